//! Amplitude and frequency sweeps of the single-input dynamic model
//! (Table 1, Figs 20–22): one time-domain run per (amplitude, frequency),
//! in parallel across cores (rayon), a callback told as each run finishes
//! (for a progress bar), each run to its steady state, and per run the mean forward
//! speed, the net displacement and the phase shift between α_1 and α_2.
//!
//! Each run starts from rest at zero joint angles and goes on period by
//! period ([`crate::analysis::orbit::steady_state`]) until the passive
//! state repeats from one period to the next to [`Sweep::steady_tol`], or
//! [`Sweep::max_cycles`] is hit (then the point is reported as not
//! settled). A run in which a passive joint reaches ±π (the dynamic
//! model's fold, [`crate::sim::Ending::Folded`]) stops there and is
//! reported as folded, without measurements.
//!
//! Definitions (α_1 = A_0 + A cos 2πft; lengths in the simulator's length
//! unit, the link length R of the model):
//! - net displacement: |r(t_end) − r(0)| of link 1's centre over the run;
//! - mean forward speed: |r(t_end) − r(t_end − T)| / T over the last
//!   period (the steady speed, once settled);
//! - phase shift: the lag of α_2's first harmonic behind α_1's over the last
//!   period, in radians ((−π, π], positive = α_2 later) and in seconds
//!   (lag/ω, the unit of Table 1).
//!
//! With [`Sweep::keep_trajectory`] each result also keeps its sampled run,
//! so a figure can draw a sweep without running it again.

use std::sync::Arc;

use rayon::prelude::*;

use super::orbit::{steady_state, OrbitError, OrbitProblem, SteadyOptions};
use crate::gait::Sinusoid;
use crate::model::dynamics::DynamicModel;
use crate::numerics::{first_harmonic, wrap_angle};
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

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointStatus {
    /// The period-to-period change fell below the tolerance.
    Steady,
    /// The cap of periods was hit before it did.
    NotSettled,
    /// A passive joint reached ±π at this time (s): no measurements.
    Folded {
        /// Fold time (s).
        t_secs: f64,
    },
}

impl PointStatus {
    /// The word of the CSV's `status` column.
    #[must_use]
    pub(crate) fn word(&self) -> &'static str {
        match self {
            Self::Steady => "steady",
            Self::NotSettled => "not_settled",
            Self::Folded { .. } => "folded",
        }
    }
}

/// What one run measured (see the module docs for the definitions); the
/// measurements are NaN for a folded run.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    /// The point.
    pub point: SweepPoint,
    /// How the run ended.
    pub status: PointStatus,
    /// Periods simulated.
    pub periods: usize,
    /// Last period-to-period change of the passive state (rad, rad/s).
    pub change: f64,
    /// Mean forward speed over the last period (length unit per second).
    pub mean_forward_speed: f64,
    /// Net displacement of link 1 over the run (length unit).
    pub net_displacement: f64,
    /// Phase lag of α_2 behind α_1 (rad, (−π, π]).
    pub phase_shift_rad: f64,
    /// The same lag in seconds.
    pub phase_shift_secs: f64,
    /// Largest constraint residual of the run (m/s).
    pub constraint_residual: f64,
    /// The sampled run (every `1/(f·samples_per_cycle)` s over the whole
    /// run), when [`Sweep::keep_trajectory`] is set and the run did not fold.
    pub trajectory: Option<Trajectory>,
}

/// A sweep: the model, the input offset, the steady-state settings and the
/// points.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The dynamic model (commanded joint a1 is driven).
    pub model: DynamicModel,
    /// Input offset A_0 (rad).
    pub offset_rad: f64,
    /// Steady when the passive state changes by less than this over one
    /// period (∞-norm, rad and rad/s).
    pub steady_tol: f64,
    /// Most input periods per run (≥ 2).
    pub max_cycles: usize,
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

/// Default steady-state tolerance of a sweep (rad, rad/s per period).
pub const STEADY_TOL: f64 = 1e-5;
/// Default cap of periods per run.
pub const MAX_CYCLES: usize = 400;

