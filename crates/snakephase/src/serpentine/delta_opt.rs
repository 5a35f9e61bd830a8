//! The phase offset δ_opt(N) that maximises k_δ on (0, π) (Sec. I), and the
//! supplement's three approximations of it.
//!
//! δ_opt is found as the root of dk_δ/dδ (eq 2 differentiated term by term)
//! inside the bracket around the best point of a grid, by Brent's method:
//! locating a maximum from function values alone is limited to about
//! √ε ≈ 1e-8, a root of the derivative is not.

use super::kdelta::{k_delta_csc, k_delta_derivative, k_delta_sum};
use super::SerpentineError;
use crate::numerics::roots::brent_root;

/// Absolute tolerance on δ_opt, radians.
pub const DELTA_TOL_RAD: f64 = 1e-10;

/// Largest N accepted (the grid bracket resolves the first maximum, near
/// 4/N, with at least 20 points per 1/N up to this size).
pub const MAX_DELTA_OPT_LINKS: usize = 10_000;

/// The maximiser of k_δ (eq 2) on (0, π) for N links, to [`DELTA_TOL_RAD`].
/// For N = 3, k_δ = (4/3) sin δ and δ_opt = π/2.
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 3 (k_δ ≡ 0 for N = 2),
/// [`SerpentineError::TooManyLinks`] above [`MAX_DELTA_OPT_LINKS`].
pub(crate) fn delta_opt(links: usize) -> Result<f64, SerpentineError> {
    if links < 3 {
        return Err(SerpentineError::TooFewLinks {
            what: "delta_opt",
            min: 3,
            got: links,
        });
    }
    if links > MAX_DELTA_OPT_LINKS {
        return Err(SerpentineError::TooManyLinks {
            what: "delta_opt",
            max: MAX_DELTA_OPT_LINKS,
            got: links,
        });
    }
    let pi = std::f64::consts::PI;
    let grid = 200 + 20 * links;
    let x = |i: usize| pi * i as f64 / grid as f64;
    // The grid only brackets: the O(1) csc³ form is accurate to ~1e-6
    // relative even at δ ~ 4/N for the largest N, the O(N) sum is used for
    // small N where it is cheap.
    let k = |d: f64| {
        if links <= 200 {
            k_delta_sum(links, d)
        } else {
            k_delta_csc(links, d)
        }
    };
    let (mut best, mut best_v) = (1, f64::NEG_INFINITY);
    for i in 1..grid {
        let v = k(x(i));
        if v > best_v {
            best_v = v;
            best = i;
        }
    }
    // k' > 0 left of the maximum and < 0 right of it; widen the bracket
    // until the exact derivative says so (one grid step is far below the
    // width of the peak, so this rarely moves).
    let dk = |d: f64| k_delta_derivative(links, d);
    let (mut lo, mut hi) = (best - 1, best + 1);
    while lo > 1 && dk(x(lo)) <= 0.0 {
        lo -= 1;
    }
    while hi < grid - 1 && dk(x(hi)) >= 0.0 {
        hi += 1;
    }
    Ok(brent_root(
        dk,
        x(lo),
        x(hi),
        0.1 * DELTA_TOL_RAD,
        "the maximum of k_delta",
    )?)
}

/// Second-order Taylor form of eq 3 at δ = 0: √(30/(3N² − 3N + 2)).
#[must_use]
pub(crate) fn delta_taylor2(links: usize) -> f64 {
    let n = links as f64;
    (30.0 / (3.0 * n * n - 3.0 * n + 2.0)).sqrt()
}

/// Fourth-order Taylor form of eq 3, as printed in the supplement, with
/// M = N(N−1):
/// 2·Re √{ (21M + √(−84M(M+3) − 119) + 14) / ((M+1)(5M+3)) }.
/// The inner root is of a negative number, hence the complex square root
/// and the real part.
#[must_use]
pub(crate) fn delta_taylor4(links: usize) -> f64 {
    let n = links as f64;
    let m = n * (n - 1.0);
    let disc = -84.0 * m * (m + 3.0) - 119.0; // < 0 for every N ≥ 1
    let den = (m + 1.0) * (5.0 * m + 3.0);
    // z = (21M + 14 + i√(−disc)) / den; Re √z = √((|z| + Re z)/2).
    let re = (21.0 * m + 14.0) / den;
    let im = (-disc).sqrt() / den;
    let modulus = re.hypot(im);
    2.0 * (0.5 * (modulus + re)).sqrt()
}

