//! Fig 15: two gaits of a 4-link robot, passive α2 lagging α1 by 150° and
//! by 80°, over dA_x of the α1–α2 connection (eq 4, which holds for any
//! number of links since it involves only the first three links' wheels).

use std::f64::consts::PI;

use anyhow::Result;

use super::{eval_fields, fmt_num, squashed, Claim, Env, FigureOutput, Options};
use snakephase::analysis::bvi::loop_integral;
use snakephase::field::{Axis, BodyRow, Component, ShapeGrid};
use snakephase::figure::{Layer, Legend, Polyline, Rgba};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{angle_units, field_figure, sinusoid_loop, FieldPanelOptions};

/// Joint magnitude of both gaits (rad), chosen ("the same input magnitude").
pub(crate) const AMP_RAD: f64 = 0.6;

/// Builds Fig 15.
///
/// # Errors
/// GPU failures, or a loop meeting a singular configuration.
pub(crate) fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
    // Eq 4 is the connection of links 1..3; the 3-link model gives it.
    let snake = Snake::new(3, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let n = opts.res;
    let ax = Axis::new(-PI / 2.0, PI / 2.0, n)?;
    let grid = ShapeGrid::new(snake, cmd, ax, ax);
    let fields = eval_fields(env, &grid, &[Component::DA(BodyRow::X)])?;
    let shown: Vec<_> = fields.iter().map(squashed).collect();
    let fopts = FieldPanelOptions {
        contours: 9,
        ..FieldPanelOptions::default()
    };
    let mut figure = angle_units(field_figure(&shown, &fopts))
        .title("Fig 15: gaits of phase 150° and 80° over dA_x");
    let mut zetas = Vec::new();
    let mut csv = snakephase::export::Table::new(&["phase_deg", "zeta_x", "zeta_y", "zeta_theta"]);
    for (deg, color) in [(150.0_f64, Rgba::BLACK), (80.0, Rgba::PALETTE[3])] {
        // α1 = a sin t, α2 = a sin(t − φ): α2 lags α1 by φ.
        let pts = sinusoid_loop(0.0, AMP_RAD, 0.0, AMP_RAD, -deg.to_radians(), 400);
        let path: Vec<Vec<f64>> = pts[..pts.len() - 1].iter().map(|p| p.to_vec()).collect();
        let z = loop_integral(&snake, cmd, &path)?;
        csv.row([deg, z[0], z[1], z[2]]);
        zetas.push((deg, z));
        if let Some(p) = figure.panels.first_mut() {
            p.layers.push(Layer::Polyline(
                Polyline::new(pts)
                    .color(color)
                    .width(2.4)
                    .arrows(3)
                    .start_marker()
                    .label(format!("φ = {deg}°")),
            ));
            p.legend = Some(Legend::UpperLeft);
        }
    }
    let (z150, z80) = (zetas[0].1[0], zetas[1].1[0]);
    let claim = Claim::new(
        "phase-80-gains-more",
        "for the same input magnitude the 80° gait gains more displacement per cycle \
                    than the 150° gait",
        format!(
            "body-velocity integral ζ_x per cycle (eq 10, 400-segment loop): 80° {} R, 150° {} R, \
             ratio {}",
            fmt_num(z80),
            fmt_num(z150),
            fmt_num(z80 / z150)
        ),
        z80.abs() > z150.abs(),
    );
    Ok(FigureOutput::new(
        figure,
        format!(
            "dA_x over α1, α2 in [−π/2, π/2] ({n}×{n} grid; shown as atan(k·v)/k) of the α1–α2 \
             connection (eq 4) of a 4-link robot with unit links, with two gaits \
             α1 = {AMP_RAD} sin t, α2 = {AMP_RAD} sin(t − φ) (magnitude chosen): φ = 150° (black) \
             and φ = 80° (red). Claim: the 80° gait, more aligned with the α1–α2 axis, gains \
             more displacement per cycle; checked by the body-velocity integral of each loop."
        ),
    )
    .param("links", "4 (eq 4 uses links 1–3), R = 1")
    .param("gaits", format!("magnitude {AMP_RAD} rad, φ = 150°, 80°"))
    .claims([claim])
    .data("fig15_gaits.csv", csv.into_bytes()))
}
