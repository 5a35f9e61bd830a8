//! Shared pieces of the simulated figures (Figs 6–8, 10, 11, 13, 16, 20–24):
//! running the kinematic model, per-window statistics of joint signals, the
//! standard panels (joint time series, α_1–α_2 loops, workspace paths), CSV
//! text and claim records. Only figure modules use it.

use std::sync::Arc;

use snakephase::figure::{Layer, Legend, Panel, PlotAxis, Polyline, Rgba};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::model::{Commanded, Snake};
use snakephase::sim::integrator::Options as SimOptions;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicRun, KinematicSetup};
use snakephase::sim::Trajectory;

use super::{fmt_num, Claim, Options};
use snakephase::figure::Figure;

/// Colour of joint α_k (1-based) in every time series: the tab10 palette.
#[must_use]
pub(crate) fn joint_color(k: usize) -> Rgba {
    Rgba::PALETTE[(k + Rgba::PALETTE.len() - 1) % Rgba::PALETTE.len()]
}

/// α(t) = offset + amplitude·cos(ω t + φ) as a shared input.
#[must_use]
pub(crate) fn sinusoid(offset: f64, amplitude: f64, omega: f64, phase: f64) -> Arc<dyn JointInput> {
    Arc::new(Sinusoid {
        offset,
        amplitude,
        omega,
        phase,
    })
}

/// Runs the kinematic model of §3 (eq 7) on an `links`-link robot (R = 1)
/// with joints `cmd` (1-based) driven open loop by `inputs`.
///
/// # Errors
/// Model or simulation failures (wrapped with context by the caller).
pub(crate) fn kinematic(
    links: usize,
    cmd: (usize, usize),
    inputs: [CommandInput; 2],
    passive_init_rad: Vec<f64>,
    t_end_secs: f64,
    dt_out_secs: f64,
) -> anyhow::Result<KinematicRun> {
    let snake = Snake::new(links, 1.0)?;
    let c = Commanded::new(&snake, cmd.0, cmd.1)?;
    let opts = SimOptions {
        dt_out: dt_out_secs,
        ..SimOptions::default()
    };
    Ok(simulate(
        KinematicSetup::new(snake, c, inputs, passive_init_rad),
        t_end_secs,
        &opts,
    )?)
}

/// Two open-loop inputs.
#[must_use]
pub(crate) fn open(a: Arc<dyn JointInput>, b: Arc<dyn JointInput>) -> [CommandInput; 2] {
    [CommandInput::Open(a), CommandInput::Open(b)]
}

/// Mean and half peak-to-peak (rad) of joint `j` (0-based) over samples
/// with `t_from ≤ t ≤ t_to`; `None` when the window is empty.
#[must_use]
pub(crate) fn mean_amp(tr: &Trajectory, j: usize, t_from: f64, t_to: f64) -> Option<(f64, f64)> {
    let v: Vec<f64> = tr
        .t_secs
        .iter()
        .zip(&tr.b_rad)
        .filter(|(t, _)| **t >= t_from - 1e-9 && **t <= t_to + 1e-9)
        .map(|(_, b)| b[j])
        .collect();
    if v.is_empty() {
        return None;
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    Some((v.iter().sum::<f64>() / v.len() as f64, 0.5 * (hi - lo)))
}

/// A joint time-series panel: one polyline per joint in `joints` (1-based),
/// commanded joints (`commanded`) dashed, as in Figs 6, 7, 10, 13.
#[must_use]
pub(crate) fn joint_series(tr: &Trajectory, joints: &[usize], commanded: &[usize]) -> Panel {
    let mut p = Panel::new(
        PlotAxis::new("t (s)"),
        PlotAxis::new("joint angle (rad)").grid(),
    );
    for &k in joints {
        let pts: Vec<[f64; 2]> = tr
            .t_secs
            .iter()
            .zip(&tr.b_rad)
            .map(|(t, b)| [*t, b[k - 1]])
            .collect();
        let mut line = Polyline::new(pts)
            .color(joint_color(k))
            .width(1.8)
            .label(format!("α_{k}"));
        if commanded.contains(&k) {
            line = line.dash(6.0, 4.0);
        }
        p = p.layer(Layer::Polyline(line));
    }
    // The layout leaves head room above the data when the legend would
    // hide it.
    p.legend(Legend::UpperRight)
}

/// An α_i–α_j panel (1-based joints) with the trajectory split into
/// `pieces` consecutive loops coloured from orange (early) to blue (late),
/// as in Figs 11, 16, 23.
#[must_use]
pub(crate) fn loops_panel(tr: &Trajectory, i: usize, j: usize, pieces: usize) -> Panel {
    let n = tr.len();
    let pieces = pieces.max(1);
    let mut p = Panel::new(
        PlotAxis::new(format!("α_{i} (rad)")),
        PlotAxis::new(format!("α_{j} (rad)")),
    )
    .equal_aspect();
    for k in 0..pieces {
        let a = k * n / pieces;
        let b = ((k + 1) * n / pieces + 1).min(n);
        if b <= a + 1 {
            continue;
        }
        let f = if pieces > 1 {
            k as f32 / (pieces - 1) as f32
        } else {
            0.0
        };
        let c = Rgba::PALETTE[1].mix(Rgba::PALETTE[0], f);
        let pts: Vec<[f64; 2]> = tr.b_rad[a..b]
            .iter()
            .map(|q| [q[i - 1], q[j - 1]])
            .collect();
        let mut line = Polyline::new(pts).color(c).width(1.5);
        if k == 0 {
            line = line.start_marker();
        }
        p = p.layer(Layer::Polyline(line));
    }
    p
}

/// The workspace path (x, y) of link 1 (units of R), equal aspect.
#[must_use]
pub(crate) fn workspace_panel(tr: &Trajectory, color: Rgba) -> Panel {
    let pts: Vec<[f64; 2]> = tr.g_world.iter().map(|g| [g[0], g[1]]).collect();
    Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .layer(Layer::Polyline(
            Polyline::new(pts)
                .color(color)
                .width(1.8)
                .net_arrows(3)
                .start_marker(),
        ))
}

/// CSV of a trajectory in the one schema of [`snakephase::export`]: t, x, y, θ,
/// then every joint angle a1..a(m−1).
#[must_use]
pub(crate) fn trajectory_csv(tr: &Trajectory) -> Vec<u8> {
    snakephase::export::trajectory_csv(tr, false)
}

/// A claim record with its stable id ([`Claim::new`]).
#[must_use]
pub(crate) fn claim(
    id: &'static str,
    statement: impl Into<String>,
    measured: impl Into<String>,
    passed: bool,
) -> Claim {
    Claim::new(id, statement, measured, passed)
}

/// Two panels stacked in one column (top and bottom run of Figs 6, 10, 13),
/// 640×480 px in quick mode, 900×680 px otherwise.
#[must_use]
pub(crate) fn stacked(top: Panel, bottom: Panel, opts: &Options) -> Figure {
    let (w, h) = opts.size((640, 480), (900, 680));
    Figure::new(w, h)
        .grid(2, 1)
        .panel(top.at(0, 0))
        .panel(bottom.at(1, 0))
        .scale(opts.scale)
}

/// `fmt_num` for several values, comma separated.
#[must_use]
pub(crate) fn nums(v: &[f64]) -> String {
    v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
}

/// `PASS`/`FAIL` word for captions.
#[must_use]
pub(crate) fn verdict(passed: bool) -> &'static str {
    if passed {
        "holds"
    } else {
        "FAILS"
    }
}

