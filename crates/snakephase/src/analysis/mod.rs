//! Analysis of gaits and runs: steady-state detection and per-cycle
//! displacement ([`steady`]), the body-velocity integral of eq 10 ([`bvi`]),
//! the Stokes area estimate of eq 11 ([`stokes`]), the harmonic balance
//! of §4.2 ([`harmonic_balance`]), and periodic orbits of the dynamic model
//! by shooting with their Floquet stability ([`orbit`]).

pub mod bvi;
pub mod harmonic_balance;
pub mod kinematic_orbit;
#[cfg(test)]
mod kinematic_orbit_tests;
pub mod loops;
pub mod orbit;
pub mod steady;
pub mod stokes;
pub mod sweep;

use thiserror::Error;

/// Errors of the analyses.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// The robot model rejected the configuration.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// The field engine rejected the grid.
    #[error(transparent)]
    Field(#[from] crate::field::FieldError),
    /// The loop crosses or encloses a configuration where the constraint
    /// system is singular: Stokes' theorem does not apply (§3.3, Fig 12).
    #[error("the loop crosses or encloses a singular configuration near ({a_i:.4}, {a_j:.4}); the Stokes estimate of eq 11 does not apply")]
    SingularInside {
        /// α_i of the offending point (rad).
        a_i: f64,
        /// α_j of the offending point (rad).
        a_j: f64,
    },
    /// Too few samples, a non-positive period, or a loop that is not closed.
    #[error("invalid analysis input: {0}")]
    Input(String),
}
