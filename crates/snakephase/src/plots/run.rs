//! The figure of one simulation run: joint traces, the loop of the
//! commanded pair over its height function, the workspace path with robot
//! snapshots, and a caption of the run's numbers; and the frames of its
//! animation (the robot with its trail beside a marker on the loop).

use std::sync::Arc;

use super::labels::joint_label;
use super::robot::{robot_row, snapshot};
use crate::figure::text::layout_line;
use crate::figure::{
    Anchor, Colorbar, Colormap, Figure, Heatmap, Layer, Legend, MarkerShape, Markers, Panel,
    PlotAxis, Polyline, Rgba, ScalarGrid, TextLabel, Ticks, ValueRange,
};
use crate::model::Snake;
use crate::sim::{Ending, Trajectory};

/// A height function in the commanded plane, ready to draw.
#[derive(Clone, Debug)]
pub struct HeightMap {
    /// The values (masked where singular).
    pub grid: Arc<ScalarGrid>,
    /// Colour-bar label (markup) with units, e.g. `dA_x (R/rad²)`.
    pub label: String,
    /// Colour limits [lo, hi].
    pub range: (f64, f64),
    /// The colour table ([`super::colour::ColourScale`]: diverging for a
    /// signed height, sequential for one of one sign).
    pub colormap: Colormap,
}

/// Robust colour limits of a grid: the `q` and `1 − q` quantiles of its
/// valid values (q = 0.01: the 1st and 99th percentiles), made symmetric
/// about 0 when they straddle it; and whether any value lies outside them
/// (clipped in the picture). `None` for a grid with no valid value.
#[must_use]
pub(crate) fn robust_range(grid: &ScalarGrid, q: f64) -> Option<((f64, f64), bool)> {
    let mut v: Vec<f64> = grid
        .values
        .iter()
        .zip(&grid.valid)
        .filter(|(x, &ok)| ok && x.is_finite())
        .map(|(&x, _)| f64::from(x))
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    let q = q.clamp(0.0, 0.5);
    let (mut lo, mut hi) = (at(q), at(1.0 - q));
    if lo < 0.0 && hi > 0.0 {
        let m = lo.abs().max(hi);
        (lo, hi) = (-m, m);
    }
    if hi <= lo {
        let m = lo.abs().max(1e-12);
        (lo, hi) = (lo - m, lo + m);
    }
    let clipped = v[0] < lo || v[v.len() - 1] > hi;
    Some(((lo, hi), clipped))
}

/// Everything the run figure and its frames draw.
#[derive(Clone, Debug)]
pub struct RunPlot<'a> {
    /// The robot.
    pub snake: Snake,
    /// The run.
    pub trajectory: &'a Trajectory,
    /// Commanded joints, 0-based (drawn dashed and highlighted).
    pub commanded: Vec<usize>,
    /// The joints of the shape-space loop (x, y axes), 0-based.
    pub pair: (usize, usize),
    /// The height function under the loop, if evaluated.
    pub height: Option<HeightMap>,
    /// Gait period, s (the last cycle carries the direction arrows).
    pub period_secs: f64,
    /// Robot snapshots along the workspace path.
    pub snapshots: usize,
    /// Caption lines (markup), under the panels.
    pub caption: Vec<String>,
}

/// Grey of paths and event lines.
const GREY: Rgba = Rgba::rgb(120, 120, 120);
/// The start marker of the workspace path (a green disc).
const START: Rgba = Rgba::rgb(30, 150, 60);
/// The end marker of the workspace path (a red square).
const END: Rgba = Rgba::rgb(200, 30, 30);

/// A short description of how a run ended: `completed`, `locked (α_3) at t = 4.2 s`.
#[must_use]
pub fn ending_text(e: &Ending) -> String {
    match *e {
        Ending::Completed => "completed".into(),
        Ending::Singular { t_secs, .. } => format!("singular at t = {t_secs:.2} s"),
        Ending::Locked { t_secs, joint } => format!(
            "joint {} locked at t = {t_secs:.2} s",
            joint_label(joint.number())
        ),
        Ending::Folded { t_secs, joint } => format!(
            "joint {} folded at t = {t_secs:.2} s",
            joint_label(joint.number())
        ),
    }
}

