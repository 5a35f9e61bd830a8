//! The body-velocity integral of eq 10, ζ = −∫ A(b) ḃ_c dt, as a line
//! integral over a closed loop of joint configurations (kinematics are
//! independent of pacing, so only the path matters).
//!
//! The simulator also integrates ζ alongside the state
//! (`sim::kinematic::KinematicRun::zeta`); this module evaluates it for a
//! given path, with the midpoint rule on each segment (second order).

use super::AnalysisError;
use crate::model::{Commanded, Snake};

/// ζ = ∮ (−A)(b) · db_c along the closed polyline `path` of full joint
/// vectors (the last point joins the first): −A at each segment's midpoint
/// times the change of the commanded angles.
///
/// # Errors
/// [`AnalysisError::Input`] for fewer than three points or rows of the
/// wrong length, or the model's error where the path meets a singular
/// configuration.
pub fn loop_integral(
    snake: &Snake,
    cmd: Commanded,
    path: &[Vec<f64>],
) -> Result<[f64; 3], AnalysisError> {
    if path.len() < 3 {
        return Err(AnalysisError::Input(
            "a loop needs at least three points".into(),
        ));
    }
    let (i, j) = (cmd.first.index(), cmd.second.index());
    let mut zeta = [0.0; 3];
    for k in 0..path.len() {
        let (a, b) = (&path[k], &path[(k + 1) % path.len()]);
        if a.len() != snake.joints() || b.len() != snake.joints() {
            return Err(AnalysisError::Input(format!(
                "loop points need {} joint angles",
                snake.joints()
            )));
        }
        let mid: Vec<f64> = a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect();
        let c = snake.connection(cmd, &mid)?;
        let (di, dj) = (b[i] - a[i], b[j] - a[j]);
        for (z, row) in zeta.iter_mut().zip(&c.neg_a) {
            *z += row[0] * di + row[1] * dj;
        }
    }
    Ok(zeta)
}
