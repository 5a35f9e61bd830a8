//! The numbers of a closed loop in the commanded plane of a field run: the
//! body-velocity integral ∮ X·db (eq 10, X = −A), the Stokes estimate
//! ∬ dX over the region the loop encloses (eq 11) for each evaluated curl
//! component, on the run's own grid, the enclosed signed area and the
//! smallest |det| along the loop. A loop that meets a singular
//! configuration gets no Stokes value (eq 11 does not hold there).

use serde_json::{json, Value};

use crate::analysis::bvi;
use crate::field::{Component, Field, ShapeGrid, Slice};
use crate::figures::kit::labels::component_label;

/// A closed loop of commanded angles (α_i, α_j), rad; the last point joins
/// the first.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitLoop {
    /// Legend entry (markup).
    pub label: String,
    /// The points.
    pub points: Vec<[f64; 2]>,
}

/// What [`loop_numbers`] measured of one loop.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopNumbers {
    /// The loop's legend entry.
    pub label: String,
    /// ∮ −A·db (x, y, θ), or `None` where the loop meets a singular point.
    pub bvi: Option<[f64; 3]>,
    /// For each evaluated curl component, ∬ w dX over the grid (w the
    /// winding number: counter-clockwise positive); `None`: not defined.
    pub stokes: Vec<(Component, Option<f64>)>,
    /// Signed area enclosed (rad², counter-clockwise positive).
    pub area: f64,
    /// Smallest |det| (row-normalised) along the loop.
    pub min_det: f64,
    /// Why a number is not defined, if one is not.
    pub warning: Option<String>,
}

impl LoopNumbers {
    /// As JSON: `label`, `bvi`, `stokes` {component: value or null},
    /// `area`, `min_abs_det`, `warning`.
    #[must_use]
    pub fn to_json(&self) -> Value {
        let stokes: serde_json::Map<String, Value> = self
            .stokes
            .iter()
            .map(|(c, v)| (c.name(), v.map_or(Value::Null, |x| json!(x))))
            .collect();
        json!({
            "label": self.label,
            "bvi": self.bvi,
            "stokes": stokes,
            "area": self.area,
            "min_abs_det": self.min_det,
            "warning": self.warning,
        })
    }

    /// One caption line (markup).
    #[must_use]
    pub fn caption(&self) -> String {
        let bvi = self.bvi.map_or_else(
            || "not defined".into(),
            |[x, y, t]| format!("({x:+.4}, {y:+.4}, {t:+.4})"),
        );
        let stokes: Vec<String> = self
            .stokes
            .iter()
            .map(|(c, v)| {
                let v = v.map_or_else(|| "not defined".into(), |x| format!("{x:+.4}"));
                format!("{} {v}", component_label(*c))
            })
            .collect();
        format!(
            "{}: BVI (x, y, θ) = {bvi}; Stokes {}; area {:+.4} rad²; min |det| {:.3}",
            self.label,
            if stokes.is_empty() {
                "no curl component evaluated".to_string()
            } else {
                stokes.join(", ")
            },
            self.area,
            self.min_det
        )
    }
}

/// Shoelace area of a closed polyline, counter-clockwise positive.
fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
}