fn ending_time(e: &Ending) -> Option<f64> {
    match *e {
        Ending::Completed => None,
        Ending::Singular { t_secs, .. }
        | Ending::Locked { t_secs, .. }
        | Ending::Folded { t_secs, .. } => Some(t_secs),
    }
}

/// Joint angles against time: commanded dashed, passive solid, the ending
/// event (lock, singular, fold) as a vertical line with its time.
#[must_use]
pub(crate) fn joint_panel(p: &RunPlot<'_>) -> Panel {
    let tr = p.trajectory;
    let mut panel = Panel::new(PlotAxis::new("t (s)"), PlotAxis::new("joint angle (rad)"))
        .title("Joint angles")
        .legend(Legend::UpperRight);
    let joints = tr.b_rad.first().map_or(0, Vec::len);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for j in 0..joints {
        let pts: Vec<[f64; 2]> = tr
            .t_secs
            .iter()
            .zip(&tr.b_rad)
            .map(|(&t, b)| [t, b[j]])
            .collect();
        for q in &pts {
            lo = lo.min(q[1]);
            hi = hi.max(q[1]);
        }
        let commanded = p.commanded.contains(&j);
        let mut line = Polyline::new(pts)
            .color(Rgba::PALETTE[j % Rgba::PALETTE.len()])
            .width(1.6)
            .label(format!(
                "{}{}",
                joint_label(j + 1),
                if commanded { " (cmd)" } else { "" }
            ));
        if commanded {
            line = line.dash(6.0, 3.0);
        }
        panel = panel.layer(Layer::Polyline(line));
    }
    if lo <= hi {
        // Head room for the legend above the traces.
        let span = (hi - lo).max(0.1);
        panel.y = panel.y.range(
            lo - 0.05 * span,
            hi + 0.05 * span + 0.2 * span * joints as f64,
        );
    }
    if let (Some(t), true) = (ending_time(&tr.ending), lo <= hi) {
        panel = panel.layer(Layer::Polyline(
            Polyline::new(vec![[t, lo], [t, hi]])
                .color(Rgba::rgb(200, 30, 30))
                .width(1.2)
                .dash(2.0, 2.0)
                .label(ending_text(&tr.ending)),
        ));
    }
    panel
}

/// The commanded pair at every sample, (α_i, α_j).
fn loop_points(p: &RunPlot<'_>) -> Vec<[f64; 2]> {
    p.trajectory
        .b_rad
        .iter()
        .map(|b| [b[p.pair.0], b[p.pair.1]])
        .collect()
}

/// The first sample of the last full period (0 for shorter runs).
fn last_cycle_start(tr: &Trajectory, period_secs: f64) -> usize {
    let t_last = tr.t_secs.last().copied().unwrap_or(0.0);
    let t0 = (t_last - period_secs).max(0.0);
    tr.t_secs.partition_point(|&t| t < t0)
}

/// Segments of `pts` coloured from dark (start) to light (end) by time,
/// sample s at s / (`total` − 1): a prefix of a run's samples keeps the
/// colours its points have in the whole run.
fn time_coloured(pts: &[[f64; 2]], total: usize, width: f32) -> Vec<Layer> {
    const CHUNKS: usize = 48;
    if pts.len() < 2 {
        return Vec::new();
    }
    let lut = Colormap::VIRIDIS.lut();
    let n = pts.len();
    let last = total.max(n) - 1;
    let per = total.max(n).div_ceil(CHUNKS).max(1);
    (0..n - 1)
        .step_by(per)
        .map(|s| {
            let e = (s + per).min(n - 1);
            let c = Colormap::eval(&lut, s as f32 / last as f32);
            Layer::Polyline(
                Polyline::new(pts[s..=e].to_vec())
                    .color(Rgba(c))
                    .width(width),
            )
        })
        .collect()
}

