//! The figure of a kinematic orbit search: the commanded pair's loop and
//! the workspace path over three periods on the (first stable) orbit, and
//! the passive joints period by period from every start — settling on an
//! orbit or running to the lock at ±π (Fig 6), each lock marked — with the
//! orbits' multipliers and displacement per period in the caption.

use std::f64::consts::PI;

use crate::analysis::kinematic_orbit::{KinematicOrbitProblem, KinematicSearch};
use crate::figure::{Figure, Layer, Legend, MarkerShape, Markers, Panel, PlotAxis, Polyline, Rgba};
use crate::plots::labels::joint_label;
use crate::plots::run::{caption_panel, loop_panel, workspace_panel, wrap_caption, RunPlot};

/// Periods each start is followed in the figure.
pub const FIGURE_PERIODS: usize = 30;

/// Most starts drawn.
pub const DRAWN_STARTS: usize = 24;

/// Red of locks.
pub const LOCK: Rgba = Rgba::rgb(200, 30, 30);
/// Grey of the lock lines.
pub const GREY: Rgba = Rgba::rgb(120, 120, 120);

/// The passive joints at t = kT, k = 0, 1, …, from `s0` until
/// [`FIGURE_PERIODS`] or a lock; the lock's time in periods, if any.
fn iterates(pb: &KinematicOrbitProblem, s0: &[f64]) -> (Vec<Vec<f64>>, Option<(f64, usize)>) {
    let mut out = vec![s0.to_vec()];
    let mut s = s0.to_vec();
    for k in 0..FIGURE_PERIODS {
        match pb.run(&s, 1, 64) {
            Ok(r) => {
                s = r.end;
                out.push(s.clone());
            }
            Err(crate::analysis::kinematic_orbit::Fate::Locked { joint, t_secs }) => {
                let j = pb
                    .passive_names()
                    .iter()
                    .position(|n| *n == joint)
                    .unwrap_or(0);
                return (out, Some((k as f64 + t_secs / pb.period_secs, j)));
            }
            Err(_) => break,
        }
    }
    (out, None)
}

/// The frame of a "passive joints period by period" panel: the lock (or
/// fold) lines at ±π labelled `edge`, and each orbit's passive angles at
/// t = 0 (`states`: angles, stable) as horizontal lines, black dashed when
/// stable, red dotted when not.
pub fn periods_panel(edge: &str, states: &[(&[f64], bool)]) -> Panel {
    let mut panel = Panel::new(
        PlotAxis::new("period k"),
        PlotAxis::new("passive joints at t = kT (rad)").range(-PI - 0.2, PI + 0.2),
    )
    .title("Passive joints period by period")
    .legend(Legend::UpperRight);
    let across = |v: f64| Polyline::new(vec![[0.0, v], [FIGURE_PERIODS as f64, v]]);
    for (k, y) in [-PI, PI].into_iter().enumerate() {
        let mut line = across(y).color(GREY).width(1.0).dash(5.0, 4.0);
        if k == 0 {
            line = line.label(edge);
        }
        panel = panel.layer(Layer::Polyline(line));
    }
    let (mut stable_named, mut unstable_named) = (false, false);
    for &(state, stable) in states {
        for &v in state {
            let mut line = across(v).width(1.4);
            line = if stable {
                line.color(Rgba::BLACK).dash(7.0, 3.0)
            } else {
                line.color(LOCK).dash(2.0, 3.0)
            };
            if stable && !stable_named {
                line = line.label("stable orbit");
                stable_named = true;
            } else if !stable && !unstable_named {
                line = line.label("unstable orbit");
                unstable_named = true;
            }
            panel = panel.layer(Layer::Polyline(line));
        }
    }
    panel
}

/// The passive joints period by period from each start.
fn starts_panel(pb: &KinematicOrbitProblem, search: &KinematicSearch) -> Panel {
    let names = pb.passive_names();
    let states: Vec<(&[f64], bool)> = search
        .orbits
        .iter()
        .map(|o| (o.state.as_slice(), o.stable))
        .collect();
    let mut panel = periods_panel("lock at ±π", &states);
    let mut locks = Vec::new();
    for (k, start) in search.starts.iter().take(DRAWN_STARTS).enumerate() {
        let (its, lock) = iterates(pb, &start.start);
        for (j, name) in names.iter().enumerate() {
            let pts: Vec<[f64; 2]> = its
                .iter()
                .enumerate()
                .map(|(p, s)| [p as f64, s[j]])
                .collect();
            let mut line = Polyline::new(pts)
                .color(Rgba::PALETTE[j % Rgba::PALETTE.len()])
                .width(1.2);
            if k == 0 {
                line = line.label(joint_label_of(name));
            }
            panel = panel.layer(Layer::Polyline(line));
        }
        if let Some((t, j)) = lock {
            let last = its.last().map_or(0.0, |s| s[j]);
            locks.push([t, PI.copysign(last)]);
        }
    }
    if !locks.is_empty() {
        panel = panel.layer(Layer::Markers(Markers {
            points: locks,
            shape: MarkerShape::Circle,
            size: 7.0,
            color: LOCK,
            label: Some("start locked".into()),
        }));
    }
    panel
}

