//! k_δ three ways, Props 1–3 and the B₄ example of the serpentine supplement
//! (Sec. I).

// Tests index several arrays in step.
#![allow(clippy::needless_range_loop)]

use snakephase::serpentine::kdelta::*;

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