/// The shape-space loop of the commanded pair over the height function,
/// coloured by time (dark: start, yellow: end), arrows along the last
/// cycle; `marker` (animation frames) draws the path only up to that
/// sample, its last cycle's arrows and a disc there, over axes fixed to
/// the whole run.
#[must_use]
pub fn loop_panel(p: &RunPlot<'_>, marker: Option<usize>) -> Panel {
    let x = PlotAxis::new(joint_label(p.pair.0 + 1) + " (rad)");
    let y = PlotAxis::new(joint_label(p.pair.1 + 1) + " (rad)");
    let mut panel = Panel::new(x, y).equal_aspect().title("Shape-space loop");
    if let Some(h) = &p.height {
        let heat = Heatmap::new(
            h.grid.clone(),
            h.colormap,
            ValueRange::Fixed(h.range.0, h.range.1),
        );
        panel = panel
            .layer(Layer::Heatmap(heat))
            .colorbar(Colorbar::new(h.label.clone()));
    }
    let all = loop_points(p);
    if marker.is_some() {
        // The same axes in every frame: the height map's box, else the
        // whole path's.
        let (xr, yr) = match &p.height {
            Some(h) => (h.grid.x, h.grid.y),
            None => padded_box(&all, 0.05),
        };
        panel.x = panel.x.range(xr.0, xr.1);
        panel.y = panel.y.range(yr.0, yr.1);
    }
    let upto = marker.map_or(all.len(), |k| (k + 1).min(all.len()));
    let pts = &all[..upto];
    let from = match marker {
        Some(k) => {
            let tr = p.trajectory;
            let t = tr.t_secs.get(k).copied().unwrap_or(0.0);
            tr.t_secs.partition_point(|&s| s < t - p.period_secs)
        }
        None => last_cycle_start(p.trajectory, p.period_secs),
    };
    if pts.len() > from + 2 {
        // A dark outline under the time colours.
        panel = panel.layer(Layer::Polyline(
            Polyline::new(pts[from..].to_vec())
                .color(Rgba::BLACK)
                .width(4.5),
        ));
    }
    panel = panel.layers(time_coloured(pts, all.len(), 2.5));
    if pts.len() > from + 2 {
        // The direction of travel on the last cycle.
        panel = panel.layer(Layer::Polyline(
            Polyline::new(pts[from..].to_vec())
                .color(Rgba::BLACK)
                .width(0.8)
                .arrows(3),
        ));
    }
    if let Some(q) = marker.and_then(|k| all.get(k)) {
        panel = panel.layer(Layer::Markers(Markers {
            points: vec![*q],
            shape: MarkerShape::Circle,
            size: 10.0,
            color: Rgba::rgb(200, 30, 30),
            label: None,
        }));
    }
    panel
}

/// The box of `pts`, padded by `pad` of its span on each side (0.1 at
/// least): ((x0, x1), (y0, y1)).
fn padded_box(pts: &[[f64; 2]], pad: f64) -> ((f64, f64), (f64, f64)) {
    let span = |c: usize| {
        let lo = pts.iter().map(|q| q[c]).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(|q| q[c]).fold(f64::NEG_INFINITY, f64::max);
        if !(lo.is_finite() && hi.is_finite()) {
            return (-1.0, 1.0);
        }
        let m = (pad * (hi - lo)).max(0.1);
        (lo - m, hi + m)
    };
    (span(0), span(1))
}

/// Body lengths across the workspace window of an animation frame.
pub(crate) const CAMERA_BODY_LENGTHS: f64 = 3.0;

/// The workspace window of frame `k`: [`CAMERA_BODY_LENGTHS`] body lengths
/// (links × link length) square, centred on the mean of the link centres
/// at that sample, so the camera follows the robot.
pub(crate) fn camera_window(p: &RunPlot<'_>, k: usize) -> ((f64, f64), (f64, f64)) {
    let links = p.trajectory.link_poses_world(&p.snake, k);
    let n = links.len().max(1) as f64;
    let cx = links.iter().map(|q| q[0]).sum::<f64>() / n;
    let cy = links.iter().map(|q| q[1]).sum::<f64>() / n;
    let half = 0.5 * CAMERA_BODY_LENGTHS * p.snake.links() as f64 * p.snake.link_length();
    ((cx - half, cx + half), (cy - half, cy + half))
}

