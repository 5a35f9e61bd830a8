//! The kinematic constraint system of the m-link wheeled snake and its general
//! solve for the local connection (eqs 1–4).
//!
//! Geometry is written in the body frame of link 1 (g = e by the symmetry of
//! the constraints): link k has orientation φ_k = α_1 + … + α_{k−1}, unit
//! direction u_k = (cos φ_k, sin φ_k) and centre p_k from the recursion of
//! eq 2; joint l sits at q_l = p_l + (R/2) u_l, so p_{l+1} = q_l + (R/2) u_{l+1}.
//!
//! Row k of the Pfaffian form ω_ξ ξ + ω_b ḃ = 0 (eq 3) is the no-slip condition
//! of the wheel at p_k:
//! - ω_ξ\[k\] = (−sin φ_k, cos φ_k, u_k · p_k),
//! - ω_b[k, l] = u_k · (p_k − q_l) for l < k, 0 otherwise
//!   (turning joint l moves p_k by ⊥(p_k − q_l)).
//!
//! For two commanded joints b_c = (α_i, α_j) the unknowns (ξ, ḃ_p) solve the
//! m×m system M X = −ω_b[:, c], M = [ω_ξ | ω_b[:, p]]. The first three rows of
//! X are −A (eq 4, ξ = −A ḃ_c), the rest J (ḃ_p = J ḃ_c). The derivatives
//! needed by the height functions reuse the factorisation:
//! ∂X = M⁻¹(∂rhs − ∂M · X).
//!
//! This file is the CPU source of truth; `shaders/field_pass.wgsl` is its GPU twin,
//! and the closed forms of eqs 9, 12, 13 (in the integration tests) are
//! tests of it.

use super::chain::{residuals_into, Chain, ChainWork, Column};
use super::dual::{Dual2, Scalar};
use super::{Commanded, ModelError, Snake};

/// Largest number of links the engine supports (the GPU pass sizes its
/// private arrays for it).
pub const MAX_LINKS: usize = 32;

/// Below this smallest |pivot| of the row-normalised LU (entries are at most
/// 1 in magnitude; the last pivot vanishes linearly at a singular
/// configuration) the f64 solve treats the configuration as singular.
pub const SINGULAR_TOL_F64: f64 = 1e-12;

/// The same threshold for f32 evaluations: f32 rounding of the matrix
/// entries alone is about 1e-7 relative.
pub(crate) const SINGULAR_TOL_F32: f64 = 1e-5;

/// Geometry of every link in the body frame of link 1: plain values
/// (`Geometry<f64>`) or duals in the two commanded angles (`Geometry<Dual2>`).
#[derive(Clone, Debug)]
pub struct Geometry<T> {
    /// u_k = (cos φ_k, sin φ_k) per link.
    pub dir: Vec<[T; 2]>,
    /// Link centre p_k per link.
    pub centre: Vec<[T; 2]>,
    /// Joint position q_l per joint (m − 1 entries).
    pub joint: Vec<[T; 2]>,
}

impl<T> Default for Geometry<T> {
    /// No links, to be filled.
    fn default() -> Self {
        Self {
            dir: Vec::new(),
            centre: Vec::new(),
            joint: Vec::new(),
        }
    }
}

fn dot<T: Scalar>(a: [T; 2], b: [T; 2]) -> T {
    a[0] * b[0] + a[1] * b[1]
}

impl<T: Scalar> Geometry<T> {
    /// Builds the geometry for joint angles `b_rad` (length m − 1). Joint
    /// `cmd.first` carries ∂/∂α_i, `cmd.second` carries ∂/∂α_j; every other
    /// joint is held fixed.
    #[must_use]
    pub fn new(link_length: f64, cmd: Option<Commanded>, b_rad: &[f64]) -> Self {
        let m = b_rad.len() + 1;
        let mut geo = Self {
            dir: Vec::with_capacity(m),
            centre: Vec::with_capacity(m),
            joint: Vec::with_capacity(m - 1),
        };
        geo.fill(link_length, cmd, b_rad);
        geo
    }