/// Runs the dynamic model of §4 (eq 15) from rest at joint angles `b0_rad`
/// with the commanded joint a1 driven by `input`; passive joints may pass
/// ±π (no fold event).
///
/// # Errors
/// Model or simulation failures.
pub(crate) fn dynamic(
    model: snakephase::model::dynamics::DynamicModel,
    input: Arc<dyn JointInput>,
    b0_rad: &[f64],
    t_end_secs: f64,
    dt_out_secs: f64,
) -> anyhow::Result<snakephase::sim::dynamic::DynamicRun> {
    let mut sim = snakephase::sim::dynamic::DynamicSim::new(model, input);
    // The sweep figures run through folds, like the sweep itself.
    sim.allow_fold = true;
    let y0 = sim.initial_state(0.0, [0.0; 3], b0_rad)?;
    let opts = SimOptions {
        dt_out: dt_out_secs,
        ..SimOptions::default()
    };
    Ok(sim.run(0.0, &y0, t_end_secs, &opts)?)
}

/// A `links`-link dynamic model with every parameter 1 (Fig 13's values)
/// and a1 commanded; `springs` overrides the spring constants when given.
///
/// # Errors
/// Model construction failures.
pub(crate) fn unit_model(
    links: usize,
    springs: Option<Vec<f64>>,
) -> anyhow::Result<snakephase::model::dynamics::DynamicModel> {
    let snake = Snake::new(links, 1.0)?;
    let mut p = snakephase::model::dynamics::DynamicParams::unit(links - 1);
    if let Some(k) = springs {
        p.spring_nm_per_rad = k;
    }
    Ok(snakephase::model::dynamics::DynamicModel::new(
        snake,
        p,
        snakephase::model::Joint::new(1)?,
    )?)
}

/// The samples of `tr` with `t_from ≤ t ≤ t_to` (a cycle of a long run);
/// the ending and residual of the whole run are kept.
#[must_use]
pub(crate) fn window(tr: &Trajectory, t_from: f64, t_to: f64) -> Trajectory {
    let a = tr.t_secs.partition_point(|&t| t < t_from - 1e-9);
    let b = tr.t_secs.partition_point(|&t| t <= t_to + 1e-9);
    let b = b.max(a);
    Trajectory {
        t_secs: tr.t_secs[a..b].to_vec(),
        g_world: tr.g_world[a..b].to_vec(),
        b_rad: tr.b_rad[a..b].to_vec(),
        b_rate: tr.b_rate[a..b].to_vec(),
        ending: tr.ending,
        constraint_residual: tr.constraint_residual,
        stats: tr.stats,
    }
}

/// A horizontal dashed reference line y = `y` from x = `x0` to `x1`.
#[must_use]
pub(crate) fn reference_line(x0: f64, x1: f64, y: f64, color: Rgba) -> Polyline {
    Polyline::new(vec![[x0, y], [x1, y]])
        .color(color)
        .width(1.2)
        .dash(5.0, 4.0)
}

/// [`stacked`] joint series of two runs, (trajectory, title) each, with
/// joints `joints` drawn and `commanded` dashed (Figs 10, 13).
#[must_use]
pub(crate) fn stacked_series(
    runs: [(&Trajectory, &str); 2],
    joints: &[usize],
    commanded: &[usize],
    opts: &Options,
) -> Figure {
    let [top, bottom] = runs.map(|(tr, title)| joint_series(tr, joints, commanded).title(title));
    stacked(top, bottom, opts)
}
