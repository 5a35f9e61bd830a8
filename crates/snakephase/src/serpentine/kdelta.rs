//! The speed coefficient k_δ of Sec. I, three ways, and the matrix facts
//! behind it (Props 1–3).
//!
//! With n = N − 1, A ∈ ℝ^{n×N} the addition matrix, D ∈ ℝ^{n×N} the
//! difference matrix, B = (DDᵀ)⁻¹ and C = A·D̄ with D̄ = Dᵀ(DDᵀ)⁻¹:
//! - eq 1: k_δ = Σ_i Σ_j c_ij sin((j − i)δ);
//! - Prop 3 (eq 2): k_δ = (2/N) Σ_{k=1}^{N−1} k(k+1) sin((N−1−k)δ);
//! - the closed form after eq 2:
//!   k_δ = csc³(δ/2)/(4N) · [(N−2)(N+1)cos(δ/2) − N(N−1)cos(3δ/2) + 2cos(δ(1−2N)/2)].
//!
//! "The k-th diagonal" counts from a corner toward the main diagonal, as in
//! the supplement: the k-th lower diagonal holds the entries with
//! i − j = n − k, the k-th upper one those with j − i = n − k (k = 1..n,
//! k = n is the main diagonal).

#[cfg(test)]
use nalgebra::DMatrix;

#[cfg(test)]
use super::SerpentineError;
#[cfg(test)]
use crate::numerics::NumericsError;

/// Checks N ≥ 2 (n ≥ 1), the smallest chain with a joint.
#[cfg(test)]
fn check_links(links: usize) -> Result<usize, SerpentineError> {
    if links < 2 {
        return Err(SerpentineError::TooFewLinks {
            what: "k_delta",
            min: 2,
            got: links,
        });
    }
    Ok(links - 1)
}

/// The addition matrix A ∈ ℝ^{(N−1)×N} of Sec. I (1 on the diagonal and the
/// superdiagonal).
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2.
#[cfg(test)]
pub(crate) fn addition_matrix(links: usize) -> Result<DMatrix<f64>, SerpentineError> {
    let n = check_links(links)?;
    Ok(DMatrix::from_fn(n, links, |i, j| {
        if j == i || j == i + 1 {
            1.0
        } else {
            0.0
        }
    }))
}

/// The difference matrix D ∈ ℝ^{(N−1)×N} of Sec. I (1 on the diagonal, −1 on
/// the superdiagonal).
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2.
#[cfg(test)]
pub(crate) fn difference_matrix(links: usize) -> Result<DMatrix<f64>, SerpentineError> {
    let n = check_links(links)?;
    Ok(DMatrix::from_fn(n, links, |i, j| {
        if j == i {
            1.0
        } else if j == i + 1 {
            -1.0
        } else {
            0.0
        }
    }))
}

/// B = (DDᵀ)⁻¹ ∈ ℝ^{n×n}, by nalgebra's LU inverse.
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2.
#[cfg(test)]
pub(crate) fn b_matrix(links: usize) -> Result<DMatrix<f64>, SerpentineError> {
    let d = difference_matrix(links)?;
    let ddt = &d * d.transpose();
    // DDᵀ is the second-difference matrix, positive definite for every n.
    ddt.try_inverse()
        .ok_or(SerpentineError::Numerics(NumericsError::NoBracket(
            "an inverse of DD^T",
        )))
}

/// C = A·D̄ = A·Dᵀ(DDᵀ)⁻¹ ∈ ℝ^{n×n} (Sec. I).
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2.
#[cfg(test)]
pub(crate) fn c_matrix(links: usize) -> Result<DMatrix<f64>, SerpentineError> {
    let a = addition_matrix(links)?;
    let d = difference_matrix(links)?;
    let b = b_matrix(links)?;
    Ok(a * d.transpose() * b)
}

