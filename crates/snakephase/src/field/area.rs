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

use super::{cpu, Axis, BodyRow, Component, Field, FieldError, ShapeGrid, Slice};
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

/// The corrected displacement estimate of a loop: ∬ w D(−A) dα over the
/// region the closed polyline `loop_rad` of (α_i, α_j) points (rad)
/// encloses, per body row (x, y, θ), in the units of the body displacement
/// (link lengths for x, y; rad for θ). Shorthand for `area_integral`
/// with [`Height::Total`].
///
/// # Errors
/// As `area_integral`.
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
pub(crate) fn area_integral(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    n: usize,
    height: Height,
) -> Result<[f64; 3], FieldError> {
    area_integral_refined(snake, cmd, loop_rad, others, n, height, 1)
}

/// `area_integral` with the cells the loop passes through split into
/// `sub`² parts valued bilinearly (`integrate`): the boundary error falls
/// from O(h) to O(h/sub).
///
/// # Errors
/// As `area_integral`.
pub fn area_integral_refined(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    n: usize,
    height: Height,
    sub: usize,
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
    let rows = [BodyRow::X, BodyRow::Y, BodyRow::Theta].map(|r| height.component(r));
    let mut fields = cpu::evaluate_many(&grid, &[rows[0], rows[1], rows[2], Component::Det], None)?;
    let det = fields.swap_remove(3);
    let refs: Vec<&Field> = fields.iter().collect();
    let (sums, region_sign) = integrate_signed(&refs, &det, loop_rad, sub)?;
    let out = [sums[0], sums[1], sums[2]];
    check_loop(snake, cmd, loop_rad, others, region_sign)?;
    Ok(out)
}

