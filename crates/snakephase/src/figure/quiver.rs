//! Vector-field arrows on a sub-sampled grid (Fig 12).

use super::Rgba;

/// Arrows of a 2-D vector field: each arrow is centred on its base point
/// (data units) and points along its vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Quiver {
    /// (base point, vector) pairs, data units.
    pub arrows: Vec<([f64; 2], [f64; 2])>,
    /// Grid spacing of the base points (x, y), data units: the length of a
    /// reference arrow.
    pub spacing: [f64; 2],
    /// Colour.
    pub color: Rgba,
    /// Shaft width, logical px.
    pub width: f32,
}

impl Quiver {
    /// Dark grey arrows at (base point, vector) pairs whose base points are
    /// `spacing` (x, y) apart, data units. Vectors are stored as given; the
    /// drawn length is set by `Quiver::scaled`.
    #[must_use]
    pub fn new(arrows: Vec<([f64; 2], [f64; 2])>, spacing: [f64; 2]) -> Self {
        Self {
            arrows,
            spacing,
            color: Rgba::rgb(30, 30, 30),
            width: 1.1,
        }
    }

    /// The arrows as drawn, as (tail, tip) in data units, centred on their
    /// grid points: the reference
    /// magnitude (the 90th percentile of |v|) spans 0.9 of a grid spacing,
    /// longer vectors are clipped to that length (the field is unbounded
    /// near singular configurations), shorter ones scale linearly.
    #[must_use]
    pub(crate) fn scaled(&self) -> Vec<([f64; 2], [f64; 2])> {
        let mut mags: Vec<f64> = self
            .arrows
            .iter()
            .map(|(_, v)| (v[0] * v[0] + v[1] * v[1]).sqrt())
            .collect();
        mags.sort_by(f64::total_cmp);
        let reference = mags
            .get(((mags.len() as f64) * 0.9) as usize)
            .copied()
            .or(mags.last().copied())
            .filter(|m| *m > 0.0)
            .unwrap_or(1.0);
        self.arrows
            .iter()
            .map(|&(p, v)| {
                let m = (v[0] * v[0] + v[1] * v[1]).sqrt();
                let k = if m > reference {
                    1.0 / m
                } else {
                    1.0 / reference
                };
                let half = [
                    0.45 * self.spacing[0] * v[0] * k,
                    0.45 * self.spacing[1] * v[1] * k,
                ];
                (
                    [p[0] - half[0], p[1] - half[1]],
                    [p[0] + half[0], p[1] + half[1]],
                )
            })
            .collect()
    }
}
