//! Animated GIF encoding of rendered frames: each frame gets its own
//! 256-colour palette (NeuQuant through `gif::Frame::from_rgba_speed`),
//! the animation loops forever.

use super::{Image, RenderError};

/// NeuQuant sampling factor of the palettes (1 slowest and best, 30
/// fastest): 10 gives a good palette at a tenth of the slowest cost.
const SPEED: i32 = 10;

/// An animated GIF being assembled in memory, `width × height` px.
pub struct GifWriter {
    encoder: gif::Encoder<Vec<u8>>,
    width: u16,
    height: u16,
    delay_cs: u16,
}

impl GifWriter {
    /// A looping GIF of `width × height` px at `fps` frames per second
    /// (the delay is rounded to hundredths of a second, at least 1).
    ///
    /// # Errors
    /// [`RenderError::Encode`] for a size over 65535 px or an encoder failure.
    pub fn new(width: u32, height: u32, fps: u32) -> Result<Self, RenderError> {
        let side = |v: u32| {
            u16::try_from(v)
                .map_err(|_| RenderError::Encode(format!("GIF side {v} px is over 65535")))
        };
        let (w, h) = (side(width)?, side(height)?);
        let mut encoder = gif::Encoder::new(Vec::new(), w, h, &[])
            .map_err(|e| RenderError::Encode(e.to_string()))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| RenderError::Encode(e.to_string()))?;
        let delay_cs = (100.0 / f64::from(fps.max(1))).round().clamp(1.0, 65535.0) as u16;
        Ok(Self {
            encoder,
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

    /// Appends frames in order, their palettes quantised in parallel.
    ///
    /// # Errors
    /// [`RenderError::Encode`] for a frame of another size or an encoder failure.
    pub fn push_all(&mut self, imgs: &[Image]) -> Result<(), RenderError> {
        use rayon::prelude::*;
        if let Some(img) = imgs
            .iter()
            .find(|i| i.width != u32::from(self.width) || i.height != u32::from(self.height))
        {
            return Err(RenderError::Encode(format!(
                "frame {}x{} px in a {}x{} px GIF",
                img.width, img.height, self.width, self.height
            )));
        }
        let (w, h, delay) = (self.width, self.height, self.delay_cs);
        let frames: Vec<gif::Frame<'static>> = imgs
            .par_iter()
            .map(|img| {
                let mut rgba = img.rgba.clone();
                let mut frame = gif::Frame::from_rgba_speed(w, h, &mut rgba, SPEED);
                frame.delay = delay;
                frame
            })
            .collect();
        for frame in &frames {
            self.encoder
                .write_frame(frame)
                .map_err(|e| RenderError::Encode(e.to_string()))?;
        }
        Ok(())
    }

    /// The finished file's bytes.
    ///
    /// # Errors
    /// [`RenderError::Encode`] when the trailer cannot be written.
    pub fn finish(self) -> Result<Vec<u8>, RenderError> {
        self.encoder
            .into_inner()
            .map_err(|e| RenderError::Encode(e.to_string()))
    }
}
