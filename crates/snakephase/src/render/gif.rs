//! Animated GIF encoding of rendered frames. One palette of at most 255
//! colours (the exact colours of the first frames pushed, or a NeuQuant
//! network trained once on them) is the file's global colour table; every later frame stores only the bounding box of the
//! pixels that changed since the frame before it, unchanged pixels in that
//! box transparent (index 255) over the kept previous frame. Palette
//! mapping and LZW compression run in parallel over the frames of a batch;
//! the animation loops forever.

use std::borrow::Cow;

use color_quant::NeuQuant;
use rayon::prelude::*;

use super::{Image, RenderError};

/// NeuQuant sampling factor of the palette (1 slowest and best, 30
/// fastest): the palette is trained once per file, so a fine factor costs
/// little.
const SPEED: i32 = 3;

/// Frames of the first batch the palette is trained on (evenly picked).
const TRAINING_FRAMES: usize = 4;

/// Palette entries of the colours; index [`TRANSPARENT`] is reserved.
const COLOURS: usize = 255;

/// The palette index of pixels unchanged since the previous frame.
const TRANSPARENT: u8 = 255;

/// An animated GIF being assembled in memory, `width × height` px.
pub struct GifWriter {
    /// Created with the palette, at the first frame.
    encoder: Option<gif::Encoder<Vec<u8>>>,
    palette: Option<Palette>,
    /// The RGBA pixels of the last frame written.
    previous: Option<Vec<u8>>,
    width: u16,
    height: u16,
    delay_cs: u16,
}

fn encode_error(e: impl std::fmt::Display) -> RenderError {
    RenderError::Encode(e.to_string())
}

impl GifWriter {
    /// A looping GIF of `width × height` px at `fps` frames per second
    /// (the delay is rounded to hundredths of a second, at least 1).
    ///
    /// # Errors
    /// [`RenderError::Encode`] for a size over 65535 px.
    pub fn new(width: u32, height: u32, fps: u32) -> Result<Self, RenderError> {
        let side = |v: u32| {
            u16::try_from(v)
                .map_err(|_| RenderError::Encode(format!("GIF side {v} px is over 65535")))
        };
        let (w, h) = (side(width)?, side(height)?);
        let delay_cs = (100.0 / f64::from(fps.max(1))).round().clamp(1.0, 65535.0) as u16;
        Ok(Self {
            encoder: None,
            palette: None,
            previous: None,
            width: w,
            height: h,
            delay_cs,
        })
    }

    /// Appends one frame (its size must be the GIF's).
    ///
    /// # Errors
    /// [`RenderError::Encode`] for a frame of another size or an encoder failure.
    pub fn push(&mut self, img: &Image) -> Result<(), RenderError> {
        self.push_all(std::slice::from_ref(img))
    }

    /// Appends frames in order, mapped to the palette and compressed in
    /// parallel.
    ///
    /// # Errors
    /// [`RenderError::Encode`] for a frame of another size or an encoder failure.
    pub fn push_all(&mut self, imgs: &[Image]) -> Result<(), RenderError> {
        if let Some(img) = imgs
            .iter()
            .find(|i| i.width != u32::from(self.width) || i.height != u32::from(self.height))
        {
            return Err(RenderError::Encode(format!(
                "frame {}x{} px in a {}x{} px GIF",
                img.width, img.height, self.width, self.height
            )));
        }
        let Some(last) = imgs.last() else {
            return Ok(());
        };
        let nq = self.palette.get_or_insert_with(|| train(imgs));
        if self.encoder.is_none() {
            let mut encoder = gif::Encoder::new(Vec::new(), self.width, self.height, &nq.rgb())
                .map_err(encode_error)?;
            encoder
                .set_repeat(gif::Repeat::Infinite)
                .map_err(encode_error)?;
            self.encoder = Some(encoder);
        }
        let (w, delay) = (usize::from(self.width), self.delay_cs);
        let previous = self.previous.as_deref();
        let frames: Vec<gif::Frame<'static>> = (0..imgs.len())
            .into_par_iter()
            .map(|i| {
                let before = if i == 0 {
                    previous
                } else {
                    Some(imgs[i - 1].rgba.as_slice())
                };
                let mut frame = indexed_frame(nq, &imgs[i].rgba, before, w);
                frame.delay = delay;
                frame.make_lzw_pre_encoded();
                frame
            })
            .collect();
        if let Some(encoder) = self.encoder.as_mut() {
            for frame in &frames {
                encoder
                    .write_lzw_pre_encoded_frame(frame)
                    .map_err(encode_error)?;
            }
        }
        self.previous = Some(last.rgba.clone());
        Ok(())
    }

