//! The general constraint solve against the paper's closed forms (eqs 9, 12,
//! 13), the chained form of eq 5, and the exactness of the dual derivatives.

#![allow(clippy::needless_range_loop)]

/// Closed forms of Dear et al., IJRR 2020 (eqs 9, 12, 13): test oracles for
/// the general constraint solve in `model::kinematics`, which stays the
/// source of truth.
mod closed_forms {
    /// Body connection of the 3-link robot, eq 9: ξ = −A (α̇_1, α̇_2) with rows
    /// (x, y, θ) and columns (α_1, α_2). `None` on the singular line α_1 = α_2
    /// (D = 0).
    #[must_use]
    pub(super) fn three_link_neg_a(link_length: f64, a1: f64, a2: f64) -> Option<[[f64; 2]; 3]> {
        let r = link_length;
        let d = 2.0 / r * (-a1.sin() - (a1 - a2).sin() + a2.sin());
        if d == 0.0 {
            return None;
        }
        Some([
            [(a1.cos() + (a1 - a2).cos()) / d, (1.0 + a1.cos()) / d],
            [0.0, 0.0],
            [
                2.0 / r * (a1.sin() + (a1 - a2).sin()) / d,
                2.0 / r * a1.sin() / d,
            ],
        ])
    }

    /// Passive joint α_{i+2} after two adjacent commanded joints α_i, α_{i+1},
    /// eq 12: α̇_{i+2} = J (α̇_i, α̇_{i+1}). The same expression holds for
    /// α_{i−1} by symmetry of the chain.
    #[must_use]
    pub(super) fn passive_after_adjacent(ai: f64, ai1: f64, ai2: f64) -> [f64; 2] {
        let pre = (0.5 * ai2).cos() / (0.5 * (ai - ai1)).sin();
        [
            pre * (0.5 * (ai1 - ai2)).sin() / (0.5 * ai).cos(),
            -pre * (0.5 * (ai - 2.0 * ai1 + ai2)).sin() / (0.5 * ai1).cos(),
        ]
    }

    /// Passive joint α_i between two commanded joints α_{i−1}, α_{i+1}, eq 13:
    /// α̇_i = J (α̇_{i−1}, α̇_{i+1}). Singular where α_i = ½(α_{i−1} + α_{i+1}).
    #[must_use]
    pub(super) fn passive_between(a_prev: f64, ai: f64, a_next: f64) -> [f64; 2] {
        let pre = (0.5 * ai).cos() / (0.5 * (a_prev - 2.0 * ai + a_next)).sin();
        [
            pre * (0.5 * (ai - a_next)).sin() / (0.5 * a_prev).cos(),
            pre * (0.5 * (ai - a_prev)).sin() / (0.5 * a_next).cos(),
        ]
    }
}

use crate::model::{Commanded, ConnectionCurl, ConnectionWork, ModelError, Snake};
use closed_forms::{passive_after_adjacent, passive_between, three_link_neg_a};

/// Small deterministic generator so the random configurations are the same
/// on every run.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn angles(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-2.5, 2.5)).collect()
    }
}

/// Every sampling loop must reach its quota (a loop that silently tests
/// nothing would pass).
fn _attempt_done(tested: usize) -> bool {
    [50, 300, 500].contains(&tested)
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-3)
}

#[test]
fn three_link_matches_eq9() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for &r in &[1.0, 0.15, 2.5] {
        let snake = Snake::new(3, r).unwrap();
        let cmd = Commanded::new(&snake, 1, 2).unwrap();
        let mut tested = 0;
        for _attempt in 0..100_000 {
            if tested == 500 {
                break;
            }
            let b = rng.angles(2);
            let Some(closed) = three_link_neg_a(r, b[0], b[1]) else {
                continue;
            };
            let Ok(c) = snake.connection(cmd, &b) else {
                continue;
            };
            if c.det_normalized.abs() < 1e-3 {
                continue;
            }
            for row in 0..3 {
                for col in 0..2 {
                    let (g, e) = (c.neg_a[row][col], closed[row][col]);
                    assert!(
                        rel_err(g, e) < 1e-10,
                        "row {row} col {col} at {b:?}: {g} vs {e}"
                    );
                }
            }
            tested += 1;
        }
        assert!(
            tested > 0 && _attempt_done(tested),
            "too few non-singular samples: {tested}"
        );
    }
}

