//! Fig 8: the "zig-zag" configuration of a 5-link robot's passive joints
//! (α_3, α_4) under the inputs of Fig 7, drawn as robot snapshots.

use std::f64::consts::PI;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, kinematic, nums, open, sinusoid};
use super::{fmt_num, Env, FigureOutput, Options};
use snakephase::figure::{
    Anchor, Figure, Layer, Markers, Panel, PlotAxis, Polyline, Rgba, TextLabel,
};
use snakephase::model::Snake;
use snakephase::plots::robot::{robot_row, snapshot};

/// Builds Fig 8 and checks the zig-zag: over the last cycle the joint
/// offsets alternate in sign (+, −, +, −), and the drawn snapshot has
/// alternating joint signs.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let t_end = if opts.quick { 20.0 } else { 30.0 };
    let dt = 0.02;
    let run = kinematic(
        5,
        (1, 2),
        open(
            sinusoid(0.4, 0.3, 1.0, 0.0),
            sinusoid(-0.4, 0.3, 1.0, PI / 6.0),
        ),
        vec![0.4, -0.4],
        t_end,
        dt,
    )
    .context("fig08 run")?;
    let tr = &run.trajectory;
    let offs: Vec<f64> = (0..4)
        .map(|j| simkit::mean_amp(tr, j, t_end - 2.0 * PI, t_end).map_or(0.0, |s| s.0))
        .collect();
    let alternating = |b: &[f64]| b.windows(2).all(|w| w[0] * w[1] < 0.0) && b[0] > 0.0;
    let offsets_ok = alternating(&offs);
    // The snapshot: the last-cycle sample whose smallest |α| is largest among
    // samples with alternating signs (the clearest zig-zag).
    let n = tr.len();
    let from = tr.t_secs.partition_point(|&t| t < t_end - 2.0 * PI);
    let mut best: Option<(usize, f64)> = None;
    let mut alt_count = 0usize;
    for k in from..n {
        let b = &tr.b_rad[k];
        if alternating(b) {
            alt_count += 1;
            let m = b.iter().map(|v| v.abs()).fold(f64::INFINITY, f64::min);
            if best.is_none_or(|(_, bm)| m > bm) {
                best = Some((k, m));
            }
        }
    }
    let frac = alt_count as f64 / (n - from).max(1) as f64;
    let k_snap = best.map_or(n - 1, |(k, _)| k);
    let snapshot_ok = best.is_some();
    let snake = Snake::new(5, 1.0)?;

    // Robot row: three snapshots one gait cycle apart, ending at the chosen one.
    let step = tr.t_secs.partition_point(|&t| t < 2.0 * PI).max(1);
    let picks: Vec<usize> = (0..3)
        .map(|i| k_snap.saturating_sub((2 - i) * step))
        .collect();
    let poses: Vec<[f64; 3]> = picks.iter().map(|&k| tr.g_world[k]).collect();
    let angles: Vec<Vec<f64>> = picks.iter().map(|&k| tr.b_rad[k].clone()).collect();
    let path: Vec<[f64; 2]> = tr.g_world.iter().map(|g| [g[0], g[1]]).collect();
    let mut row = Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .title("Snapshots along the path")
        .layer(Layer::Polyline(
            Polyline::new(path)
                .color(Rgba::rgb(150, 150, 150))
                .width(1.2),
        ));
    row = row.layers(robot_row(snake, &poses, &angles, &[1, 2], 0.7));
    // Close-up of the chosen snapshot in link 1's frame.
    let b = tr.b_rad[k_snap].clone();
    let mut close = Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .title(format!(
            "Link-1 frame, t = {} s",
            fmt_num(tr.t_secs[k_snap])
        ))
        .layer(Layer::Robot(
            snapshot(snake, &b, [0.0; 3]).commanded(vec![1, 2]),
        ));
    // Room above the robot for the key.
    let body = snake.link_poses_body(&b);
    let (lo, hi) = body
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, c), p| {
            (a.min(p[1]), c.max(p[1]))
        });
    let left = body.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min) - 0.5;
    close = close.layers(joint_key([left, hi + 1.2], 0.45));
    close.y.range = Some((lo - 0.6, hi + 1.6));
    let (w, h) = opts.size((640, 300), (1100, 420));
    let figure = Figure::new(w, h)
        .grid(1, 2)
        .panel(row.at(0, 0))
        .panel(close.at(0, 1))
        .scale(opts.scale);
    let claims = vec![
        claim(
            "zigzag-offsets",
            "The passive joints settle into a zig-zag: joint offsets alternate in sign along the chain (+, −, +, −)",
            format!("last-cycle offsets α_1..α_4 = {} rad", nums(&offs)),
            offsets_ok,
        ),
        claim(
            "zigzag-kept",
            "The zig-zag shape is maintained during locomotion: a configuration with alternating joint signs occurs every cycle",
            format!(
                "{:.0}% of last-cycle samples alternate; snapshot at t = {} s",
                100.0 * frac,
                fmt_num(tr.t_secs[k_snap])
            ),
            snapshot_ok,
        ),
    ];
    let caption = format!(
        "Fig 8. Five links (R = 1), α_1 = 0.3 cos t + 0.4, α_2 = 0.3 cos(t + π/6) − 0.4 \
         commanded (highlighted joints), passive α_3, α_4 from 0.4, −0.4 rad (chosen), {t_end} s. \
         Left: three snapshots one cycle apart along link 1's path (grey), older ones faded. Right: the \
         snapshot at t = {} s in link 1's frame, α = ({}) rad. Offsets over the last cycle {} rad: the zig-zag \
         {}; {:.0}% of last-cycle samples have alternating joint signs.",
        fmt_num(tr.t_secs[k_snap]),
        nums(&b),
        nums(&offs),
        simkit::verdict(offsets_ok),
        100.0 * frac
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "5")
        .param("α_1", "0.3 cos t + 0.4")
        .param("α_2", "0.3 cos(t + π/6) − 0.4")
        .param("α_3, α_4 (0)", "0.4, −0.4 rad (chosen)")
        .param("t_end", format!("{t_end} s"))
        .claims(claims)
        .data("fig08.csv", simkit::trajectory_csv(tr)))
}

/// A key to the robot's joint discs at `at` (data units, R), rows `dy`
/// apart: a commanded joint (orange, larger) and a passive joint (light
/// grey), each drawn as the robot draws it, a dark rim under the fill.
fn joint_key(at: [f64; 2], dy: f64) -> Vec<Layer> {
    let disc = |p: [f64; 2], size: f32, color: Rgba| {
        let mut m = Markers::new(vec![p]);
        m.size = size;
        m.color = color;
        Layer::Markers(m)
    };
    let rim = Rgba::rgb(20, 20, 20);
    let rows = [
        (Rgba::rgb(230, 90, 20), 1.35, "commanded joint (α_1, α_2)"),
        (Rgba::rgb(235, 235, 235), 1.0, "passive joint (α_3, α_4)"),
    ];
    let mut out = Vec::new();
    for (k, (fill, grow, text)) in rows.into_iter().enumerate() {
        let p = [at[0], at[1] - dy * k as f64];
        out.push(disc(p, 9.0 * grow, rim));
        out.push(disc(p, 9.0 * grow - 3.0, fill));
        out.push(Layer::Text(TextLabel {
            pos: [at[0] + 0.25, p[1]],
            text: text.into(),
            size: snakephase::figure::text::DEFAULT_FONT_EM,
            color: Rgba::DARK,
            anchor: Anchor::Left,
        }));
    }
    out
}
