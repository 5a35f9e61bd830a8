//! The numbers of a closed loop in the commanded plane of a field run: the
//! body-velocity integral ∮ X·db (eq 10, X = −A), the Stokes estimate
//! ∬ dX over the region the loop encloses (eq 11) for each evaluated curl
//! component, on the run's own grid, the corrected estimate ∬ DX (the total
//! Lie bracket), the enclosed signed area and the smallest |det| along the
//! loop; the area integrals are [`crate::field::area`]'s. A loop that meets a singular
//! configuration gets no Stokes value (eq 11 does not hold there).

use serde_json::{json, Value};

use crate::analysis::bvi;
use crate::field::{area, cpu, Axis, BodyRow, Component, Field, FieldError, ShapeGrid, Slice};

/// A closed loop of commanded angles (α_i, α_j), rad; the last point joins
/// the first.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitLoop {
    /// Legend entry (markup).
    pub label: String,
    /// The points.
    pub points: Vec<[f64; 2]>,
    /// Every joint's angle at each point, where the loop comes from a run
    /// that carries them (a trajectory CSV): its body-velocity integral is
    /// then taken along the run's own joints rather than at the slice.
    pub joints: Option<Vec<Vec<f64>>>,
}

/// What [`loop_numbers`] measured of one loop.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopNumbers {
    /// The loop's legend entry.
    pub label: String,
    /// ∮ −A·db (x, y, θ), or `None` where the loop meets a singular point.
    pub bvi: Option<[f64; 3]>,
    /// Where the joints off the axes are in `bvi`: `"trajectory"` (the
    /// run's own values) or `"slice"` (the grid's slice values).
    pub bvi_along: &'static str,
    /// The corrected estimate (x, y, θ): ∬ w D(−A) over the enclosed
    /// region, D(−A) = d(−A) + [X₁, X₂] the total Lie bracket (it adds the
    /// leading effect of the body frame's rotation during the loop); `None`
    /// where the loop meets a singular configuration.
    pub cbvi: Option<[f64; 3]>,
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
    /// As JSON: `label`, `bvi`, `cbvi`, `stokes` {component: value or null},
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
            "bvi_along": self.bvi_along,
            "cbvi": self.cbvi,
            "stokes": stokes,
            "area": self.area,
            "min_abs_det": self.min_det,
            "warning": self.warning,
        })
    }

    /// One caption line (markup).
    #[must_use]
    pub fn caption(&self) -> String {
        let (bvi, cbvi) = (
            crate::report::triple(self.bvi),
            crate::report::triple(self.cbvi),
        );
        let stokes: Vec<String> = self
            .stokes
            .iter()
            .map(|(c, v)| {
                let v = v.map_or_else(|| "not defined".into(), crate::report::signed4);
                format!("{} {v}", c.markup())
            })
            .collect();
        format!(
            "{}: BVI along the {} (x, y, θ) = {bvi}; cBVI {cbvi}; Stokes {}; area {:+.4} rad²; min |det| {:.3}",
            self.label,
            self.bvi_along,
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

/// Sub-rows and sub-columns of a grid cell the loop passes through.
const SUB: usize = 16;

/// The text of a loop's singular-configuration error.
fn singular_text(e: &FieldError) -> String {
    match e {
        FieldError::SingularInside { a_i, a_j } => {
            format!("the loop encloses a singular configuration near ({a_i:.3}, {a_j:.3}) rad")
        }
        other => other.to_string(),
    }
}

/// The corrected estimate ∬ w D(−A) over the region `lp` encloses
/// ([`area::integrate`]): the total Lie bracket rows and det evaluated on
/// the CPU over the loop's bounding box (one cell of margin) at the step of
/// `grid`, with its slices.
///
/// # Errors
/// [`FieldError`] for a loop that encloses a singular configuration.
fn corrected_on(grid: &ShapeGrid, lp: &[[f64; 2]]) -> Result<[f64; 3], FieldError> {
    let axis = |c: usize, a: &Axis| {
        let lo = lp.iter().map(|p| p[c]).fold(f64::INFINITY, f64::min) - a.step();
        let hi = lp.iter().map(|p| p[c]).fold(f64::NEG_INFINITY, f64::max) + a.step();
        let n = (((hi - lo) / a.step()).ceil() as usize + 1).clamp(16, 1024);
        Axis::new(lo, hi, n)
    };
    let g = ShapeGrid {
        x: axis(0, &grid.x)?,
        y: axis(1, &grid.y)?,
        ..grid.clone()
    };
    let total = [BodyRow::X, BodyRow::Y, BodyRow::Theta].map(Component::TotalDA);
    let mut rows = cpu::evaluate_many(&g, &[total[0], total[1], total[2], Component::Det], None)?;
    let det = rows.swap_remove(3);
    let v = area::integrate(&rows.iter().collect::<Vec<_>>(), &det, lp, SUB)?;
    Ok([v[0], v[1], v[2]])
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
    let slice_path: Vec<Vec<f64>> = lp.points.iter().map(|&q| full(q)).collect();
    let own = lp
        .joints
        .as_ref()
        .filter(|j| j.len() == lp.points.len() && j.iter().all(|b| b.len() == grid.slices.len()));
    let bvi_along = if own.is_some() { "trajectory" } else { "slice" };
    let path = own.unwrap_or(&slice_path);
    let mut warning = None;
    let mut min_det = f64::INFINITY;
    let mut sign = 0.0;
    for (q, b) in lp.points.iter().zip(&slice_path) {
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
    let bvi = bvi::loop_integral(&grid.snake, cmd, path).ok();
    let (lo_x, hi_x, lo_y, hi_y) = (grid.x.lo, grid.x.hi, grid.y.lo, grid.y.hi);
    let outside = lp
        .points
        .iter()
        .any(|q| q[0] < lo_x || q[0] > hi_x || q[1] < lo_y || q[1] > hi_y);
    if outside && warning.is_none() {
        warning = Some("the loop leaves the grid; widen --range".into());
    }
    let curl: Vec<&Field> = fields
        .iter()
        .filter(|f| matches!(f.component, Component::DA(_) | Component::DJ(_)))
        .collect();
    let values = match (&warning, det) {
        (None, Some(det)) => area::integrate(&curl, det, &lp.points, SUB)
            .map_err(|e| warning = Some(singular_text(&e)))
            .ok(),
        _ => None,
    };
    let stokes = curl
        .iter()
        .enumerate()
        .map(|(k, f)| (f.component, values.as_ref().map(|v| v[k])))
        .collect();
    let cbvi = if warning.is_none() {
        corrected_on(grid, &lp.points)
            .map_err(|e| warning = Some(singular_text(&e)))
            .ok()
    } else {
        None
    };
    LoopNumbers {
        label: lp.label.clone(),
        bvi,
        bvi_along,
        cbvi,
        stokes,
        area: area::signed_area(&lp.points),
        min_det: if min_det.is_finite() { min_det } else { 0.0 },
        warning,
    }
}
