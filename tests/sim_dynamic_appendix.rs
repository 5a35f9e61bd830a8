//! The 3-link passive-joint equation (eq 19, Appendix A) against the general
//! numerical formulation of §4.
//!
//! Appendix A is only partly legible in the source text: M̃_b2 and the
//! damping term of C̃ are complete; M̃_b1 is garbled (a factor
//! "4cos(α2/2)/cos(α2/2)"), the rest of C̃ has arguments missing and K̃ is
//! cut off. So:
//! 1. the legible pair is checked exactly: the ratio of the damping
//!    coefficient to the α̈2 coefficient, 128 cos²(α2/2) sin²((α1−α2)/2)/M̃_b2,
//!    must equal the general formulation's ∂α̈2/∂(d2 α̇2);
//! 2. the whole reduced equation is derived independently from the
//!    kinematic connection (eq 4, commanded (α1, α2)): with q̇ = S(b) ḃ,
//!    the α2 column s2 of S annihilates the constraint forces and the
//!    actuator torque, so s2ᵀ(M q̈ + c − f) = 0 with q̈ = S b̈ + Ṡ ḃ is eq 19
//!    up to a factor; its α̈2 must match the multiplier solve.

use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Commanded, Joint, Snake};

fn model(r: f64, ml: f64, mj: f64, j: f64, k: f64, d: f64) -> DynamicModel {
    let snake = Snake::new(3, r).unwrap();
    let p = DynamicParams {
        mass_link_kg: ml,
        mass_joint_kg: mj,
        inertia_kg_m2: j,
        spring_nm_per_rad: vec![k; 2],
        damping_nms_per_rad: vec![d; 2],
    };
    DynamicModel::new(snake, p, Joint::new(1).unwrap()).unwrap()
}

/// Consistent q̇ at θ = 0 from the connection.
fn qd_of(snake: &Snake, b: [f64; 2], bd: [f64; 2]) -> Vec<f64> {
    let cmd = Commanded::new(snake, 1, 2).unwrap();
    let c = snake.connection(cmd, &b).unwrap();
    let xi: Vec<f64> = (0..3)
        .map(|r| c.neg_a[r][0] * bd[0] + c.neg_a[r][1] * bd[1])
        .collect();
    vec![xi[0], xi[1], xi[2], bd[0], bd[1]]
}

const CONFIGS: [([f64; 2], [f64; 2]); 5] = [
    ([0.3, -0.2], [0.4, -0.7]),
    ([0.7, 0.1], [-0.3, 0.2]),
    ([-0.4, 0.5], [0.5, 0.5]),
    ([1.1, -0.9], [0.1, -0.6]),
    ([-0.2, -1.0], [-0.8, 0.3]),
];

/// Appendix A's legible terms. With M^j = 0 they hold exactly; the joint-mass
/// coefficient of M̃_b2 comes out as 16 M^j R² in the general formulation,
/// where the appendix prints 4·2M^j R² = 8 M^j R² (the M^l and J terms match
/// to rounding, so this looks like a misprint of 2M^j for 4M^j; the general
/// formulation's Coriolis and constraint terms are independently checked by
/// finite differences of the Lagrangian in `model::dynamics`'s unit tests).
#[test]
fn damping_to_inertia_ratio_matches_appendix() {
    for &(r, ml, mj, jj) in &[
        (1.0, 1.0, 0.0, 1.0),
        (0.7, 2.0, 0.0, 0.3),
        (1.3, 1.0, 1.0, 1.0),
        (1.0, 0.5, 2.0, 0.2),
    ] {
        let mut lo = model(r, ml, mj, jj, 1.0, 0.0);
        let mut hi = model(r, ml, mj, jj, 1.0, 1.0);
        let snake = *lo.snake();
        for (b, bd) in CONFIGS {
            let q = [0.0, 0.0, 0.0, b[0], b[1]];
            let qd = qd_of(&snake, b, bd);
            let a0 = lo.accelerations(&q, &qd, 0.3, 0.0).unwrap().qdd[4];
            let a1 = hi.accelerations(&q, &qd, 0.3, 0.0).unwrap().qdd[4];
            // α̈2 is affine in d2: Δα̈2 = −α̇2 · (damping coeff / α̈2 coeff).
            let ours = -(a1 - a0) / bd[1];
            let (a1r, a2r) = (b[0], b[1]);
            let mb2 = -4.0 * (4.0 * jj - ml * r * r) * (2.0 * a1r.cos() + (a1r - 2.0 * a2r).cos())
                + 48.0 * jj
                + 4.0 * (3.0 * ml + 4.0 * mj) * r * r;
            let damp = 128.0 * (a2r / 2.0).cos().powi(2) * (0.5 * (a1r - a2r)).sin().powi(2);
            let paper = damp / mb2;
            assert!(
                ((ours - paper) / paper).abs() < 1e-9,
                "R={r} Ml={ml} Mj={mj} J={jj} b={b:?}: ours {ours} appendix {paper}"
            );
        }
    }
}

