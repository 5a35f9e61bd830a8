//! The Stokes estimate of eq 11: ζ = ∮ −A db = ∬_β d(−A), the area integral
//! of the connection's curl (the height function, `Component::DA`) over the
//! region β a loop encloses in the commanded plane.
//!
//! The curl is evaluated by the field engine's CPU evaluator
//! ([`crate::field::cpu::evaluate`]) on a grid covering the loop with every
//! other joint at a constant slice value; each grid cell counts with the
//! loop's winding number about its centre, so the orientation
//! (counter-clockwise positive) comes out by itself. Loops that cross or
//! enclose a singular configuration are rejected (§3.3: such a loop
//! encloses two regions and eq 11 does not hold).

use super::AnalysisError;
use crate::field::area::{self, Height};
use crate::field::FieldError;
use crate::model::{Commanded, Snake};

/// ∬ w(α) d(−A)_r dα over the plane of `cmd` for the closed polyline
/// `loop_rad` of (α_i, α_j) points, on an `n`×`n` grid of cell centres over
/// the loop's bounding box; `others` gives the constant value of every
/// non-commanded joint (0-based index, rad).
///
/// # Errors
/// [`AnalysisError::SingularInside`] when a grid point inside or next to the
/// loop is singular or a loop vertex is; [`AnalysisError::Input`] for fewer
/// than three points or n < 8.
pub(crate) fn area_integral(
    snake: &Snake,
    cmd: Commanded,
    loop_rad: &[[f64; 2]],
    others: &[(usize, f64)],
    n: usize,
) -> Result<[f64; 3], AnalysisError> {
    // The same quadrature, winding weights and singular checks as the
    // corrected estimate, on the curl.
    area::area_integral(snake, cmd, loop_rad, others, n, Height::Curl).map_err(|e| match e {
        FieldError::SingularInside { a_i, a_j } => AnalysisError::SingularInside { a_i, a_j },
        FieldError::Loop(what) => AnalysisError::Input(format!("Stokes estimate {what}")),
        other => other.into(),
    })
}