    /// The finished file's bytes.
    ///
    /// # Errors
    /// [`RenderError::Encode`] when the header or trailer cannot be written.
    pub fn finish(self) -> Result<Vec<u8>, RenderError> {
        let encoder = match self.encoder {
            Some(e) => e,
            None => {
                let mut e = gif::Encoder::new(Vec::new(), self.width, self.height, &[])
                    .map_err(encode_error)?;
                e.set_repeat(gif::Repeat::Infinite).map_err(encode_error)?;
                e
            }
        };
        encoder.into_inner().map_err(encode_error)
    }
}

/// The colour table of a file: its exact colours where the training
/// frames have no more than [`COLOURS`], else a NeuQuant network.
enum Palette {
    /// Sorted RGB colours.
    Exact(Vec<[u8; 3]>),
    Quantised(NeuQuant),
}

impl Palette {
    /// The table as RGB bytes.
    fn rgb(&self) -> Vec<u8> {
        match self {
            Self::Exact(c) => c.iter().flatten().copied().collect(),
            Self::Quantised(nq) => nq.color_map_rgb(),
        }
    }

    /// The index of the entry nearest `[r, g, b]`.
    fn index_of(&self, p: [u8; 3]) -> u8 {
        match self {
            Self::Exact(c) => c.binary_search(&p).unwrap_or_else(|_| nearest(c, p)) as u8,
            Self::Quantised(nq) => nq.index_of(&[p[0], p[1], p[2], 255]) as u8,
        }
    }
}

/// The index of the colour of `c` nearest `p` (squared RGB distance).
fn nearest(c: &[[u8; 3]], p: [u8; 3]) -> usize {
    let d = |q: &[u8; 3]| -> u32 { (0..3).map(|i| u32::from(q[i].abs_diff(p[i])).pow(2)).sum() };
    (0..c.len()).min_by_key(|&i| d(&c[i])).unwrap_or(0)
}

/// The palette of `imgs`, trained on up to [`TRAINING_FRAMES`] of them,
/// evenly picked, as opaque pixels.
fn train(imgs: &[Image]) -> Palette {
    let n = imgs.len().clamp(1, TRAINING_FRAMES);
    let mut pixels = Vec::new();
    for k in 0..n {
        let img = &imgs[k * (imgs.len() - 1) / (n - 1).max(1)];
        pixels.extend(
            img.rgba
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2], 255]),
        );
    }
    let mut colours = std::collections::BTreeSet::new();
    for p in pixels.chunks_exact(4) {
        colours.insert([p[0], p[1], p[2]]);
        if colours.len() > COLOURS {
            return Palette::Quantised(NeuQuant::new(SPEED, COLOURS, &pixels));
        }
    }
    Palette::Exact(colours.into_iter().collect())
}

/// The pixel box (x0, y0, x1, y1; exclusive ends) where `rgba` differs from
/// `before`, rows `w` px wide; `None` when they are equal.
fn changed_box(rgba: &[u8], before: &[u8], w: usize) -> Option<(usize, usize, usize, usize)> {
    let mut bx: Option<(usize, usize, usize, usize)> = None;
    for (y, (row, prev)) in rgba
        .chunks_exact(4 * w)
        .zip(before.chunks_exact(4 * w))
        .enumerate()
    {
        if row == prev {
            continue;
        }
        let differs = |x: &usize| row[4 * x..4 * x + 4] != prev[4 * x..4 * x + 4];
        let x0 = (0..w).find(differs).unwrap_or(0);
        let x1 = (0..w).rev().find(differs).map_or(w, |x| x + 1);
        bx = Some(bx.map_or((x0, y, x1, y + 1), |(a, b, c, _)| {
            (a.min(x0), b, c.max(x1), y + 1)
        }));
    }
    bx
}

