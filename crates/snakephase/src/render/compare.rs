//! Image comparison with NVIDIA FLIP (the `nv-flip` crate, as wgpu's own
//! image tests use it): the check snakephase's golden tests make, offered to
//! users so they can golden-test their own figures (`snakephase compare`).

use thiserror::Error;

use super::Image;

/// A comparison that could not be made.
#[derive(Debug, Error)]
pub enum CompareError {
    /// A file is not a readable 8-bit PNG.
    #[error("{path}: not a readable 8-bit PNG ({detail})")]
    Decode {
        /// The file.
        path: String,
        /// The decoder's reason.
        detail: String,
    },
    /// The PNG declares more than [`MAX_PIXELS`] pixels.
    #[error("{path}: a {width}x{height} image is over the {} million pixels compared", MAX_PIXELS / 1_000_000)]
    TooLarge {
        /// The file.
        path: String,
        /// Declared width, px.
        width: u32,
        /// Declared height, px.
        height: u32,
    },
    /// The two images differ in size.
    #[error("the images differ in size: {a_w}x{a_h} and {b_w}x{b_h}")]
    Size {
        /// First width, px.
        a_w: u32,
        /// First height, px.
        a_h: u32,
        /// Second width, px.
        b_w: u32,
        /// Second height, px.
        b_h: u32,
    },
}

/// FLIP limits: the mean error over the image and the error at a
/// percentile (FLIP errors lie in 0..1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Largest allowed mean FLIP error.
    pub mean: f32,
    /// Percentile checked, e.g. 0.999.
    pub percentile: f32,
    /// Largest allowed FLIP error at that percentile.
    pub at_percentile: f32,
}

impl Default for Thresholds {
    /// The limits of snakephase's own golden tests: lavapipe reproduces its
    /// goldens exactly and llvmpipe differs by a mean ≤ 1e-5 and p99.9 ≤
    /// 2.2e-3 in heat-map arithmetic, so mean 1e-3 and p99.9 5e-2 leave ≥ 10×
    /// headroom while a missing gait loop (mean 0.0156, p99.9 0.98) fails.
    fn default() -> Self {
        Self {
            mean: 0.001,
            percentile: 0.999,
            at_percentile: 0.05,
        }
    }
}

/// The outcome of one comparison.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Mean FLIP error.
    pub mean: f32,
    /// FLIP error at the thresholds' percentile.
    pub at_percentile: f32,
    /// Whether both are within the thresholds.
    pub within: bool,
    /// The FLIP error map as RGBA8 (magma colour map), same size.
    pub difference_rgba: Vec<u8>,
}

/// The most pixels a compared image may have (33.5 million, e.g. 8192 ×
/// 4096): the comparison holds several float images of that size, and a
/// PNG of a few hundred bytes can declare 32000 × 32000.
pub const MAX_PIXELS: u64 = 1 << 25;

/// Decodes a PNG (any 8-bit colour type) to RGBA8. The size its header
/// declares is checked against [`MAX_PIXELS`] before any pixel buffer is
/// allocated.
///
/// # Errors
/// [`CompareError::Decode`], [`CompareError::TooLarge`].
pub fn decode_png(bytes: &[u8], path: &str) -> Result<Image, CompareError> {
    let err = |detail: String| CompareError::Decode {
        path: path.to_string(),
        detail,
    };
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(|e| err(e.to_string()))?;
    let (w, h) = (reader.info().width, reader.info().height);
    if u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(CompareError::TooLarge {
            path: path.to_string(),
            width: w,
            height: h,
        });
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| err("image too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| err(e.to_string()))?;
    buf.truncate(info.buffer_size());
    let rgba = match info.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::Rgb => buf
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        png::ColorType::GrayscaleAlpha => buf
            .chunks_exact(2)
            .flat_map(|p| [p[0], p[0], p[0], p[1]])
            .collect(),
        png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g, 255]).collect(),
        png::ColorType::Indexed => return Err(err("palette not expanded".into())),
    };
    Ok(Image {
        width: info.width,
        height: info.height,
        rgba,
    })
}

/// Compares `actual` with `reference` (alpha ignored, as FLIP compares RGB).
///
/// # Errors
/// [`CompareError::Size`] when the sizes differ.
pub fn compare(
    reference: &Image,
    actual: &Image,
    limits: Thresholds,
) -> Result<Comparison, CompareError> {
    if (reference.width, reference.height) != (actual.width, actual.height) {
        return Err(CompareError::Size {
            a_w: reference.width,
            a_h: reference.height,
            b_w: actual.width,
            b_h: actual.height,
        });
    }
    let rgb = |i: &Image| -> Vec<u8> {
        i.rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    };
    let r = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &rgb(reference));
    let a = nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &rgb(actual));
    let err = nv_flip::flip(r, a, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&err);
    let mean = pool.mean();
    let at_percentile = pool.get_percentile(limits.percentile, false);
    let difference_rgba = err
        .apply_color_lut(&nv_flip::magma_lut())
        .to_vec()
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    Ok(Comparison {
        mean,
        at_percentile,
        within: mean <= limits.mean && at_percentile <= limits.at_percentile,
        difference_rgba,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Image {
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                rgba.extend_from_slice(&f(x, y));
            }
        }
        Image {
            width: w,
            height: h,
            rgba,
        }
    }

    #[test]
    fn identical_within_changed_outside() {
        let a = image(64, 48, |x, y| [(x * 4) as u8, (y * 5) as u8, 128, 255]);
        let same = compare(&a, &a, Thresholds::default()).unwrap();
        assert!(same.within && same.mean == 0.0);
        let b = image(64, 48, |x, y| {
            if (20..40).contains(&x) && (10..30).contains(&y) {
                [255, 255, 255, 255]
            } else {
                [(x * 4) as u8, (y * 5) as u8, 128, 255]
            }
        });
        let diff = compare(&a, &b, Thresholds::default()).unwrap();
        assert!(!diff.within && diff.mean > 0.01, "{}", diff.mean);
        assert_eq!(diff.difference_rgba.len(), a.rgba.len());
        let small = image(8, 8, |_, _| [0, 0, 0, 255]);
        assert!(matches!(
            compare(&a, &small, Thresholds::default()),
            Err(CompareError::Size { .. })
        ));
    }

    #[test]
    fn png_round_trip() {
        let a = image(5, 3, |x, y| [x as u8 * 40, y as u8 * 80, 7, 255]);
        let bytes = crate::export::encode_png(5, 3, &a.rgba, &[]).unwrap();
        let back = decode_png(&bytes, "a.png").unwrap();
        assert_eq!(back.rgba, a.rgba);
        assert!(decode_png(b"not a png", "x.png").is_err());
    }
}
