//! Fig 12: the ξ_x row of the 3-link connection (eq 4) as a vector field
//! over (α1, α2), with a trajectory crossing the singular line α1 = α2 with
//! α̇1 = −α̇2.

use std::f64::consts::PI;

use anyhow::Result;

use super::{eval_fields, fmt_num, Claim, Env, FigureOutput, Options};
use snakephase::field::{Axis, BodyRow, Component, ShapeGrid};
use snakephase::figure::{Anchor, Layer, Markers, Panel, Polyline, Quiver, Rgba, TextLabel};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{angle_units, field_figure, FieldPanelOptions};

/// Where the trajectory crosses α1 = α2 (rad), chosen.
pub(crate) const CROSSING_RAD: f64 = 0.6;

/// Builds Fig 12.
///
/// # Errors
/// GPU failures, or the model failing off the singular line.
pub(crate) fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
    let snake = Snake::new(3, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    // An even number of points keeps grid points off the singular line.
    let n = (opts.res / 4).max(22) & !1;
    let ax = Axis::new(-PI / 2.0, PI / 2.0, n)?;
    let grid = ShapeGrid::new(snake, cmd, ax, ax);
    let fields = eval_fields(env, &grid, &[Component::A(BodyRow::X)])?;
    // Trajectory (chosen): α1 = c + s, α2 = c − s + 0.4 s², s in [−0.6, 0.6]:
    // at s = 0 it is on α1 = α2 with α̇1 = −α̇2.
    let traj: Vec<[f64; 2]> = (0..=60)
        .map(|k| {
            let s = -0.6 + 1.2 * f64::from(k) / 60.0;
            [CROSSING_RAD + s, CROSSING_RAD - s + 0.4 * s * s]
        })
        .collect();
    let fopts = FieldPanelOptions {
        quiver: true,
        ..FieldPanelOptions::default()
    };
    let mut figure = angle_units(field_figure(&fields, &fopts))
        .title("Fig 12: the ξ_x field of the 3-link robot");
    let singular = vec![[-PI / 2.0, -PI / 2.0], [PI / 2.0, PI / 2.0]];
    let mut cross = Markers::new(vec![[CROSSING_RAD, CROSSING_RAD]]);
    cross.color = Rgba::PALETTE[3];
    cross.size = 9.0;
    if let Some(p) = figure.panels.first_mut() {
        p.layers.push(Layer::Polyline(
            Polyline::new(singular)
                .color(Rgba::PALETTE[0])
                .width(1.5)
                .dash(6.0, 4.0),
        ));
        p.layers.push(Layer::Polyline(
            Polyline::new(traj.clone())
                .color(Rgba::PALETTE[3])
                .width(2.2)
                .arrows(2),
        ));
        p.layers.push(Layer::Markers(cross));
        add_quiver_key(p);
    }
    // Claim: along the crossing direction d = (1, −1)/√2 the integrand
    // −A_x · d stays bounded while |A_x| blows up, i.e. the field becomes
    // perpendicular to d at α1 = α2. Measured at distances δ from the line.
    let mut rows = snakephase::export::Table::new(&["delta_rad", "norm_A_x", "A_x_dot_d", "ratio"]);
    let mut ratios = Vec::new();
    for delta in [1e-2, 1e-3, 1e-4] {
        let b = [CROSSING_RAD + delta, CROSSING_RAD - delta];
        let c = snake.connection(cmd, &b)?;
        let a = c.neg_a[0];
        let norm = a[0].hypot(a[1]);
        let along = (a[0] - a[1]) / std::f64::consts::SQRT_2;
        let ratio = along.abs() / norm;
        rows.row([delta, norm, along, ratio]);
        ratios.push((delta, norm, along, ratio));
    }
    let last = ratios[ratios.len() - 1];
    // Perpendicular within 1e-2 rad of angle at δ = 1e-4, and |A_x| at least
    // 100× its value at δ = 1e-2 would make a non-perpendicular field blow up.
    let passed = last.3 < 1e-2 && ratios.iter().all(|r| r.2.is_finite());
    let claim = Claim::new(
        "field-perpendicular",
        "at the α1 = α2 crossing with α̇1 = −α̇2 the ξ_x field is perpendicular to the \
                    path, so the line integral stays finite there",
        ratios
            .iter()
            .map(|r| {
                format!(
                    "δ = {}: |A_x| = {}, |A_x·d|/|A_x| = {}",
                    fmt_num(r.0),
                    fmt_num(r.1),
                    fmt_num(r.3)
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        passed,
    );
    Ok(FigureOutput::new(
        figure,
        format!(
            "The x row of the local connection (ξ_x = −A_x · α̇, eq 4) of the 3-link robot with \
             unit links as arrows over α1, α2 in [−π/2, π/2] ({n}×{n} samples; the key above is an \
             arrow of the stated magnitude at the same scale, the 90th-percentile magnitude being 0.9 grid spacings long; arrows clipped near the singular line α1 = α2, dashed blue), with a trajectory (red, chosen: \
             α1 = {CROSSING_RAD} + s, α2 = {CROSSING_RAD} − s + 0.4 s²) crossing the line with \
             α̇1 = −α̇2. Claim: there the field is perpendicular to the path, so the crossing adds \
             nothing unbounded to the line integral."
        ),
    )
    .param("links", "3, R = 1")
    .param("crossing", format!("α1 = α2 = {CROSSING_RAD}"))
    .claims([claim])
    .data("fig12_crossing.csv", rows.into_bytes()))
}

/// A key above the arrows: one arrow of a round magnitude (R/rad) at or
/// below the reference one (the one drawn 0.9 grid spacings long,
/// [`Quiver::scaled`]), drawn to the same scale and labelled with it, in a
/// strip added above the shape-space window.
fn add_quiver_key(p: &mut Panel) {
    let Some(q) = p.layers.iter().find_map(|l| match l {
        Layer::Quiver(q) => Some(q.clone()),
        _ => None,
    }) else {
        return;
    };
    let mut mags: Vec<f64> = q.arrows.iter().map(|(_, v)| v[0].hypot(v[1])).collect();
    mags.sort_by(f64::total_cmp);
    let Some(&reference) = mags.get((mags.len() as f64 * 0.9) as usize).or(mags.last()) else {
        return;
    };
    let half = PI / 2.0;
    let y = half + 0.3;
    let x = -half + 0.6 * q.spacing[0];
    p.x.range = Some((-half - 0.1, half + 0.1));
    p.y.range = Some((-half - 0.1, half + 0.5));
    // A round value at most the reference, drawn to the field's scale: a
    // lone arrow is drawn 0.9 of its quiver's spacing long, so the key's
    // spacing is the field's scaled by value / reference.
    let value = nice_floor(reference);
    let f = value / reference;
    // Two significant digits (a round value has at most two).
    let digits = (1.0 - value.log10().floor()).max(0.0) as usize;
    let mut key = Quiver::new(
        vec![([x, y], [value, 0.0])],
        [q.spacing[0] * f, q.spacing[1] * f],
    );
    key.color = q.color;
    key.width = q.width;
    p.layers.push(Layer::Quiver(key));
    p.layers.push(Layer::Text(TextLabel {
        pos: [x + 0.6 * q.spacing[0], y],
        text: format!("|A_x| = {value:.digits$} R/rad"),
        size: 11.0,
        color: Rgba::BLACK,
        anchor: Anchor::Left,
    }));
}

/// The largest of 1, 2, 2.5, 5 × 10^k not above `v` (`v` itself when it is
/// not a positive finite number).
fn nice_floor(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return v;
    }
    let e = 10f64.powf(v.log10().floor());
    let m = v / e;
    let step = [5.0, 2.5, 2.0, 1.0]
        .into_iter()
        .find(|&s| s <= m + 1e-12)
        .unwrap_or(1.0);
    step * e
}