#[test]
fn adjacent_passive_matches_eq12() {
    let mut rng = Rng(12345);
    // (links, i): commanded (i, i+1), passive i+2; the rest of the chain is
    // random too, which eq 5 says must not matter.
    for &(m, i) in &[(4usize, 1usize), (6, 2), (8, 5)] {
        let snake = Snake::new(m, 1.0).unwrap();
        let cmd = Commanded::new(&snake, i, i + 1).unwrap();
        let mut tested = 0;
        for _attempt in 0..100_000 {
            if tested == 300 {
                break;
            }
            let b = rng.angles(m - 1);
            let Ok(c) = snake.connection(cmd, &b) else {
                continue;
            };
            if c.det_normalized.abs() < 1e-3 {
                continue;
            }
            let k = c.passive.iter().position(|&p| p == i + 1).unwrap();
            let e = passive_after_adjacent(b[i - 1], b[i], b[i + 1]);
            for col in 0..2 {
                assert!(
                    rel_err(c.jac[k][col], e[col]) < 1e-10,
                    "m={m} i={i} col {col}: {} vs {}",
                    c.jac[k][col],
                    e[col]
                );
            }
            tested += 1;
        }
        assert!(
            tested > 0 && _attempt_done(tested),
            "too few non-singular samples: {tested}"
        );
    }
}

#[test]
fn between_passive_matches_eq13() {
    let mut rng = Rng(777);
    for &(m, i) in &[(4usize, 2usize), (7, 4)] {
        let snake = Snake::new(m, 1.0).unwrap();
        let cmd = Commanded::new(&snake, i - 1, i + 1).unwrap();
        let mut tested = 0;
        for _attempt in 0..100_000 {
            if tested == 300 {
                break;
            }
            let b = rng.angles(m - 1);
            let Ok(c) = snake.connection(cmd, &b) else {
                continue;
            };
            if c.det_normalized.abs() < 1e-3 {
                continue;
            }
            let k = c.passive.iter().position(|&p| p == i - 1).unwrap();
            let e = passive_between(b[i - 2], b[i - 1], b[i]);
            for col in 0..2 {
                assert!(
                    rel_err(c.jac[k][col], e[col]) < 1e-10,
                    "m={m} i={i} col {col}: {} vs {}",
                    c.jac[k][col],
                    e[col]
                );
            }
            tested += 1;
        }
        assert!(
            tested > 0 && _attempt_done(tested),
            "too few non-singular samples: {tested}"
        );
    }
}

/// Eq 5: the row of passive joint k depends only on the joints between k and
/// the farther commanded joint (k < i: α_k..α_j; k > j: α_i..α_k;
/// i < k < j: α_i..α_j). Changing any joint outside that span leaves it.
#[test]
fn chained_form_of_eq5() {
    let mut rng = Rng(4242);
    let m = 9;
    let snake = Snake::new(m, 1.0).unwrap();
    for &(i, j) in &[(1usize, 2usize), (3, 4), (3, 6), (7, 8), (2, 7)] {
        let cmd = Commanded::new(&snake, i, j).unwrap();
        for _ in 0..40 {
            let b = rng.angles(m - 1);
            let Ok(base) = snake.connection(cmd, &b) else {
                continue;
            };
            if base.det_normalized.abs() < 1e-3 {
                continue;
            }
            for (row, &p) in base.passive.iter().enumerate() {
                let k = p + 1; // 1-based
                let span = if k < i {
                    k..=j
                } else if k > j {
                    i..=k
                } else {
                    i..=j
                };
                for l in 1..m {
                    if span.contains(&l) {
                        continue;
                    }
                    let mut b2 = b.clone();
                    b2[l - 1] += rng.uniform(-0.5, 0.5);
                    let Ok(moved) = snake.connection(cmd, &b2) else {
                        continue;
                    };
                    if moved.det_normalized.abs() < 1e-3 {
                        continue;
                    }
                    for col in 0..2 {
                        let (x, y) = (base.jac[row][col], moved.jac[row][col]);
                        assert!(
                            rel_err(y, x) < 1e-9,
                            "({i},{j}) joint a{k} changed with a{l}: {x} vs {y}"
                        );
                    }
                }
            }
        }
    }
}

