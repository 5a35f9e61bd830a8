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
pub fn delta_opt(links: usize) -> Result<f64, SerpentineError> {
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
pub fn delta_taylor2(links: usize) -> f64 {
    let n = links as f64;
    (30.0 / (3.0 * n * n - 3.0 * n + 2.0)).sqrt()
}

/// Fourth-order Taylor form of eq 3, as printed in the supplement, with
/// M = N(N−1):
/// 2·Re √{ (21M + √(−84M(M+3) − 119) + 14) / ((M+1)(5M+3)) }.
/// The inner root is of a negative number, hence the complex square root
/// and the real part.
#[must_use]
pub fn delta_taylor4(links: usize) -> f64 {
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
pub fn eq3_taylor_coefficients(links: usize) -> [f64; 3] {
    let n = links as f64;
    let c = |p: i32, fact: f64, sign: f64| {
        sign * ((1.0 + n * (n - 1.0)) + (n - 2.0) * n.powi(p) - (n + 1.0) * (n - 1.0).powi(p))
            / fact
    };
    [c(4, 24.0, 1.0), c(6, 720.0, -1.0), c(8, 40_320.0, 1.0)]
}

/// The supplement's large-N form, eq 4: 4.10/N + 2.15/N².
#[must_use]
pub fn delta_asym(links: usize) -> f64 {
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
    /// [`delta_taylor2`], radians.
    pub delta_taylor2: f64,
    /// [`delta_taylor4`], radians.
    pub delta_taylor4: f64,
    /// [`delta_asym`], radians.
    pub delta_asym: f64,
}

impl DeltaRow {
    /// The row for N links.
    ///
    /// # Errors
    /// As [`delta_opt`].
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
/// As [`delta_opt`] for the first bad N.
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
pub fn fig1_series() -> Vec<(f64, f64, f64)> {
    (3..=30)
        .filter_map(|n| DeltaRow::new(n).ok())
        .map(|r| (r.links as f64, r.delta_exact, r.delta_asym))
        .collect()
}