/// Link 1's path in the workspace with `p.snapshots` robots evenly in time
/// (oldest faded) and start/end markers; `upto` draws the path only to
/// that sample and the robot there (animation frames).
#[must_use]
pub fn workspace_panel(p: &RunPlot<'_>, upto: Option<usize>) -> Panel {
    let tr = p.trajectory;
    let n = tr.len();
    let last = upto.map_or(n.saturating_sub(1), |k| k.min(n.saturating_sub(1)));
    let path: Vec<[f64; 2]> = tr.g_world[..=last.min(n.saturating_sub(1))]
        .iter()
        .map(|g| [g[0], g[1]])
        .collect();
    let cmd1: Vec<usize> = p.commanded.iter().map(|j| j + 1).collect();
    let mut panel = Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .title("Workspace (link 1)");
    if n > 0 && upto.is_some() {
        // The camera follows the robot: a window a few body lengths wide
        // centred on it, the path drawn through it.
        let (xr, yr) = camera_window(p, last);
        panel.x = panel.x.range(xr.0, xr.1);
        panel.y = panel.y.range(yr.0, yr.1);
        panel = panel.title("Workspace (following the robot)");
    }
    panel = panel.layer(Layer::Polyline(
        Polyline::new(path.clone()).color(GREY).width(1.2),
    ));
    if n == 0 {
        return panel;
    }
    match upto {
        Some(_) => {
            panel = panel.layer(Layer::Robot(
                snapshot(p.snake, &tr.b_rad[last], tr.g_world[last]).commanded(cmd1),
            ));
        }
        None => {
            let s = p.snapshots;
            let picks: Vec<usize> = match s {
                0 => Vec::new(),
                1 => vec![n - 1],
                _ => (0..s).map(|k| k * (n - 1) / (s - 1)).collect(),
            };
            let poses: Vec<[f64; 3]> = picks.iter().map(|&k| tr.g_world[k]).collect();
            let angles: Vec<Vec<f64>> = picks.iter().map(|&k| tr.b_rad[k].clone()).collect();
            panel = panel.layers(robot_row(p.snake, &poses, &angles, &cmd1, 0.6));
        }
    }
    let mark = |pt: [f64; 2], shape, color| {
        Layer::Markers(Markers {
            points: vec![pt],
            shape,
            size: 8.0,
            color,
            label: None,
        })
    };
    panel = panel.layer(mark(path[0], MarkerShape::Circle, START));
    if upto.is_none() {
        panel = panel.layer(mark(path[path.len() - 1], MarkerShape::Square, END));
    }
    panel
}

/// Caption lines wrapped so that none is wider than `width_px` logical px at
/// an em of `font_px` px: a line too wide breaks first at its item gaps
/// (three spaces), then at single spaces; continuation lines are indented
/// by two spaces. A single word wider than the room stays whole.
#[must_use]
pub(crate) fn wrap_caption(lines: &[String], font_px: f32, width_px: f32) -> Vec<String> {
    let fits = |s: &str| layout_line(s, font_px).width <= width_px;
    let mut out = Vec::new();
    for line in lines {
        let first = out.len();
        let mut cur = String::new();
        // Pieces: whole items where they fit, else the item's words.
        for item in line.split("   ") {
            let words: Vec<&str> = if fits(&format!("  {item}")) {
                vec![item]
            } else {
                item.split(' ').collect()
            };
            let mut gap = "   ";
            for w in words {
                let lead = if out.len() > first { "  " } else { "" };
                let next = if cur.is_empty() {
                    format!("{lead}{w}")
                } else {
                    format!("{cur}{gap}{w}")
                };
                if cur.is_empty() || fits(&next) {
                    cur = next;
                } else {
                    out.push(std::mem::take(&mut cur));
                    cur = format!("  {w}");
                }
                gap = " ";
            }
        }
        out.push(cur);
    }
    out
}

