//! Fig 5: the curl of the Jacobian row of α_{i+2} (eq 12) over (α_i, α_{i+1})
//! with α_{i+2} = π − ε: whether the pair pushes α_{i+2} away from π.

use std::f64::consts::PI;
use std::sync::Arc;

use anyhow::Result;

use super::{
    dj_on_slice, field_csv, fmt_num, regular_only, regular_values, squashed, Claim, Env,
    FigureOutput, Options,
};
use snakephase::field::Slice;
use snakephase::figure::{Figure, Layer, ScalarGrid};
use snakephase::plots::fields::{angle_units, field_figure, quantile_contours, FieldPanelOptions};

/// ε of the slice α3 = π − ε (chosen; the paper says "a small positive number").
pub(crate) const EPS_RAD: f64 = 0.05;

/// Grid cells (Chebyshev distance) around a masked point in which no
/// contour is drawn: the field is steep there and the lines pile up.
const CONTOUR_MASK_CELLS: usize = 2;

/// `fig` with the contour grids' masks grown by `cells` grid cells (the
/// heat maps and the levels keep the original mask).
fn contours_clear_of_mask(mut fig: Figure, cells: usize) -> Figure {
    for p in &mut fig.panels {
        for l in &mut p.layers {
            if let Layer::Contours(c) = l {
                c.grid = Arc::new(dilated_mask(&c.grid, cells));
            }
        }
    }
    fig
}

/// `g` with every point within `cells` grid cells (Chebyshev distance) of
/// a masked point masked too.
fn dilated_mask(g: &ScalarGrid, cells: usize) -> ScalarGrid {
    let (nx, ny) = (g.nx, g.ny);
    let mut out = g.clone();
    for iy in 0..ny {
        for ix in 0..nx {
            if g.valid[iy * nx + ix] {
                continue;
            }
            for jy in iy.saturating_sub(cells)..=(iy + cells).min(ny - 1) {
                for jx in ix.saturating_sub(cells)..=(ix + cells).min(nx - 1) {
                    out.valid[jy * nx + jx] = false;
                }
            }
        }
    }
    out
}

/// Builds Fig 5.
///
/// # Errors
/// GPU failures.
pub(crate) fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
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
    let figure = quantile_contours(angle_units(figure), fopts.contours);
    let figure = contours_clear_of_mask(figure, CONTOUR_MASK_CELLS);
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
             points and points with row-normalised |det| < 1e-2 masked grey; shown as atan(k·v)/k (the paper's arctan scaling) on a sequential colormap from 0, contours at nine quantiles of the shown values, left out within two grid cells of a masked point. Claim: the surface is positive everywhere (checked at every grid point with row-normalised |det| ≥ 1e-2), so the gait phasing \
             alone decides whether α3 is pushed away from π."
        )).param("links", "4, R = 1").param("slice", format!("α3 = π − {EPS_RAD}")).param("grid", format!("{n}×{n} over [−π, π]²")).claims([claim]).data("fig05_dJ_3.csv", field_csv(&fields[0], 0)))
}
