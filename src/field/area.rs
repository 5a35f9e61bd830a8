//! Area integrals of height functions over the region a closed loop in the
//! commanded plane encloses: ∬ w(α) h(α) dα_i dα_j, each grid cell weighted
//! by the loop's winding number w about its centre (counter-clockwise
//! positive), evaluated with the CPU evaluator ([`super::cpu`]).
//!
//! With h = d(−A) (`dA_*`) this is the Stokes estimate of eq 11; with
//! h = D(−A) = d(−A) + [X₁, X₂] (`DA_*`, the total Lie bracket) it is the
//! corrected displacement estimate of the loop, which adds the leading
//! noncommutative (body-frame rotation) effect; both are exact in the θ row
//! and agree there. Loops that enclose or touch a singular configuration
//! are rejected (§3.3 of Dear et al., IJRR 2020: such a loop encloses two
//! regions).

use super::{cpu, Axis, BodyRow, Component, FieldError, ShapeGrid, Slice};
use crate::model::{Commanded, Joint, Snake};

/// Which height function to integrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Height {
    /// d(−A), the curl (`dA_*`): the Stokes estimate.
    Curl,
    /// D(−A), the total Lie bracket (`DA_*`): the corrected estimate.
    Total,
}

impl Height {
    fn component(self, r: BodyRow) -> Component {
        match self {
            Self::Curl => Component::DA(r),
            Self::Total => Component::TotalDA(r),
        }
    }
}

/// Winding number of the closed polyline `lp` about `p`.
#[must_use]
pub fn winding(lp: &[[f64; 2]], p: [f64; 2]) -> i32 {
    let mut w = 0;
    for k in 0..lp.len() {
        let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
        let cross = (b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1]);
        if a[1] <= p[1] {
            if b[1] > p[1] && cross > 0.0 {
                w += 1;
            }
        } else if b[1] <= p[1] && cross < 0.0 {
            w -= 1;
        }
    }
    w
}

/// The corrected displacement estimate of a loop: ∬ w D(−A) dα over the
/// region the closed polyline `loop_rad` of (α_i, α_j) points (rad)
/// encloses, per body row (x, y, θ), in the units of the body displacement
/// (link lengths for x, y; rad for θ). Shorthand for [`area_integral`]
/// with [`Height::Total`].
///
/// # Errors
/// As [`area_integral`].
pub fn corrected_displacement(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    n: usize,
) -> Result<[f64; 3], FieldError> {
    area_integral(snake, cmd, loop_rad, others, n, Height::Total)
}

/// ∬ w(α) h_r(α) dα over the plane of `cmd` for the closed polyline
/// `loop_rad` of (α_i, α_j) points (rad), on an `n`×`n` grid of cell
/// centres over the loop's bounding box; `others` gives the constant value
/// of every non-commanded joint (0-based index, rad). Cell-centre
/// quadrature: boundary cells give an O(h) error.
///
/// # Errors
/// [`FieldError::Loop`] for fewer than three points, n < 8 or no area;
/// [`FieldError::SingularInside`] when a grid point inside the loop or a
/// loop vertex is singular, or det changes sign inside; model and slice
/// errors for bad joints.
pub fn area_integral(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    n: usize,
    height: Height,
) -> Result<[f64; 3], FieldError> {
    if loop_rad.len() < 3 || n < 8 {
        return Err(FieldError::Loop(
            "needs a loop of at least 3 points and at least 8 cells per axis",
        ));
    }
    let lo = |c: usize| loop_rad.iter().map(|p| p[c]).fold(f64::INFINITY, f64::min);
    let hi = |c: usize| {
        loop_rad
            .iter()
            .map(|p| p[c])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (x0, x1, y0, y1) = (lo(0), hi(0), lo(1), hi(1));
    let (hx, hy) = ((x1 - x0) / n as f64, (y1 - y0) / n as f64);
    if !(hx > 0.0 && hy > 0.0 && hx.is_finite() && hy.is_finite()) {
        return Err(FieldError::Loop("the loop encloses no area"));
    }
    let xa = Axis::new(x0 + 0.5 * hx, x1 - 0.5 * hx, n)?;
    let ya = Axis::new(y0 + 0.5 * hy, y1 - 0.5 * hy, n)?;
    let mut grid = ShapeGrid::new(*snake, cmd, xa, ya);
    for &(l, v) in others {
        grid = grid.with_slice(Joint::new(l + 1)?, Slice::constant(v))?;
    }
    let fields: Vec<_> = [BodyRow::X, BodyRow::Y, BodyRow::Theta]
        .iter()
        .map(|&r| cpu::evaluate(&grid, height.component(r), None))
        .collect::<Result<_, _>>()?;
    let det = cpu::evaluate(&grid, Component::Det, None)?;
    let mut region_sign = 0.0;
    let mut out = [0.0; 3];
    for iy in 0..n {
        for ix in 0..n {
            let p = [xa.at(ix), ya.at(iy)];
            let w = winding(loop_rad, p);
            if w == 0 {
                continue;
            }
            let singular = FieldError::SingularInside {
                a_i: p[0],
                a_j: p[1],
            };
            // A sign change of det inside the region is a singular line.
            let sg = det.get(ix, iy, 0).map_or(0.0, f64::signum);
            if sg == 0.0 || region_sign * sg < 0.0 {
                return Err(singular);
            }
            region_sign = sg;
            for (r, f) in fields.iter().enumerate() {
                out[r] += f64::from(w) * f.get(ix, iy, 0).ok_or(singular.clone())? * hx * hy;
            }
        }
    }
    check_loop(snake, cmd, loop_rad, others, region_sign)?;
    Ok(out)
}

/// The loop itself must not touch a singular configuration: det keeps the
/// sign `sign` of the enclosed region (or of the first vertex) along it.
fn check_loop(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    mut sign: f64,
) -> Result<(), FieldError> {
    let mut b = vec![0.0; snake.joints()];
    for &(l, v) in others {
        if let Some(x) = b.get_mut(l) {
            *x = v;
        }
    }
    for p in loop_rad {
        b[cmd.first.index()] = p[0];
        b[cmd.second.index()] = p[1];
        let det = snake
            .connection(cmd, &b)
            .map(|c| c.det_normalized)
            .unwrap_or(0.0);
        if det == 0.0 || sign * det < 0.0 {
            return Err(FieldError::SingularInside {
                a_i: p[0],
                a_j: p[1],
            });
        }
        sign = det.signum();
    }
    Ok(())
}