/// The room for a line of text in a caption panel ([`caption_panel`]) laid
/// out in a grid cell `cell_width` logical px wide: its box (the cell less
/// the margins of a panel without ticks or labels) less the lines' inset.
#[must_use]
pub(crate) fn caption_room(cell_width: f32) -> f32 {
    let m = crate::figure::layout::Metrics::new(10.0, 1.0);
    let frame = cell_width - (m.pad + m.tick_len + m.y_label_gap) - (m.pad + m.right_pad);
    (1.0 - CAPTION_INSET) as f32 * frame - 2.0 * m.frame
}

/// Where caption lines start, as a fraction of the caption box's width.
const CAPTION_INSET: f64 = 0.01;

/// Caption lines wrapped (`wrap_caption`) to fit a caption panel of
/// font `font_px` in a grid cell `cell_width` logical px wide.
#[must_use]
pub fn fit_caption(lines: &[String], font_px: f32, cell_width: f32) -> Vec<String> {
    wrap_caption(lines, font_px, caption_room(cell_width))
}

/// A framed text box of caption lines (no ticks, no axis labels).
#[must_use]
pub fn caption_panel(lines: &[String], font_px: f32) -> Panel {
    let mut x = PlotAxis::new("").range(0.0, 1.0);
    x.ticks = Ticks::None;
    let mut y = PlotAxis::new("").range(0.0, 1.0);
    y.ticks = Ticks::None;
    let n = lines.len().max(1) as f64;
    let layers = lines.iter().enumerate().map(|(k, l)| {
        Layer::Text(TextLabel {
            pos: [CAPTION_INSET, 1.0 - (k as f64 + 0.5) / n],
            text: l.clone(),
            size: font_px,
            color: Rgba::DARK,
            anchor: Anchor::Left,
        })
    });
    Panel::new(x, y).layers(layers)
}

/// The run figure: joint traces, loop over the height function and
/// workspace in a row, the caption under them (below 900 px wide: loop and
/// workspace side by side, the joint traces and the caption under them);
/// `width × height` logical px.
#[must_use]
pub(crate) fn run_figure(p: &RunPlot<'_>, width: u32, height: u32) -> Figure {
    run_figure_sized(p, width, height, 11.0)
}

/// `run_figure` with base font size `font_px` (logical px).
#[must_use]
pub fn run_figure_sized(p: &RunPlot<'_>, width: u32, height: u32, font_px: f32) -> Figure {
    // The caption spans the figure's width.
    let lines = fit_caption(&p.caption, font_px + 1.0, width as f32);
    let caption = caption_panel(&lines, font_px + 1.0);
    if width < 900 {
        let mut fig = Figure::new(width, height).grid(7, 2);
        fig.font_size = font_px;
        return fig
            .panel(loop_panel(p, None).at(0, 0).span(3, 1))
            .panel(workspace_panel(p, None).at(0, 1).span(3, 1))
            .panel(joint_panel(p).at(3, 0).span(2, 2))
            .panel(caption.at(5, 0).span(2, 2));
    }
    let mut fig = Figure::new(width, height).grid(3, 3);
    fig.font_size = font_px;
    fig.panel(joint_panel(p).at(0, 0).span(2, 1))
        .panel(loop_panel(p, None).at(0, 1).span(2, 1))
        .panel(workspace_panel(p, None).at(0, 2).span(2, 1))
        .panel(caption.at(2, 0).span(1, 3))
}

/// Frame `k` (a sample index) of the animation: the robot moving with its
/// trail beside a marker moving along the loop; `width × height` logical px.
#[must_use]
pub fn frame_figure(p: &RunPlot<'_>, k: usize, width: u32, height: u32) -> Figure {
    let t = p.trajectory.t_secs.get(k).copied().unwrap_or(0.0);
    let mut fig = Figure::new(width, height)
        .grid(1, 2)
        .title(format!("t = {t:.2} s"));
    fig.font_size = 11.0;
    fig.panel(workspace_panel(p, Some(k)).at(0, 0))
        .panel(loop_panel(p, Some(k)).at(0, 1))
}
