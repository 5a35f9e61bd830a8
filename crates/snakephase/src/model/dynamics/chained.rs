//! The equations of motion solved through the chained structure of the
//! wheel constraints (Dear et al., IJRR 2020, eq 5: each passive joint's
//! rate follows from the links before it), in O(m²) small operations
//! instead of the dense Cholesky factorisations of the Schur complement.
//!
//! # Structure
//! Row k of W (the wheel of link k) has entries only in the pose columns
//! and the joint columns before link k, and its last entry, column 2 + k
//! (joint k), is n_k · ⊥(P_k − Q_k) = R/2: a pivot that never vanishes. So
//! W_f x = r fixes each passive coordinate from the ones before it, leaving
//! every free coordinate an affine function x_i = A_i · g + b_i of the pose
//! part g ∈ ℝ³. The two rows without a pivot of their own (link 1's wheel and
//! the wheel just after the commanded joint) are two equations E g = e on
//! the pose, whose solutions are g_p + μ n_g with n_g = E₀ × E₁ and g_p the
//! minimum-norm one. With x_p and N the images of g_p and n_g (W_f N = 0),
//! projecting M_ff x − W_fᵀ λ = h onto N gives
//!
//!   μ = Nᵀ (h − M_ff x_p) / (Nᵀ M_ff N),   x = x_p + μ N,
//!
//! and λ follows from W_fᵀ λ = M_ff x − h by back substitution over the
//! joint columns (last joint first, λ of the wheel after the commanded joint
//! kept as a parameter) and a 3 × 2 least-squares solve on the pose columns.
//!
//! Where E is close to rank 2 loss (the constraints nearly redundant) the
//! solve declines and the dense, rank-revealing one is used instead; the
//! dense solve is also the tests' oracle.

/// Smallest sin² of the angle between E's two rows for which the chained
/// solve is used; below it the dense solve (with its rank test) decides.
const MIN_SIN2: f64 = 1e-6;

/// The system of one solve: m wheels, the commanded coordinate `cc`, the
/// (m+2)² mass matrix and the m × (m+2) constraint matrix (row-major, full
/// coordinates), h (free coordinates) and r (one per wheel).
pub(super) struct Kkt<'a> {
    pub m: usize,
    pub cc: usize,
    pub mass: &'a [f64],
    pub w: &'a [f64],
    pub h: &'a [f64],
    pub r: &'a [f64],
}

/// Scratch of the solve, kept between solves (indexed by full coordinate).
#[derive(Clone, Debug, Default)]
pub(super) struct Scratch {
    /// x_i = aff[i][..3] · g + aff[i][3].
    aff: Vec<[f64; 4]>,
    /// x_p and N (0 at the commanded coordinate).
    xp: Vec<f64>,
    nv: Vec<f64>,
    /// M_ff N, and M_ff x_p then the residual M_ff x − h.
    mn: Vec<f64>,
    mxp: Vec<f64>,
    /// λ_k = lam[k][0] + lam[k][1] λ_{k*} during the back substitution.
    lam: Vec<[f64; 2]>,
}

impl Scratch {
    /// Every buffer `n` zeros long.
    fn reset(&mut self, n: usize) {
        for v in [&mut self.xp, &mut self.nv, &mut self.mn, &mut self.mxp] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.aff.clear();
        self.aff.resize(n, [0.0; 4]);
        self.lam.clear();
        self.lam.resize(n, [0.0; 2]);
    }
}

