//! Gait optimisation on the true passive-joint dynamics: every candidate is
//! simulated (kinematic model of §3 or dynamic model of §4 of Dear et al.,
//! IJRR 2020) through its lock, singular and fold events, rather than scored
//! on a surrogate such as the connection's curvature.
//!
//! - [`fourier`]: the gait family, a truncated Fourier series per commanded
//!   joint, bounded by |α(t)| ≤ B (scaled down on a dense sampling);
//! - [`objective`]: W warm-up and C measured cycles, scored by the mean
//!   per-cycle displacement, signed components, rotation or speed;
//!   kinematic runs must keep |det| of the row-normalised constraint matrix
//!   above a margin D (a terminal event of the simulation; a smooth exterior
//!   penalty just inside it); infeasible runs
//!   get a finite penalty and a flag;
//! - [`search`]: a scan of single-harmonic ellipses, particle swarm
//!   optimisation (argmin) seeded with the best ellipses, then a (1 + λ)
//!   evolution strategy with step adaptation from the best few feasible
//!   candidates; candidates evaluated in parallel, deterministic for a
//!   seed, bounded by a budget of simulations.

pub mod fourier;
pub mod objective;
pub mod search;

use thiserror::Error;

pub use fourier::{FourierGait, MAX_HARMONICS};
pub use objective::{
    DynamicProblem, Evaluation, KinematicProblem, Objective, DEFAULT_DET_MIN, MAX_CYCLES,
};
pub use search::{
    optimize_dynamic, optimize_kinematic, IterationLog, OptimizeResult, Progress, SearchSettings,
    Stage,
};

/// Errors of a gait optimisation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OptimizeError {
    /// The number of harmonics is 0 or above [`MAX_HARMONICS`].
    #[error("harmonics must be 1..={MAX_HARMONICS}, got {0}")]
    Harmonics(usize),
    /// The joint-angle bound is not positive and finite.
    #[error("the joint-angle bound must be positive and finite, got {0}")]
    Bound(f64),
    /// The same joint is commanded twice.
    #[error("joint a{0} is commanded twice")]
    RepeatedJoint(usize),
    /// The simulation budget is zero or smaller than the starting scan.
    #[error("a budget of {got} simulations is below the {min} the search needs")]
    Budget {
        /// The budget given.
        got: usize,
        /// The least budget that runs the scan and one population.
        min: usize,
    },
    /// Warm-up or measured cycles are zero or above [`MAX_CYCLES`].
    #[error("{what} cycles must be 1..={MAX_CYCLES}, got {got}")]
    Cycles {
        /// "warm-up" or "measured".
        what: &'static str,
        /// The value given.
        got: usize,
    },
    /// The settings leave no gait that could run without an event.
    #[error("no feasible gait: {0}")]
    NoFeasibleGait(String),
    /// Every simulated candidate was infeasible: none had a stable periodic
    /// orbit clear of the singular set and the lock (kinematic), or every
    /// run stopped at an event (dynamic).
    #[error("no steady gait: all {evaluations} simulated gaits were infeasible (no stable periodic orbit of the passive joints clear of the singular set and the lock at ±pi, or a lock, singular or fold event); a passive joint ahead of the commanded ones, or the wrong direction of travel, runs to the lock; nothing written")]
    AllInfeasible {
        /// Simulations run.
        evaluations: usize,
    },
    /// Another parameter is out of range.
    #[error("invalid optimisation parameter: {0}")]
    Parameter(String),
    /// The optimiser failed.
    #[error("optimiser failed: {0}")]
    Solver(String),
}

#[cfg(test)]
mod tests;
