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

    /// Smallest and largest valid value (NaN values are skipped; a grid
    /// whose valid values are all NaN gives (NaN, NaN)).
    #[must_use]
    pub(crate) fn range(&self) -> Option<(f32, f32)> {
        use rayon::prelude::*;
        // Blocks in parallel, each in sixteen branch-free lanes: at memory
        // speed (a 1024² grid in a fraction of a millisecond).
        const BLOCK: usize = 1 << 16;
        let (lo, hi, any) = self
            .values
            .par_chunks(BLOCK)
            .zip(self.valid.par_chunks(BLOCK))
            .map(|(v, ok)| lane_range(v, ok))
            .reduce(
                || ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES], false),
                |(lo, hi, any), (lo2, hi2, any2)| {
                    (
                        std::array::from_fn(|j| lo[j].min(lo2[j])),
                        std::array::from_fn(|j| hi[j].max(hi2[j])),
                        any | any2,
                    )
                },
            );
        if !any {
            return None;
        }
        let lo = lo.into_iter().fold(f32::INFINITY, f32::min);
        let hi = hi.into_iter().fold(f32::NEG_INFINITY, f32::max);
        // Only NaN seen: no lane moved (+∞ and −∞ alone set one side).
        if lo == f32::INFINITY && hi == f32::NEG_INFINITY {
            // Every valid value is NaN.
            return Some((f32::NAN, f32::NAN));
        }
        Some((lo, hi))
    }
}

/// Lanes of [`lane_range`].
const LANES: usize = 16;

/// Per-lane smallest and largest valid value of `values` (lane j holds
/// every value at an index ≡ j mod [`LANES`]; ±∞ where none), and whether
/// any value is valid. Comparisons are false for NaN, so NaN values never
/// enter a lane.
fn lane_range(values: &[f32], valid: &[bool]) -> ([f32; LANES], [f32; LANES], bool) {
    let mut lo = [f32::INFINITY; LANES];
    let mut hi = [f32::NEG_INFINITY; LANES];
    let mut any = false;
    let chunks = values.chunks_exact(LANES);
    let oks = valid.chunks_exact(LANES);
    let (rest_v, rest_ok) = (chunks.remainder(), oks.remainder());
    for (v, ok) in chunks.zip(oks) {
        // Fixed-size lanes: no bounds checks, so the loop vectorises.
        let (Ok(v), Ok(ok)) = (<&[f32; LANES]>::try_from(v), <&[bool; LANES]>::try_from(ok)) else {
            continue;
        };
        for j in 0..LANES {
            let (x, m) = (v[j], ok[j]);
            lo[j] = if m && x < lo[j] { x } else { lo[j] };
            hi[j] = if m && x > hi[j] { x } else { hi[j] };
            any |= m;
        }
    }
    for (&x, &m) in rest_v.iter().zip(rest_ok) {
        lo[0] = if m && x < lo[0] { x } else { lo[0] };
        hi[0] = if m && x > hi[0] { x } else { hi[0] };
        any |= m;
    }
    (lo, hi, any)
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

impl ValueRange {
    /// The [lo, hi] this choice gives for data whose valid values span
    /// `data()` ([`ScalarGrid::range`], asked only when needed), never
    /// empty: a single value v becomes [v − |v|, v + |v|] (1e-12 at least
    /// for |v|); no data gives [0, 1] ([−1, 1] when symmetric).
    #[must_use]
    pub(crate) fn resolve(self, data: impl FnOnce() -> Option<(f32, f32)>) -> (f64, f64) {
        let (lo, hi) = match self {
            Self::Fixed(lo, hi) => (lo, hi),
            Self::Data => data().map_or((0.0, 1.0), |(a, b)| (f64::from(a), f64::from(b))),
            Self::Symmetric => {
                let v = data().map_or(1.0, |(a, b)| f64::from(a.abs().max(b.abs())));
                (-v, v)
            }
        };
        if hi > lo {
            (lo, hi)
        } else {
            let m = lo.abs().max(1e-12);
            (lo - m, lo + m)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain fold over valid values that [`ScalarGrid::range`] speeds up.
    fn reference_range(g: &ScalarGrid) -> Option<(f32, f32)> {
        let mut out: Option<(f32, f32)> = None;
        for (v, ok) in g.values.iter().zip(&g.valid) {
            if *ok {
                out = Some(match out {
                    None => (*v, *v),
                    Some((lo, hi)) => (lo.min(*v), hi.max(*v)),
                });
            }
        }
        out
    }

    #[test]
    fn range_matches_the_plain_fold_with_masks_nans_and_remainders() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for n in [1usize, 5, 16, 17, 33, 1000] {
            let mut values = Vec::new();
            let mut valid = Vec::new();
            for _ in 0..n {
                let r = next();
                values.push(match r % 11 {
                    0 => f32::NAN,
                    _ => ((r >> 16) % 2001) as f32 / 10.0 - 100.0,
                });
                valid.push(r % 5 != 0);
            }
            let g = ScalarGrid::new((0.0, 1.0), (0.0, 1.0), n, 1, values, valid);
            assert_eq!(g.range(), reference_range(&g), "n = {n}");
        }
        let none = ScalarGrid::new((0.0, 1.0), (0.0, 1.0), 3, 1, vec![1.0; 3], vec![false; 3]);
        assert_eq!(none.range(), None);
        let nans = ScalarGrid::new(
            (0.0, 1.0),
            (0.0, 1.0),
            2,
            1,
            vec![f32::NAN; 2],
            vec![true; 2],
        );
        assert!(nans.range().is_some_and(|(a, b)| a.is_nan() && b.is_nan()));
    }
}