/// A frame of `rgba` (rows `w` px wide) in palette indices: the whole
/// image, or where `before` is given only the box of changed pixels with
/// the unchanged ones transparent (a 1×1 transparent frame when nothing
/// changed). Colours are looked up through a direct-mapped cache.
fn indexed_frame(
    nq: &Palette,
    rgba: &[u8],
    before: Option<&[u8]>,
    w: usize,
) -> gif::Frame<'static> {
    let h = rgba.len() / (4 * w).max(1);
    let (x0, y0, x1, y1) = match before {
        None => (0, 0, w, h),
        Some(b) => changed_box(rgba, b, w).unwrap_or((0, 0, 1, 1)),
    };
    const SLOTS: usize = 1 << 14;
    let mut cache = vec![(u32::MAX, 0u8); SLOTS];
    let mut index = |p: &[u8]| {
        let key = u32::from_le_bytes([p[0], p[1], p[2], 0]);
        let slot = (key.wrapping_mul(0x9E37_79B1) >> 18) as usize % SLOTS;
        if cache[slot].0 != key {
            cache[slot] = (key, nq.index_of([p[0], p[1], p[2]]));
        }
        cache[slot].1
    };
    let mut buffer = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        for x in x0..x1 {
            let i = 4 * (y * w + x);
            let p = &rgba[i..i + 4];
            let same = before.is_some_and(|b| b[i..i + 4] == *p);
            buffer.push(if same { TRANSPARENT } else { index(p) });
        }
    }
    let side = |v: usize| u16::try_from(v).unwrap_or(u16::MAX);
    gif::Frame {
        left: side(x0),
        top: side(y0),
        width: side(x1 - x0),
        height: side(y1 - y0),
        buffer: Cow::Owned(buffer),
        transparent: before.map(|_| TRANSPARENT),
        dispose: gif::DisposalMethod::Keep,
        ..gif::Frame::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w × h` image of a grey ramp with a red square at (x, 2).
    fn image(w: u32, h: u32, x: u32) -> Image {
        let mut rgba = Vec::new();
        for py in 0..h {
            for px in 0..w {
                let on = (x..x + 3).contains(&px) && (2..5).contains(&py);
                let g = (px * 255 / w) as u8;
                rgba.extend(if on {
                    [220, 20, 20, 255]
                } else {
                    [g, g, g, 255]
                });
            }
        }
        Image {
            width: w,
            height: h,
            rgba,
        }
    }

    #[test]
    fn frames_decode_to_the_images() {
        let imgs: Vec<Image> = (0..5).map(|k| image(40, 12, 3 * k)).collect();
        let mut g = GifWriter::new(40, 12, 20).unwrap();
        g.push_all(&imgs[..2]).unwrap();
        g.push_all(&imgs[2..]).unwrap();
        g.push(&imgs[4]).unwrap();
        let bytes = g.finish().unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(std::io::Cursor::new(bytes)).unwrap();
        let mut screen = vec![0u8; 40 * 12 * 4];
        let mut n = 0;
        while let Some(f) = dec.read_next_frame().unwrap() {
            let (l, t, fw) = (
                usize::from(f.left),
                usize::from(f.top),
                usize::from(f.width),
            );
            for (i, p) in f.buffer.chunks_exact(4).enumerate() {
                if p[3] != 0 {
                    let at = 4 * ((t + i / fw) * 40 + l + i % fw);
                    screen[at..at + 4].copy_from_slice(p);
                }
            }
            let want = &imgs[n.min(4)].rgba;
            let worst = screen
                .iter()
                .zip(want)
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap();
            assert!(worst <= 12, "frame {n}: worst channel error {worst}");
            n += 1;
        }
        assert_eq!(n, 6);
    }

    #[test]
    fn a_frame_of_another_size_is_refused() {
        let mut g = GifWriter::new(40, 12, 20).unwrap();
        assert!(g.push(&image(20, 12, 0)).is_err());
    }
}
