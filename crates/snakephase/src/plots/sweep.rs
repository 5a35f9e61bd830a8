//! The panels of a parameter sweep of the dynamic model (Figs 20–22 and
//! `snakephase sweep`'s figure): each run's last period as a loop in the
//! (α_1, α_2) plane and its last periods of link 1's path, runs shaded
//! light to dark along viridis in sweep order.

use crate::analysis::sweep::SweepPoint;
use crate::figure::{Colormap, Layer, Legend, Panel, PlotAxis, Polyline, Rgba};
use crate::sim::Trajectory;

/// Periods of each run drawn in the paths panel (its last ones).
pub const PATH_PERIODS: f64 = 10.0;

/// One run of a sweep as the panels draw it.
#[derive(Clone, Debug)]
pub struct SweptRunPlot<'a> {
    /// The swept point.
    pub point: SweepPoint,
    /// The run's kept samples (`None`: nothing to draw, e.g. a failed run).
    pub trajectory: Option<&'a Trajectory>,
    /// The run's legend entry (e.g. "30°" or "0.3 Hz").
    pub label: String,
}

/// The two panels of a sweep.
#[derive(Clone, Debug)]
pub struct SweepPanels {
    /// The shape-space panel: the last period of each run as a loop with
    /// an arrow, the α_1 axis fitted to the loops, the legend beside it.
    pub loops: Panel,
    /// The workspace panel: the last [`PATH_PERIODS`] periods of each run's
    /// path of link 1, started at (0, k·gap) and turned so that its net
    /// displacement points along +x (the paper places the runs "at
    /// regular intervals" and reorients them).
    pub paths: Panel,
}

/// Colour of run `k` of `n`, light to dark along viridis (perceptually
/// uniform and sequential: lightness falls monotonically), from its
/// yellow-green at 0.85 to its dark purple end.
fn shade(k: usize, n: usize) -> Rgba {
    let f = if n > 1 {
        k as f32 / (n - 1) as f32
    } else {
        1.0
    };
    Rgba(Colormap::eval(&Colormap::Viridis.lut(), 0.85 * (1.0 - f)))
}

/// The first sample of `tr` in its last `periods` periods at
/// `frequency_hz`.
fn last_periods(tr: &Trajectory, periods: f64, frequency_hz: f64) -> usize {
    let t_end = tr.t_secs.last().copied().unwrap_or(0.0);
    tr.t_secs
        .partition_point(|&t| t < t_end - periods / frequency_hz - 1e-9)
}

/// The loops and paths panels of `runs` (in sweep order), the paths
/// `path_gap` apart in y (the trajectories' length unit).
#[must_use]
pub fn sweep_panels(runs: &[SweptRunPlot<'_>], path_gap: f64) -> SweepPanels {
    let mut loops = Panel::new(PlotAxis::new("α_1 (rad)"), PlotAxis::new("α_2 (rad)"));
    // Not equal-aspect: the offset runs span far more y than x, and an
    // equal-aspect panel became a narrow strip with colliding x tick labels.
    let mut paths = Panel::new(PlotAxis::new("x (m)"), PlotAxis::new("y (m), runs offset"));
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = runs.len();
    for (k, r) in runs.iter().enumerate() {
        let Some(tr) = r.trajectory.filter(|t| t.len() > 1) else {
            continue;
        };
        let f = r.point.frequency_hz;
        let from = last_periods(tr, 1.0, f);
        let pts: Vec<[f64; 2]> = tr.b_rad[from..].iter().map(|b| [b[0], b[1]]).collect();
        for q in &pts {
            lo = lo.min(q[0]);
            hi = hi.max(q[0]);
        }
        loops = loops.layer(Layer::Polyline(
            Polyline::new(pts)
                .color(shade(k, n))
                .width(1.8)
                .arrows(1)
                .label(r.label.clone()),
        ));
        // The last PATH_PERIODS periods (at steady state), so every run is
        // drawn over the same number of periods whatever it took to settle.
        let from = last_periods(tr, PATH_PERIODS, f);
        let (g0, g1) = (tr.g_world[from], tr.g_world[tr.len() - 1]);
        let heading = (g1[1] - g0[1]).atan2(g1[0] - g0[0]);
        let (sn, cs) = heading.sin_cos();
        let pts: Vec<[f64; 2]> = tr.g_world[from..]
            .iter()
            .map(|g| {
                let (dx, dy) = (g[0] - g0[0], g[1] - g0[1]);
                [cs * dx + sn * dy, -sn * dx + cs * dy + path_gap * k as f64]
            })
            .collect();
        paths = paths.layer(Layer::Polyline(
            Polyline::new(pts)
                .color(shade(k, n))
                .width(1.6)
                .start_marker(),
        ));
    }
    if lo < hi {
        let m = 0.05 * (hi - lo);
        loops.x = loops.x.range(lo - m, hi + m);
    }
    SweepPanels {
        // The loops fill the plot: the legend goes beside it.
        loops: loops.legend(Legend::OutsideRight),
        paths,
    }
}