    /// [`Geometry::new`] into this geometry's buffers.
    pub(crate) fn fill(&mut self, link_length: f64, cmd: Option<Commanded>, b_rad: &[f64]) {
        let half = 0.5 * link_length;
        let Self { dir, centre, joint } = self;
        dir.clear();
        centre.clear();
        joint.clear();
        let mut phi = T::constant(0.0);
        let mut p = [T::constant(0.0); 2];
        let (s, c) = phi.sin_cos();
        let mut u = [c, s];
        dir.push(u);
        centre.push(p);
        for (l, &a) in b_rad.iter().enumerate() {
            let q = [p[0] + u[0].scale(half), p[1] + u[1].scale(half)];
            joint.push(q);
            let da = match cmd {
                Some(c) if c.first.index() == l => T::seeded(a, 1.0, 0.0),
                Some(c) if c.second.index() == l => T::seeded(a, 0.0, 1.0),
                _ => T::constant(a),
            };
            phi = phi + da;
            let (s, c) = phi.sin_cos();
            u = [c, s];
            p = [q[0] + u[0].scale(half), q[1] + u[1].scale(half)];
            dir.push(u);
            centre.push(p);
        }
    }

    /// Number of links.
    #[must_use]
    pub fn links(&self) -> usize {
        self.dir.len()
    }

    /// ω_ξ[k, col] for col in 0..3 (eq 3).
    #[must_use]
    pub(crate) fn omega_xi(&self, k: usize, col: usize) -> T {
        let u = self.dir[k];
        match col {
            0 => -u[1],
            1 => u[0],
            _ => dot(u, self.centre[k]),
        }
    }

    /// ω_b[k, l] (eq 3): the effect of joint l's rate on link k's wheel.
    #[must_use]
    pub(crate) fn omega_b(&self, k: usize, l: usize) -> T {
        if l >= k {
            return T::constant(0.0);
        }
        let d = [
            self.centre[k][0] - self.joint[l][0],
            self.centre[k][1] - self.joint[l][1],
        ];
        dot(self.dir[k], d)
    }
}

impl Geometry<f64> {
    /// The largest |row k| of ω_ξ ξ + ω_b ḃ (eq 3) over the links: how far
    /// body velocity `xi` and joint rates `b_rate` are from keeping every
    /// wheel from slipping. In one pass over the chain: with the running
    /// sums S_k = Σ_{l<k} ḃ_l and J_k = Σ_{l<k} ḃ_l Q_l, row k is
    /// ⊥u_k·(ξ_x, ξ_y) + u_k·((ξ_θ + S_k) C_k − J_k).
    #[must_use]
    pub(crate) fn constraint_residual(&self, xi: [f64; 3], b_rate: &[f64]) -> f64 {
        let (mut s, mut j) = (0.0, [0.0, 0.0]);
        let mut worst = 0.0f64;
        for (k, (u, c)) in self.dir.iter().zip(&self.centre).enumerate() {
            let w = xi[2] + s;
            let row = -u[1] * xi[0] + u[0] * xi[1] + dot(*u, [w * c[0] - j[0], w * c[1] - j[1]]);
            worst = worst.max(row.abs());
            if let (Some(q), Some(&r)) = (self.joint.get(k), b_rate.get(k)) {
                s += r;
                j = [j[0] + r * q[0], j[1] + r * q[1]];
            }
        }
        worst
    }
}

/// The Pfaffian matrices of eq 3 at `b_rad`: ω_ξ (m×3) and ω_b (m×(m−1)),
/// row-major.
#[must_use]
pub(crate) fn pfaffian(link_length: f64, b_rad: &[f64]) -> (Vec<[f64; 3]>, Vec<Vec<f64>>) {
    let geo = Geometry::<f64>::new(link_length, None, b_rad);
    let m = geo.links();
    let w_xi = (0..m)
        .map(|k| [0, 1, 2].map(|c| geo.omega_xi(k, c)))
        .collect();
    let w_b = (0..m)
        .map(|k| (0..m - 1).map(|l| geo.omega_b(k, l)).collect())
        .collect();
    (w_xi, w_b)
}

/// Partial-pivot LU of a dense n×n matrix stored row-major, in place.
///
/// Hand-written rather than nalgebra's so that the CPU twin performs the same
/// operations, in the same order, as the WGSL solve in `shaders/field_pass.wgsl`.
#[derive(Clone, Debug)]
pub struct Lu {
    n: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
    det: f64,
    min_pivot: f64,
}