/// `a3` as the figure's joint label.
fn joint_label_of(name: &str) -> String {
    name.trim_start_matches('a')
        .parse::<usize>()
        .map_or_else(|_| name.to_string(), joint_label)
}

/// The caption: per orbit its stability, start, multipliers, displacement
/// per period and margins; where the starts ended.
fn caption(
    pb: &KinematicOrbitProblem,
    search: &KinematicSearch,
    drawn: Option<usize>,
) -> Vec<String> {
    let mut lines = Vec::new();
    for (k, o) in search.orbits.iter().enumerate() {
        let state: Vec<String> = o
            .joints
            .iter()
            .zip(&o.state)
            .map(|(j, v)| format!("{} = {v:.4}", joint_label_of(j)))
            .collect();
        let mu: Vec<String> = o
            .floquet
            .iter()
            .map(|m| format!("{:.4}", m.modulus))
            .collect();
        let d = o.displacement_body;
        lines.push(format!(
            "Orbit {}{}: {}, {} rad at t = 0; multipliers |μ| [{}]; per period (frame {}) \
             Δx {:+.4}, Δy {:+.4} R, Δθ {:+.4} rad; min |det| {:.2e}, lock margin {:.3} rad",
            k + 1,
            if drawn == Some(k) { " (drawn)" } else { "" },
            if o.stable { "stable" } else { "UNSTABLE" },
            state.join(", "),
            mu.join(", "),
            o.frame,
            d[0],
            d[1],
            d[2],
            o.min_det,
            o.lock_margin_rad
        ));
    }
    if search.orbits.is_empty() {
        lines.push("No periodic orbit found.".into());
    }
    lines.push(format!(
        "Starts ({}, period T = {:.4} s): {}",
        search.starts.len(),
        pb.period_secs,
        search.fates_summary()
    ));
    lines
}

/// The size and titles of an orbit figure.
pub struct Layout {
    /// The figure title.
    pub title: String,
    /// Width, logical px.
    pub width: u32,
    /// Height, logical px.
    pub height: u32,
    /// The loop panel's title.
    pub loop_title: &'static str,
}

/// An orbit figure: the loop, the period-by-period panel and link 1's
/// path side by side, the caption under them.
pub fn assemble(
    l: Layout,
    plot: Option<&RunPlot<'_>>,
    periods: Panel,
    caption: &[String],
) -> Figure {
    let font = 11.0;
    let lines = wrap_caption(caption, font + 1.0, 0.9 * l.width as f32 - 12.0);
    let mut fig = Figure::new(l.width, l.height).grid(5, 3).title(l.title);
    fig.font_size = font;
    if let Some(plot) = plot {
        fig = fig
            .panel(
                loop_panel(plot, None)
                    .title(l.loop_title)
                    .at(0, 0)
                    .span(4, 1),
            )
            .panel(
                workspace_panel(plot, None)
                    .title("Link 1 over 3 periods")
                    .at(0, 2)
                    .span(4, 1),
            );
    }
    fig.panel(periods.at(0, 1).span(4, 1))
        .panel(caption_panel(&lines, font + 1.0).at(4, 0).span(1, 3))
}

/// The figure of a search, `width × height` logical px.
#[must_use]
pub fn orbit_figure(
    pb: &KinematicOrbitProblem,
    search: &KinematicSearch,
    width: u32,
    height: u32,
) -> Figure {
    let drawn = search
        .orbits
        .iter()
        .position(|o| o.stable)
        .or((!search.orbits.is_empty()).then_some(0));
    let trajectory = drawn.and_then(|k| {
        let s = &search.orbits[k].state;
        pb.run(s, 3, 128).or_else(|_| pb.run(s, 1, 128)).ok()
    });
    let c = pb.commanded;
    let plot = trajectory.as_ref().map(|run| RunPlot {
        snake: pb.snake,
        trajectory: &run.trajectory,
        commanded: vec![c.first.index(), c.second.index()],
        pair: (c.first.index(), c.second.index()),
        height: None,
        period_secs: pb.period_secs,
        snapshots: 4,
        caption: Vec::new(),
    });
    let title = format!(
        "Periodic orbits of the {}-link kinematic model, commanded {}, {}",
        pb.snake.links(),
        joint_label(c.first.number()),
        joint_label(c.second.number())
    );
    assemble(
        Layout {
            title,
            width,
            height,
            loop_title: "Commanded loop on the orbit",
        },
        plot.as_ref(),
        starts_panel(pb, search),
        &caption(pb, search, drawn),
    )
}
