//! The animations of `orbit` and `balance`: the robot on a periodic orbit,
//! simulated from the orbit's state for the cycles an animation shows and
//! drawn as `simulate --gif` draws a run
//! ([`snakephase::plots::run_figure::draw`]: the robot followed by the
//! camera beside the loop over the height function, the path up to the
//! current frame).

use std::path::Path;

use anyhow::{Context as _, Result};

use snakephase::analysis::kinematic_orbit::KinematicOrbitProblem;
use snakephase::analysis::orbit::OrbitProblem;
use snakephase::export::OutputSet;
use snakephase::gpu::Backend;
use snakephase::plots::run_figure::{self, Drawing, RunView, FRAMES, FRAMES_PER_CYCLE};
use snakephase::report::Stages;
use snakephase::sim::integrator::Options;
use snakephase::sim::Trajectory;

/// Periods simulated: the cycles of the default animation.
const PERIODS: usize = FRAMES / FRAMES_PER_CYCLE;
/// Samples per period (four a frame).
const SAMPLES: usize = 4 * FRAMES_PER_CYCLE;

/// The dynamic robot from `state` (passive angles, then rates, at the
/// problem's section) over `periods` periods, `samples` a period.
///
/// # Errors
/// A state the model cannot start from; a failed run.
pub(crate) fn orbit_run(
    pb: &OrbitProblem,
    state: &[f64],
    periods: usize,
    samples: usize,
) -> Result<Trajectory> {
    let t = pb.period_secs;
    let y0 = pb.lift(pb.t0_secs, state)?;
    let opts = Options {
        dt_out: t / samples as f64,
        ..pb.options
    };
    let run = pb
        .simulator()
        .run(pb.t0_secs, &y0, pb.t0_secs + periods as f64 * t, &opts)?;
    Ok(run.trajectory)
}

/// Animates the dynamic robot on the orbit through `state` over
/// [`PERIODS`] periods and stages the GIF at `gif`.
///
/// # Errors
/// A failed run; no adapter for `backend`; render and encoding failures.
pub(crate) fn stage_dynamic(
    set: &mut OutputSet,
    gif: &Path,
    backend: Backend,
    pb: &OrbitProblem,
    state: &[f64],
) -> Result<()> {
    let tr =
        orbit_run(pb, state, PERIODS, SAMPLES).context("simulating the orbit for its animation")?;
    let c = pb.model.commanded().index();
    let commanded = [c];
    let view = RunView {
        snake: *pb.model.snake(),
        trajectory: &tr,
        zeta: None,
        commanded: &commanded,
        pair: if c == 0 { (0, 1) } else { (c - 1, c) },
        period_secs: pb.period_secs,
    };
    stage_gif(set, gif, backend, &view)
}

/// Animates the kinematic robot on the orbit through `state` (passive
/// angles at t = 0) over [`PERIODS`] periods and stages the GIF at `gif`.
///
/// # Errors
/// A run that locks or fails; no adapter for `backend`; render and
/// encoding failures.
pub(crate) fn stage_kinematic(
    set: &mut OutputSet,
    gif: &Path,
    backend: Backend,
    pb: &KinematicOrbitProblem,
    state: &[f64],
) -> Result<()> {
    let tr = pb
        .run(state, PERIODS, SAMPLES)
        .map_err(|f| anyhow::anyhow!("simulating the orbit for its animation: {f}"))?
        .trajectory;
    let commanded = [pb.commanded.first.index(), pb.commanded.second.index()];
    let view = RunView {
        snake: pb.snake,
        trajectory: &tr,
        zeta: None,
        commanded: &commanded,
        pair: (commanded[0], commanded[1]),
        period_secs: pb.period_secs,
    };
    stage_gif(set, gif, backend, &view)
}

/// Renders the animation of `view` and stages it at `gif`.
fn stage_gif(set: &mut OutputSet, gif: &Path, backend: Backend, view: &RunView<'_>) -> Result<()> {
    let d = Drawing {
        gif: Some(gif.to_path_buf()),
        backend,
        ..Drawing::default()
    };
    let drawn = run_figure::draw(view, &d, &|_, _| {}, &mut Stages::default())?;
    for (p, bytes) in drawn.files {
        set.stage(&p, &bytes)?;
    }
    Ok(())
}
