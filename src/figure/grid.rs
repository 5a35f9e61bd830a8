//! Scalar grids: [`ScalarGrid`] (values on a regular grid with a validity
//! mask) and [`ValueRange`] (how a heat map's range is chosen).

/// A scalar field on a regular grid, as a heat map or contours draw it:
/// `values[iy * nx + ix]` at x = x_lo + ix·(x_hi − x_lo)/(nx − 1), the same
/// for y (row 0 at the bottom). Cells with `valid == false` are masked.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarGrid {
    /// x of column 0 and of column nx − 1.
    pub x: (f64, f64),
    /// y of row 0 and of row ny − 1.
    pub y: (f64, f64),
    /// Columns.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Values, row-major; masked points hold 0.
    pub values: Vec<f32>,
    /// Validity mask.
    pub valid: Vec<bool>,
}

impl ScalarGrid {
    /// A grid from its values: `values[iy * nx + ix]` at x from `x.0` to
    /// `x.1` and y from `y.0` to `y.1`; `valid` masks points (masked values
    /// should hold 0). Both vectors have `nx · ny` entries.
    #[must_use]
    pub fn new(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        values: Vec<f32>,
        valid: Vec<bool>,
    ) -> Self {
        Self {
            x,
            y,
            nx,
            ny,
            values,
            valid,
        }
    }

    /// A grid sampled from `f(x, y)`; non-finite results are masked.
    #[must_use]
    pub fn from_fn(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        f: impl Fn(f64, f64) -> f64,
    ) -> Self {
        let nx = nx.max(2);
        let ny = ny.max(2);
        let mut values = vec![0f32; nx * ny];
        let mut valid = vec![false; nx * ny];
        for iy in 0..ny {
            let yv = y.0 + (y.1 - y.0) * iy as f64 / (ny - 1) as f64;
            for ix in 0..nx {
                let xv = x.0 + (x.1 - x.0) * ix as f64 / (nx - 1) as f64;
                let v = f(xv, yv) as f32;
                if v.is_finite() {
                    values[iy * nx + ix] = v;
                    valid[iy * nx + ix] = true;
                }
            }
        }
        Self::new(x, y, nx, ny, values, valid)
    }

    /// Smallest and largest valid value.
    #[must_use]
    pub fn range(&self) -> Option<(f32, f32)> {
        let mut out: Option<(f32, f32)> = None;
        for (v, ok) in self.values.iter().zip(&self.valid) {
            if *ok {
                out = Some(match out {
                    None => (*v, *v),
                    Some((lo, hi)) => (lo.min(*v), hi.max(*v)),
                });
            }
        }
        out
    }
}

/// How a heat map's value range is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ValueRange {
    /// [−v, v] with v the largest |value|: 0 sits at the colormap's middle.
    Symmetric,
    /// [min, max] of the valid values.
    Data,
    /// A given [lo, hi].
    Fixed(f64, f64),
}
