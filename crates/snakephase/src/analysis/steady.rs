//! Steady-state detection and per-cycle quantities of a sampled run:
//! displacement g(t₀)⁻¹ g(t₀ + T) in the frame of link 1 at the cycle start,
//! rotation, mean speed, and the body-velocity integral over the cycle.

use super::AnalysisError;
use crate::sim::{relative, Trajectory};

/// One gait cycle [t_start, t_start + T].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Start time (s).
    pub t_start_secs: f64,
    /// Displacement (x, y, θ) over the cycle in link 1's frame at the start.
    pub displacement_body: [f64; 3],
    /// Body-velocity integral ζ over the cycle (eq 10), when the run
    /// carries ζ.
    pub bvi: Option<[f64; 3]>,
    /// Mean speed: |Δ(x, y)| / T (length units of R per second).
    pub mean_speed: f64,
    /// Largest change of any joint angle between the cycle's start and end
    /// (rad): zero on a periodic orbit.
    pub joint_mismatch_rad: f64,
}

/// Linear interpolation of sampled rows at time `t` (samples ascending).
fn interp<const N: usize>(ts: &[f64], rows: &[[f64; N]], t: f64) -> [f64; N] {
    let k = ts.partition_point(|&s| s <= t).clamp(1, ts.len() - 1);
    let (t0, t1) = (ts[k - 1], ts[k]);
    let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    std::array::from_fn(|i| rows[k - 1][i] + w * (rows[k][i] - rows[k - 1][i]))
}

fn interp_vec(ts: &[f64], rows: &[Vec<f64>], t: f64) -> Vec<f64> {
    let k = ts.partition_point(|&s| s <= t).clamp(1, ts.len() - 1);
    let (t0, t1) = (ts[k - 1], ts[k]);
    let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    rows[k - 1]
        .iter()
        .zip(&rows[k])
        .map(|(a, b)| a + w * (b - a))
        .collect()
}

/// Every complete cycle of period `period_secs` from t = t_0 (linear
/// interpolation between samples: error O(dt_out²)).
///
/// # Errors
/// [`AnalysisError::Input`] for a non-positive period or fewer than two
/// samples.
pub fn cycles(
    traj: &Trajectory,
    zeta: Option<&[[f64; 3]]>,
    period_secs: f64,
) -> Result<Vec<Cycle>, AnalysisError> {
    if !(period_secs.is_finite() && period_secs > 0.0) {
        return Err(AnalysisError::Input(format!(
            "period must be positive, got {period_secs}"
        )));
    }
    let ts = &traj.t_secs;
    if ts.len() < 2 {
        return Err(AnalysisError::Input("need at least two samples".into()));
    }
    let (t0, t_last) = (ts[0], ts[ts.len() - 1]);
    let n = ((t_last - t0) / period_secs * (1.0 + 1e-12)).floor() as usize;
    Ok((0..n)
        .map(|c| {
            let ta = t0 + c as f64 * period_secs;
            let tb = (ta + period_secs).min(t_last);
            let (ga, gb) = (interp(ts, &traj.g_world, ta), interp(ts, &traj.g_world, tb));
            let d = relative(ga, gb);
            let (ba, bb) = (
                interp_vec(ts, &traj.b_rad, ta),
                interp_vec(ts, &traj.b_rad, tb),
            );
            Cycle {
                t_start_secs: ta,
                displacement_body: d,
                bvi: zeta.map(|z| {
                    let (za, zb) = (interp(ts, z, ta), interp(ts, z, tb));
                    [0, 1, 2].map(|i| zb[i] - za[i])
                }),
                mean_speed: d[0].hypot(d[1]) / period_secs,
                joint_mismatch_rad: ba
                    .iter()
                    .zip(&bb)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max),
            }
        })
        .collect())
}

/// Index of the first cycle from which every later cycle returns every
/// joint to within `tol_rad` of its start value (the periodic orbit is
/// reached); `None` if the run never settles.
#[must_use]
pub fn steady_from(cycles: &[Cycle], tol_rad: f64) -> Option<usize> {
    let last_bad = cycles
        .iter()
        .rposition(|c| c.joint_mismatch_rad.is_nan() || c.joint_mismatch_rad >= tol_rad);
    match last_bad {
        None if !cycles.is_empty() => Some(0),
        Some(k) if k + 1 < cycles.len() => Some(k + 1),
        _ => None,
    }
}
