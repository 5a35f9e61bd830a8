//! Fig 9: the curl of the Jacobian row of α_i (eq 13) over (α_{i−1}, α_{i+1})
//! with α_i = ½(α_{i−1} + α_{i+1}) − ε.

use anyhow::Result;

use super::{
    dj_on_slice, field_csv, fmt_num, regular_values, squashed, Claim, Env, FigureOutput, Options,
};
use snakephase::field::Slice;
use snakephase::plots::fields::{angle_units, field_figure, FieldPanelOptions};

/// ε of the slice (chosen; "a small positive number").
pub(crate) const EPS_RAD: f64 = 0.05;

/// Builds Fig 9.
///
/// # Errors
/// GPU failures.
pub(crate) fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
    // i = 2 on a 4-link robot: axes α1, α3; α2 = ½(α1 + α3) − ε.
    let n = opts.res;
    let slice = Slice::Affine {
        c0: -EPS_RAD,
        ci: 0.5,
        cj: 0.5,
    };
    let (dj, det) = dj_on_slice(env, opts, (1, 3), 2, slice)?;
    let fields = [dj];
    let fopts = FieldPanelOptions {
        contours: 9,
        ..FieldPanelOptions::default()
    };
    let figure = angle_units(field_figure(
        &fields.iter().map(squashed).collect::<Vec<_>>(),
        &fopts,
    ))
    .title("Fig 9: dJ_2 at α_2 = ½(α_1 + α_3) − ε");
    let vals = regular_values(&fields[0], &det, 0);
    let mut mags: Vec<f64> = vals.iter().map(|v| v.2.abs()).collect();
    mags.sort_by(f64::total_cmp);
    let median = mags.get(mags.len() / 2).copied().unwrap_or(0.0);
    let pos = vals.iter().filter(|v| v.2 > 1e-3 * median).count();
    let neg = vals.iter().filter(|v| v.2 < -1e-3 * median).count();
    let frac = |k: usize| 100.0 * k as f64 / vals.len().max(1) as f64;
    // Both signs must be present well above rounding (0.1 % of the median |dJ|) on
    // at least 1 % of the valid points each.
    let claim = Claim::new("dj-mixed-sign", "dJ_i at α_i = ½(α_{i−1}+α_{i+1}) − ε is not sign-definite", format!(
            "{:.1} % of regular points > +1e-3·median, {:.1} % < −1e-3·median (median |dJ| = {}; regular points |det| ≥ 1e-2)",
            frac(pos),
            frac(neg),
            fmt_num(median)
        ), frac(pos) >= 1.0 && frac(neg) >= 1.0);
    Ok(FigureOutput::new(figure, format!(
            "Exterior derivative dJ_2 of the Jacobian row of α2 (eq 13, i = 2) over α1, α3 in \
             [−π, π] for a 4-link robot with unit links (chosen) and α2 = ½(α1 + α3) − ε, \
             ε = {EPS_RAD} (chosen); {n}×{n} grid, singular points masked grey; shown as atan(k·v)/k (the paper's arctan scaling). Claim: unlike \
             Fig 5 the surface is not sign-definite."
        )).param("links", "4, R = 1").param("slice", format!("α2 = ½(α1 + α3) − {EPS_RAD}")).param("grid", format!("{n}×{n} over [−π, π]²")).claims([claim]).data("fig09_dJ_2.csv", field_csv(&fields[0], 0)))
}
