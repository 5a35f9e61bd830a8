//! The application layer: the one place that decides what runs for a
//! command or a figure. A job takes a checked configuration (built by the
//! command line or by a figure of the catalogue), runs the library, and
//! hands back results and files through [`crate::export`]. Jobs print
//! nothing: what a command shows is the command line's business.
//!
//! - [`field`]: shape-space fields on the CPU or the GPU, tiled to a memory
//!   budget, and their `.npy` arrays and figure.
//! - [`simulate`]: kinematic (§3) and dynamic (§4) runs and their summaries.
//! - [`sweep`]: amplitude/frequency sweeps of the dynamic model to CSV.
//! - [`optimize`]: gait optimisation and its best-gait config file.
//! - [`balance`]: harmonic balance of the passive joints and phase maps.
//! - [`orbit`]: periodic orbits by shooting, with Floquet stability.
//! - [`fit`]: springs and dampers fitted to measured phase shifts.
//! - [`serpentine`]: the serpentine supplement's tables.

pub mod balance;
pub mod field;
pub mod fit;
pub mod loops;
pub mod optimize;
pub mod orbit;
pub mod run_figure;
pub mod serpentine;
pub mod simulate;
pub mod sweep;

use std::time::Duration;

/// A problem with what was asked for that only shows once work starts (an
/// adapter without f64, a start configuration the model rejects). The
/// command line reports it like bad input (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl InputError {
    /// Wraps any error's message as an [`InputError`].
    pub fn of(e: impl std::fmt::Display) -> anyhow::Error {
        anyhow::Error::new(Self(e.to_string()))
    }
}

/// Named stage times of one job, in the order they ran.
#[derive(Debug, Clone, Default)]
pub struct Stages(pub Vec<(&'static str, Duration)>);

impl Stages {
    /// Records a stage.
    pub fn push(&mut self, name: &'static str, d: Duration) {
        self.0.push((name, d));
    }

    /// Records a stage given in seconds.
    pub fn push_secs(&mut self, name: &'static str, secs: f64) {
        self.0.push((name, Duration::from_secs_f64(secs.max(0.0))));
    }
}
