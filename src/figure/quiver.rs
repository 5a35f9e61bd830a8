//! Vector-field arrows on a sub-sampled grid (Fig 12).

use crate::field::Field;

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
    /// About `per_axis` arrows along each axis of a two-channel field, at
    /// grid points (never interpolated), skipping masked points. Vectors are
    /// stored as computed; the drawn length is set by [`Quiver::scaled`].
    #[must_use]
    pub fn from_field(field: &Field, per_axis: usize) -> Self {
        let per_axis = per_axis.max(2);
        let (nx, ny) = (field.nx(), field.ny());
        let sx = ((nx - 1) / (per_axis - 1)).max(1);
        let sy = ((ny - 1) / (per_axis - 1)).max(1);
        let mut arrows = Vec::new();
        // Centre the sub-grid in the field.
        let ox = ((nx - 1) % sx) / 2;
        let oy = ((ny - 1) % sy) / 2;
        for iy in (oy..ny).step_by(sy) {
            for ix in (ox..nx).step_by(sx) {
                let (Some(u), Some(v)) = (
                    field.get(ix, iy, 0),
                    field.get(ix, iy, 1.min(field.channels() - 1)),
                ) else {
                    continue;
                };
                if u.is_finite() && v.is_finite() {
                    arrows.push(([field.grid.x.at(ix), field.grid.y.at(iy)], [u, v]));
                }
            }
        }
        Self {
            arrows,
            spacing: [
                field.grid.x.step() * sx as f64,
                field.grid.y.step() * sy as f64,
            ],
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
    pub fn scaled(&self) -> Vec<([f64; 2], [f64; 2])> {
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
