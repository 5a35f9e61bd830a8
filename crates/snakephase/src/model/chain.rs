//! The O(m) chained solve of the constraint system of eq 3.
//!
//! Row k of M x = w involves the body twist ξ and the rates of joints
//! 0..k−1 only, and joint k−1 first appears in row k with coefficient
//! ω_b[k, k−1] = u_k · (p_k − q_{k−1}) = R/2 (the chained structure of eq 5,
//! Dear et al., IJRR 2020). A forward sweep over the links therefore
//! expresses every passive rate as an affine function of ξ,
//! ḃ_l = g_l · ξ + f_l, from the row where it first appears; the three rows
//! in which no passive rate appears (row 0 and the rows just after the two
//! commanded joints) form the 3×3 Schur complement S ξ = r, solved by the
//! partial-pivot [`Lu`]. The sums Σ_{l<k} ω_b[k, l] y_l are carried as
//! D_k = Σ_{l<k} (p_k − q_l) y_l, Y_k = Σ_{l<k} y_l, with
//! D_{k+1} = D_k + (p_{k+1} − p_k) Y_k + (p_{k+1} − q_k) y_k, so a row costs
//! O(1) and the solve O(m).
//!
//! The row norms of the row-normalised system (its determinant is the
//! Hadamard ratio, and its pivots are the singularity test) come from the
//! second moments T_k = Σ (p_k − q_l)(p_k − q_l)ᵀ over the passive l < k,
//! carried the same way: ‖row k‖² = ‖ω_ξ[k]‖² + u_kᵀ T_k u_k.
//!
//! Determinant: with the rows reordered as (Schur rows, passive rows) M is
//! block [[A, B], [C, L]] with L lower triangular (diagonal ω_b[l+1, l]),
//! so det M = σ · Π_l ω_b[l+1, l] · det S, σ the sign of the row
//! permutation, and the normalised determinant multiplies by Π_k 1/‖row k‖.
//!
//! `shaders/field_pass.wgsl` (through `src/gpu/field_codegen.rs`) is the GPU
//! twin and performs the same operations in the same order.

use super::dual::Scalar;
use super::kinematics::{Geometry, Lu};

/// Plain values of a 2-vector of `T`.
fn v2<T: Scalar>(a: [T; 2]) -> [f64; 2] {
    [a[0].value(), a[1].value()]
}

/// ω_ξ[k] (eq 3) as plain values.
fn omega_xi<T: Scalar>(geo: &Geometry<T>, k: usize) -> [f64; 3] {
    let u = v2(geo.dir[k]);
    let p = v2(geo.centre[k]);
    [-u[1], u[0], u[0] * p[0] + u[1] * p[1]]
}

/// One solved column: the body twist ξ and every joint's rate.
pub(crate) type Column = ([f64; 3], Vec<f64>);

/// The factorised chain at one configuration: what a solve for any
/// right-hand side reuses.
#[derive(Clone, Debug)]
pub(crate) struct Chain {
    /// 0-based commanded joints.
    ci: usize,
    cj: usize,
    /// Per joint: the coefficients g_l of ξ in its rate (zero for the
    /// commanded joints).
    g: Vec<[f64; 3]>,
    /// 1/‖row‖ of the three Schur rows (links 0, min(ci, cj) + 1,
    /// max(ci, cj) + 1).
    scale3: [f64; 3],
    /// Partial-pivot LU of the row-normalised Schur complement.
    schur: Lu,
    /// Normalised determinant of M.
    det: f64,
    /// Smallest |pivot| of the row-normalised elimination.
    min_pivot: f64,
}

/// One forward sweep for N columns: `inject(k)` is row k's own part (the
/// ξ coefficients or −w_k), `rates` the columns of the commanded joints'
/// rates. Fills `y` (per joint) and returns the three Schur rows.
fn sweep<T: Scalar, const N: usize>(
    geo: &Geometry<T>,
    (ci, cj): (usize, usize),
    inject: impl Fn(usize) -> [f64; N],
    rates: [[f64; N]; 2],
    y: &mut [[f64; N]],
) -> [[f64; N]; 3] {
    let mut d = [[0.0; N]; 2];
    let mut ysum = [0.0; N];
    let mut schur = [inject(0), [0.0; N], [0.0; N]];
    let mut next = 1;
    for k in 1..geo.links() {
        let l = k - 1;
        let u = v2(geo.dir[k]);
        let p = v2(geo.centre[k]);
        let pp = v2(geo.centre[l]);
        let q = v2(geo.joint[l]);
        let shift = [p[0] - pp[0], p[1] - pp[1]];
        let arm = [p[0] - q[0], p[1] - q[1]];
        for n in 0..N {
            d[0][n] += shift[0] * ysum[n];
            d[1][n] += shift[1] * ysum[n];
        }
        let inj = inject(k);
        let commanded = l == ci || l == cj;
        let yl = if commanded {
            rates[usize::from(l == cj)]
        } else {
            let c = u[0] * arm[0] + u[1] * arm[1];
            std::array::from_fn(|n| -(inj[n] + u[0] * d[0][n] + u[1] * d[1][n]) / c)
        };
        for n in 0..N {
            d[0][n] += arm[0] * yl[n];
            d[1][n] += arm[1] * yl[n];
            ysum[n] += yl[n];
        }
        if commanded {
            schur[next] = std::array::from_fn(|n| inj[n] + u[0] * d[0][n] + u[1] * d[1][n]);
            next += 1;
        }
        y[l] = yl;
    }
    schur
}

