//! Levenberg–Marquardt for a square or over-determined nonlinear system
//! F(x) = 0, minimising |F(x)|₂ with a forward-difference Jacobian: free
//! (`levenberg_marquardt`) or in a box of bounds
//! ([`levenberg_marquardt_bounded`]).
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
pub(crate) fn levenberg_marquardt<E>(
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

/// Settings of [`levenberg_marquardt_bounded`].
#[derive(Clone, Debug, PartialEq)]
pub struct BoundedOptions {
    /// Lower bound of each unknown.
    pub lower: Vec<f64>,
    /// Upper bound of each unknown (≥ its lower bound).
    pub upper: Vec<f64>,
    /// Forward-difference step of each unknown (> 0; taken backwards at
    /// the upper bound so that no evaluation leaves the box).
    pub step: Vec<f64>,
    /// Longest step of any one unknown per trial (a trust region in the
    /// max norm; `f64::INFINITY` for none): a longer step is scaled down
    /// to it, keeping its direction.
    pub max_step: f64,
    /// Most iterations (Jacobian evaluations).
    pub max_iter: usize,
    /// Stop when |F|₂ ≤ tol.
    pub tol: f64,
}

/// Which bound an unknown sits on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// Its lower bound.
    Lower,
    /// Its upper bound.
    Upper,
}

/// Why a bounded run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LmStop {
    /// |F|₂ reached the tolerance.
    Converged,
    /// Every unknown sits on a bound that the gradient of |F|² presses
    /// against (or is fixed, its bounds equal): a minimum of the box to
    /// first order.
    PinnedByBounds,
    /// No trial step lowered |F|₂, down to steps 10¹² times shorter than
    /// Gauss–Newton's: a local minimum to the resolution of F.
    NoDescent,
    /// The iteration cap was reached while steps still lowered |F|₂.
    IterationCap,
}

/// Where a bounded Levenberg–Marquardt run stopped, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundedSolution {
    /// The unknowns at the best point reached (inside the box).
    pub x: Vec<f64>,
    /// |F(x)|₂ there.
    pub residual_norm: f64,
    /// Iterations (Jacobian evaluations) done.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: LmStop,
    /// Per unknown, the bound it ends on, if any.
    pub at_bound: Vec<Option<Bound>>,
}

