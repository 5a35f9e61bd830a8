//! The serpentine supplement as software, and a
//! physical test of it.
//!
//! This module owns:
//! - [`kdelta`]: the speed coefficient k_δ of eq 1 three ways (matrix
//!   definition C = A·D̄, Prop 3's sum, the closed csc³ expansion), the
//!   diagonal sums of Props 1 and 2, and the exact B₄ example;
//! - [`delta_opt`]: the maximiser δ_opt(N) of k_δ on (0, π) and the three
//!   approximations of Sec. I (2nd- and 4th-order Taylor forms of eq 3, eq 4);
//! - [`pd`]: the PD-driven joint of Sec. II (steady state and transient);
//! - [`linkage`]: the area error of an N-link convex linkage fitted to a
//!   half-period sinusoid (Sec. III);
//! - [`friction`]: a planar N-link snake on anisotropic viscous ground
//!   friction under lateral undulation (Liljebäck et al., ref \[5\] of the
//!   supplement), used to test δ_opt and to recover the wheeled snake as
//!   c_n/c_t → ∞;
//!
//! The numerical tools they share (RK4, Brent's root finder, Newton) live in
//! [`crate::numerics`].
//!
//! Figures are not drawn here; plain data for the figure renderer comes from
//! `delta_opt::fig1_series` (the supplement's Fig 1),
//! [`linkage::linkage_series`] with [`linkage::loglog_slope`] (the log-log
//! plot), [`friction::sweep`] (speed against δ, δ_sim and δ_opt against N)
//! and [`pd::PdJoint::simulate`] (the joint response).

pub mod delta_opt;
pub mod friction;
pub mod kdelta;
pub mod linkage;
pub mod pd;

use thiserror::Error;

use crate::numerics::NumericsError;

/// Errors of the serpentine computations (all are bad input).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SerpentineError {
    /// The number of links is below what the computation needs.
    #[error("{what} needs at least {min} links, got {got}")]
    TooFewLinks {
        /// Which computation.
        what: &'static str,
        /// Smallest number of links accepted.
        min: usize,
        /// The number asked for.
        got: usize,
    },
    /// The number of links is above what the computation supports.
    #[error("{what} supports at most {max} links, got {got}")]
    TooManyLinks {
        /// Which computation.
        what: &'static str,
        /// Largest number of links accepted.
        max: usize,
        /// The number asked for.
        got: usize,
    },
    /// A parameter that must be positive and finite is not.
    #[error("{name} must be positive and finite, got {value}")]
    NotPositive {
        /// Parameter name as the user sees it.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter that must be finite (or non-negative and finite) is not.
    #[error("{name} must be {need}, got {value}")]
    OutOfRange {
        /// Parameter name as the user sees it.
        name: &'static str,
        /// What it must be, in words.
        need: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter outside its physically meaningful range.
    #[error(
        "{name} must be in [{}, {}], got {}",
        crate::export::message_number(*.lo),
        crate::export::message_number(*.hi),
        crate::export::message_number(*.value)
    )]
    OutsideRange {
        /// Parameter name as the user sees it.
        name: &'static str,
        /// Smallest value accepted.
        lo: f64,
        /// Largest value accepted.
        hi: f64,
        /// The value given.
        value: f64,
    },
    /// A run would take more work than any figure of the supplement needs.
    #[error("{what}: {amount:.3e} is over the limit of {limit:.0e}")]
    TooMuchWork {
        /// What was counted (e.g. `RK4 steps of the sweep`).
        what: &'static str,
        /// The count asked for.
        amount: f64,
        /// The limit.
        limit: f64,
    },
    /// A numerical search could not bracket its target, or an iteration
    /// reached its cap without converging.
    #[error(transparent)]
    Numerics(#[from] NumericsError),
}

/// Checks that `value` is finite and within `[lo, hi]`.
///
/// # Errors
/// [`SerpentineError::OutsideRange`].
pub(crate) fn within(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<f64, SerpentineError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(SerpentineError::OutsideRange {
            name,
            lo,
            hi,
            value,
        })
    }
}

/// Least-squares line y = slope·x + intercept through `(x, y)` points
/// (used for log-log slopes and decay rates). `None` with fewer than two
/// distinct x.
#[must_use]
pub(crate) fn fit_line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}
