//! Levenberg–Marquardt for a square or over-determined nonlinear system
//! F(x) = 0, minimising |F(x)|₂ with a forward-difference Jacobian.
//!
//! Per iteration: J by forward differences (step 1e-7·(1 + |x_j|)), then
//! up to 12 trials of (JᵀJ + μ·diag(max(JᵀJ_ii, 1e-12))) δ = −JᵀF, each
//! accepted when it lowers |F| (μ ← max(0.3μ, 1e-12)) and otherwise
//! retried with μ ← 10μ; the start is μ = 1e-3. The loop stops at
//! |F| ≤ tol, after `max_iter` iterations, or when no trial improves.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Where a Levenberg–Marquardt run stopped.
#[derive(Clone, Debug, PartialEq)]
pub struct LmSolution {
    /// The unknowns at the best point reached.
    pub x: Vec<f64>,
    /// |F(x)|₂ there.
    pub residual_norm: f64,
    /// Iterations (Jacobian evaluations) done.
    pub iterations: usize,
}

/// Why a Levenberg–Marquardt run did not converge.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LmError<E> {
    /// The residual function itself failed.
    #[error("residual evaluation failed")]
    Residual(E),
    /// The residual norm stayed above the tolerance (the iteration cap was
    /// reached or no trial step improved); the best point is kept.
    #[error("Levenberg–Marquardt did not converge (residual {:.3e} after {} iterations)", .0.residual_norm, .0.iterations)]
    NoConvergence(LmSolution),
}

fn norm2(f: &[f64]) -> f64 {
    f.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Runs Levenberg–Marquardt on `residual` from `x0` for at most `max_iter`
/// iterations, until |F(x)|₂ ≤ `tol`.
///
/// # Errors
/// [`LmError::Residual`] when `residual` fails; [`LmError::NoConvergence`]
/// (carrying the best point) when the tolerance is not met.
pub fn levenberg_marquardt<E>(
    mut residual: impl FnMut(&[f64]) -> Result<Vec<f64>, E>,
    x0: Vec<f64>,
    max_iter: usize,
    tol: f64,
) -> Result<LmSolution, LmError<E>> {
    let n = x0.len();
    let mut x = x0;
    let mut f = residual(&x).map_err(LmError::Residual)?;
    let m = f.len();
    let mut norm = norm2(&f);
    let mut mu = 1e-3;
    let mut it = 0;
    while it < max_iter && norm > tol {
        it += 1;
        let mut jac = DMatrix::zeros(m, n);
        for j in 0..n {
            let h = 1e-7 * (1.0 + x[j].abs());
            let mut xp = x.clone();
            xp[j] += h;
            let fp = residual(&xp).map_err(LmError::Residual)?;
            for i in 0..m {
                jac[(i, j)] = (fp[i] - f[i]) / h;
            }
        }
        let jt = jac.transpose();
        let jtj = &jt * &jac;
        let g = &jt * DVector::from_column_slice(&f);
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += mu * (jtj[(i, i)].max(1e-12));
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                mu *= 10.0;
                continue;
            };
            let xn: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let fnew = residual(&xn).map_err(LmError::Residual)?;
            let nn = norm2(&fnew);
            if nn.is_finite() && nn < norm {
                x = xn;
                f = fnew;
                norm = nn;
                mu = (mu * 0.3).max(1e-12);
                improved = true;
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let sol = LmSolution {
        x,
        residual_norm: norm,
        iterations: it,
    };
    if norm <= tol {
        Ok(sol)
    } else {
        Err(LmError::NoConvergence(sol))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_system_and_reports_failure() {
        // x² + y² = 4, x = y: the root (√2, √2) from (1, 0.5).
        let f = |x: &[f64]| -> Result<Vec<f64>, ()> {
            Ok(vec![x[0] * x[0] + x[1] * x[1] - 4.0, x[0] - x[1]])
        };
        let s = levenberg_marquardt(f, vec![1.0, 0.5], 60, 1e-12).unwrap();
        assert!((s.x[0] - std::f64::consts::SQRT_2).abs() < 1e-9, "{s:?}");
        // x² + 1 = 0 has no real root.
        let g = |x: &[f64]| -> Result<Vec<f64>, ()> { Ok(vec![x[0] * x[0] + 1.0]) };
        assert!(matches!(
            levenberg_marquardt(g, vec![0.3], 60, 1e-12),
            Err(LmError::NoConvergence(_))
        ));
    }
}