/// The coefficients (c₄, c₆, c₈) of δ⁴, δ⁶, δ⁸ in the Taylor series of eq 3's
/// left side minus right side at δ = 0 (the lower ones vanish). Derived
/// here (cos x = Σ (−1)ʲx²ʲ/(2j)!) to check the printed forms.
#[must_use]
#[cfg(test)]
pub(crate) fn eq3_taylor_coefficients(links: usize) -> [f64; 3] {
    let n = links as f64;
    let c = |p: i32, fact: f64, sign: f64| {
        sign * ((1.0 + n * (n - 1.0)) + (n - 2.0) * n.powi(p) - (n + 1.0) * (n - 1.0).powi(p))
            / fact
    };
    [c(4, 24.0, 1.0), c(6, 720.0, -1.0), c(8, 40_320.0, 1.0)]
}

/// The supplement's large-N form, eq 4: 4.10/N + 2.15/N².
#[must_use]
pub(crate) fn delta_asym(links: usize) -> f64 {
    let n = links as f64;
    4.10 / n + 2.15 / (n * n)
}

/// One row of the δ table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaRow {
    /// Number of links N.
    pub links: usize,
    /// δ_opt, radians.
    pub delta_exact: f64,
    /// `delta_taylor2`, radians.
    pub delta_taylor2: f64,
    /// `delta_taylor4`, radians.
    pub delta_taylor4: f64,
    /// `delta_asym`, radians.
    pub delta_asym: f64,
}

impl DeltaRow {
    /// The row for N links.
    ///
    /// # Errors
    /// As `delta_opt`.
    pub fn new(links: usize) -> Result<Self, SerpentineError> {
        Ok(Self {
            links,
            delta_exact: delta_opt(links)?,
            delta_taylor2: delta_taylor2(links),
            delta_taylor4: delta_taylor4(links),
            delta_asym: delta_asym(links),
        })
    }

    /// Relative errors |approx − exact|/exact of (taylor2, taylor4, asym).
    #[must_use]
    pub fn errors(&self) -> [f64; 3] {
        let e = |a: f64| (a - self.delta_exact).abs() / self.delta_exact;
        [
            e(self.delta_taylor2),
            e(self.delta_taylor4),
            e(self.delta_asym),
        ]
    }
}

/// Rows for N in `lo..=hi`.
///
/// # Errors
/// As `delta_opt` for the first bad N.
pub fn delta_table(lo: usize, hi: usize) -> Result<Vec<DeltaRow>, SerpentineError> {
    (lo..=hi).map(DeltaRow::new).collect()
}

/// Largest relative error of each approximation over `rows` and the N
/// where it occurs: [(err, N); 3] for (taylor2, taylor4, asym).
#[must_use]
pub fn max_errors(rows: &[DeltaRow]) -> [(f64, usize); 3] {
    let mut out = [(0.0, 0); 3];
    for r in rows {
        for (slot, e) in out.iter_mut().zip(r.errors()) {
            if e > slot.0 {
                *slot = (e, r.links);
            }
        }
    }
    out
}

/// Data of the supplement's Fig 1: (N, δ exact, δ approx by eq 4) for
/// N = 3..30, radians.
#[must_use]
#[cfg(test)]
pub(crate) fn fig1_series() -> Vec<(f64, f64, f64)> {
    (3..=30)
        .filter_map(|n| DeltaRow::new(n).ok())
        .map(|r| (r.links as f64, r.delta_exact, r.delta_asym))
        .collect()
}

/// δ_opt and the supplement's approximations (eqs 2–4).
#[cfg(test)]
mod approximations {
    use super::*;
    use crate::serpentine::kdelta::{eq3_residual, k_delta_derivative, k_delta_sum};

    #[test]
    fn three_links_gives_half_pi() {
        let d = delta_opt(3).unwrap();
        assert!((d - std::f64::consts::FRAC_PI_2).abs() < 1e-10, "{d}");
    }

