//! Fig 5: the curl of the Jacobian row of α_{i+2} (eq 12) over (α_i, α_{i+1})
//! with α_{i+2} = π − ε: whether the pair pushes α_{i+2} away from π.

use std::f64::consts::PI;

use anyhow::Result;

use super::{
    dj_on_slice, field_csv, fmt_num, regular_only, regular_values, squashed, Claim, Env,
    FigureOutput, Options,
};
use crate::field::Slice;
use crate::figures::kit::fields::{
    angle_units, field_figure, quantile_contours, sequential_from_zero, FieldPanelOptions,
};

/// ε of the slice α3 = π − ε (chosen; the paper says "a small positive number").
pub const EPS_RAD: f64 = 0.05;

/// Builds Fig 5.
///
/// # Errors
/// GPU failures.
pub fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
    // i = 1 on a 4-link robot: grid axes α1, α2; α3 = π − ε is the slice.
    let n = opts.res;
    let (dj, det) = dj_on_slice(env, opts, (1, 2), 3, Slice::constant(PI - EPS_RAD))?;
    let fields = [dj];
    let fopts = FieldPanelOptions {
        contours: 9,
        ..FieldPanelOptions::default()
    };
    let shown = squashed(&regular_only(&fields[0], &det));
    let figure = field_figure(&[shown], &fopts).title("Fig 5: dJ_3 at α_3 = π − ε");
    let figure = sequential_from_zero(quantile_contours(angle_units(figure), fopts.contours));
    let vals = regular_values(&fields[0], &det, 0);
    let min = vals.iter().map(|v| v.2).fold(f64::INFINITY, f64::min);
    let max = vals.iter().map(|v| v.2).fold(f64::NEG_INFINITY, f64::max);
    let claim = Claim::new(
        "dj-positive",
        "dJ of α_{i+2} at α_{i+2} = π − ε is positive everywhere",
        format!(
            "min = {}, max = {} over {} regular points (|det| ≥ 1e-2; {:.1} % of the grid valid)",
            fmt_num(min),
            fmt_num(max),
            vals.len(),
            100.0 * fields[0].valid_fraction()
        ),
        !vals.is_empty() && min > 0.0,
    );
    Ok(FigureOutput::new(figure, format!(
            "Exterior derivative dJ_3 of the Jacobian row of α3 (eq 12, i = 1) over α1, α2 in \
             [−π, π] for a 4-link robot with unit links and α3 = π − ε, ε = {EPS_RAD} (chosen; \
             the robot size is chosen as the smallest with an α_{{i+2}}); {n}×{n} grid, singular \
             points and points with row-normalised |det| < 1e-2 masked grey; shown as atan(k·v)/k (the paper's arctan scaling) on a sequential colormap from 0, contours at nine quantiles of the shown values. Claim: the surface is positive everywhere (checked at every grid point with row-normalised |det| ≥ 1e-2), so the gait phasing \
             alone decides whether α3 is pushed away from π."
        )).param("links", "4, R = 1").param("slice", format!("α3 = π − {EPS_RAD}")).param("grid", format!("{n}×{n} over [−π, π]²")).claims([claim]).data("fig05_dJ_3.csv", field_csv(&fields[0], 0)))
}