fn dot3(a: &[f64; 4], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Solves the system into `x` (full coordinates, x_cc = `cmd_value`) and,
/// if given, `lambda`; `false` where the constraints are too close to rank
/// deficient for this solve (then `x` and `lambda` hold nothing useful).
pub(super) fn solve(
    s: &Kkt<'_>,
    sc: &mut Scratch,
    cmd_value: f64,
    x: &mut Vec<f64>,
    lambda: Option<&mut Vec<f64>>,
) -> bool {
    let m = s.m;
    let (n, cc) = (m + 2, s.cc);
    let (mass, h) = (&s.mass[..n * n], &s.h[..n - 1]);
    sc.reset(n);
    let Some([g_p, n_g]) = pose_equations(m, s, &mut sc.aff) else {
        return false;
    };
    for i in 0..n {
        if i != cc {
            let a = &sc.aff[i];
            sc.xp[i] = dot3(a, g_p) + a[3];
            sc.nv[i] = dot3(a, n_g);
        }
    }
    // M_ff N and M_ff x_p, free rows (the commanded column does not enter:
    // x_p and N are 0 there).
    for i in (0..n).filter(|&i| i != cc) {
        let row = &mass[i * n..(i + 1) * n];
        let (mut a, mut b) = (0.0, 0.0);
        for j in 0..n {
            a += row[j] * sc.nv[j];
            b += row[j] * sc.xp[j];
        }
        sc.mn[i] = a;
        sc.mxp[i] = b;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..n {
        if i != cc {
            let hi = h[if i < cc { i } else { i - 1 }];
            num += sc.nv[i] * (hi - sc.mxp[i]);
            den += sc.nv[i] * sc.mn[i];
        }
    }
    if !(den > 0.0 && den.is_finite()) {
        return false;
    }
    let mu = num / den;
    x.clear();
    x.extend((0..n).map(|i| sc.xp[i] + mu * sc.nv[i]));
    x[cc] = cmd_value;
    let Some(lambda) = lambda else {
        return true;
    };
    // The residual M_ff x − h, into `mxp` (free rows).
    for i in 0..n {
        if i != cc {
            let hi = h[if i < cc { i } else { i - 1 }];
            sc.mxp[i] = sc.mxp[i] + mu * sc.mn[i] - hi;
        }
    }
    multipliers(m, s, sc, lambda)
}

/// The affine maps of every coordinate in the pose (into `aff`) and the
/// pose equations' solutions [g_p, n_g]; `None` if E is nearly rank
/// deficient.
fn pose_equations(m: usize, s: &Kkt<'_>, aff: &mut [[f64; 4]]) -> Option<[[f64; 3]; 2]> {
    let (n, cc) = (m + 2, s.cc);
    let (w, r) = (&s.w[..m * n], &s.r[..m]);
    let ks = cc - 2;
    aff[0] = [1.0, 0.0, 0.0, 0.0];
    aff[1] = [0.0, 1.0, 0.0, 0.0];
    aff[2] = [0.0, 0.0, 1.0, 0.0];
    // Row k ≥ 1 (but k*) fixes joint column 2 + k from the columns before
    // it; rows 0 and k* become the pose equations.
    let mut eq = [[0.0; 4]; 2];
    for k in 0..m {
        let p = 2 + k;
        let row = &w[k * n..(k + 1) * n];
        let mut acc = [0.0, 0.0, 0.0, r[k]];
        for c in 0..p {
            if c != cc {
                let (wc, a) = (row[c], aff[c]);
                acc = [
                    acc[0] - wc * a[0],
                    acc[1] - wc * a[1],
                    acc[2] - wc * a[2],
                    acc[3] - wc * a[3],
                ];
            }
        }
        if k == 0 || k == ks {
            // Σ w_c x_c = r_k: (wp A_p − acc[..3]) · g = acc[3] − wp b_p
            // (column p of row 0 is θ's, kept though its weight is 0).
            let wp = if k == 0 { row[p] } else { 0.0 };
            let a = aff[p];
            eq[usize::from(k != 0)] = [
                wp * a[0] - acc[0],
                wp * a[1] - acc[1],
                wp * a[2] - acc[2],
                acc[3] - wp * a[3],
            ];
        } else {
            let wp = row[p];
            aff[p] = acc.map(|v| v / wp);
        }
    }
    let [e0, e1] = eq;
    let n_g = [
        e0[1] * e1[2] - e0[2] * e1[1],
        e0[2] * e1[0] - e0[0] * e1[2],
        e0[0] * e1[1] - e0[1] * e1[0],
    ];
    let (g00, g11) = (
        dot3(&e0, [e0[0], e0[1], e0[2]]),
        dot3(&e1, [e1[0], e1[1], e1[2]]),
    );
    let g01 = dot3(&e0, [e1[0], e1[1], e1[2]]);
    let det = n_g[0] * n_g[0] + n_g[1] * n_g[1] + n_g[2] * n_g[2];
    if !(det > MIN_SIN2 * g00 * g11 && det.is_finite()) {
        return None;
    }
    // Minimum-norm g_p = Eᵀ (E Eᵀ)⁻¹ e.
    let y0 = (g11 * e0[3] - g01 * e1[3]) / det;
    let y1 = (g00 * e1[3] - g01 * e0[3]) / det;
    let g_p = [0, 1, 2].map(|i| y0 * e0[i] + y1 * e1[i]);
    Some([g_p, n_g])
}

/// λ from W_fᵀ λ = M_ff x − h (the residual in `sc.mxp`): back substitution
/// over the joint columns, then the pose columns by least squares; `false`
/// if those are degenerate.
fn multipliers(m: usize, s: &Kkt<'_>, sc: &mut Scratch, lambda: &mut Vec<f64>) -> bool {
    let n = m + 2;
    let w = &s.w[..m * n];
    let ks = s.cc - 2;
    sc.lam[ks] = [0.0, 1.0];
    for k in (1..m).rev() {
        if k == ks {
            continue;
        }
        let p = 2 + k;
        let (mut a, mut b) = (sc.mxp[p], 0.0);
        for kk in k + 1..m {
            let wc = w[kk * n + p];
            a -= wc * sc.lam[kk][0];
            b -= wc * sc.lam[kk][1];
        }
        let wp = w[k * n + p];
        sc.lam[k] = [a / wp, b / wp];
    }
    // Pose column c: w_0c λ_0 + β_c λ_{k*} = res_c − α_c.
    let (mut p00, mut p01, mut p11, mut q0, mut q1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for c in 0..3 {
        let (mut t, mut v) = (sc.mxp[c], 0.0);
        for kk in 1..m {
            let wc = w[kk * n + c];
            t -= wc * sc.lam[kk][0];
            v += wc * sc.lam[kk][1];
        }
        let u = w[c];
        p00 += u * u;
        p01 += u * v;
        p11 += v * v;
        q0 += u * t;
        q1 += v * t;
    }
    let det = p00 * p11 - p01 * p01;
    if !(det > MIN_SIN2 * p00 * p11 && det.is_finite()) {
        return false;
    }
    let l0 = (p11 * q0 - p01 * q1) / det;
    let lk = (p00 * q1 - p01 * q0) / det;
    lambda.clear();
    lambda.push(l0);
    lambda.extend(sc.lam[1..m].iter().map(|[a, b]| a + b * lk));
    true
}
