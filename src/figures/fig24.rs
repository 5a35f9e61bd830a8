//! Fig 24: navigation around an obstacle. A 4-link dynamic robot driven at
//! α_1 = a(t) + A cos t with the offset a(t) in three segments (positive:
//! turn away; negative: cancel the heading change; zero: straight on),
//! stitched by C² transitions ([`snakephase::gait::Piecewise`]). The obstacle
//! sits on the path of the unmodified (zero-offset) gait.

use std::f64::consts::PI;
use std::sync::Arc;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, sinusoid};
use super::{fmt_num, Env, FigureOutput, Options};
use snakephase::figure::{Figure, Layer, Panel, PlotAxis, Polyline, Rgba, Shape};
use snakephase::gait::{JointInput, Piecewise};
use snakephase::sim::Trajectory;

/// Amplitude (rad), segment offsets (rad), segment starts (s), transition (s).
const AMP: f64 = 0.4;
const OFFSETS: [f64; 3] = [0.3, -0.15, 0.0];
const CYCLES: f64 = 12.0;
const OBSTACLE_RADIUS: f64 = 0.6;

fn schedule(amp: f64) -> anyhow::Result<Piecewise> {
    let period = 2.0 * PI;
    let starts = [0.0, 3.0 * period, 6.0 * period];
    let segs: Vec<(f64, Arc<dyn JointInput>)> = starts
        .iter()
        .zip(OFFSETS)
        .map(|(&t, a)| (t, sinusoid(a, amp, 1.0, 0.0)))
        .collect();
    Ok(Piecewise::new(segs, period)?)
}

/// Smallest distance from any link centre (sampled) to `c`.
fn clearance(snake: snakephase::model::Snake, tr: &Trajectory, c: [f64; 2]) -> f64 {
    (0..tr.len())
        .flat_map(|k| tr.link_poses_world(&snake, k))
        .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Builds Fig 24 and checks: the unmodified gait's path hits the obstacle
/// (some link centre within its radius) and the navigated path clears it.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let period = 2.0 * PI;
    let t_end = CYCLES * period;
    let dt = period / if opts.quick { 40.0 } else { 120.0 };
    let model = simkit::unit_model(4, None)?;
    let snake = *model.snake();
    let nav = simkit::dynamic(
        model.clone(),
        Arc::new(schedule(AMP)?),
        &[0.0; 3],
        t_end,
        dt,
    )
    .context("fig24 navigated run")?;
    let straight = simkit::dynamic(model, sinusoid(0.0, AMP, 1.0, 0.0), &[0.0; 3], t_end, dt)
        .context("fig24 straight run")?;
    let (tn, ts) = (&nav.trajectory, &straight.trajectory);
    // Obstacle on the straight path, halfway along it.
    let mid = ts.g_world[ts.len() / 2];
    let obstacle = [mid[0], mid[1]];
    let hit = clearance(snake, ts, obstacle);
    let clear = clearance(snake, tn, obstacle);
    let avoid_ok = hit < OBSTACLE_RADIUS && clear > OBSTACLE_RADIUS;
    // Offset schedule: the same Piecewise with zero amplitude.
    let off = schedule(0.0)?;
    let seg_t = [0.0, 3.0 * period, 6.0 * period, t_end];
    let mut top = Vec::new();
    let mut off_panel = Panel::new(
        PlotAxis::new("t (s)"),
        PlotAxis::new("α_1 offset (rad)").grid(),
    )
    .title("Input offset");
    let mut ws = Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .title("Workspace with the obstacle")
        .layer(Layer::Shape(Shape::circle(obstacle, OBSTACLE_RADIUS)))
        .layer(Layer::Polyline(
            Polyline::new(ts.g_world.iter().map(|g| [g[0], g[1]]).collect())
                .color(Rgba::rgb(160, 160, 160))
                .dash(5.0, 4.0)
                .width(1.2),
        ));
    for s in 0..3 {
        let c = Rgba::PALETTE[s];
        let idx: Vec<usize> = (0..tn.len())
            .filter(|&k| tn.t_secs[k] >= seg_t[s] && tn.t_secs[k] <= seg_t[s + 1])
            .collect();
        let pts: Vec<[f64; 2]> = idx
            .iter()
            .map(|&k| [tn.b_rad[k][0], tn.b_rad[k][1]])
            .collect();
        top.push(
            Panel::new(PlotAxis::new("α_1 (rad)"), PlotAxis::new("α_2 (rad)"))
                .equal_aspect()
                .title(format!("Segment {}", s + 1))
                .layer(Layer::Polyline(
                    Polyline::new(pts).color(c).width(1.4).start_marker(),
                ))
                .at(0, s),
        );
        let o: Vec<[f64; 2]> = idx
            .iter()
            .map(|&k| [tn.t_secs[k], off.at(tn.t_secs[k]).angle_rad])
            .collect();
        off_panel = off_panel.layer(Layer::Polyline(Polyline::new(o).color(c).width(2.0)));
        let p: Vec<[f64; 2]> = idx
            .iter()
            .map(|&k| [tn.g_world[k][0], tn.g_world[k][1]])
            .collect();
        ws = ws.layer(Layer::Polyline(Polyline::new(p).color(c).width(2.0)));
    }
    let (w, h) = opts.size((512, 400), (1100, 760));
    let mut figure = Figure::new(w, h).grid(2, 3).scale(opts.scale);
    for p in top {
        figure = figure.panel(p);
    }
    figure = figure
        .panel(off_panel.at(1, 0))
        .panel(ws.at(1, 1).span(1, 2));
    let claims = vec![claim(
        "steers-around-obstacle",
        "Offset segments steer the robot around an obstacle placed on its unmodified trajectory",
        format!(
            "closest link centre to the obstacle (radius {}): unmodified gait {} R, navigated {} R",
            fmt_num(OBSTACLE_RADIUS),
            fmt_num(hit),
            fmt_num(clear)
        ),
        avoid_ok,
    )];
    let caption = format!(
        "Fig 24. Dynamic four-link robot (all parameters 1), α_1 = a(t) + {AMP} cos t with the \
         offset a = {}, {}, {} rad from t = 0, 3 and 6 cycles, joined by quintic C² transitions \
         one cycle wide, {CYCLES} cycles from rest. Top: α_1–α_2 per segment. Bottom left: the \
         offset. Bottom right: link 1's path per segment, the unmodified gait's path (dashed) and \
         the obstacle (radius {OBSTACLE_RADIUS} R, centred on the unmodified path halfway). \
         Closest link centre: unmodified {} R, navigated {} R; the path avoids the obstacle: {}. \
         Chosen (the paper gives none): every number here.",
        OFFSETS[0],
        OFFSETS[1],
        OFFSETS[2],
        fmt_num(hit),
        fmt_num(clear),
        simkit::verdict(avoid_ok)
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4 (dynamic, all parameters 1)")
        .param("offsets", format!("{:?} rad (chosen)", OFFSETS))
        .param("amplitude", format!("{AMP} rad, ω = 1 rad/s (chosen)"))
        .param(
            "obstacle",
            format!("radius {OBSTACLE_RADIUS} R on the unmodified path"),
        )
        .claims(claims)
        .data("fig24_navigated.csv", simkit::trajectory_csv(tn))
        .data("fig24_unmodified.csv", simkit::trajectory_csv(ts)))
}