impl Lu {
    /// Factorises `a` (row-major, n×n). Never fails: a zero pivot gives
    /// det = 0, which the caller checks before solving.
    #[must_use]
    pub fn new(n: usize, a: Vec<f64>) -> Self {
        let mut lu = Self {
            n,
            lu: a,
            perm: (0..n).collect(),
            det: 1.0,
            min_pivot: f64::INFINITY,
        };
        lu.factor();
        lu
    }

    /// [`Lu::new`] of `a` (row-major, n×n) into this factorisation's buffers.
    pub(crate) fn refactor(&mut self, n: usize, a: &[f64]) {
        self.n = n;
        self.lu.clear();
        self.lu.extend_from_slice(a);
        self.perm.clear();
        self.perm.extend(0..n);
        self.factor();
    }

    /// Factorises `self.lu` in place (identity `perm` on entry).
    fn factor(&mut self) {
        let (n, a, perm) = (self.n, &mut self.lu[..], &mut self.perm[..]);
        let (det, min_pivot) = lu_factor(n, a, perm);
        self.det = det;
        self.min_pivot = min_pivot;
    }

    /// Smallest |pivot|: the singularity test (see [`SINGULAR_TOL_F64`]).
    #[must_use]
    pub(crate) fn min_pivot(&self) -> f64 {
        self.min_pivot
    }

    /// Determinant of the factorised matrix.
    #[must_use]
    pub(crate) fn det(&self) -> f64 {
        self.det
    }

    /// Solves A x = b for one right-hand side.
    #[must_use]
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.n);
        self.solve_into(b, &mut x);
        x
    }

    /// [`Lu::solve`] into `x` (resized to n).
    pub(crate) fn solve_into(&self, b: &[f64], x: &mut Vec<f64>) {
        let n = self.n;
        x.clear();
        x.extend(self.perm.iter().map(|&p| b[p]));
        lu_substitute(n, &self.lu, x);
    }
}

/// Partial-pivot LU of the row-major n×n `a` in place, row swaps recorded
/// in `perm` (identity on entry): (determinant, smallest |pivot|).
fn lu_factor(n: usize, a: &mut [f64], perm: &mut [usize]) -> (f64, f64) {
    let a = &mut a[..n * n];
    let perm = &mut perm[..n];
    let mut det = 1.0;
    let mut min_pivot = f64::INFINITY;
    for col in 0..n {
        // Partial pivoting as a compare-and-swap sweep, as the GPU twins
        // do it: row col ends with the largest |entry| of the column.
        for r in col + 1..n {
            if a[r * n + col].abs() > a[col * n + col].abs() {
                for c in 0..n {
                    a.swap(col * n + c, r * n + c);
                }
                perm.swap(col, r);
                det = -det;
            }
        }
        let d = a[col * n + col];
        det *= d;
        min_pivot = min_pivot.min(d.abs());
        if d == 0.0 {
            continue;
        }
        for r in col + 1..n {
            let f = a[r * n + col] / d;
            a[r * n + col] = f;
            for c in col + 1..n {
                a[r * n + c] -= f * a[col * n + c];
            }
        }
    }
    (det, min_pivot)
}

/// Forward and back substitution with the factor of [`lu_factor`], in
/// place on the permuted right-hand side `x`.
fn lu_substitute(n: usize, lu: &[f64], x: &mut [f64]) {
    let lu = &lu[..n * n];
    let x = &mut x[..n];
    for r in 0..n {
        let mut s = x[r];
        for c in 0..r {
            s -= lu[r * n + c] * x[c];
        }
        x[r] = s;
    }
    for r in (0..n).rev() {
        let mut s = x[r];
        for c in r + 1..n {
            s -= lu[r * n + c] * x[c];
        }
        x[r] = s / lu[r * n + r];
    }
}

/// The local connection at one configuration (eq 4).
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// Rows (x, y, θ) of −A, columns (α_i, α_j): ξ = −A ḃ_c.
    pub neg_a: [[f64; 2]; 3],
    /// 0-based indices of the passive joints, ascending.
    pub passive: Vec<usize>,
    /// One row per passive joint: ḃ_p = J ḃ_c.
    pub jac: Vec<[f64; 2]>,
    /// Signed determinant of the row-normalised constraint matrix M: the
    /// Hadamard ratio, 0 at singular configurations, |·| ≤ 1.
    pub det_normalized: f64,
}

