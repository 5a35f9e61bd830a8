//! Fig 4: the height functions dA_x and dA_θ (curls of the connection rows,
//! eq 9) of the 3-link robot over (α1, α2), with a gait loop.

use std::f64::consts::PI;

use anyhow::Result;

use super::{
    eval_fields, field_csv, fmt_num, squashed, valid_values, Claim, Env, FigureOutput, Options,
};
use snakephase::field::{Axis, BodyRow, Component, ShapeGrid};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{angle_units, field_figure, sinusoid_loop, FieldPanelOptions};

/// Half-width of the shape-space window (rad), chosen: the paper's axes are
/// not given in the text; ±π/2 keeps the singular line α1 = α2 = ±π out.
pub(crate) const HALF_RANGE_RAD: f64 = PI / 2.0;

/// Builds Fig 4.
///
/// # Errors
/// GPU failures.
pub(crate) fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
    let snake = Snake::new(3, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let n = opts.res;
    let ax = Axis::new(-HALF_RANGE_RAD, HALF_RANGE_RAD, n)?;
    let grid = ShapeGrid::new(snake, cmd, ax, ax);
    let fields = eval_fields(
        env,
        &grid,
        &[Component::DA(BodyRow::X), Component::DA(BodyRow::Theta)],
    )?;
    // The gait loop (chosen): α1 = 0.8 sin t, α2 = 0.8 sin(t + π/2).
    let gait = sinusoid_loop(0.0, 0.8, 0.0, 0.8, PI / 2.0, 200);
    let fopts = FieldPanelOptions {
        contours: 9,
        quiver: false,
        gait_loop: Some(gait),
        colormap: None,
    };
    let figure = angle_units(field_figure(
        &fields.iter().map(squashed).collect::<Vec<_>>(),
        &fopts,
    ))
    .title("Fig 4: dA_x and dA_θ of the 3-link robot");

    // Claim 1: dA_x > 0 everywhere (on the valid grid points).
    let dax = valid_values(&fields[0], 0);
    let min_x = dax.iter().map(|v| v.2).fold(f64::INFINITY, f64::min);
    let max_x = dax.iter().map(|v| v.2).fold(f64::NEG_INFINITY, f64::max);
    let c1 = Claim::new(
        "dax-positive",
        "dA_x > 0 everywhere",
        format!(
            "min dA_x = {} , max = {} over {} valid points",
            fmt_num(min_x),
            fmt_num(max_x),
            dax.len()
        ),
        !dax.is_empty() && min_x > 0.0,
    );
    // Claim 2: dA_θ is anti-symmetric about α1 = −α2: reflecting (a, b) to
    // (−b, −a) is grid point (ix, iy) -> (n−1−iy, n−1−ix) on this symmetric grid.
    let f = &fields[1];
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for iy in 0..n {
        for ix in 0..n {
            if let (Some(a), Some(b)) = (f.get(ix, iy, 0), f.get(n - 1 - iy, n - 1 - ix, 0)) {
                worst = worst.max((a + b).abs());
                peak = peak.max(a.abs());
            }
        }
    }
    let rel = if peak > 0.0 {
        worst / peak
    } else {
        f64::INFINITY
    };
    // f32 on llvmpipe: 1e-4 of the peak is far above rounding there and far
    // below any real asymmetry.
    let c2 = Claim::new(
        "datheta-antisymmetric",
        "dA_θ anti-symmetric about α1 = −α2",
        format!(
            "max |dA_θ(a,b) + dA_θ(−b,−a)| / max |dA_θ| = {} (tol 1e-4)",
            fmt_num(rel)
        ),
        rel < 1e-4,
    );
    Ok(FigureOutput::new(figure, format!(
            "Height functions dA_x (left) and dA_θ (right), the curls of the x and θ rows of the \
             local connection (eq 9), of the 3-link robot with unit links over α1, α2 in \
             [−π/2, π/2] ({n}×{n} grid; window chosen), with the gait α1 = 0.8 sin t, \
             α2 = 0.8 sin(t + π/2) (chosen) drawn with its direction; shown as atan(k·v)/k (the paper's arctan scaling). Claims: dA_x is positive \
             everywhere; dA_θ is anti-symmetric about α1 = −α2."
        )).param("links", "3, R = 1").param("grid", format!("{n}×{n} over [−π/2, π/2]²")).param("gait", "α1 = 0.8 sin t, α2 = 0.8 sin(t + π/2)").claims([c1, c2]).data("fig04_dA_x.csv", field_csv(&fields[0], 0)).data("fig04_dA_theta.csv", field_csv(&fields[1], 0)))
}