/// Per link k, 1/‖row k of M‖ (0 for a zero row) into `scale` and, for
/// k ≥ 1 with joint k−1 passive, its pivot ω_b[k, k−1] into `pivot` (else 0).
fn row_scales<T: Scalar>(
    geo: &Geometry<T>,
    (ci, cj): (usize, usize),
    scale: &mut Vec<f64>,
    pivot: &mut Vec<f64>,
) {
    let m = geo.links();
    scale.clear();
    pivot.clear();
    pivot.resize(m, 0.0);
    // T = [[txx, txy], [txy, tyy]], E = Σ (p_k − q_l), count over passive l < k.
    let (mut txx, mut txy, mut tyy) = (0.0, 0.0, 0.0);
    let mut e = [0.0; 2];
    let mut count = 0.0;
    for k in 0..m {
        let u = v2(geo.dir[k]);
        if k > 0 {
            let l = k - 1;
            let p = v2(geo.centre[k]);
            let pp = v2(geo.centre[l]);
            let s = [p[0] - pp[0], p[1] - pp[1]];
            txx += 2.0 * s[0] * e[0] + count * s[0] * s[0];
            txy += s[0] * e[1] + e[0] * s[1] + count * s[0] * s[1];
            tyy += 2.0 * s[1] * e[1] + count * s[1] * s[1];
            e = [e[0] + count * s[0], e[1] + count * s[1]];
            if l != ci && l != cj {
                let q = v2(geo.joint[l]);
                let a = [p[0] - q[0], p[1] - q[1]];
                txx += a[0] * a[0];
                txy += a[0] * a[1];
                tyy += a[1] * a[1];
                e = [e[0] + a[0], e[1] + a[1]];
                count += 1.0;
                pivot[k] = u[0] * a[0] + u[1] * a[1];
            }
        }
        let w = omega_xi(geo, k);
        let norm2 = w[0] * w[0]
            + w[1] * w[1]
            + w[2] * w[2]
            + (u[0] * u[0] * txx + 2.0 * u[0] * u[1] * txy + u[1] * u[1] * tyy);
        let norm = norm2.sqrt();
        scale.push(if norm > 0.0 { 1.0 / norm } else { 0.0 });
    }
}

/// Buffers of a chain factorisation reused from one configuration to the
/// next: row scales, pivots, sweep rows, the 3×3 Schur matrix and the
/// solve's right-hand side and result.
#[derive(Clone, Debug, Default)]
pub(crate) struct ChainWork {
    scale: Vec<f64>,
    pivot: Vec<f64>,
    y: Vec<[f64; 5]>,
    /// The sweep rows of [`Chain::solve_into`].
    y1: Vec<[f64; 1]>,
    a: Vec<f64>,
    f: Vec<f64>,
    x: Vec<f64>,
}

impl Chain {
    /// A chain of no links, to be [`Chain::refill`]ed.
    pub(crate) fn empty() -> Self {
        Self {
            ci: 0,
            cj: 0,
            g: Vec::new(),
            scale3: [0.0; 3],
            schur: Lu::new(0, Vec::new()),
            det: 0.0,
            min_pivot: 0.0,
        }
    }