/// The connection together with its exterior derivatives in the commanded
/// plane (the height functions).
#[derive(Clone, Debug, PartialEq)]
pub struct ConnectionCurl {
    /// The connection itself.
    pub connection: Connection,
    /// Per row r of −A: ∂(−A)_{r,2}/∂α_i − ∂(−A)_{r,1}/∂α_j.
    pub d_neg_a: [f64; 3],
    /// Per passive joint: ∂J_{k,2}/∂α_i − ∂J_{k,1}/∂α_j.
    pub d_jac: Vec<f64>,
}

/// The se(2) bracket of two body velocities u, v = (x, y, θ):
/// [u, v] = (θ_v·y_u − θ_u·y_v, θ_u·x_v − θ_v·x_u, 0), the matrix
/// commutator û v̂ − v̂ û of their twists (ξ̂ = [[0, −θ, x], [θ, 0, y], [0, 0, 0]]),
/// which is also the Lie bracket of the left-invariant vector fields g ξ̂.
#[must_use]
pub(crate) fn se2_bracket(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [v[2] * u[1] - u[2] * v[1], u[2] * v[0] - v[2] * u[0], 0.0]
}

impl ConnectionCurl {
    /// The total Lie bracket D(−A) = d(−A) + [X₁, X₂] per row (x, y, θ),
    /// X = −A with columns X₁ (α_i) and X₂ (α_j): the corrected height
    /// functions. For a small counter-clockwise loop in the (α_i, α_j)
    /// plane of area a, the net displacement in the body frame at the loop
    /// start is a·D(−A) to leading order: the loop is the commutator of the
    /// vector fields ∂_i + X₁ and ∂_j + X₂ on shape × SE(2), whose bracket is
    /// ∂_i X₂ − ∂_j X₁ + [X₁, X₂]. Rotations commute, so the θ row is dA_θ.
    #[must_use]
    pub fn total_curl(&self) -> [f64; 3] {
        let a = &self.connection.neg_a;
        let b = se2_bracket([a[0][0], a[1][0], a[2][0]], [a[0][1], a[1][1], a[2][1]]);
        [0, 1, 2].map(|r| self.d_neg_a[r] + b[r])
    }
}

/// The dense reference solve: the row-normalised m×m system factorised by
/// the partial-pivot [`Lu`] (O(m³)); the test oracle of the chained solve.
#[cfg(test)]
struct Dense<T> {
    geo: Geometry<T>,
    passive: Vec<usize>,
    scale: Vec<f64>,
    lu: Lu,
    x0: Vec<f64>,
    x1: Vec<f64>,
}

#[cfg(test)]
impl<T: Scalar> Dense<T> {
    /// Entry (k, col) of M = [ω_ξ | ω_b[:, passive]].
    fn entry(&self, k: usize, col: usize) -> T {
        if col < 3 {
            self.geo.omega_xi(k, col)
        } else {
            self.geo.omega_b(k, self.passive[col - 3])
        }
    }

    /// Builds, row-normalises, factorises and solves M X = −ω_b[:, c].
    fn new(snake: &Snake, cmd: Commanded, b_rad: &[f64]) -> Result<Self, ModelError> {
        let m = snake.links();
        let (geo, passive) = geometry::<T>(snake, cmd, b_rad)?;
        let mut solved = Self {
            geo,
            passive,
            scale: vec![0.0; m],
            lu: Lu::new(0, Vec::new()),
            x0: Vec::new(),
            x1: Vec::new(),
        };
        // Row-normalised system: scaling an equation changes no solution,
        // and the determinant of the normalised matrix is the Hadamard ratio.
        let mut a = vec![0.0; m * m];
        let mut rhs = [vec![0.0; m], vec![0.0; m]];
        for k in 0..m {
            let norm = (0..m)
                .map(|c| solved.entry(k, c).value().powi(2))
                .sum::<f64>()
                .sqrt();
            let s = if norm > 0.0 { 1.0 / norm } else { 0.0 };
            solved.scale[k] = s;
            for c in 0..m {
                a[k * m + c] = solved.entry(k, c).value() * s;
            }
            rhs[0][k] = -solved.geo.omega_b(k, cmd.first.index()).value() * s;
            rhs[1][k] = -solved.geo.omega_b(k, cmd.second.index()).value() * s;
        }
        solved.lu = Lu::new(m, a);
        // NaN pivots count as singular too.
        let p = solved.lu.min_pivot();
        if p.is_nan() || p < SINGULAR_TOL_F64 {
            return Err(ModelError::Singular {
                det_normalized: solved.lu.det(),
            });
        }
        solved.x0 = solved.lu.solve(&rhs[0]);
        solved.x1 = solved.lu.solve(&rhs[1]);
        Ok(solved)
    }

