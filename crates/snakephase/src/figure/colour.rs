//! Colours: [`Rgba`] (sRGB, straight alpha) and the [`Colormap`] tables
//! heat maps and colorbars are coloured through.

/// An sRGB colour with straight (not premultiplied) alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    /// Opaque black.
    pub const BLACK: Self = Self([0, 0, 0, 255]);
    /// Opaque white.
    pub const WHITE: Self = Self([255, 255, 255, 255]);
    /// Dark grey for axes and text.
    pub const DARK: Self = Self([34, 34, 34, 255]);
    /// Neutral grey for masked (singular) heat-map cells.
    pub const MASKED: Self = Self([190, 190, 190, 255]);
    /// matplotlib's tab10 palette, for series without a colour of their own.
    pub const PALETTE: [Self; 6] = [
        Self([31, 119, 180, 255]),
        Self([255, 127, 14, 255]),
        Self([44, 160, 44, 255]),
        Self([214, 39, 40, 255]),
        Self([148, 103, 189, 255]),
        Self([140, 86, 75, 255]),
    ];

    /// An opaque colour.
    #[must_use]
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self([r, g, b, 255])
    }

    /// This colour mixed toward `toward` by `t` in 0..=1 (0 = unchanged).
    /// Used for fading snapshots: opaque mixing never double-blends where
    /// two strokes of one snapshot overlap.
    #[must_use]
    pub fn mix(self, toward: Self, t: f32) -> Self {
        let t = t.clamp(0.0, 1.0);
        let mut out = [0u8; 4];
        for (k, o) in out.iter_mut().enumerate() {
            let a = f32::from(self.0[k]);
            let b = f32::from(toward.0[k]);
            *o = (a + (b - a) * t).round() as u8;
        }
        Self(out)
    }

    /// `#rrggbb` for SVG.
    #[must_use]
    pub(crate) fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0[0], self.0[1], self.0[2])
    }
}

/// A colour table: diverging tables for signed fields (centred at 0),
/// sequential ones for magnitudes. Backed by the `colorous` gradients; the
/// value names are what `--colormap` accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Colormap {
    /// ColorBrewer RdBu: negative red, positive blue, as the paper's Fig 4
    /// (the text of §3.3: "negative regions of dA_θ (shown as red in Figure 4)").
    RdBu,
    /// ColorBrewer RdYlBu (diverging).
    RdYlBu,
    /// ColorBrewer Spectral (diverging).
    Spectral,
    /// ColorBrewer PiYG (diverging).
    PiYG,
    /// ColorBrewer PRGn (diverging).
    PRGn,
    /// ColorBrewer PuOr (diverging).
    PuOr,
    /// ColorBrewer BrBG (diverging).
    BrBG,
    /// Viridis, for sign-definite quantities.
    Viridis,
    /// Plasma (sequential).
    Plasma,
    /// Inferno (sequential).
    Inferno,
    /// Magma (sequential).
    Magma,
    /// Cividis (sequential).
    Cividis,
}

impl Colormap {
    /// ColorBrewer RdBu, the default for signed fields.
    pub const RED_BLUE: Self = Self::RdBu;
    /// Viridis, the default for sign-definite quantities.
    pub const VIRIDIS: Self = Self::Viridis;

    /// Every table, diverging ones first.
    pub const ALL: [Self; 12] = [
        Self::RdBu,
        Self::RdYlBu,
        Self::Spectral,
        Self::PiYG,
        Self::PRGn,
        Self::PuOr,
        Self::BrBG,
        Self::Viridis,
        Self::Plasma,
        Self::Inferno,
        Self::Magma,
        Self::Cividis,
    ];

    /// Every accepted name, diverging ones first.
    pub const NAMES: [&'static str; 12] = [
        "rdbu", "rdylbu", "spectral", "piyg", "prgn", "puor", "brbg", "viridis", "plasma",
        "inferno", "magma", "cividis",
    ];

    /// The name as `--colormap` takes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Whether it is a diverging table (its middle is the zero of a signed field).
    #[must_use]
    pub(crate) fn is_diverging(self) -> bool {
        matches!(
            self,
            Self::RdBu
                | Self::RdYlBu
                | Self::Spectral
                | Self::PiYG
                | Self::PRGn
                | Self::PuOr
                | Self::BrBG
        )
    }

    /// Looks a colormap up by name (case-insensitive).
    ///
    /// # Errors
    /// A message listing the accepted names.
    pub fn parse(name: &str) -> Result<Self, String> {
        let lower = name.trim().to_ascii_lowercase();
        Self::ALL
            .into_iter()
            .find(|c| c.name() == lower)
            .ok_or_else(|| {
                format!(
                    "unknown colormap '{name}' (expected one of {})",
                    Self::NAMES.join(", ")
                )
            })
    }

    fn gradient(self) -> colorous::Gradient {
        match self {
            Self::RdBu => colorous::RED_BLUE,
            Self::RdYlBu => colorous::RED_YELLOW_BLUE,
            Self::Spectral => colorous::SPECTRAL,
            Self::PiYG => colorous::PINK_GREEN,
            Self::PRGn => colorous::PURPLE_GREEN,
            Self::PuOr => colorous::PURPLE_ORANGE,
            Self::BrBG => colorous::BROWN_GREEN,
            Self::Viridis => colorous::VIRIDIS,
            Self::Plasma => colorous::PLASMA,
            Self::Inferno => colorous::INFERNO,
            Self::Magma => colorous::MAGMA,
            Self::Cividis => colorous::CIVIDIS,
        }
    }

    /// Entries in the lookup table uploaded to the GPU.
    pub const LUT_SIZE: usize = 256;

    /// The lookup table: [`Self::LUT_SIZE`] RGBA8 entries from t = 0 to 1.
    #[must_use]
    pub fn lut(self) -> Vec<[u8; 4]> {
        let g = self.gradient();
        (0..Self::LUT_SIZE)
            .map(|i| {
                let c = g.eval_continuous(i as f64 / (Self::LUT_SIZE - 1) as f64);
                [c.r, c.g, c.b, 255]
            })
            .collect()
    }

    /// CPU twin of `colormap()` in `shaders/shared/colormap.wgsl`: the LUT
    /// linearly interpolated at t (clamped to 0..=1), rounded to 8 bits.
    #[must_use]
    pub fn eval(lut: &[[u8; 4]], t: f32) -> [u8; 4] {
        let x = t.clamp(0.0, 1.0) * (lut.len() - 1) as f32;
        let i = (x.floor() as usize).min(lut.len() - 2);
        let f = x - i as f32;
        let mut out = [255u8; 4];
        for k in 0..3 {
            let a = f32::from(lut[i][k]) / 255.0;
            let b = f32::from(lut[i + 1][k]) / 255.0;
            out[k] = ((a + (b - a) * f) * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Colormap;

    #[test]
    fn names_round_trip_and_diverging_first() {
        for (i, c) in Colormap::ALL.into_iter().enumerate() {
            assert_eq!(Colormap::parse(c.name()), Ok(c));
            assert_eq!(Colormap::parse(&c.name().to_uppercase()), Ok(c));
            assert_eq!(c.is_diverging(), i < 7);
        }
        assert!(Colormap::parse("jet").is_err());
    }
}