/// Runs one point to its steady state (or the cap, or a fold).
///
/// # Errors
/// Simulation failures other than a fold.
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
    let mut pb = OrbitProblem::new(sweep.model.clone(), input, period);
    pb.options = sweep.options;
    let joints = sweep.model.snake().joints();
    let y0 = pb
        .simulator()
        .initial_state(0.0, [0.0; 3], &vec![0.0; joints])?;
    let samples = sweep.samples_per_cycle.max(16);
    let opts = SteadyOptions {
        tol: sweep.steady_tol,
        max_periods: sweep.max_cycles.max(2),
        samples_per_period: Some(samples),
        ..SteadyOptions::default()
    };
    let settled = match steady_state(&pb, &y0, &opts) {
        Ok(r) => r,
        Err(OrbitError::Stopped { t_secs, .. }) => {
            return Ok(SweepResult {
                point,
                status: PointStatus::Folded { t_secs },
                periods: (t_secs / period).ceil() as usize,
                change: f64::NAN,
                mean_forward_speed: f64::NAN,
                net_displacement: f64::NAN,
                phase_shift_rad: f64::NAN,
                phase_shift_secs: f64::NAN,
                constraint_residual: f64::NAN,
                trajectory: None,
            })
        }
        Err(OrbitError::Sim(e)) => return Err(e),
        Err(e) => return Err(SimError::Setup(e.to_string())),
    };
    let Some(tr) = settled.trajectory.filter(|t| t.len() > samples) else {
        return Err(SimError::Setup(format!(
            "sweep point {point:?} gave too few samples"
        )));
    };
    let n = tr.len();
    let last = n - 1 - samples;
    let (g0, gl, g1) = (tr.g_world[0], tr.g_world[last], tr.g_world[n - 1]);
    let net = (g1[0] - g0[0]).hypot(g1[1] - g0[1]);
    let speed = (g1[0] - gl[0]).hypot(g1[1] - gl[1]) / period;
    let ts = &tr.t_secs[last..];
    let a1: Vec<f64> = tr.b_rad[last..].iter().map(|b| b[0]).collect();
    let a2: Vec<f64> = tr.b_rad[last..].iter().map(|b| b[1]).collect();
    let p1 = first_harmonic(ts, &a1, omega).phase;
    let p2 = first_harmonic(ts, &a2, omega).phase;
    let lag = wrap_angle(p2 - p1);
    Ok(SweepResult {
        point,
        status: if settled.converged {
            PointStatus::Steady
        } else {
            PointStatus::NotSettled
        },
        periods: settled.periods,
        change: settled.change,
        mean_forward_speed: speed,
        net_displacement: net,
        phase_shift_rad: lag,
        phase_shift_secs: lag / omega,
        constraint_residual: tr.constraint_residual,
        trajectory: sweep.keep_trajectory.then_some(tr),
    })
}

/// Runs every point in parallel, calling `done` as each point finishes (a
/// progress bar's tick). Results keep the order of `sweep.points`.
#[must_use]
pub fn run(sweep: &Sweep, done: &(dyn Fn() + Sync)) -> Vec<Result<SweepResult, SimError>> {
    sweep
        .points
        .par_iter()
        .map(|&p| {
            let r = run_point(sweep, p);
            done();
            r
        })
        .collect()
}

/// CSV text of a sweep: header and one row per point. `status` is
/// `steady`, `not_settled` (the cap was hit), `folded` (a passive joint
/// reached ±π; measurements empty, `fold_time_s` set) or the error of a
/// failed run. Lengths are in the simulator's length unit; the lag is
/// α_2's behind α_1 in (−π, π], positive = α_2 later, and in seconds lag/ω.
#[must_use]
pub fn csv_text(points: &[SweepPoint], results: &[Result<SweepResult, SimError>]) -> String {
    let mut t = crate::export::Table::new(&[
        "amplitude_deg",
        "amplitude_rad",
        "frequency_hz",
        "mean_forward_speed_length_per_s",
        "net_displacement_length",
        "lag_a2_behind_a1_s",
        "lag_a2_behind_a1_rad",
        "constraint_residual",
        "periods",
        "last_change",
        "fold_time_s",
        "status",
    ]);
    let num = |v: f64| {
        if v.is_finite() {
            v.to_string()
        } else {
            String::new()
        }
    };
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
                    .map(num),
                );
                row.push(r.periods.to_string());
                row.push(num(r.change));
                row.push(match r.status {
                    PointStatus::Folded { t_secs } => t_secs.to_string(),
                    _ => String::new(),
                });
                row.push(r.status.word().into());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 8));
                row.push(e.to_string().replace([',', '\n'], ";"));
            }
        }
        t.row(row);
    }
    t.into_string()
}