    /// Factorises the chain and solves the two commanded columns
    /// (ḃ_ci = 1, ḃ_cj = 0 and ḃ_ci = 0, ḃ_cj = 1) with w = 0, into this
    /// chain's, `work`'s and `cols`' buffers: per column, (ξ, every joint's
    /// rate).
    pub(crate) fn refill<T: Scalar>(
        &mut self,
        geo: &Geometry<T>,
        (ci, cj): (usize, usize),
        work: &mut ChainWork,
        cols: &mut [Column; 2],
    ) {
        let m = geo.links();
        let (lo, hi) = (ci.min(cj), ci.max(cj));
        let rows = [0, lo + 1, hi + 1];
        row_scales(geo, (ci, cj), &mut work.scale, &mut work.pivot);
        let (scale, pivot) = (&work.scale, &work.pivot);
        work.y.clear();
        work.y.resize(m - 1, [0.0; 5]);
        let schur = sweep(
            geo,
            (ci, cj),
            |k| {
                let w = omega_xi(geo, k);
                [w[0], w[1], w[2], 0.0, 0.0]
            },
            [[0.0, 0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0]],
            &mut work.y,
        );
        let scale3 = rows.map(|k| scale[k]);
        work.a.clear();
        for (r, row) in schur.iter().enumerate() {
            work.a.extend(row[..3].iter().map(|v| v * scale3[r]));
        }
        self.schur.refactor(3, &work.a);
        let mut det = self.schur.det();
        let mut min_pivot = self.schur.min_pivot();
        for k in 1..m {
            if k - 1 != ci && k - 1 != cj {
                let pk = pivot[k] * scale[k];
                det *= pk;
                min_pivot = min_pivot.min(pk.abs());
            }
        }
        if (lo + hi + 1) % 2 == 1 {
            // Sign of moving rows lo + 1 and hi + 1 to positions 1 and 2.
            det = -det;
        }
        self.ci = ci;
        self.cj = cj;
        self.g.clear();
        self.g.extend(work.y.iter().map(|v| [v[0], v[1], v[2]]));
        self.scale3 = scale3;
        self.det = det;
        self.min_pivot = min_pivot;
        for (n, col) in [3, 4].into_iter().zip(cols.iter_mut()) {
            let rhs = [0, 1, 2].map(|r| -schur[r][n] * scale3[r]);
            work.f.clear();
            work.f.extend(work.y.iter().map(|v| v[n]));
            self.finish_into(&rhs, &work.f, &mut work.x, col);
        }
    }

    /// ξ from the normalised Schur right-hand side, then every joint's rate
    /// g_l · ξ + f_l, into `col`, with `x` as the Schur solve's buffer.
    fn finish_into(&self, rhs: &[f64], f: &[f64], x: &mut Vec<f64>, col: &mut Column) {
        self.schur.solve_into(rhs, x);
        let xi = [x[0], x[1], x[2]];
        col.0 = xi;
        col.1.clear();
        col.1.extend(
            self.g
                .iter()
                .zip(f)
                .map(|(g, f)| g[0] * xi[0] + g[1] * xi[1] + g[2] * xi[2] + f),
        );
    }

    /// Normalised determinant of M (the Hadamard ratio).
    pub(crate) fn det(&self) -> f64 {
        self.det
    }

    /// Smallest |pivot| of the row-normalised elimination: the singularity
    /// test (see `SINGULAR_TOL_F64`).
    pub(crate) fn min_pivot(&self) -> f64 {
        self.min_pivot
    }

    /// Solves M x = w (commanded rates zero) into `col`: ξ and every
    /// joint's rate, in `work`'s buffers.
    pub(crate) fn solve_into<T: Scalar>(
        &self,
        geo: &Geometry<T>,
        w: &[f64],
        work: &mut ChainWork,
        col: &mut Column,
    ) {
        let y = &mut work.y1;
        y.clear();
        y.resize(geo.links() - 1, [0.0; 1]);
        let schur = sweep(geo, (self.ci, self.cj), |k| [-w[k]], [[0.0]; 2], y);
        let rhs = [0, 1, 2].map(|r| -schur[r][0] * self.scale3[r]);
        work.f.clear();
        work.f.extend(y.iter().map(|v| v[0]));
        self.finish_into(&rhs, &work.f, &mut work.x, col);
    }
}

/// The derivative parts of row k of M applied to a full solution, into `out`:
/// ρ_k = ω_ξ[k] · ξ + Σ_{l<k} ω_b[k, l] y_l, for every k (duals carry
/// ∂/∂α_i and ∂/∂α_j); its value part is the residual, ≈ 0.
pub(crate) fn residuals_into<T: Scalar>(
    geo: &Geometry<T>,
    xi: [f64; 3],
    y: &[f64],
    out: &mut Vec<T>,
) {
    let m = geo.links();
    out.clear();
    let mut d = [T::constant(0.0); 2];
    let mut ysum = 0.0;
    for k in 0..m {
        let u = geo.dir[k];
        let p = geo.centre[k];
        if k > 0 {
            let l = k - 1;
            let pp = geo.centre[l];
            let q = geo.joint[l];
            d = [
                d[0] + (p[0] - pp[0]).scale(ysum) + (p[0] - q[0]).scale(y[l]),
                d[1] + (p[1] - pp[1]).scale(ysum) + (p[1] - q[1]).scale(y[l]),
            ];
            ysum += y[l];
        }
        let e2 = u[0] * p[0] + u[1] * p[1];
        out.push(
            (-u[1]).scale(xi[0]) + u[0].scale(xi[1]) + e2.scale(xi[2]) + u[0] * d[0] + u[1] * d[1],
        );
    }
}