/// Numerators of B·(n+1) in exact integer arithmetic:
/// (n+1)·b_ij = min(i, j)·(n + 1 − max(i, j)) (1-based i, j), the inverse of
/// the second-difference matrix. `b_exact_numerators(5)` is the supplement's
/// 5·B₄.
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2.
#[cfg(test)]
pub(crate) fn b_exact_numerators(links: usize) -> Result<Vec<Vec<i64>>, SerpentineError> {
    let n = check_links(links)? as i64;
    Ok((1..=n)
        .map(|i| (1..=n).map(|j| i.min(j) * (n + 1 - i.max(j))).collect())
        .collect())
}

/// Sum of the k-th lower diagonal (k = 1..n, counted from the bottom-left
/// corner; k = n is the main diagonal) of a square matrix.
#[must_use]
#[cfg(test)]
pub(crate) fn lower_diagonal_sum(m: &DMatrix<f64>, k: usize) -> f64 {
    let n = m.nrows();
    let off = n - k; // i − j
    (0..k).map(|j| m[(j + off, j)]).sum()
}

/// Sum of the k-th upper diagonal (k = 1..n, counted from the top-right
/// corner; k = n is the main diagonal) of a square matrix.
#[must_use]
#[cfg(test)]
pub(crate) fn upper_diagonal_sum(m: &DMatrix<f64>, k: usize) -> f64 {
    let n = m.nrows();
    let off = n - k; // j − i
    (0..k).map(|i| m[(i, i + off)]).sum()
}

/// The k-th tetrahedral number T_k = k(k+1)(k+2)/6 (Prop 1).
#[must_use]
#[cfg(test)]
pub(crate) fn tetrahedral(k: usize) -> f64 {
    (k * (k + 1) * (k + 2)) as f64 / 6.0
}

/// The k-th triangular number t_k = k(k+1)/2 (Prop 2).
#[must_use]
#[cfg(test)]
pub(crate) fn triangular(k: usize) -> f64 {
    (k * (k + 1)) as f64 / 2.0
}

/// k_δ from its definition, eq 1, with C from [`c_matrix`].
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2.
#[cfg(test)]
pub(crate) fn k_delta_matrix(links: usize, delta_rad: f64) -> Result<f64, SerpentineError> {
    let c = c_matrix(links)?;
    Ok(k_delta_from_c(&c, delta_rad))
}

/// Eq 1 for a given C (lets a caller reuse one C over many δ).
#[must_use]
#[cfg(test)]
pub(crate) fn k_delta_from_c(c: &DMatrix<f64>, delta_rad: f64) -> f64 {
    let n = c.nrows();
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += c[(i, j)] * ((j as f64 - i as f64) * delta_rad).sin();
        }
    }
    s
}

/// k_δ from Prop 3's sum, eq 2: (2/N) Σ_{k=1}^{N−1} k(k+1) sin((N−1−k)δ).
/// Needs N ≥ 2 (N < 2 gives the empty sum, 0).
#[must_use]
pub(crate) fn k_delta_sum(links: usize, delta_rad: f64) -> f64 {
    let nn = links as f64;
    (1..links)
        .map(|k| {
            let kf = k as f64;
            kf * (kf + 1.0) * ((nn - 1.0 - kf) * delta_rad).sin()
        })
        .sum::<f64>()
        * 2.0
        / nn
}

/// The scale of k_δ at δ: Σ |terms| of eq 2, the denominator of the
/// relative comparisons (k_δ itself crosses zero in (0, π) for N ≥ 4).
#[must_use]
#[cfg(test)]
pub(crate) fn k_delta_scale(links: usize, delta_rad: f64) -> f64 {
    let nn = links as f64;
    (1..links)
        .map(|k| {
            let kf = k as f64;
            (kf * (kf + 1.0) * ((nn - 1.0 - kf) * delta_rad).sin()).abs()
        })
        .sum::<f64>()
        * 2.0
        / nn
}