/// Where the closed polyline crosses the line y = `y` (x, ±1: +1 upward),
/// sorted by x. The winding number about (x₀, y) is the sum of the signs
/// of the crossings right of x₀.
fn crossings(p: &[[f64; 2]], y: f64) -> Vec<(f64, i32)> {
    let n = p.len();
    let mut out = Vec::new();
    for k in 0..n {
        let (a, b) = (p[k], p[(k + 1) % n]);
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

/// Bilinear value of channel 0 of `f` at (x, y); `None` outside the grid
/// or next to a masked point.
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

/// Sub-rows and sub-columns of a grid cell the loop passes through.
const SUB: usize = 16;

/// ∬ w f over the grid, each node standing for the cell around it; cells
/// the loop passes through are split into SUB² parts valued bilinearly.
/// `det` (the det field on the same grid) must keep one sign inside.
fn stokes_on_grid(f: &Field, det: &Field, p: &[[f64; 2]]) -> Result<f64, String> {
    let g = &f.grid;
    let (hx, hy) = (g.x.step(), g.y.step());
    let singular = |x: f64, y: f64| {
        format!("the loop encloses a singular configuration near ({x:.3}, {y:.3}) rad")
    };
    let mut sign = 0.0;
    let mut total = 0.0;
    for iy in 0..g.y.n {
        let yc = g.y.at(iy);
        let rows: Vec<Vec<(f64, i32)>> = (0..SUB)
            .map(|s| crossings(p, yc - 0.5 * hy + (s as f64 + 0.5) * hy / SUB as f64))
            .collect();
        if rows.iter().all(Vec::is_empty) {
            continue;
        }
        for ix in 0..g.x.n {
            let xc = g.x.at(ix);
            let (x0, x1) = (xc - 0.5 * hx, xc + 0.5 * hx);
            let touched = rows.iter().any(|r| {
                let k = r.partition_point(|c| c.0 < x0);
                k < r.len() && r[k].0 <= x1
            });
            let part = if touched {
                let mut s = 0.0;
                let mut inside = false;
                for (k, r) in rows.iter().enumerate() {
                    let y = yc - 0.5 * hy + (k as f64 + 0.5) * hy / SUB as f64;
                    for c in 0..SUB {
                        let x = x0 + (c as f64 + 0.5) * hx / SUB as f64;
                        let w = winding_at(r, x);
                        if w != 0 {
                            inside = true;
                            s += f64::from(w) * bilinear(f, x, y).ok_or_else(|| singular(x, y))?;
                        }
                    }
                }
                if !inside {
                    continue;
                }
                s * hx * hy / (SUB * SUB) as f64
            } else {
                let w = winding_at(&rows[SUB / 2], xc);
                if w == 0 {
                    continue;
                }
                f64::from(w) * f.get(ix, iy, 0).ok_or_else(|| singular(xc, yc))? * hx * hy
            };
            let d = det.get(ix, iy, 0).map_or(0.0, f64::signum);
            if d == 0.0 || sign * d < 0.0 {
                return Err(singular(xc, yc));
            }
            sign = d;
            total += part;
        }
    }
    Ok(total)
}

/// The numbers of `lp` on `grid`: `fields` are the run's evaluated
/// components (curl components `dA_*`, `dJ_*` get a Stokes value), `det`
/// the det field on the same grid (needed for Stokes values).
#[must_use]
pub fn loop_numbers(
    grid: &ShapeGrid,
    fields: &[Field],
    det: Option<&Field>,
    lp: &GaitLoop,
) -> LoopNumbers {
    let cmd = grid.commanded;
    let i = cmd.first.index();
    // The full joint vector at a point of the commanded plane: the other
    // joints at their slice values there.
    let full = |q: [f64; 2]| -> Vec<f64> {
        grid.slices
            .iter()
            .enumerate()
            .map(|(l, sl)| match sl {
                Slice::Commanded if l == i => q[0],
                Slice::Commanded => q[1],
                Slice::Affine { c0, ci, cj } => c0 + ci * q[0] + cj * q[1],
            })
            .collect()
    };
    let path: Vec<Vec<f64>> = lp.points.iter().map(|&q| full(q)).collect();
    let mut warning = None;
    let mut min_det = f64::INFINITY;
    let mut sign = 0.0;
    for (q, b) in lp.points.iter().zip(&path) {
        let d = grid
            .snake
            .connection(cmd, b)
            .map_or(0.0, |c| c.det_normalized);
        min_det = min_det.min(d.abs());
        if (d == 0.0 || sign * d < 0.0) && warning.is_none() {
            warning = Some(format!(
                "the loop crosses a singular configuration near ({:.3}, {:.3}) rad",
                q[0], q[1]
            ));
        }
        sign = d.signum();
    }
    let bvi = bvi::loop_integral(&grid.snake, cmd, &path).ok();
    let (lo_x, hi_x, lo_y, hi_y) = (grid.x.lo, grid.x.hi, grid.y.lo, grid.y.hi);
    let outside = lp
        .points
        .iter()
        .any(|q| q[0] < lo_x || q[0] > hi_x || q[1] < lo_y || q[1] > hi_y);
    if outside && warning.is_none() {
        warning = Some("the loop leaves the grid; widen --range".into());
    }
    let stokes = fields
        .iter()
        .filter(|f| matches!(f.component, Component::DA(_) | Component::DJ(_)))
        .map(|f| {
            let v = match (&warning, det) {
                (None, Some(det)) => stokes_on_grid(f, det, &lp.points)
                    .map_err(|e| warning = Some(e))
                    .ok(),
                _ => None,
            };
            (f.component, v)
        })
        .collect();
    LoopNumbers {
        label: lp.label.clone(),
        bvi,
        stokes,
        area: signed_area(&lp.points),
        min_det: if min_det.is_finite() { min_det } else { 0.0 },
        warning,
    }
}