/// The loop itself must not touch a singular configuration: det keeps the
/// sign `sign` of the enclosed region (or, with 0, of the first vertex)
/// along it; `others` as in [`area_integral`].
///
/// # Errors
/// [`FieldError::SingularInside`] at the first vertex where it does not.
pub(crate) fn check_loop(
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

/// Shoelace area of the closed polyline `lp` (rad², counter-clockwise
/// positive).
#[must_use]
pub(crate) fn signed_area(lp: &[[f64; 2]]) -> f64 {
    let n = lp.len();
    0.5 * (0..n)
        .map(|k| {
            let (a, b) = (lp[k], lp[(k + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
}

/// Where the closed polyline crosses the line y = `y` (x, ±1: +1 upward),
/// sorted by x. The winding number about (x₀, y) is the sum of the signs
/// of the crossings right of x₀ ([`winding_at`]).
fn crossings(lp: &[[f64; 2]], y: f64) -> Vec<(f64, i32)> {
    let n = lp.len();
    let mut out = Vec::new();
    for k in 0..n {
        let (a, b) = (lp[k], lp[(k + 1) % n]);
        let dir = if a[1] <= y && b[1] > y {
            1
        } else if b[1] <= y && a[1] > y {
            -1
        } else {
            continue;
        };
        out.push((a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]), dir));
    }
    out.sort_by(|u, v| u.0.total_cmp(&v.0));
    out
}

fn winding_at(cr: &[(f64, i32)], x: f64) -> i32 {
    let k = cr.partition_point(|c| c.0 <= x);
    cr[k..].iter().map(|c| c.1).sum()
}

/// Bilinear value of channel 0 of `f` at (x, y); `None` next to a masked
/// point.
fn bilinear(f: &Field, x: f64, y: f64) -> Option<f64> {
    let g = &f.grid;
    let fx = ((x - g.x.lo) / g.x.step()).clamp(0.0, (g.x.n - 1) as f64);
    let fy = ((y - g.y.lo) / g.y.step()).clamp(0.0, (g.y.n - 1) as f64);
    let (i0, j0) = (fx.floor() as usize, fy.floor() as usize);
    let (i1, j1) = ((i0 + 1).min(g.x.n - 1), (j0 + 1).min(g.y.n - 1));
    let (u, v) = (fx - i0 as f64, fy - j0 as f64);
    let q = |i, j| f.get(i, j, 0);
    Some(
        (1.0 - v) * ((1.0 - u) * q(i0, j0)? + u * q(i1, j0)?)
            + v * ((1.0 - u) * q(i0, j1)? + u * q(i1, j1)?),
    )
}

/// ∬ w f over the region the closed polyline `lp` (rad) encloses, for each
/// of `fields` (channel 0, evaluated on `det`'s grid), each grid node
/// standing for the cell around it and weighted by the winding number w
/// about the node (counter-clockwise positive). With `sub` > 1 the cells
/// the loop passes through are split into `sub`² parts valued bilinearly
/// (the boundary error falls from O(h) to O(h/sub)); `sub` = 1 is plain
/// node quadrature. `det` (the det field on the same grid) must keep one
/// sign inside.
///
/// # Errors
/// [`FieldError::Loop`] for fields on another grid or fewer than three
/// points; [`FieldError::SingularInside`] at the first node inside the
/// loop that is masked or where det changes sign.
pub(crate) fn integrate(
    fields: &[&Field],
    det: &Field,
    lp: &[[f64; 2]],
    sub: usize,
) -> Result<Vec<f64>, FieldError> {
    integrate_signed(fields, det, lp, sub).map(|(v, _)| v)
}

/// [`integrate`], and the sign of det inside (0 for an empty region).
fn integrate_signed(
    fields: &[&Field],
    det: &Field,
    lp: &[[f64; 2]],
    sub: usize,
) -> Result<(Vec<f64>, f64), FieldError> {
    let g = &det.grid;
    if lp.len() < 3 {
        return Err(FieldError::Loop("needs a loop of at least 3 points"));
    }
    if fields.iter().any(|f| f.grid.x != g.x || f.grid.y != g.y) {
        return Err(FieldError::Loop("needs every field on one grid"));
    }
    let sub = sub.max(1);
    let (hx, hy) = (g.x.step(), g.y.step());
    let singular = |a_i: f64, a_j: f64| FieldError::SingularInside { a_i, a_j };
    let mut sign = 0.0;
    let mut total = vec![0.0; fields.len()];
    let mut part = vec![0.0; fields.len()];
    let sub_y = |yc: f64, s: usize| yc - 0.5 * hy + (s as f64 + 0.5) * hy / sub as f64;
    for iy in 0..g.y.n {
        let yc = g.y.at(iy);
        let centre = crossings(lp, yc);
        let rows: Vec<Vec<(f64, i32)>> = if sub > 1 {
            (0..sub).map(|s| crossings(lp, sub_y(yc, s))).collect()
        } else {
            Vec::new()
        };
        if centre.is_empty() && rows.iter().all(Vec::is_empty) {
            continue;
        }
        for ix in 0..g.x.n {
            let xc = g.x.at(ix);
            let (x0, x1) = (xc - 0.5 * hx, xc + 0.5 * hx);
            let touched = rows.iter().any(|r| {
                let k = r.partition_point(|c| c.0 < x0);
                k < r.len() && r[k].0 <= x1
            });
            part.iter_mut().for_each(|p| *p = 0.0);
            if touched {
                let mut inside = false;
                for (k, r) in rows.iter().enumerate() {
                    let y = sub_y(yc, k);
                    for c in 0..sub {
                        let x = x0 + (c as f64 + 0.5) * hx / sub as f64;
                        let w = winding_at(r, x);
                        if w == 0 {
                            continue;
                        }
                        inside = true;
                        for (p, f) in part.iter_mut().zip(fields) {
                            *p += f64::from(w) * bilinear(f, x, y).ok_or_else(|| singular(x, y))?;
                        }
                    }
                }
                if !inside {
                    continue;
                }
                let cell = hx * hy / (sub * sub) as f64;
                part.iter_mut().for_each(|p| *p *= cell);
            } else {
                let w = winding_at(&centre, xc);
                if w == 0 {
                    continue;
                }
                for (p, f) in part.iter_mut().zip(fields) {
                    *p = f64::from(w) * f.get(ix, iy, 0).ok_or_else(|| singular(xc, yc))? * hx * hy;
                }
            }
            let d = det.get(ix, iy, 0).map_or(0.0, f64::signum);
            if d == 0.0 || sign * d < 0.0 {
                return Err(singular(xc, yc));
            }
            sign = d;
            for (t, p) in total.iter_mut().zip(&part) {
                *t += p;
            }
        }
    }
    Ok((total, sign))
}
