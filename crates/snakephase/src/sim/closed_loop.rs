//! The closed-loop run of the stabilising controller of §4.3 (Fig 16):
//! the dynamic model driven by [`BlendedSinusoid`] inputs, one per gait
//! cycle, with the command updated after each cycle by
//! `Stabilizing::update` from α_2's measured first harmonic.

use std::sync::Arc;

use super::dynamic::DynamicSim;
use super::integrator::Options;
use super::{SimError, Trajectory};
use crate::gait::stabilizing::{BlendedSinusoid, Stabilizing};
use crate::model::dynamics::DynamicModel;
use crate::numerics::first_harmonic;

/// One controller cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRecord {
    /// Start of the cycle (s).
    pub t_start_secs: f64,
    /// Commanded (offset, magnitude) at the end of the cycle (rad).
    pub command: (f64, f64),
    /// Measured offset of every passive joint is summarised by α_2's (rad).
    pub offset_a2_rad: f64,
    /// Measured magnitude of α_2 (rad).
    pub magnitude_a2_rad: f64,
    /// Measured offset of the last joint (rad), to see the chain follow.
    pub offset_last_rad: f64,
}

/// The output of a closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedLoopRun {
    /// One record per controller cycle, in order.
    pub cycles: Vec<CycleRecord>,
    /// The whole run, every cycle stitched in order (200 samples per
    /// period; the shared cycle boundaries appear once).
    pub trajectory: Trajectory,
}

/// Runs `cycles` cycles of the stabilising controller `ctrl` on `model`
/// (commanded joint a1) from rest, with the input starting at (offset,
/// magnitude) = `start` (rad). Within cycle k the input blends from the
/// command before it to the one after it; `opts` are the integrator options
/// (`dt_out` is set to T/200).
///
/// # Errors
/// [`SimError::Setup`] for bad gains or targets, a model not driven at a1,
/// or zero cycles; simulation failures.
pub fn run(
    ctrl: &Stabilizing,
    model: &DynamicModel,
    start: (f64, f64),
    cycles: usize,
    opts: &Options,
) -> Result<ClosedLoopRun, SimError> {
    ctrl.validate().map_err(SimError::Setup)?;
    if model.commanded().number() != 1 {
        return Err(SimError::Setup(format!(
            "invalid stabilising controller {ctrl:?}"
        )));
    }
    if cycles == 0 {
        return Err(SimError::Setup(
            "the stabilising controller needs at least one cycle".into(),
        ));
    }
    let period = ctrl.period_secs();
    let joints = model.snake().joints();
    let mut cmd = start;
    let mut next = start;
    let mut records = Vec::with_capacity(cycles);
    let mut whole: Option<Trajectory> = None;
    let mut y: Option<Vec<f64>> = None;
    let opts = Options {
        dt_out: period / 200.0,
        ..*opts
    };
    for k in 0..cycles {
        let t0 = k as f64 * period;
        let input = Arc::new(BlendedSinusoid {
            omega: ctrl.omega,
            t0_secs: t0,
            span_secs: period,
            from: cmd,
            to: next,
        });
        let mut sim = DynamicSim::new(model.clone(), input);
        let y0 = match y.take() {
            Some(v) => v,
            None => sim.initial_state(t0, [0.0; 3], &vec![0.0; joints])?,
        };
        let run = sim.run(t0, &y0, t0 + period, &opts)?;
        let tr = &run.trajectory;
        let col = |j: usize| tr.b_rad.iter().map(|b| b[j]).collect::<Vec<f64>>();
        let a2 = first_harmonic(&tr.t_secs, &col(1), ctrl.omega);
        let alast = first_harmonic(&tr.t_secs, &col(joints - 1), ctrl.omega);
        cmd = next;
        next = ctrl.update(cmd, a2.offset, a2.magnitude);
        records.push(CycleRecord {
            t_start_secs: t0,
            command: cmd,
            offset_a2_rad: a2.offset,
            magnitude_a2_rad: a2.magnitude,
            offset_last_rad: alast.offset,
        });
        y = Some(run.final_state);
        match whole.as_mut() {
            Some(acc) => acc.append(run.trajectory),
            None => whole = Some(run.trajectory),
        }
    }
    let trajectory = whole.ok_or_else(|| SimError::Setup("no controller cycles".into()))?;
    Ok(ClosedLoopRun {
        cycles: records,
        trajectory,
    })
}
