//! The Stokes estimate of eq 11: ζ = ∮ −A db = ∬_β d(−A), the area integral
//! of the connection's curl (the height function, `Component::DA`) over the
//! region β a loop encloses in the commanded plane.
//!
//! The curl is evaluated by the field engine's CPU evaluator
//! ([`crate::field::cpu::evaluate`]) on a grid covering the loop with every
//! other joint at a constant slice value; each grid cell counts with the
//! loop's winding number about its centre, so the orientation
//! (counter-clockwise positive) comes out by itself. Loops that cross or
//! enclose a singular configuration are rejected (§3.3: such a loop
//! encloses two regions and eq 11 does not hold).

use super::AnalysisError;
use crate::field::{cpu, Axis, BodyRow, Component, ShapeGrid, Slice};
use crate::model::{Commanded, Joint, Snake};

/// Winding number of the closed polyline `lp` about `p`.
fn winding(lp: &[[f64; 2]], p: [f64; 2]) -> i32 {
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

/// ∬ w(α) d(−A)_r dα over the plane of `cmd` for the closed polyline
/// `loop_rad` of (α_i, α_j) points, on an `n`×`n` grid of cell centres over
/// the loop's bounding box; `others` gives the constant value of every
/// non-commanded joint (0-based index, rad).
///
/// # Errors
/// [`AnalysisError::SingularInside`] when a grid point inside or next to the
/// loop is singular or a loop vertex is; [`AnalysisError::Input`] for fewer
/// than three points or n < 8.
pub fn area_integral(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    n: usize,
) -> Result<[f64; 3], AnalysisError> {
    if loop_rad.len() < 3 || n < 8 {
        return Err(AnalysisError::Input(
            "Stokes estimate needs a loop of at least 3 points and at least 8 cells per axis"
                .into(),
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
    if !(hx > 0.0 && hy > 0.0) {
        return Err(AnalysisError::Input("the loop encloses no area".into()));
    }
    // Cell centres.
    let xa = Axis::new(x0 + 0.5 * hx, x1 - 0.5 * hx, n)?;
    let ya = Axis::new(y0 + 0.5 * hy, y1 - 0.5 * hy, n)?;
    let mut grid = ShapeGrid::new(*snake, cmd, xa, ya);
    for &(l, v) in others {
        grid = grid.with_slice(Joint::new(l + 1)?, Slice::constant(v))?;
    }
    let rows = [BodyRow::X, BodyRow::Y, BodyRow::Theta];
    let fields: Vec<_> = rows
        .iter()
        .map(|&r| cpu::evaluate(&grid, Component::DA(r), None))
        .collect::<Result<_, _>>()?;
    let det = cpu::evaluate(&grid, Component::Det, None)?;
    let det_sign = |ix: usize, iy: usize| det.get(ix, iy, 0).map_or(0.0, f64::signum);
    let mut region_sign = 0.0;
    let mut out = [0.0; 3];
    for iy in 0..n {
        for ix in 0..n {
            let p = [xa.at(ix), ya.at(iy)];
            let w = winding(loop_rad, p);
            if w == 0 {
                continue;
            }
            // A sign change of det inside the region is a singular line.
            let sg = det_sign(ix, iy);
            if sg == 0.0 || region_sign * sg < 0.0 {
                return Err(AnalysisError::SingularInside {
                    a_i: p[0],
                    a_j: p[1],
                });
            }
            region_sign = sg;
            for (r, f) in fields.iter().enumerate() {
                match f.get(ix, iy, 0) {
                    Some(v) => out[r] += f64::from(w) * v * hx * hy,
                    None => {
                        return Err(AnalysisError::SingularInside {
                            a_i: p[0],
                            a_j: p[1],
                        })
                    }
                }
            }
        }
    }
    // The loop itself must not touch a singular configuration either: the
    // sign of det along the loop stays that of the first vertex.
    let mut b = vec![0.0; snake.joints()];
    for &(l, v) in others {
        b[l] = v;
    }
    let mut sign = region_sign;
    for p in loop_rad {
        b[cmd.first.index()] = p[0];
        b[cmd.second.index()] = p[1];
        let det = snake
            .connection(cmd, &b)
            .map(|c| c.det_normalized)
            .unwrap_or(0.0);
        if det == 0.0 || sign * det < 0.0 {
            return Err(AnalysisError::SingularInside {
                a_i: p[0],
                a_j: p[1],
            });
        }
        sign = det.signum();
    }
    Ok(out)
}
