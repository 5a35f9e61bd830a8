//! Ground-floor numerical tools shared by the simulation, the analyses and
//! the serpentine supplement: the classical fixed-step Runge–Kutta method
//! (`rk4`), Brent's bracketed root finder and a scalar Newton iteration
//! (`roots`), Fourier tools and the one angle wrap ([`fourier`]), and
//! the Levenberg–Marquardt least-squares loop (`lm`).
//!
//! Nothing here knows about the robot. Every iterative loop has an
//! iteration cap and reports non-convergence as a [`NumericsError`].

pub mod fourier;
pub mod lm;
pub(crate) mod rk4;
pub(crate) mod roots;

pub use fourier::{first_harmonic, wrap_angle, FirstHarmonic};

use thiserror::Error;

/// Errors of the numerical tools.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NumericsError {
    /// A bracketed search was given an interval whose ends do not bracket
    /// a root (the function values have the same sign or are not finite).
    #[error("could not bracket {0}")]
    NoBracket(&'static str),
    /// An iteration reached its cap without meeting its tolerance.
    #[error("{what} did not converge in {iterations} iterations")]
    NoConvergence {
        /// What was being computed.
        what: &'static str,
        /// The iteration cap that was reached.
        iterations: usize,
    },
}
