//! Animated GIF encoding of rendered frames: each frame gets its own
//! 256-colour palette (NeuQuant through `gif::Frame::from_rgba_speed`),
//! the animation loops forever.

use super::{Image, RenderError};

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
        if img.width != u32::from(self.width) || img.height != u32::from(self.height) {
            return Err(RenderError::Encode(format!(
                "frame {}x{} px in a {}x{} px GIF",
                img.width, img.height, self.width, self.height
            )));
        }
        let mut rgba = img.rgba.clone();
        // Speed 10: a good palette at a tenth of the slowest quantiser's cost.
        let mut frame = gif::Frame::from_rgba_speed(self.width, self.height, &mut rgba, 10);
        frame.delay = self.delay_cs;
        self.encoder
            .write_frame(&frame)
            .map_err(|e| RenderError::Encode(e.to_string()))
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