    fn connection(&self) -> Connection {
        let (x0, x1) = (&self.x0, &self.x1);
        Connection {
            neg_a: [0, 1, 2].map(|r| [x0[r], x1[r]]),
            passive: self.passive.clone(),
            jac: (0..self.passive.len())
                .map(|p| [x0[3 + p], x1[3 + p]])
                .collect(),
            det_normalized: self.lu.det(),
        }
    }
}

#[cfg(test)]
impl Dense<Dual2> {
    /// ∂_i of column 2 minus ∂_j of column 1, in one solve (linearity):
    /// curl = M⁻¹ S[(∂_i rhs₂ − ∂_i M · X₂) − (∂_j rhs₁ − ∂_j M · X₁)].
    /// Differencing before the solve avoids cancelling two large solved
    /// columns, which matters in f32.
    fn curl(&self, cmd: Commanded) -> Vec<f64> {
        let m = self.scale.len();
        let mut w = vec![0.0; m];
        for (k, wk) in w.iter_mut().enumerate() {
            let mut s1 = -self.geo.omega_b(k, cmd.second.index()).di;
            let mut s0 = -self.geo.omega_b(k, cmd.first.index()).dj;
            for c in 0..m {
                let e = self.entry(k, c);
                s1 -= e.di * self.x1[c];
                s0 -= e.dj * self.x0[c];
            }
            *wk = (s1 - s0) * self.scale[k];
        }
        self.lu.solve(&w)
    }
}

#[cfg(test)]
/// Checks the joint count and builds the geometry for `cmd`.
fn geometry<T: Scalar>(
    snake: &Snake,
    cmd: Commanded,
    b_rad: &[f64],
) -> Result<(Geometry<T>, Vec<usize>), ModelError> {
    check_joints(snake, b_rad)?;
    let m = snake.links();
    let geo = Geometry::<T>::new(snake.link_length(), Some(cmd), b_rad);
    let passive = (0..m - 1)
        .filter(|&l| l != cmd.first.index() && l != cmd.second.index())
        .collect();
    Ok((geo, passive))
}

/// Buffers of the chained solve reused by [`Snake::connection_with`] from
/// one configuration to the next, so that a repeated evaluation (an ODE
/// right-hand side) allocates nothing once they have grown to size.
#[derive(Clone, Debug)]
pub struct ConnectionWork {
    geo: Geometry<f64>,
    chain: Chain,
    work: ChainWork,
    cols: [Column; 2],
    conn: Connection,
}

impl Default for ConnectionWork {
    fn default() -> Self {
        Self {
            geo: Geometry::default(),
            chain: Chain::empty(),
            work: ChainWork::default(),
            cols: [([0.0; 3], Vec::new()), ([0.0; 3], Vec::new())],
            conn: Connection {
                neg_a: [[0.0; 2]; 3],
                passive: Vec::new(),
                jac: Vec::new(),
                det_normalized: 0.0,
            },
        }
    }
}

impl ConnectionWork {
    /// The geometry of the last [`Snake::connection_with`] (body frame of
    /// link 1, plain values): the entries of eq 3's Pfaffian matrices
    /// there, [`Geometry::omega_xi`] and [`Geometry::omega_b`], equal those
    /// of [`pfaffian`] at the same angles.
    #[must_use]
    pub(crate) fn geometry(&self) -> &Geometry<f64> {
        &self.geo
    }

    /// The connection of the last successful [`Snake::connection_with`].
    #[must_use]
    pub(crate) fn last_connection(&self) -> &Connection {
        &self.conn
    }
}