/// dk_δ/dδ from eq 2 (exact term by term), whose zero is δ_opt.
#[must_use]
pub(crate) fn k_delta_derivative(links: usize, delta_rad: f64) -> f64 {
    let nn = links as f64;
    (1..links)
        .map(|k| {
            let kf = k as f64;
            let m = nn - 1.0 - kf;
            kf * (kf + 1.0) * m * (m * delta_rad).cos()
        })
        .sum::<f64>()
        * 2.0
        / nn
}

/// k_δ from the closed csc³ expansion after eq 2. Loses about
/// log10(1/δ³) digits to cancellation as δ → 0 (the bracket is O(δ³)).
#[must_use]
pub(crate) fn k_delta_csc(links: usize, delta_rad: f64) -> f64 {
    let nn = links as f64;
    let d = delta_rad;
    let csc = 1.0 / (0.5 * d).sin();
    csc.powi(3) / (4.0 * nn)
        * ((nn - 2.0) * (nn + 1.0) * (0.5 * d).cos() - nn * (nn - 1.0) * (1.5 * d).cos()
            + 2.0 * (0.5 * d * (1.0 - 2.0 * nn)).cos())
}

/// The left side minus the right side of eq 3,
/// [1+N(N−1)]cos δ + (N−2)cos(Nδ) − (N+1)[N−2+cos((N−1)δ)]; it vanishes at
/// the stationary points of k_δ.
#[must_use]
#[cfg(test)]
pub(crate) fn eq3_residual(links: usize, delta_rad: f64) -> f64 {
    let nn = links as f64;
    let d = delta_rad;
    (1.0 + nn * (nn - 1.0)) * d.cos() + (nn - 2.0) * (d * nn).cos()
        - (nn + 1.0) * (nn - 2.0 + (d * (nn - 1.0)).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn b_exact_matches_inverse_for_small_n() {
        for links in 2..12 {
            let b = b_matrix(links).unwrap();
            let ex = b_exact_numerators(links).unwrap();
            let s = links as f64;
            for (i, row) in ex.iter().enumerate() {
                for (j, &v) in row.iter().enumerate() {
                    assert!((b[(i, j)] * s - v as f64).abs() < 1e-12);
                }
            }
        }
    }
}

/// Props 1–3, the B₄ example and k_δ three ways (Sec. I of the serpentine
/// supplement).
#[cfg(test)]
mod props {
    use super::*;

    /// Eq 1 (nalgebra C = A·D̄), Prop 3's sum (eq 2) and the csc³ expansion
    /// agree to 1e-12 relative to the scale Σ|terms| of eq 2 (k_δ itself has
    /// zeros in (0, π) for N ≥ 4). δ runs over [0.2, π − 0.05] (at δ = π every
    /// term is sin(mπ), rounding noise). Below 0.2 the csc³ form cancels
    /// O(N²) terms to an O(δ³) bracket, losing log10(1/δ³) digits below that.
    #[test]
    fn three_ways_agree_to_1e_12() {
        let mut worst: f64 = 0.0;
        for links in 2..=41 {
            let c = c_matrix(links).unwrap();
            for s in 0..=60 {
                let d = 0.2 + (std::f64::consts::PI - 0.25) * s as f64 / 60.0;
                let m = k_delta_from_c(&c, d);
                let p = k_delta_sum(links, d);
                let z = k_delta_csc(links, d);
                let scale = k_delta_scale(links, d).max(1e-300);
                worst = worst.max((m - p).abs() / scale).max((z - p).abs() / scale);
                if p.abs() > 1e-3 * scale {
                    assert!(
                        (m - p).abs() <= 1e-12 * p.abs(),
                        "N={links} d={d}: {m} vs {p}"
                    );
                    assert!(
                        (z - p).abs() <= 1e-12 * p.abs(),
                        "N={links} d={d}: {z} vs {p}"
                    );
                }
            }
        }
        assert!(worst < 1e-12, "worst {worst:e}");
        // And the single-call matrix form.
        let v = k_delta_matrix(7, 0.9).unwrap();
        assert!((v - k_delta_sum(7, 0.9)).abs() < 1e-12 * v.abs());
    }

    /// N = 3: k_δ = (4/3) sin δ exactly (eq 2 has one non-zero term).
    #[test]
    fn three_links_is_a_sine() {
        for d in [0.3, 1.0, 2.0] {
            assert!((k_delta_sum(3, d) - 4.0 / 3.0 * f64::sin(d)).abs() < 1e-15);
        }
    }

    /// Prop 1: the k-th diagonal of B = (DDᵀ)⁻¹ sums to T_k/(n+1), for both
    /// triangles (B is symmetric), n = 1..40. Tolerance 1e-10 absolute on sums
    /// up to T_40/41 ≈ 280: the LU inverse of a matrix with condition number
    /// ~ n² ≈ 1600.
    #[test]
    fn prop1_diagonals_of_b() {
        for n in 1..=40 {
            let b = b_matrix(n + 1).unwrap();
            for k in 1..=n {
                let want = tetrahedral(k) / (n + 1) as f64;
                assert!(
                    (lower_diagonal_sum(&b, k) - want).abs() < 1e-10,
                    "n={n} k={k}"
                );
                assert!(
                    (upper_diagonal_sum(&b, k) - want).abs() < 1e-10,
                    "n={n} k={k}"
                );
            }
        }
    }

    /// Prop 2: the k-th diagonal of C sums to +2t_k/(n+1) in the upper triangle
    /// and −2t_k/(n+1) in the lower one (k = 1..n−1), n = 1..40. The
    /// supplement excepts the main diagonal; it sums to 0 (checked here too).
    #[test]
    fn prop2_diagonals_of_c() {
        for n in 1..=40 {
            let c = c_matrix(n + 1).unwrap();
            for k in 1..n {
                let want = 2.0 * triangular(k) / (n + 1) as f64;
                assert!(
                    (upper_diagonal_sum(&c, k) - want).abs() < 1e-10,
                    "n={n} k={k}"
                );
                assert!(
                    (lower_diagonal_sum(&c, k) + want).abs() < 1e-10,
                    "n={n} k={k}"
                );
            }
            assert!(
                upper_diagonal_sum(&c, n).abs() < 1e-10,
                "main diagonal, n={n}"
            );
        }
    }

    /// The supplement's B₄ = (1/5)[[4,3,2,1],[3,6,4,2],[2,4,6,3],[1,2,3,4]],
    /// exactly: the integer numerators satisfy (DDᵀ)(5B₄) = 5I in integer
    /// arithmetic, and nalgebra's inverse matches them to rounding.
    #[test]
    fn b4_example_exactly() {
        let want = [[4, 3, 2, 1], [3, 6, 4, 2], [2, 4, 6, 3], [1, 2, 3, 4]];
        let num = b_exact_numerators(5).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                assert_eq!(num[i][j], want[i][j]);
            }
        }
        // (DDᵀ) = tridiag(−1, 2, −1); times the numerators is 5·I exactly.
        for i in 0..4usize {
            for j in 0..4usize {
                let mut s = 2 * num[i][j];
                if i > 0 {
                    s -= num[i - 1][j];
                }
                if i < 3 {
                    s -= num[i + 1][j];
                }
                assert_eq!(s, if i == j { 5 } else { 0 });
            }
        }
        let b = b_matrix(5).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                assert!((5.0 * b[(i, j)] - want[i][j] as f64).abs() < 1e-13);
            }
        }
        // Its diagonals: 1, 2+2, 3+4+3, 4+6+6+4 over 5 = T_1..T_4 over 5.
        for k in 1..=4 {
            assert!((5.0 * lower_diagonal_sum(&b, k) - tetrahedral(k)).abs() < 1e-13);
        }
    }

    #[test]
    fn too_few_links_is_an_error() {
        assert!(c_matrix(1).is_err());
        assert!(b_exact_numerators(0).is_err());
    }
}