    /// δ_opt is a stationary point to rounding, satisfies eq 3 (the supplement's
    /// condition), and is the global maximum on (0, π) against a fine grid;
    /// N = 300 and 2000 exercise the csc³ bracketing used above N = 200.
    #[test]
    fn delta_opt_is_the_maximum() {
        for n in [4, 5, 7, 10, 17, 30, 64, 100, 300, 2000] {
            let d = delta_opt(n).unwrap();
            if n <= 100 {
                // Magnitudes: k' sums O(N³) terms, eq 3 O(N²) ones; at the root
                // both are rounding plus slope × 1e-10 (which grows like N⁴,
                // so larger N rely on the sign test below).
                let scale = (n * n * n) as f64;
                assert!(k_delta_derivative(n, d).abs() < 1e-11 * scale, "N={n}");
                assert!(eq3_residual(n, d).abs() < 1e-9 * (n * n) as f64, "N={n}");
            }
            let best = k_delta_sum(n, d);
            for i in 1..4000 {
                let x = std::f64::consts::PI * i as f64 / 4000.0;
                assert!(
                    k_delta_sum(n, x) <= best + 1e-12 * best.abs(),
                    "N={n} x={x}"
                );
            }
            // Moving off by 1e-10 changes the derivative's sign: the root is
            // located to the stated tolerance.
            let lo = k_delta_derivative(n, d - 2e-10);
            let hi = k_delta_derivative(n, d + 2e-10);
            assert!(lo > 0.0 && hi < 0.0, "N={n}: {lo} {hi}");
        }
        assert!(delta_opt(2).is_err());
    }

    /// The printed Taylor forms are the roots of the truncated series of eq 3:
    /// c₄ + c₆u = 0 (2nd order) and c₄ + c₆u + c₈u² = 0, δ = Re √u (4th order).
    #[test]
    fn taylor_forms_match_the_truncated_series() {
        for n in 3..=100 {
            let [c4, c6, c8] = eq3_taylor_coefficients(n);
            let t2 = (-c4 / c6).sqrt();
            assert!((t2 - delta_taylor2(n)).abs() < 1e-12 * t2, "N={n}");
            // Complex roots u = (−c₆ ± i√(4c₄c₈ − c₆²))/(2c₈); Re √u is the same
            // for both conjugates.
            let disc = 4.0 * c4 * c8 - c6 * c6;
            assert!(disc > 0.0, "the 4th-order roots are complex for N={n}");
            let (re, im) = (-c6 / (2.0 * c8), disc.sqrt() / (2.0 * c8));
            let t4 = (0.5 * (re.hypot(im) + re)).sqrt();
            assert!(
                (t4 - delta_taylor4(n)).abs() < 1e-9 * t4,
                "N={n}: {t4} vs {}",
                delta_taylor4(n)
            );
        }
        // Eq 4's leading coefficient: 2√(21/5) = 4.0988 ≈ 4.10.
        assert!((2.0 * (21.0f64 / 5.0).sqrt() - 4.10).abs() < 1.3e-3);
    }

    /// The supplement: eq 4 is within 2.75 % of the exact δ for 3 ≤ N ≤ 100.
    /// True: the largest error is 2.7156 % at N = 11 (measured here; the
    /// maximiser is exact to 1e-10, so the error is known to ~1e-9).
    #[test]
    fn eq4_within_2_75_percent_for_n_3_to_100() {
        let rows = delta_table(3, 100).unwrap();
        let [t2, t4, asym] = max_errors(&rows);
        assert!(asym.0 < 0.0275, "claim fails: {asym:?}");
        assert_eq!(asym.1, 11);
        assert!((asym.0 - 0.027_156).abs() < 1e-5, "{asym:?}");
        // The Taylor forms are worse: 22.0 % (N = 3) and 4.88 % (N = 100).
        assert_eq!(t2.1, 3);
        assert!((t2.0 - 0.2203).abs() < 1e-3, "{t2:?}");
        assert_eq!(t4.1, 100);
        assert!((t4.0 - 0.0488).abs() < 1e-3, "{t4:?}");
    }

    #[test]
    fn fig1_series_covers_3_to_30() {
        let s = fig1_series();
        assert_eq!(s.len(), 28);
        assert_eq!(s[0].0, 3.0);
        assert_eq!(s[27].0, 30.0);
        for (n, exact, approx) in s {
            assert!((exact - approx).abs() / exact < 0.0275, "N={n}");
        }
    }
}