/// Buffers of `Snake::connection_curl_with`, reused from one
/// configuration to the next (an evaluation over a grid allocates nothing
/// once they have grown to size).
#[derive(Clone, Debug)]
pub struct CurlWork {
    geo: Geometry<Dual2>,
    chain: Chain,
    work: ChainWork,
    cols: [Column; 2],
    /// The residuals of the two columns, their difference and its solve.
    rho: [Vec<Dual2>; 2],
    w: Vec<f64>,
    z: Column,
    curl: ConnectionCurl,
}

impl Default for CurlWork {
    fn default() -> Self {
        Self {
            geo: Geometry::default(),
            chain: Chain::empty(),
            work: ChainWork::default(),
            cols: [([0.0; 3], Vec::new()), ([0.0; 3], Vec::new())],
            rho: [Vec::new(), Vec::new()],
            w: Vec::new(),
            z: ([0.0; 3], Vec::new()),
            curl: ConnectionCurl {
                connection: Connection {
                    neg_a: [[0.0; 2]; 3],
                    passive: Vec::new(),
                    jac: Vec::new(),
                    det_normalized: 0.0,
                },
                d_neg_a: [0.0; 3],
                d_jac: Vec::new(),
            },
        }
    }
}

impl CurlWork {
    /// The curl of the last successful [`Snake::connection_curl_with`].
    #[must_use]
    pub(crate) fn last_curl(&self) -> &ConnectionCurl {
        &self.curl
    }
}

/// Checks the joint count of `b_rad` for `snake`.
fn check_joints(snake: &Snake, b_rad: &[f64]) -> Result<(), ModelError> {
    let m = snake.links();
    if b_rad.len() == m - 1 {
        Ok(())
    } else {
        Err(ModelError::WrongJointCount {
            expected: m - 1,
            got: b_rad.len(),
        })
    }
}

/// The chain's singularity test: its smallest pivot (NaN counts as
/// singular too).
fn check_pivots(chain: &Chain) -> Result<(), ModelError> {
    let p = chain.min_pivot();
    if p.is_nan() || p < SINGULAR_TOL_F64 {
        Err(ModelError::Singular {
            det_normalized: chain.det(),
        })
    } else {
        Ok(())
    }
}

/// The connection of solved columns `cols` of `chain` into `conn`.
fn fill_connection(
    m: usize,
    (ci, cj): (usize, usize),
    cols: &[Column; 2],
    chain: &Chain,
    conn: &mut Connection,
) {
    let [c0, c1] = cols;
    conn.neg_a = [0, 1, 2].map(|r| [c0.0[r], c1.0[r]]);
    conn.passive.clear();
    conn.passive
        .extend((0..m - 1).filter(|&l| l != ci && l != cj));
    conn.jac.clear();
    conn.jac
        .extend(conn.passive.iter().map(|&l| [c0.1[l], c1.1[l]]));
    conn.det_normalized = chain.det();
}

impl Snake {
    /// The chained solve of the two commanded columns at `b_rad` into the
    /// given buffers (geometry from plain values or duals `T`): the joint
    /// count checked, the chain refilled and its pivots tested.
    fn solve_chain<T: Scalar>(
        &self,
        cmd: Commanded,
        b_rad: &[f64],
        geo: &mut Geometry<T>,
        chain: &mut Chain,
        work: &mut ChainWork,
        cols: &mut [Column; 2],
    ) -> Result<(), ModelError> {
        check_joints(self, b_rad)?;
        geo.fill(self.link_length(), Some(cmd), b_rad);
        chain.refill(geo, (cmd.first.index(), cmd.second.index()), work, cols);
        check_pivots(chain)
    }

