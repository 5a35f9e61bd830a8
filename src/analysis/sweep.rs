//! Amplitude and frequency sweeps of the single-input dynamic model
//! (Table 1, Figs 20–22): one time-domain run per (amplitude, frequency),
//! in parallel across cores (rayon), with an indicatif progress bar on a
//! terminal, and per run the mean forward speed, the net displacement and
//! the phase shift between α_1 and α_2.
//!
//! Definitions (per run, α_1 = A_0 + A cos 2πft over `cycles` periods):
//! - net displacement: |r(t_end) − r(0)| of link 1's centre (units of R);
//! - mean forward speed: |r(t_end) − r(t_mid)| / (t_end − t_mid) over the
//!   second half of the run (units of R per second; the steady speed, as the
//!   first half contains the start-up transient);
//! - phase shift: the lag of α_2's first harmonic behind α_1's over the last
//!   period, in radians ((−π, π], positive = α_2 later) and in seconds
//!   (lag/ω, the unit of Table 1).
//!
//! With [`Sweep::keep_trajectory`] each result also keeps its sampled run,
//! so a figure can draw a sweep without running it again.

use std::io::IsTerminal as _;
use std::sync::Arc;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::gait::Sinusoid;
use crate::model::dynamics::DynamicModel;
use crate::numerics::{first_harmonic, wrap_angle};
use crate::sim::dynamic::DynamicSim;
use crate::sim::integrator::Options;
use crate::sim::{SimError, Trajectory};

/// One point of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepPoint {
    /// Input amplitude A (rad).
    pub amplitude_rad: f64,
    /// Input frequency f (Hz).
    pub frequency_hz: f64,
}

/// What one run measured (see the module docs for the definitions).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    /// The point.
    pub point: SweepPoint,
    /// Mean forward speed over the second half (R/s).
    pub mean_forward_speed: f64,
    /// Net displacement of link 1 over the run (R).
    pub net_displacement: f64,
    /// Phase lag of α_2 behind α_1 (rad).
    pub phase_shift_rad: f64,
    /// The same lag in seconds.
    pub phase_shift_secs: f64,
    /// Largest constraint residual of the run (m/s).
    pub constraint_residual: f64,
    /// The sampled run (every `1/(f·samples_per_cycle)` s over the whole
    /// run), when [`Sweep::keep_trajectory`] is set.
    pub trajectory: Option<Trajectory>,
}

/// A sweep: the model, the input offset, the run length and the points.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The dynamic model (commanded joint a1 is driven).
    pub model: DynamicModel,
    /// Input offset A_0 (rad).
    pub offset_rad: f64,
    /// Input periods per run (≥ 2).
    pub cycles: f64,
    /// Samples per period for the analysis (≥ 16).
    pub samples_per_cycle: usize,
    /// Integrator options (`dt_out` is set per run from the frequency).
    pub options: Options,
    /// The points.
    pub points: Vec<SweepPoint>,
    /// Whether each result keeps its sampled run
    /// ([`SweepResult::trajectory`]).
    pub keep_trajectory: bool,
}

/// Runs one point.
///
/// # Errors
/// Simulation failures.
pub fn run_point(sweep: &Sweep, point: SweepPoint) -> Result<SweepResult, SimError> {
    let omega = 2.0 * std::f64::consts::PI * point.frequency_hz;
    if !(omega.is_finite() && omega > 0.0 && point.amplitude_rad.is_finite()) {
        return Err(SimError::Setup(format!("bad sweep point {point:?}")));
    }
    let period = 1.0 / point.frequency_hz;
    let input = Arc::new(Sinusoid {
        offset: sweep.offset_rad,
        amplitude: point.amplitude_rad,
        omega,
        phase: 0.0,
    });
    let mut sim = DynamicSim::new(sweep.model.clone(), input);
    // Large fast points fold a passive joint (55° at 0.8 Hz does at 3 s);
    // the sweep runs through, as it always has.
    sim.allow_fold = true;
    let joints = sweep.model.snake().joints();
    let y0 = sim.initial_state(0.0, [0.0; 3], &vec![0.0; joints])?;
    let t_end = sweep.cycles.max(2.0) * period;
    let opts = Options {
        dt_out: period / sweep.samples_per_cycle.max(16) as f64,
        ..sweep.options
    };
    let run = sim.run(0.0, &y0, t_end, &opts)?;
    let tr = &run.trajectory;
    if tr.is_empty() {
        return Err(SimError::Setup(format!(
            "sweep point {point:?} gave no samples"
        )));
    }
    let g0 = tr.g_world[0];
    let g1 = *tr.g_world.last().unwrap_or(&g0);
    let mid = tr
        .t_secs
        .partition_point(|&t| t < 0.5 * t_end)
        .min(tr.len() - 1);
    let gm = tr.g_world[mid];
    let net = (g1[0] - g0[0]).hypot(g1[1] - g0[1]);
    let span = t_end - tr.t_secs[mid];
    let speed = if span > 0.0 {
        (g1[0] - gm[0]).hypot(g1[1] - gm[1]) / span
    } else {
        0.0
    };
    let a1: Vec<f64> = tr.b_rad.iter().map(|b| b[0]).collect();
    let a2: Vec<f64> = tr.b_rad.iter().map(|b| b[1]).collect();
    let p1 = first_harmonic(&tr.t_secs, &a1, omega).phase;
    let p2 = first_harmonic(&tr.t_secs, &a2, omega).phase;
    let lag = wrap_angle(p2 - p1);
    Ok(SweepResult {
        point,
        mean_forward_speed: speed,
        net_displacement: net,
        phase_shift_rad: lag,
        phase_shift_secs: lag / omega,
        constraint_residual: tr.constraint_residual,
        trajectory: sweep.keep_trajectory.then_some(run.trajectory),
    })
}

/// Runs every point in parallel; the progress bar is drawn on stderr only
/// when `progress` is set and stderr is a terminal. Results keep the order
/// of `sweep.points`.
#[must_use]
pub fn run(sweep: &Sweep, progress: bool) -> Vec<Result<SweepResult, SimError>> {
    let bar = if progress && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(sweep.points.len() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} ({eta} left)")
        {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let out = sweep
        .points
        .par_iter()
        .map(|&p| {
            let r = run_point(sweep, p);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    out
}

/// CSV text of a sweep: header and one row per point; a failed run keeps its
/// row with empty numbers and the error in `status`.
#[must_use]
pub fn csv_text(points: &[SweepPoint], results: &[Result<SweepResult, SimError>]) -> String {
    let mut t = crate::export::Table::new(&[
        "amplitude_deg",
        "amplitude_rad",
        "frequency_hz",
        "mean_forward_speed",
        "net_displacement",
        "phase_shift_s",
        "phase_shift_rad",
        "constraint_residual",
        "status",
    ]);
    for (p, r) in points.iter().zip(results) {
        let mut row = [
            p.amplitude_rad.to_degrees(),
            p.amplitude_rad,
            p.frequency_hz,
        ]
        .map(|v| v.to_string())
        .to_vec();
        match r {
            Ok(r) => {
                row.extend(
                    [
                        r.mean_forward_speed,
                        r.net_displacement,
                        r.phase_shift_secs,
                        r.phase_shift_rad,
                        r.constraint_residual,
                    ]
                    .map(|v| v.to_string()),
                );
                row.push("ok".into());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 5));
                row.push(e.to_string().replace([',', '\n'], ";"));
            }
        }
        t.row(row);
    }
    t.into_string()
}
