//! Scalar root finders and a maximiser: Brent's bracketed method (Brent
//! 1973, "Algorithms for Minimization without Derivatives", ch. 4),
//! Newton's iteration, and golden-section search for a maximum.

use super::NumericsError;

/// Most iterations of [`brent_root`].
const BRENT_MAX_ITER: usize = 200;

/// A root of `f` in `[a, b]` to absolute tolerance `tol` in x, where
/// `f(a)` and `f(b)` have opposite signs (or one is zero).
///
/// # Errors
/// [`NumericsError::NoBracket`] (with `what`) when the signs agree or an
/// end value is not finite; [`NumericsError::NoConvergence`] when the
/// bracket has not shrunk to the tolerance after 200 iterations.
pub(crate) fn brent_root(
    mut f: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    tol: f64,
    what: &'static str,
) -> Result<f64, NumericsError> {
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (f(a), f(b));
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
        return Err(NumericsError::NoBracket(what));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..BRENT_MAX_ITER {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
    Err(NumericsError::NoConvergence {
        what,
        iterations: BRENT_MAX_ITER,
    })
}

/// A root of `f` by Newton's iteration x ← x − f(x)/f′(x) from `x0`, where
/// `f_and_slope(x)` returns (f(x), f′(x)); it stops once a step is smaller
/// than `tol` in absolute value and returns the updated x.
///
/// # Errors
/// [`NumericsError::NoConvergence`] (with `what`) when no step fell below
/// `tol` within `max_iter` steps.
pub(crate) fn newton_root(
    mut f_and_slope: impl FnMut(f64) -> (f64, f64),
    x0: f64,
    tol: f64,
    max_iter: usize,
    what: &'static str,
) -> Result<f64, NumericsError> {
    let mut x = x0;
    for _ in 0..max_iter {
        let (f, slope) = f_and_slope(x);
        let step = f / slope;
        x -= step;
        if step.abs() < tol {
            return Ok(x);
        }
    }
    Err(NumericsError::NoConvergence {
        what,
        iterations: max_iter,
    })
}

/// The maximum of a unimodal `f` on [a, b] by golden-section search, to
/// `tol` in x: returns (x, f(x)) at the better of the two interior points
/// once the bracket is no wider than `tol`.
///
/// # Errors
/// [`NumericsError::NoConvergence`] (with `what`) when the bracket is still
/// wider than `tol` after `max_iter` iterations.
pub(crate) fn golden_section_max(
    f: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    tol: f64,
    max_iter: usize,
    what: &'static str,
) -> Result<(f64, f64), NumericsError> {
    let (mut a, mut b) = (a, b);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    let mut it = 0;
    while b - a > tol {
        if it == max_iter {
            return Err(NumericsError::NoConvergence {
                what,
                iterations: max_iter,
            });
        }
        it += 1;
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    Ok(if fc > fd { (c, fc) } else { (d, fd) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cos_root_and_rejects_no_bracket() {
        let r = brent_root(f64::cos, 1.0, 2.0, 1e-14, "cos").unwrap();
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-13);
        assert!(brent_root(|x| x * x + 1.0, -1.0, 1.0, 1e-12, "none").is_err());
    }

    #[test]
    fn golden_section_finds_peak_and_caps() {
        let peak = |x: f64| -(x - 0.3).abs();
        let (x, v) = golden_section_max(peak, -1.0, 0.5, 1e-9, 200, "peak").unwrap();
        assert!((x - 0.3).abs() < 1e-9 && v.abs() < 1e-9, "{x} {v}");
        assert!(golden_section_max(f64::cos, -1.0, 0.5, 0.0, 200, "cos").is_err());
    }

    #[test]
    fn newton_finds_sqrt2_and_reports_no_convergence() {
        let r = newton_root(|x| (x * x - 2.0, 2.0 * x), 1.0, 1e-15, 50, "sqrt").unwrap();
        assert!((r - std::f64::consts::SQRT_2).abs() < 1e-15);
        let e = newton_root(|x| (x * x + 1.0, 2.0 * x), 0.5, 1e-15, 20, "none");
        assert!(matches!(e, Err(NumericsError::NoConvergence { .. })));
    }
}