    /// [`Snake::connection_curl`] computed in `work`'s buffers: the same
    /// values, without allocating once `work` has been used at this link
    /// count.
    ///
    /// The curl is ∂_i of column 2 minus ∂_j of column 1, in one solve
    /// (linearity): curl = M⁻¹[(∂_i rhs₂ − ∂_i M · X₂) − (∂_j rhs₁ − ∂_j M ·
    /// X₁)], the right-hand side being the derivative parts of the rows
    /// applied to each column's full solution. Differencing before the
    /// solve avoids cancelling two large solved columns, which matters in
    /// f32.
    ///
    /// # Errors
    /// As [`Snake::connection`].
    pub(crate) fn connection_curl_with<'w>(
        &self,
        cmd: Commanded,
        b_rad: &[f64],
        work: &'w mut CurlWork,
    ) -> Result<&'w ConnectionCurl, ModelError> {
        self.solve_chain(
            cmd,
            b_rad,
            &mut work.geo,
            &mut work.chain,
            &mut work.work,
            &mut work.cols,
        )?;
        let (m, ci, cj) = (self.links(), cmd.first.index(), cmd.second.index());
        let [(xi0, y0), (xi1, y1)] = &work.cols;
        let [r0, r1] = &mut work.rho;
        residuals_into(&work.geo, *xi0, y0, r0);
        residuals_into(&work.geo, *xi1, y1, r1);
        work.w.clear();
        work.w
            .extend(r0.iter().zip(r1.iter()).map(|(a, b)| a.dj - b.di));
        work.chain
            .solve_into(&work.geo, &work.w, &mut work.work, &mut work.z);
        let out = &mut work.curl;
        fill_connection(m, (ci, cj), &work.cols, &work.chain, &mut out.connection);
        let (zx, zy) = &work.z;
        out.d_neg_a = *zx;
        out.d_jac.clear();
        out.d_jac
            .extend(out.connection.passive.iter().map(|&l| zy[l]));
        Ok(&work.curl)
    }

    /// [`Snake::connection`] computed in `work`'s buffers: the same values,
    /// without allocating once `work` has been used at this link count.
    ///
    /// # Errors
    /// As [`Snake::connection`].
    pub fn connection_with<'w>(
        &self,
        cmd: Commanded,
        b_rad: &[f64],
        work: &'w mut ConnectionWork,
    ) -> Result<&'w Connection, ModelError> {
        self.solve_chain(
            cmd,
            b_rad,
            &mut work.geo,
            &mut work.chain,
            &mut work.work,
            &mut work.cols,
        )?;
        let (ci, cj) = (cmd.first.index(), cmd.second.index());
        fill_connection(
            self.links(),
            (ci, cj),
            &work.cols,
            &work.chain,
            &mut work.conn,
        );
        Ok(&work.conn)
    }

    /// The local connection −A and passive Jacobian J at `b_rad` (eq 4),
    /// from the chained O(m) solve.
    ///
    /// # Errors
    /// [`ModelError::Singular`] when the constraint system loses rank, and
    /// [`ModelError::WrongJointCount`] when `b_rad` has the wrong length.
    pub fn connection(&self, cmd: Commanded, b_rad: &[f64]) -> Result<Connection, ModelError> {
        self.connection_with(cmd, b_rad, &mut ConnectionWork::default())
            .cloned()
    }

    /// The connection and its curls in the commanded plane, exact to
    /// floating point (forward-mode duals through the solve).
    ///
    /// # Errors
    /// As [`Snake::connection`].
    pub fn connection_curl(
        &self,
        cmd: Commanded,
        b_rad: &[f64],
    ) -> Result<ConnectionCurl, ModelError> {
        self.connection_curl_with(cmd, b_rad, &mut CurlWork::default())
            .cloned()
    }

    /// [`Snake::connection_curl`] from the dense LU (the reference).
    ///
    /// # Errors
    /// As [`Snake::connection`].
    #[cfg(test)]
    pub(crate) fn connection_curl_dense(
        &self,
        cmd: Commanded,
        b_rad: &[f64],
    ) -> Result<ConnectionCurl, ModelError> {
        let solved = Dense::<Dual2>::new(self, cmd, b_rad)?;
        let curl = solved.curl(cmd);
        Ok(ConnectionCurl {
            connection: solved.connection(),
            d_neg_a: [curl[0], curl[1], curl[2]],
            d_jac: curl[3..].to_vec(),
        })
    }

    /// Poses (x, y, θ) of every link centre in the body frame of link 1.
    #[must_use]
    pub fn link_poses_body(&self, b_rad: &[f64]) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(b_rad.len() + 1);
        let half = 0.5 * self.link_length();
        let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
        out.push([x, y, th]);
        for &a in b_rad {
            let (s0, c0) = f64::sin_cos(th);
            th += a;
            let (s1, c1) = f64::sin_cos(th);
            x += half * (c0 + c1);
            y += half * (s0 + s1);
            out.push([x, y, th]);
        }
        out
    }
}