/// Levenberg–Marquardt in the box `lower ≤ x ≤ upper` (projected, with an
/// active set): each iteration takes the forward-difference Jacobian J
/// and the gradient g = JᵀF; an unknown on a bound whose gradient points
/// out of the box is held there, the others take the damped Gauss–Newton
/// step (JᵀJ + μ·diag(max(JᵀJ_ii, 1e-12))) δ = −g, and the trial point is
/// projected onto the box, its longest component at most `max_step`. A
/// trial is accepted when it lowers |F|
/// (μ ← max(0.3μ, 1e-12)), else μ ← 10μ, at most 12 times; μ starts at
/// 1e-3. Because the step is projected rather than the unknowns mapped
/// (a logistic map of the bounds flattens |F| near them, and a run that
/// reaches a bound there cannot leave it), an unknown leaves its bound as
/// soon as the gradient points inside.
///
/// # Errors
/// The residual's own error; not meeting `tol` is no error (see
/// [`BoundedSolution::stop`]).
///
/// # Panics
/// If the bounds, steps and `x0` differ in length (a caller's bug).
pub fn levenberg_marquardt_bounded<E>(
    mut residual: impl FnMut(&[f64]) -> Result<Vec<f64>, E>,
    x0: &[f64],
    opts: &BoundedOptions,
) -> Result<BoundedSolution, E> {
    let n = x0.len();
    assert!(
        opts.lower.len() == n && opts.upper.len() == n && opts.step.len() == n,
        "bounds, steps and start must have one entry per unknown"
    );
    let (lo, hi) = (&opts.lower, &opts.upper);
    let clamp = |x: &mut [f64]| {
        for j in 0..n {
            x[j] = x[j].clamp(lo[j], hi[j].max(lo[j]));
        }
    };
    let bound_of = |x: &[f64], j: usize| {
        if x[j] <= lo[j] {
            Some(Bound::Lower)
        } else if x[j] >= hi[j] {
            Some(Bound::Upper)
        } else {
            None
        }
    };
    let mut x = x0.to_vec();
    clamp(&mut x);
    let mut f = residual(&x)?;
    let m = f.len();
    let mut norm = norm2(&f);
    let mut mu = 1e-3;
    let mut it = 0;
    let stop = loop {
        if norm <= opts.tol {
            break LmStop::Converged;
        }
        if it >= opts.max_iter {
            break LmStop::IterationCap;
        }
        it += 1;
        let mut jac = DMatrix::zeros(m, n);
        for j in 0..n {
            let mut h = opts.step[j];
            if x[j] + h > hi[j] {
                h = -h;
            }
            let mut xp = x.clone();
            xp[j] += h;
            let fp = residual(&xp)?;
            for i in 0..m {
                jac[(i, j)] = (fp[i] - f[i]) / h;
            }
        }
        let jt = jac.transpose();
        let jtj = &jt * &jac;
        let g = &jt * DVector::from_column_slice(&f);
        // Held: fixed (equal bounds), or on a bound with the descent
        // direction −g pointing outside.
        let free: Vec<usize> = (0..n)
            .filter(|&j| hi[j] > lo[j])
            .filter(|&j| match bound_of(&x, j) {
                Some(Bound::Lower) => g[j] < 0.0,
                Some(Bound::Upper) => g[j] > 0.0,
                None => true,
            })
            .collect();
        if free.is_empty() {
            break LmStop::PinnedByBounds;
        }
        let k = free.len();
        let mut improved = false;
        for _ in 0..12 {
            let mut a = DMatrix::zeros(k, k);
            let mut b = DVector::zeros(k);
            for (r, &i) in free.iter().enumerate() {
                for (c, &j) in free.iter().enumerate() {
                    a[(r, c)] = jtj[(i, j)];
                }
                a[(r, r)] += mu * jtj[(i, i)].max(1e-12);
                b[r] = -g[i];
            }
            let Some(mut step) = a.lu().solve(&b) else {
                mu *= 10.0;
                continue;
            };
            let longest = step.amax();
            if longest > opts.max_step {
                step *= opts.max_step / longest;
            }
            let mut xn = x.clone();
            for (r, &j) in free.iter().enumerate() {
                xn[j] += step[r];
            }
            clamp(&mut xn);
            let fnew = residual(&xn)?;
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
            break LmStop::NoDescent;
        }
    };
    let at_bound = (0..n).map(|j| bound_of(&x, j)).collect();
    Ok(BoundedSolution {
        x,
        residual_norm: norm,
        iterations: it,
        stop,
        at_bound,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(lower: Vec<f64>, upper: Vec<f64>) -> BoundedOptions {
        let n = lower.len();
        BoundedOptions {
            lower,
            upper,
            step: vec![1e-7; n],
            max_step: f64::INFINITY,
            max_iter: 100,
            tol: 1e-12,
        }
    }

    #[test]
    fn bounded_run_leaves_a_corner_for_an_interior_minimum() {
        // |F|² = (x − 0.3)² + (y − 0.6)² + 0.01 over [0, 1]²: started in
        // the corner (1, 1), the minimum (0.3, 0.6) is inside.
        let f = |x: &[f64]| -> Result<Vec<f64>, ()> { Ok(vec![x[0] - 0.3, x[1] - 0.6, 0.1]) };
        let s = levenberg_marquardt_bounded(f, &[1.0, 1.0], &boxed(vec![0.0; 2], vec![1.0; 2]))
            .unwrap();
        assert!(
            (s.x[0] - 0.3).abs() < 1e-6 && (s.x[1] - 0.6).abs() < 1e-6,
            "{s:?}"
        );
        assert_eq!(s.at_bound, [None, None]);
        assert_eq!(s.stop, LmStop::NoDescent);
    }

    #[test]
    fn bounded_run_stops_on_the_bound_it_is_pressed_against() {
        // The free minimum (1.5, 0.4) lies beyond x ≤ 1: x ends on its
        // upper bound, y at 0.4.
        let f = |x: &[f64]| -> Result<Vec<f64>, ()> { Ok(vec![x[0] - 1.5, x[1] - 0.4]) };
        let s = levenberg_marquardt_bounded(f, &[0.2, 0.9], &boxed(vec![0.0; 2], vec![1.0; 2]))
            .unwrap();
        assert_eq!(s.x[0], 1.0);
        assert!((s.x[1] - 0.4).abs() < 1e-6, "{s:?}");
        assert_eq!(s.at_bound, [Some(Bound::Upper), None]);
        // Both pressed outward from a corner: pinned there.
        let g = |x: &[f64]| -> Result<Vec<f64>, ()> { Ok(vec![x[0] - 2.0, x[1] + 1.0]) };
        let s = levenberg_marquardt_bounded(g, &[0.5, 0.5], &boxed(vec![0.0; 2], vec![1.0; 2]))
            .unwrap();
        assert_eq!((s.x[0], s.x[1]), (1.0, 0.0));
        assert_eq!(s.stop, LmStop::PinnedByBounds);
        // Fixed unknowns (equal bounds) are never moved.
        let s = levenberg_marquardt_bounded(f, &[0.7, 0.9], &boxed(vec![0.7, 0.0], vec![0.7, 1.0]))
            .unwrap();
        assert_eq!(s.x[0], 0.7);
        assert!((s.x[1] - 0.4).abs() < 1e-6, "{s:?}");
        let s = levenberg_marquardt_bounded(f, &[0.7, 0.9], &boxed(vec![0.7; 2], vec![0.7; 2]))
            .unwrap();
        assert_eq!((s.stop, s.x[1]), (LmStop::PinnedByBounds, 0.7));
        // A root inside converges.
        let h = |x: &[f64]| -> Result<Vec<f64>, ()> { Ok(vec![x[0] * x[0] - 0.25]) };
        let s = levenberg_marquardt_bounded(h, &[0.9], &boxed(vec![0.0], vec![1.0])).unwrap();
        assert_eq!(s.stop, LmStop::Converged);
        assert!((s.x[0] - 0.5).abs() < 1e-9);
        let capped = BoundedOptions {
            max_iter: 1,
            ..boxed(vec![0.0], vec![1.0])
        };
        let s = levenberg_marquardt_bounded(h, &[0.9], &capped).unwrap();
        assert_eq!((s.stop, s.iterations), (LmStop::IterationCap, 1));
    }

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