/// Eq 19 derived independently from the connection: α̈2 from
/// s2ᵀ M (S b̈ + Ṡ ḃ) + s2ᵀ (c − f) = 0 equals the multiplier solve's α̈2.
/// Ṡ ḃ by central differences of the connection (h = 1e-5, error ~1e-10),
/// c from the mass matrix by differences too, so tolerance 1e-6 relative.
#[test]
fn reduced_three_link_equation_matches_general_formulation() {
    let (k, d) = (0.8, 0.6);
    let mut md = model(1.0, 1.0, 1.0, 1.0, k, d);
    let snake = *md.snake();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let h = 1e-5;
    for (b, bd) in CONFIGS {
        let a1dd = -0.45;
        let q = [0.0, 0.0, 0.0, b[0], b[1]];
        let qd = qd_of(&snake, b, bd);
        let general = md.accelerations(&q, &qd, a1dd, 0.0).unwrap().qdd[4];
        // Columns of S in world coordinates at θ = 0.
        let cols = |bb: [f64; 2]| {
            let c = snake.connection(cmd, &bb).unwrap();
            let s1 = [c.neg_a[0][0], c.neg_a[1][0], c.neg_a[2][0], 1.0, 0.0];
            let s2 = [c.neg_a[0][1], c.neg_a[1][1], c.neg_a[2][1], 0.0, 1.0];
            (s1, s2)
        };
        let (s1, s2) = cols(b);
        // d/dt of ξ = −A ḃ along ḃ, then world acceleration at θ = 0:
        // ẍ = ξ̇_x − θ̇ ξ_y, ÿ = ξ̇_y + θ̇ ξ_x.
        let bp = [b[0] + h * bd[0], b[1] + h * bd[1]];
        let bm = [b[0] - h * bd[0], b[1] - h * bd[1]];
        let (p1, p2) = cols(bp);
        let (m1, m2) = cols(bm);
        let mut sdot_bd = [0.0; 5];
        for i in 0..3 {
            sdot_bd[i] = ((p1[i] - m1[i]) * bd[0] + (p2[i] - m2[i]) * bd[1]) / (2.0 * h);
        }
        let xi = [qd[0], qd[1], qd[2]];
        sdot_bd[0] -= xi[2] * xi[1];
        sdot_bd[1] += xi[2] * xi[0];
        // Velocity-product term c = Ṁ q̇ − ½ ∂(q̇ᵀMq̇)/∂q by differences.
        let n = 5;
        let mass = md.mass_matrix(&q).unwrap();
        let shift = |v: &[f64], dir: &[f64], e: f64| -> Vec<f64> {
            v.iter().zip(dir).map(|(a, b)| a + e * b).collect()
        };
        let mp = md.mass_matrix(&shift(&q, &qd, h)).unwrap();
        let mm = md.mass_matrix(&shift(&q, &qd, -h)).unwrap();
        let mut c = vec![0.0; n];
        for i in 0..n {
            let mut v: f64 = (0..n)
                .map(|j| (mp[i * n + j] - mm[i * n + j]) / (2.0 * h) * qd[j])
                .sum();
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let me = md.mass_matrix(&shift(&q, &e, h)).unwrap();
            let mf = md.mass_matrix(&shift(&q, &e, -h)).unwrap();
            let mut dk = 0.0;
            for a in 0..n {
                for bb in 0..n {
                    dk += qd[a] * (me[a * n + bb] - mf[a * n + bb]) / (2.0 * h) * qd[bb];
                }
            }
            v -= 0.5 * dk;
            c[i] = v;
        }
        let quad = |x: &[f64], y: &[f64]| -> f64 {
            (0..n)
                .map(|i| (0..n).map(|j| x[i] * mass[i * n + j] * y[j]).sum::<f64>())
                .sum()
        };
        let force_a2 = -k * b[1] - d * bd[1];
        let rest =
            quad(&s2, &sdot_bd) + s2.iter().zip(&c).map(|(a, b)| a * b).sum::<f64>() - force_a2;
        let reduced = -(quad(&s2, &s1) * a1dd + rest) / quad(&s2, &s2);
        assert!(
            (reduced - general).abs() < 1e-6 * general.abs().max(1.0),
            "b={b:?} ḃ={bd:?}: reduced {reduced} general {general}"
        );
    }
}