/// The curls from the dual numbers agree with a central difference of the
/// solved connection (here in a test only; the engine never differences).
#[test]
fn curls_match_central_differences() {
    let mut rng = Rng(99);
    for &(m, i, j) in &[(3usize, 1usize, 2usize), (5, 1, 2), (6, 2, 4)] {
        let snake = Snake::new(m, 1.0).unwrap();
        let cmd = Commanded::new(&snake, i, j).unwrap();
        let mut tested = 0;
        for _attempt in 0..100_000 {
            if tested == 50 {
                break;
            }
            let b = rng.angles(m - 1);
            let Ok(c) = snake.connection_curl(cmd, &b) else {
                continue;
            };
            if c.connection.det_normalized.abs() < 1e-2 {
                continue;
            }
            let h = 1e-5;
            let at = |di: f64, dj: f64| {
                let mut b2 = b.clone();
                b2[i - 1] += di;
                b2[j - 1] += dj;
                snake.connection(cmd, &b2).unwrap()
            };
            let (ip, im, jp, jm) = (at(h, 0.0), at(-h, 0.0), at(0.0, h), at(0.0, -h));
            for r in 0..3 {
                let fd = (ip.neg_a[r][1] - im.neg_a[r][1]) / (2.0 * h)
                    - (jp.neg_a[r][0] - jm.neg_a[r][0]) / (2.0 * h);
                assert!(
                    (fd - c.d_neg_a[r]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "row {r}: {fd} vs {}",
                    c.d_neg_a[r]
                );
            }
            for p in 0..c.d_jac.len() {
                let fd = (ip.jac[p][1] - im.jac[p][1]) / (2.0 * h)
                    - (jp.jac[p][0] - jm.jac[p][0]) / (2.0 * h);
                assert!(
                    (fd - c.d_jac[p]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "passive {p}: {fd} vs {}",
                    c.d_jac[p]
                );
            }
            tested += 1;
        }
        assert!(
            tested > 0 && _attempt_done(tested),
            "too few non-singular samples: {tested}"
        );
    }
}

/// Fig 4's claim: dA_x > 0 everywhere for the 3-link robot; dA_θ is
/// anti-symmetric about α_1 = −α_2; dA_y = 0.
#[test]
fn three_link_height_function_signs() {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let n = 41;
    for ix in 0..n {
        for iy in 0..n {
            let a1 = -2.5 + 5.0 * ix as f64 / (n - 1) as f64 + 1e-3;
            let a2 = -2.5 + 5.0 * iy as f64 / (n - 1) as f64;
            let Ok(c) = snake.connection_curl(cmd, &[a1, a2]) else {
                continue;
            };
            if c.connection.det_normalized.abs() < 1e-6 {
                continue;
            }
            assert!(
                c.d_neg_a[0] > 0.0,
                "dA_x = {} at ({a1}, {a2})",
                c.d_neg_a[0]
            );
            assert!(c.d_neg_a[1].abs() < 1e-9);
            let mirror = snake.connection_curl(cmd, &[-a2, -a1]).unwrap();
            assert!((c.d_neg_a[2] + mirror.d_neg_a[2]).abs() < 1e-8 * (1.0 + c.d_neg_a[2].abs()));
        }
    }
}

/// Fig 5's claim: the Jacobian exterior derivative of α_{i+2} at
/// α_{i+2} = π − ε is positive everywhere.
#[test]
fn fig5_jacobian_curl_is_positive() {
    let snake = Snake::new(4, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let n = 31;
    let a3 = std::f64::consts::PI - 0.01;
    for ix in 0..n {
        for iy in 0..n {
            let a1 = -2.5 + 5.0 * ix as f64 / (n - 1) as f64 + 1e-3;
            let a2 = -2.5 + 5.0 * iy as f64 / (n - 1) as f64;
            let Ok(c) = snake.connection_curl(cmd, &[a1, a2, a3]) else {
                continue;
            };
            if c.connection.det_normalized.abs() < 1e-6 {
                continue;
            }
            assert!(c.d_jac[0] > 0.0, "dJ_3 = {} at ({a1}, {a2})", c.d_jac[0]);
        }
    }
}

/// The plain-value solve (`connection`) and the dual one (`connection_curl`)
/// run the same generic code: their values agree bitwise.
#[test]
fn plain_and_dual_paths_agree_bitwise() {
    let mut rng = Rng(31337);
    let snake = Snake::new(7, 0.8).unwrap();
    let cmd = Commanded::new(&snake, 2, 4).unwrap();
    for _ in 0..200 {
        let b = rng.angles(6);
        match (snake.connection(cmd, &b), snake.connection_curl(cmd, &b)) {
            (Ok(a), Ok(c)) => assert_eq!(a, c.connection),
            (Err(a), Err(c)) => assert_eq!(a, c),
            (a, c) => panic!(
                "paths disagree at {b:?}: {a:?} vs {:?}",
                c.map(|c| c.connection)
            ),
        }
    }
}

/// The reused-buffer solve gives bit for bit the allocating one, with one
/// work area carried across link counts, commanded pairs and singular or
/// wrong-length inputs.
#[test]
fn reused_buffers_agree_bitwise() {
    let mut rng = Rng(4242);
    let mut work = ConnectionWork::default();
    for (links, i, j) in [(3, 1, 2), (7, 2, 4), (12, 1, 11), (5, 4, 2)] {
        let snake = Snake::new(links, 0.8).unwrap();
        let cmd = Commanded::new(&snake, i, j).unwrap();
        for k in 0..100 {
            let b = if k == 0 {
                vec![0.0; links - 1]
            } else {
                rng.angles(links - 1)
            };
            let fresh = snake.connection(cmd, &b);
            let reused = snake.connection_with(cmd, &b, &mut work).cloned();
            assert_eq!(fresh, reused, "m = {links} at {b:?}");
        }
        let short = vec![0.1; links - 2];
        assert_eq!(
            snake.connection(cmd, &short),
            snake.connection_with(cmd, &short, &mut work).cloned()
        );
    }
}

/// The se(2) bracket is the commutator û v̂ − v̂ û of the twists
/// ξ̂ = [[0, −θ, x], [θ, 0, y], [0, 0, 0]].
#[test]
fn se2_bracket_is_the_twist_commutator() {
    use crate::model::kinematics::se2_bracket;
    let hat = |u: [f64; 3]| [[0.0, -u[2], u[0]], [u[2], 0.0, u[1]], [0.0, 0.0, 0.0]];
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    let (u, v) = ([0.3, -1.2, 0.7], [-0.4, 0.9, 1.6]);
    let (uv, vu) = (mul(hat(u), hat(v)), mul(hat(v), hat(u)));
    let b = se2_bracket(u, v);
    let want = [
        uv[0][2] - vu[0][2],
        uv[1][2] - vu[1][2],
        uv[1][0] - vu[1][0],
    ];
    for k in 0..3 {
        assert!((b[k] - want[k]).abs() < 1e-15, "{b:?} vs {want:?}");
    }
    let r = se2_bracket(v, u);
    assert!((0..3).all(|k| r[k] == -b[k]));
}

/// D(−A) = d(−A) + [X₁, X₂]: the θ row is dA_θ, and for the 3-link robot
/// the y row (dA_y = 0) is the bracket θ₁x₂ − θ₂x₁ of the columns.
#[test]
fn total_curl_adds_the_column_bracket() {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let c = snake.connection_curl(cmd, &[0.5, -0.3]).unwrap();
    let t = c.total_curl();
    let a = c.connection.neg_a;
    assert_eq!(t[0], c.d_neg_a[0]);
    assert_eq!(t[2], c.d_neg_a[2]);
    assert!((t[1] - (a[2][0] * a[0][1] - a[2][1] * a[0][0])).abs() < 1e-15);
    assert!(t[1].abs() > 0.1);
}

/// Largest |a − b| over the entries of two connections with curls,
/// relative to the largest |entry| of `b` of the same kind (connection,
/// Jacobian, curls; at least 1) and to 1 for the determinant.
fn curl_diff(a: &ConnectionCurl, b: &ConnectionCurl) -> f64 {
    let (ca, cb) = (&a.connection, &b.connection);
    assert_eq!(ca.passive, cb.passive);
    let mut pairs: Vec<(f64, f64)> = Vec::new();
    for r in 0..3 {
        for c in 0..2 {
            pairs.push((ca.neg_a[r][c], cb.neg_a[r][c]));
        }
    }
    for (ja, jb) in ca.jac.iter().zip(&cb.jac) {
        pairs.push((ja[0], jb[0]));
        pairs.push((ja[1], jb[1]));
    }
    let mut worst = 0.0f64;
    for (x, y) in [
        (&a.d_neg_a[..], &b.d_neg_a[..]),
        (&a.d_jac[..], &b.d_jac[..]),
    ] {
        let scale = y.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        for (u, v) in x.iter().zip(y) {
            worst = worst.max((u - v).abs() / scale);
        }
    }
    let scale = pairs.iter().fold(1.0f64, |s, &(_, y)| s.max(y.abs()));
    pairs.iter().map(|&(x, y)| (x - y).abs() / scale).fold(
        worst.max((ca.det_normalized - cb.det_normalized).abs()),
        f64::max,
    )
}

/// The chained O(m) solve against the dense m×m LU for m = 3..32, random
/// shapes and link lengths, and every commanded pair up to m = 9 (adjacent,
/// non-adjacent, either order), a spread of pairs above: connection,
/// Jacobian and curls agree to ~1e-13 of their largest entry for m ≤ 16 and
/// ~1e-11 above (where the solutions reach hundreds and the systems are
/// ill-conditioned), the normalised determinant to the same relative
/// accuracy, and both flag the same singular points.
#[test]
fn chained_solve_matches_dense_lu() {
    let mut rng = Rng(0x5eed_c4a1);
    let mut worst = 0.0f64;
    let mut compared = 0;
    for m in 3..=32 {
        let r = rng.uniform(0.2, 2.0);
        let snake = Snake::new(m, r).unwrap();
        let mut pairs = Vec::new();
        for i in 1..m {
            for j in 1..m {
                if i != j && (m <= 9 || (i * 7 + j * 3 + m) % 23 == 0 || (i, j) == (1, m - 1)) {
                    pairs.push((i, j));
                }
            }
        }
        let shapes = if m <= 9 { 3 } else { 8 };
        for (i, j) in pairs {
            let cmd = Commanded::new(&snake, i, j).unwrap();
            for _ in 0..shapes {
                // Long robots curled at random have Hadamard ratios far
                // below 1e-14; gentler random shapes keep them measurable.
                let spread = if m <= 9 { 1.0 } else { 0.5 };
                let b: Vec<f64> = rng.angles(m - 1).iter().map(|a| a * spread).collect();
                let (fast, dense) = (
                    snake.connection_curl(cmd, &b),
                    snake.connection_curl_dense(cmd, &b),
                );
                match (fast, dense) {
                    (Ok(f), Ok(d)) => {
                        let e = curl_diff(&f, &d);
                        let det = d.connection.det_normalized;
                        let det_rel = (f.connection.det_normalized - det).abs() / det.abs();
                        assert!(
                            e < 1e-10 && det_rel < 1e-10,
                            "m {m} ({i},{j}) at {b:?}: {e:.3e}, det {det_rel:.3e}\n{f:?}\n{d:?}"
                        );
                        worst = worst.max(e);
                        compared += 1;
                    }
                    (Err(_), Err(_)) => {}
                    (f, d) => {
                        let det = |x: &Result<ConnectionCurl, ModelError>| match x {
                            Ok(c) => c.connection.det_normalized,
                            Err(ModelError::Singular { det_normalized }) => *det_normalized,
                            Err(e) => panic!("{e}"),
                        };
                        // Only at the singularity threshold may the two differ.
                        assert!(
                            det(&d).abs() < 1e-9,
                            "m {m} ({i},{j}) at {b:?}: {f:?} vs {d:?}"
                        );
                    }
                }
            }
        }
    }
    eprintln!("chained vs dense: worst {worst:.2e} over {compared} configurations");
    assert!(
        worst < 1e-10 && compared > 3000,
        "worst {worst:.2e}, {compared} compared"
    );
}

/// The constraint residual of eq 3 taken in one pass over the chain is the
/// largest |row| of ω_ξ ξ + ω_b ḃ from the Pfaffian matrices themselves,
/// for random angles and rates (slipping ones, far from zero) up to 12 links.
#[test]
fn chain_residual_is_the_pfaffians() {
    use crate::model::kinematics::{pfaffian, Geometry};
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for m in 3..=12 {
        for _ in 0..20 {
            let b: Vec<f64> = (0..m - 1).map(|_| 2.5 * rnd()).collect();
            let rates: Vec<f64> = (0..m - 1).map(|_| rnd()).collect();
            let xi = [rnd(), rnd(), rnd()];
            let (w_xi, w_b) = pfaffian(0.7, &b);
            let want = (0..m)
                .map(|k| {
                    let r: f64 = (0..3).map(|c| w_xi[k][c] * xi[c]).sum::<f64>()
                        + (0..m - 1).map(|l| w_b[k][l] * rates[l]).sum::<f64>();
                    r.abs()
                })
                .fold(0.0f64, f64::max);
            let got = Geometry::<f64>::new(0.7, None, &b).constraint_residual(xi, &rates);
            assert!(
                (got - want).abs() <= 1e-13 * want.max(1.0),
                "m {m}: {got} vs {want}"
            );
        }
    }
}

/// One set of buffers reused over random configurations, link counts and
/// commanded pairs gives the curls and connections of fresh solves bit for
/// bit, and the same errors (singular, wrong joint count).
#[test]
fn reused_buffers_give_fresh_solves() {
    use crate::model::CurlWork;
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let (mut curl_work, mut conn_work) = (CurlWork::default(), ConnectionWork::default());
    for round in 0..120 {
        let m = 3 + round % 8;
        let snake = Snake::new(m, 1.0).unwrap();
        let i = 1 + round % (m - 1);
        let j = 1 + (round / 3 + 1 + i) % (m - 1);
        let Ok(cmd) = Commanded::new(&snake, i, j) else {
            continue;
        };
        let b: Vec<f64> = (0..m - 1).map(|_| 3.0 * rnd()).collect();
        let fresh = snake.connection_curl(cmd, &b);
        let reused = snake.connection_curl_with(cmd, &b, &mut curl_work).cloned();
        assert_eq!(format!("{fresh:?}"), format!("{reused:?}"), "m {m} {b:?}");
        let fresh = snake.connection(cmd, &b);
        let reused = snake.connection_with(cmd, &b, &mut conn_work).cloned();
        assert_eq!(format!("{fresh:?}"), format!("{reused:?}"));
    }
    let snake = Snake::new(4, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    assert!(matches!(
        snake.connection_curl_with(cmd, &[0.1], &mut curl_work),
        Err(ModelError::WrongJointCount { .. })
    ));
}
