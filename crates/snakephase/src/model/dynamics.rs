//! The dynamic model of §4 for an m-link snake with ONE commanded joint:
//! the mass matrix of the Lagrangian (eq 15), the constraint forces by
//! Lagrange multipliers (eqs 17–18) and the prescribed commanded joint,
//! formulated numerically for general m (no symbolic expansion).
//!
//! # Formulation
//! Generalised coordinates q = (x, y, θ, α_1 … α_{m−1}) ∈ ℝ^{m+2}, with
//! (x, y, θ) the world pose of link 1 (its centre and heading). Every link
//! centre P_k, joint point Q_l and link heading ψ_k = θ + α_1 + … + α_{k−1}
//! has a Jacobian in q (∂P_k/∂α_l = ⊥(P_k − Q_l) for l < k, ∂P/∂θ = ⊥(P − r₀),
//! ⊥(v) = (−v_y, v_x)), so the kinetic energy of eq 15 is ½ q̇ᵀ M(q) q̇ with
//!
//!   M = Σ_k M^l J_{P_k}ᵀ J_{P_k} + J J_{ψ_k}ᵀ J_{ψ_k} + Σ_l M^j J_{Q_l}ᵀ J_{Q_l}.
//!
//! The Euler–Lagrange equations with the constraint forces (eqs 17–18, here
//! in world coordinates rather than through the reduced Lagrangian of eq 16,
//! which is the same system after the change of variables ġ → ξ) read
//!
//!   M q̈ + c(q, q̇) = f(q, q̇) + Wᵀ λ + e_c τ,
//!
//! with c = Σ m J_Pᵀ (J̇_P q̇) the velocity-product terms, f the springs and
//! dampers on every joint (−k_i α_i − d_i α̇_i), λ ∈ ℝ^m the multipliers of
//! the m wheel constraints, and τ the torque of the commanded joint c, whose
//! angle, rate and acceleration are prescribed. The constraint matrix W is
//! the Pfaffian form of eq 3 from `super::kinematics::pfaffian` (the single
//! source of truth), rotated from body to world velocities:
//! W = [ω_ξ T(θ) | ω_b], ξ = T(θ) ġ.
//!
//! # The solve, and why it stays well-posed at singular configurations
//! The commanded coordinate is removed (its acceleration is known), leaving
//! the free coordinates f (x, y, θ and the passive joints, m + 1 of them):
//!
//!   M_ff q̈_f − W_fᵀ λ = h := f_f − c_f − M_fc α̈_c,
//!   W_f q̈_f = r := −(Ẇ q̇) − W_c α̈_c − β (W q̇),
//!
//! the last term being Baumgarte stabilisation of the velocity constraint
//! (W q̇ obeys d/dt (W q̇) = −β W q̇, so drift decays at rate β instead of
//! growing). M_ff is positive definite (Cholesky). The multipliers solve the
//! Schur complement G λ = r − W_f M_ff⁻¹ h with G = W_f M_ff⁻¹ W_fᵀ (m×m).
//! Where the constraints are well conditioned (every step of an ordinary
//! run) the same system is solved through their chained structure instead
//! (`chained`: each passive joint follows from the links before it, eq 5,
//! leaving one free direction of the pose), in O(m²) small operations; the
//! dense solve below handles the rest and is the tests' oracle.
//!
//! The singular configurations of §4.1 (α_1 = α_2 for three links, eq 9's
//! denominator) are where the *kinematic* matrix [ω_ξ | ω_b,passive] with two
//! commanded joints loses rank: the wheel axles meet in one point and ω_ξ
//! has rank 2. The full matrix W_f used here does not lose rank there: the
//! left null vector c of ω_ξ gives cᵀ W_f = (0, 0, 0, cᵀ ω_b,passive) ≠ 0.
//! So G stays positive definite and the accelerations stay bounded; the
//! velocity condition α̇_1 = −α̇_2 at the crossing is then a *consequence*
//! of W q̇ = 0, exactly as the paper states. Configurations where W_f itself
//! loses rank (possible for larger m) are handled by a rank-revealing
//! fallback: when the Cholesky of G fails or its smallest pivot falls below
//! [`RANK_TOL`] times its largest, λ is the minimum-norm least-squares
//! solution from the symmetric eigen-decomposition of G with eigenvalues
//! below the same relative tolerance dropped (a truncated pseudo-inverse),
//! so a redundant constraint contributes no force instead of an infinite
//! one.

#![allow(clippy::needless_range_loop)] // dense linear algebra reads best indexed

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use super::kinematics::Geometry;
use super::{Joint, ModelError, Snake};

mod chained;

/// Relative pivot / eigenvalue threshold below which the Schur complement
/// G is treated as rank deficient (see the module docs).
pub const RANK_TOL: f64 = 1e-12;

/// Errors of the dynamic model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// A mass, inertia, spring or damping constant is negative or not finite.
    #[error("{name} must be finite and non-negative, got {value}")]
    Negative {
        /// Which parameter ("link mass", "joint mass", "link inertia", "spring k2", …).
        name: String,
        /// The value given.
        value: f64,
    },
    /// A per-joint list has the wrong length.
    #[error("{name} needs one value per joint ({expected}), got {got}")]
    PerJointCount {
        /// "spring" or "damping".
        name: &'static str,
        /// m − 1.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// The mass matrix of the free coordinates is not positive definite
    /// (e.g. every mass and inertia is zero).
    #[error("the mass matrix is not positive definite (are all masses and inertias zero?)")]
    MassMatrix,
    /// A state vector has the wrong length.
    #[error("expected a state of {expected} values, got {got}")]
    StateLength {
        /// m + 2.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A model error (joint numbering, link count).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Physical parameters of the dynamic model (§4, eq 15). Every default is 1,
/// as in Fig 13.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicParams {
    /// Link mass M^l (kg), identical links. Default 1.
    pub mass_link_kg: f64,
    /// Point mass M^j at every joint (kg). Default 1.
    pub mass_joint_kg: f64,
    /// Moment of inertia J of a link about its centre (kg·m²). Default 1.
    pub inertia_kg_m2: f64,
    /// Torsional spring k_i on joint i (N·m/rad), one per joint, rest angle 0.
    /// Default 1 on every joint.
    pub spring_nm_per_rad: Vec<f64>,
    /// Viscous damping d_i on joint i (N·m·s/rad), one per joint (eq 18).
    /// Default 1 on every joint.
    pub damping_nms_per_rad: Vec<f64>,
}

impl DynamicParams {
    /// All parameters 1 (Fig 13) for a robot with `joints` joints.
    #[must_use]
    pub fn unit(joints: usize) -> Self {
        Self {
            mass_link_kg: 1.0,
            mass_joint_kg: 1.0,
            inertia_kg_m2: 1.0,
            spring_nm_per_rad: vec![1.0; joints],
            damping_nms_per_rad: vec![1.0; joints],
        }
    }

    /// Checks signs, finiteness and list lengths for a robot with `joints` joints.
    ///
    /// # Errors
    /// [`DynamicsError::Negative`] or [`DynamicsError::PerJointCount`].
    pub fn validate(&self, joints: usize) -> Result<(), DynamicsError> {
        let check = |name: String, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(DynamicsError::Negative { name, value: v })
            }
        };
        check("link mass".into(), self.mass_link_kg)?;
        check("joint mass".into(), self.mass_joint_kg)?;
        check("link inertia".into(), self.inertia_kg_m2)?;
        for (name, list) in [
            ("spring", &self.spring_nm_per_rad),
            ("damping", &self.damping_nms_per_rad),
        ] {
            if list.len() != joints {
                return Err(DynamicsError::PerJointCount {
                    name,
                    expected: joints,
                    got: list.len(),
                });
            }
            for (i, &v) in list.iter().enumerate() {
                check(format!("{name} on a{}", i + 1), v)?;
            }
        }
        Ok(())
    }
}

/// Result of one evaluation of the equations of motion.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Accelerations {
    /// q̈ of all m + 2 coordinates (x, y, θ, α_1 …), world frame.
    pub qdd: Vec<f64>,
    /// Lagrange multipliers λ, one per wheel (N, lateral force on wheel k).
    pub lambda: Vec<f64>,
    /// Largest |(W q̇)_k| (m/s): the velocity constraint residual.
    pub constraint_residual: f64,
    /// Whether the rank-revealing fallback was used (a redundant constraint).
    pub rank_deficient: bool,
}

/// The dynamic model: a [`Snake`], its parameters and the commanded joint.
#[derive(Clone, Debug)]
pub struct DynamicModel {
    snake: Snake,
    params: DynamicParams,
    commanded: Joint,
    ws: Workspace,
}

/// Scratch buffers reused between evaluations (no allocation per step).
#[derive(Clone, Debug, Default)]
struct Workspace {
    /// The walked point masses, in chain order.
    points: Vec<PointMass>,
    mass: Vec<f64>,
    w: Vec<f64>,
    coriolis: Vec<f64>,
    wdot_qd: Vec<f64>,
    chol: Vec<f64>,
    g: Vec<f64>,
    minv_wt: Vec<f64>,
    gf: Vec<f64>,
    joints: Vec<[f64; 2]>,
    /// Body-frame geometry of the constraints (eq 3).
    geo: Geometry<f64>,
    /// h, r and M_ff⁻¹ h of the KKT solve.
    h: Vec<f64>,
    r: Vec<f64>,
    minv_h: Vec<f64>,
    /// The chained solve's.
    chained: chained::Scratch,
}

/// What one evaluation of the equations of motion is asked for.
#[derive(Clone, Copy, Debug)]
struct Rhs {
    /// The commanded joint's acceleration (rad/s²).
    cmd_accel: f64,
    /// Baumgarte rate β (1/s).
    baumgarte_per_sec: f64,
    /// Whether λ is wanted too.
    multipliers: bool,
}

/// A point mass of the chain (a link centre or a joint).
#[derive(Clone, Copy, Debug, Default)]
struct PointMass {
    /// World position (m).
    pos: [f64; 2],
    /// Mass (kg).
    mass: f64,
    /// Velocity-product acceleration J̇ q̇ (m/s²).
    acc: [f64; 2],
}

/// ⊥(v) = (−v_y, v_x).
fn perp(v: [f64; 2]) -> [f64; 2] {
    [-v[1], v[0]]
}

/// In-place Cholesky of an n×n SPD matrix (row-major, lower triangle used).
/// Returns the smallest/largest pivot ratio, or None if not positive definite.
fn cholesky(n: usize, a: &mut [f64]) -> Option<f64> {
    let a = &mut a[..n * n];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for j in 0..n {
        let (_, from_j) = a.split_at_mut(j * n);
        let (row_j, below) = from_j.split_at_mut(n);
        let mut d = row_j[j];
        for &v in &row_j[..j] {
            d -= v * v;
        }
        if d <= 0.0 || !d.is_finite() {
            return None;
        }
        lo = lo.min(d);
        hi = hi.max(d);
        let l = d.sqrt();
        row_j[j] = l;
        for row_i in below.chunks_exact_mut(n) {
            let mut s = row_i[j];
            for (x, y) in row_i[..j].iter().zip(&row_j[..j]) {
                s -= x * y;
            }
            row_i[j] = s / l;
        }
    }
    Some(if hi > 0.0 { lo / hi } else { 0.0 })
}

/// Solves L Lᵀ x = b in place with the factor from [`cholesky`].
fn chol_solve(n: usize, l: &[f64], x: &mut [f64]) {
    let (l, x) = (&l[..n * n], &mut x[..n]);
    for i in 0..n {
        let row = &l[i * n..i * n + i + 1];
        let mut s = x[i];
        for (lk, xk) in row[..i].iter().zip(&x[..i]) {
            s -= lk * xk;
        }
        x[i] = s / row[i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for (k, xk) in x.iter().enumerate().skip(i + 1) {
            s -= l[k * n + i] * xk;
        }
        x[i] = s / l[i * n + i];
    }
}

/// Solves L Lᵀ X = B in place for the `cols` columns of the row-major
/// n×cols matrix `x` (factor from [`cholesky`]): every column undergoes
/// exactly the operations of [`chol_solve`], side by side.
fn chol_solve_columns(n: usize, cols: usize, l: &[f64], x: &mut [f64]) {
    let (l, x) = (&l[..n * n], &mut x[..n * cols]);
    for i in 0..n {
        let (done, rest) = x.split_at_mut(i * cols);
        let xi = &mut rest[..cols];
        for (k, xk) in done.chunks_exact(cols).enumerate() {
            let lik = l[i * n + k];
            for (a, b) in xi.iter_mut().zip(xk) {
                *a -= lik * b;
            }
        }
        let d = l[i * n + i];
        for a in xi.iter_mut() {
            *a /= d;
        }
    }
    for i in (0..n).rev() {
        let (head, later) = x.split_at_mut((i + 1) * cols);
        let xi = &mut head[i * cols..];
        for (k, xk) in later.chunks_exact(cols).enumerate() {
            let lki = l[(i + 1 + k) * n + i];
            for (a, b) in xi.iter_mut().zip(xk) {
                *a -= lki * b;
            }
        }
        let d = l[i * n + i];
        for a in xi.iter_mut() {
            *a /= d;
        }
    }
}

impl DynamicModel {
    /// The model of `snake` with `params`, joint `commanded` prescribed.
    ///
    /// # Errors
    /// Invalid parameters ([`DynamicParams::validate`]), a joint the robot
    /// lacks, or a mass matrix that is not positive definite.
    pub fn new(
        snake: Snake,
        params: DynamicParams,
        commanded: Joint,
    ) -> Result<Self, DynamicsError> {
        params.validate(snake.joints())?;
        let commanded = snake.joint(commanded.number())?;
        let mut model = Self {
            snake,
            params,
            commanded,
            ws: Workspace::default(),
        };
        // Positive definiteness does not depend on the configuration's
        // passive angles in any way that matters here; check it at rest.
        let n = model.coords();
        let q = vec![0.0; n];
        model.build_mass(&q);
        let nf = n - 1;
        let mut mff = model.free_mass();
        if cholesky(nf, &mut mff).is_none() {
            return Err(DynamicsError::MassMatrix);
        }
        Ok(model)
    }

    /// The robot.
    #[must_use]
    pub fn snake(&self) -> &Snake {
        &self.snake
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &DynamicParams {
        &self.params
    }

    /// The commanded joint.
    #[must_use]
    pub fn commanded(&self) -> Joint {
        self.commanded
    }

    /// Number of generalised coordinates, m + 2.
    #[must_use]
    pub(crate) fn coords(&self) -> usize {
        self.snake.links() + 2
    }

    /// Index in q of the commanded joint.
    #[must_use]
    pub(crate) fn commanded_coord(&self) -> usize {
        3 + self.commanded.index()
    }

    fn check_len(&self, v: &[f64]) -> Result<(), DynamicsError> {
        if v.len() != self.coords() {
            return Err(DynamicsError::StateLength {
                expected: self.coords(),
                got: v.len(),
            });
        }
        Ok(())
    }

    /// Mass matrix M(q) of eq 15 in the coordinates (x, y, θ, α), row-major
    /// (m+2)×(m+2).
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`].
    pub fn mass_matrix(&mut self, q: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        self.check_len(q)?;
        self.build_mass(q);
        Ok(self.ws.mass.clone())
    }

    /// Total energy ½ q̇ᵀ M q̇ + ½ Σ k_i α_i² (J).
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`].
    pub fn energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, DynamicsError> {
        self.check_len(q)?;
        self.check_len(qd)?;
        self.build_mass(q);
        let n = self.coords();
        let mut t = 0.0;
        for i in 0..n {
            for j in 0..n {
                t += qd[i] * self.ws.mass[i * n + j] * qd[j];
            }
        }
        let v: f64 = (0..n - 3)
            .map(|l| self.params.spring_nm_per_rad[l] * q[3 + l] * q[3 + l])
            .sum();
        Ok(0.5 * (t + v))
    }

    /// Left side of the equations of motion without the constraint and
    /// actuator forces, M q̈ + c(q, q̇) − f(q, q̇) (m + 2 entries): zero up to
    /// Wᵀλ + e_c τ on a true motion (eqs 17–18).
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`].
    pub(crate) fn eom_lhs(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<Vec<f64>, DynamicsError> {
        self.check_len(q)?;
        self.check_len(qd)?;
        self.check_len(qdd)?;
        self.build_dynamics(q, qd);
        let n = self.coords();
        Ok((0..n)
            .map(|i| {
                let mut v: f64 = (0..n)
                    .map(|j| self.ws.mass[i * n + j] * qdd[j])
                    .sum::<f64>()
                    + self.ws.coriolis[i];
                if i >= 3 {
                    v += self.params.spring_nm_per_rad[i - 3] * q[i]
                        + self.params.damping_nms_per_rad[i - 3] * qd[i];
                }
                v
            })
            .collect())
    }

    /// The constraint matrix W(q) (m × (m+2), row-major) in world velocities:
    /// W q̇ = 0 is eq 3 with ξ = T(θ) ġ.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`].
    pub(crate) fn constraint_matrix(&mut self, q: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        self.check_len(q)?;
        self.build_constraints(q);
        Ok(self.ws.w.clone())
    }

    /// Largest |(W q̇)_k| (m/s): the lateral velocity n_k · Ṗ_k of every
    /// wheel, walked along the chain (Ṗ_k = Q̇_{k−1} + (R/2) ψ̇_k ⊥u_k,
    /// Q̇_k = Ṗ_k + (R/2) ψ̇_k ⊥u_k; eq 3 row by row, without forming W).
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`].
    pub(crate) fn constraint_residual(
        &mut self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<f64, DynamicsError> {
        self.check_len(q)?;
        self.check_len(qd)?;
        let m = self.snake.links();
        let half = 0.5 * self.snake.link_length();
        let (mut psi, mut rate) = (q[2], qd[2]);
        let mut vel = [qd[0], qd[1]];
        let mut worst = 0.0f64;
        for k in 0..m {
            let (s, c) = psi.sin_cos();
            // ⊥u = (−sin ψ, cos ψ) is also the wheel's normal n_k.
            let step = [-half * rate * s, half * rate * c];
            if k > 0 {
                vel = [vel[0] + step[0], vel[1] + step[1]];
            }
            worst = worst.max((-s * vel[0] + c * vel[1]).abs());
            if k + 1 < m {
                vel = [vel[0] + step[0], vel[1] + step[1]];
                psi += q[3 + k];
                rate += qd[3 + k];
            }
        }
        Ok(worst)
    }

    fn build_constraints(&mut self, q: &[f64]) {
        let m = self.snake.links();
        let n = m + 2;
        // The Pfaffian matrices of eq 3 (`kinematics::pfaffian`), entry by
        // entry from the body-frame geometry.
        let ws = &mut self.ws;
        ws.geo.fill(self.snake.link_length(), None, &q[3..]);
        let (s, c) = q[2].sin_cos();
        ws.w.clear();
        ws.w.resize(m * n, 0.0);
        for k in 0..m {
            let row = &mut ws.w[k * n..(k + 1) * n];
            let [a, b, th] = [0, 1, 2].map(|col| ws.geo.omega_xi(k, col));
            row[0] = a * c - b * s;
            row[1] = a * s + b * c;
            row[2] = th;
            for (l, e) in row[3..].iter_mut().enumerate() {
                *e = ws.geo.omega_b(k, l);
            }
        }
    }

    /// Geometry pass: mass matrix, velocity-product terms c = Σ m J_Pᵀ J̇_P q̇,
    /// the constraint matrix W (n_k · J_{P_k}, the same rows as
    /// [`Self::build_constraints`] up to rounding) and the constraint drift
    /// term Ẇ q̇, all in world coordinates.
    fn build_dynamics(&mut self, q: &[f64], qd: &[f64]) {
        self.walk_chain(q, qd);
        self.assemble_mass();
    }

    /// Walks the chain: the point masses (link centres and joints, with
    /// their velocity-product accelerations J̇ q̇) into `ws.points`, the joint
    /// positions into `ws.joints`, W and Ẇ q̇.
    fn walk_chain(&mut self, q: &[f64], qd: &[f64]) {
        let m = self.snake.links();
        let n = m + 2;
        let half = 0.5 * self.snake.link_length();
        let (ml, mj) = (self.params.mass_link_kg, self.params.mass_joint_kg);
        let ws = &mut self.ws;
        // Every entry is written below (those right of a row's last joint
        // column as 0).
        ws.wdot_qd.resize(m, 0.0);
        ws.w.resize(m * n, 0.0);
        ws.points.clear();
        ws.joints.clear();
        let r0 = [q[0], q[1]];
        // Heading ψ, its rate, the current point and its velocity-product
        // acceleration a0 (J̇ q̇).
        let mut psi = q[2];
        let mut psi_rate = qd[2];
        let mut p = r0;
        let mut a0 = [0.0, 0.0];
        for k in 0..m {
            let (s, c) = psi.sin_cos();
            let u = [c, s];
            let step = |p: &mut [f64; 2], a0: &mut [f64; 2]| {
                *p = [p[0] + half * u[0], p[1] + half * u[1]];
                *a0 = [
                    a0[0] - half * psi_rate * psi_rate * u[0],
                    a0[1] - half * psi_rate * psi_rate * u[1],
                ];
            };
            if k > 0 {
                // Second half of link k: from Q_{k−1} to P_k.
                step(&mut p, &mut a0);
            }
            ws.points.push(PointMass {
                pos: p,
                mass: ml,
                acc: a0,
            });
            // Wheel constraint k: n_k · Ṗ_k = 0, row k of W = n_k · J_P;
            // its derivative gives (Ẇ q̇)_k = −ψ̇_k u_k·Ṗ_k + n_k · a0_k.
            let nk = perp(u);
            let w_row = &mut ws.w[k * n..(k + 1) * n];
            w_row[0] = nk[0];
            w_row[1] = nk[1];
            let mut vel = [qd[0], qd[1]];
            let d = perp([p[0] - r0[0], p[1] - r0[1]]);
            w_row[2] = nk[0] * d[0] + nk[1] * d[1];
            vel[0] += d[0] * qd[2];
            vel[1] += d[1] * qd[2];
            for (l, qj) in ws.joints.iter().enumerate() {
                let d = perp([p[0] - qj[0], p[1] - qj[1]]);
                w_row[3 + l] = nk[0] * d[0] + nk[1] * d[1];
                vel[0] += d[0] * qd[3 + l];
                vel[1] += d[1] * qd[3 + l];
            }
            w_row[3 + ws.joints.len()..].fill(0.0);
            ws.wdot_qd[k] =
                -psi_rate * (u[0] * vel[0] + u[1] * vel[1]) + nk[0] * a0[0] + nk[1] * a0[1];
            if k + 1 < m {
                // First half of link k: P_k to Q_k, the joint point mass.
                step(&mut p, &mut a0);
                ws.points.push(PointMass {
                    pos: p,
                    mass: mj,
                    acc: a0,
                });
                ws.joints.push(p);
                psi += q[3 + k];
                psi_rate += qd[3 + k];
            }
        }
    }

    /// M = Σ m J_Pᵀ J_P + the links' rotational inertia, and c = Σ m J_Pᵀ J̇_P q̇,
    /// from the walked points. Column j ≥ 2 of J_P is ⊥(P − O_j) for the
    /// points P beyond its pivot O_j (r0 for θ, joint Q_l for α_l), so with
    /// the moments about O_j over those points, V_j = Σ m (P − O_j) and
    /// U_j = Σ m |P − O_j|², M_ij = U_j + (O_j − O_i)·V_j for 2 ≤ i ≤ j.
    /// The moments are accumulated from the tail: column j's are column
    /// j + 1's moved to O_j (parallel axes: U + 2 d·V + M|d|², V + M d, with
    /// d = O_{j+1} − O_j) plus the points between the two pivots, O(m) in all.
    fn assemble_mass(&mut self) {
        let n = self.coords();
        let inertia = self.params.inertia_kg_m2;
        let ws = &mut self.ws;
        // Every entry is written below ((0, 1) and (1, 0) as 0).
        ws.mass.resize(n * n, 0.0);
        ws.mass[1] = 0.0;
        ws.coriolis.resize(n, 0.0);
        let pivot = |j: usize, r0: [f64; 2]| if j == 2 { r0 } else { ws.joints[j - 3] };
        let r0 = ws.points[0].pos;
        // Mass, Σ m a and the moments about the current pivot of the points
        // taken in so far (those from `next` on).
        let (mut total, mut force) = (0.0, [0.0, 0.0]);
        let (mut v, mut u, mut c) = ([0.0, 0.0], 0.0, 0.0);
        let mut o_prev = pivot(n - 1, r0);
        let mut next = ws.points.len();
        for j in (2..n).rev() {
            let oj = pivot(j, r0);
            let d = [o_prev[0] - oj[0], o_prev[1] - oj[1]];
            u += 2.0 * (d[0] * v[0] + d[1] * v[1]) + total * (d[0] * d[0] + d[1] * d[1]);
            v = [v[0] + total * d[0], v[1] + total * d[1]];
            c += d[0] * force[1] - d[1] * force[0];
            // Points beyond the pivot: all for θ, those after joint j − 3.
            // In chain order link k's centre and joint point k are 2k and
            // 2k + 1, so those after joint a start at 2a.
            let from = if j == 2 { 0 } else { 2 * (j - 2) };
            for pt in &ws.points[from..next] {
                let e = [pt.pos[0] - oj[0], pt.pos[1] - oj[1]];
                v = [v[0] + pt.mass * e[0], v[1] + pt.mass * e[1]];
                u += pt.mass * (e[0] * e[0] + e[1] * e[1]);
                // ⊥e · a = e × a.
                c += pt.mass * (e[0] * pt.acc[1] - e[1] * pt.acc[0]);
                total += pt.mass;
                force = [
                    force[0] + pt.mass * pt.acc[0],
                    force[1] + pt.mass * pt.acc[1],
                ];
            }
            next = from;
            o_prev = oj;
            ws.coriolis[j] = c;
            // Translation columns: e_x · ⊥d = −d_y, e_y · ⊥d = d_x.
            ws.mass[j] = -v[1];
            ws.mass[n + j] = v[0];
            // Links k ≥ j − 2 turn with every angle 2..=j: inertia each.
            let rot = inertia * (n - j) as f64;
            for i in 2..=j {
                let oi = pivot(i, r0);
                let o = [oj[0] - oi[0], oj[1] - oi[1]];
                ws.mass[i * n + j] = u + o[0] * v[0] + o[1] * v[1] + rot;
            }
        }
        // The θ column took in every point: the translation block.
        ws.mass[0] = total;
        ws.mass[n + 1] = total;
        ws.coriolis[0] = force[0];
        ws.coriolis[1] = force[1];
        // M is symmetric: the lower triangle from the upper one.
        for i in 1..n {
            for j in 0..i {
                ws.mass[i * n + j] = ws.mass[j * n + i];
            }
        }
    }

    fn build_mass(&mut self, q: &[f64]) {
        let zeros = vec![0.0; q.len()];
        self.build_dynamics(q, &zeros);
    }

    fn free_mass(&self) -> Vec<f64> {
        let n = self.coords();
        let c = self.commanded_coord();
        let free: Vec<usize> = (0..n).filter(|&i| i != c).collect();
        let mut out = Vec::with_capacity((n - 1) * (n - 1));
        for &i in &free {
            for &j in &free {
                out.push(self.ws.mass[i * n + j]);
            }
        }
        out
    }

    /// The velocity-product term Ẇ q̇ (m/s², one per wheel) — exposed so the
    /// tests can compare it with finite differences of eq 3.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`].
    #[cfg(test)]
    pub(crate) fn constraint_drift_term(
        &mut self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<Vec<f64>, DynamicsError> {
        self.check_len(q)?;
        self.check_len(qd)?;
        self.build_dynamics(q, qd);
        Ok(self.ws.wdot_qd.clone())
    }

    /// Solves the equations of motion at (q, q̇) with the commanded joint's
    /// acceleration `cmd_accel` (its angle and rate are those in q, q̇), with
    /// Baumgarte rate `baumgarte_per_sec` (β ≥ 0; 0 for the exact
    /// index-reduced system). See the module docs for the solve.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`], or [`DynamicsError::MassMatrix`] if
    /// the mass matrix is not positive definite here.
    pub fn accelerations(
        &mut self,
        q: &[f64],
        qd: &[f64],
        cmd_accel: f64,
        baumgarte_per_sec: f64,
    ) -> Result<Accelerations, DynamicsError> {
        let mut out = Accelerations::default();
        self.accelerations_into(q, qd, cmd_accel, baumgarte_per_sec, &mut out)?;
        Ok(out)
    }

    /// [`Self::accelerations`] into `out`'s buffers: once they have grown to
    /// size an evaluation allocates nothing (an ODE right-hand side).
    ///
    /// # Errors
    /// As [`Self::accelerations`].
    pub(crate) fn accelerations_into(
        &mut self,
        q: &[f64],
        qd: &[f64],
        cmd_accel: f64,
        baumgarte_per_sec: f64,
        out: &mut Accelerations,
    ) -> Result<(), DynamicsError> {
        let rhs = Rhs {
            cmd_accel,
            baumgarte_per_sec,
            multipliers: true,
        };
        self.accelerations_checked(q, qd, rhs, out)
    }

    /// [`Self::accelerations_into`] without the multipliers (`out.lambda`
    /// is left empty where the chained solve is used): q̈ alone, for an ODE
    /// right-hand side.
    ///
    /// # Errors
    /// As [`Self::accelerations`].
    pub(crate) fn accelerations_qdd_into(
        &mut self,
        q: &[f64],
        qd: &[f64],
        cmd_accel: f64,
        baumgarte_per_sec: f64,
        out: &mut Accelerations,
    ) -> Result<(), DynamicsError> {
        let rhs = Rhs {
            cmd_accel,
            baumgarte_per_sec,
            multipliers: false,
        };
        self.accelerations_checked(q, qd, rhs, out)
    }

    /// [`Self::accelerations_into`] after checking the state lengths.
    fn accelerations_checked(
        &mut self,
        q: &[f64],
        qd: &[f64],
        rhs: Rhs,
        out: &mut Accelerations,
    ) -> Result<(), DynamicsError> {
        self.check_len(q)?;
        self.check_len(qd)?;
        let Rhs {
            cmd_accel,
            baumgarte_per_sec,
            multipliers,
        } = rhs;
        let m = self.snake.links();
        let n = m + 2;
        let nf = n - 1;
        let cc = self.commanded_coord();
        self.build_dynamics(q, qd);
        let free = |i: usize| if i < cc { i } else { i + 1 };
        let (springs, dampers) = (
            &self.params.spring_nm_per_rad[..m - 1],
            &self.params.damping_nms_per_rad[..m - 1],
        );
        let mut h = std::mem::take(&mut self.ws.h);
        let mut r = std::mem::take(&mut self.ws.r);
        // h = f_f − c_f − M_fc α̈_c.
        h.clear();
        h.extend((0..nf).map(|fi| {
            let i = free(fi);
            let mut v = -self.ws.coriolis[i] - self.ws.mass[i * n + cc] * cmd_accel;
            if i >= 3 {
                let l = i - 3;
                v -= springs[l] * q[i] + dampers[l] * qd[i];
            }
            v
        }));
        // r = −Ẇq̇ − W_c α̈_c − β W q̇.
        r.clear();
        let mut resid = 0.0f64;
        for k in 0..m {
            let row = &self.ws.w[k * n..(k + 1) * n];
            let wq: f64 = row.iter().zip(qd).map(|(a, b)| a * b).sum();
            resid = resid.max(wq.abs());
            r.push(-self.ws.wdot_qd[k] - row[cc] * cmd_accel - baumgarte_per_sec * wq);
        }
        out.lambda.clear();
        let lambda = multipliers.then_some(&mut out.lambda);
        let solved = self.solve_kkt(&h, &mut r, cmd_accel, &mut out.qdd, lambda);
        self.ws.h = h;
        self.ws.r = r;
        out.rank_deficient = solved?;
        out.constraint_residual = resid;
        Ok(())
    }

    /// Solves M_ff x_f − W_fᵀ λ = h, W_f x_f = r (with the geometry already
    /// built; `r` may be used up) into `x` (x_c = `cmd_value`) and, if
    /// given, `lambda` (else the chained solve skips the multipliers);
    /// returns whether the rank-revealing fallback was used. The chained
    /// solve ([`chained`]) where the constraints are well conditioned, else
    /// the dense one ([`Self::solve_kkt_dense`]).
    fn solve_kkt(
        &mut self,
        h: &[f64],
        r: &mut [f64],
        cmd_value: f64,
        x: &mut Vec<f64>,
        mut lambda: Option<&mut Vec<f64>>,
    ) -> Result<bool, DynamicsError> {
        let ws = &mut self.ws;
        let system = chained::Kkt {
            m: self.snake.links(),
            cc: 3 + self.commanded.index(),
            mass: &ws.mass,
            w: &ws.w,
            h,
            r,
        };
        if chained::solve(
            &system,
            &mut ws.chained,
            cmd_value,
            x,
            lambda.as_deref_mut(),
        ) {
            return Ok(false);
        }
        let mut unused = Vec::new();
        self.solve_kkt_dense(h, r, cmd_value, x, lambda.unwrap_or(&mut unused))
    }

    /// [`Self::solve_kkt`] by dense factorisations: the Cholesky of M_ff,
    /// the Schur complement G and its Cholesky, or the rank-revealing
    /// fallback (see the module docs); `r` is used up.
    fn solve_kkt_dense(
        &mut self,
        h: &[f64],
        r: &mut [f64],
        cmd_value: f64,
        x: &mut Vec<f64>,
        lambda: &mut Vec<f64>,
    ) -> Result<bool, DynamicsError> {
        let m = self.snake.links();
        let n = m + 2;
        let nf = n - 1;
        let cc = self.commanded_coord();
        let free = |i: usize| if i < cc { i } else { i + 1 };
        // Cholesky of M_ff.
        let ws = &mut self.ws;
        ws.chol.clear();
        for fi in 0..nf {
            let row = &ws.mass[free(fi) * n..free(fi) * n + n];
            ws.chol.extend_from_slice(&row[..cc]);
            ws.chol.extend_from_slice(&row[cc + 1..]);
        }
        if cholesky(nf, &mut ws.chol).is_none() {
            return Err(DynamicsError::MassMatrix);
        }
        // M_ff⁻¹ W_fᵀ (nf × m, column k = M⁻¹ row k of W_f) and M_ff⁻¹ h.
        ws.minv_wt.clear();
        for fi in 0..nf {
            let c = free(fi);
            ws.minv_wt.extend((0..m).map(|k| ws.w[k * n + c]));
        }
        chol_solve_columns(nf, m, &ws.chol, &mut ws.minv_wt);
        let minv_h = &mut ws.minv_h;
        minv_h.clear();
        minv_h.extend_from_slice(h);
        chol_solve(nf, &ws.chol, minv_h);
        // G = W_f M⁻¹ W_fᵀ, s = r − W_f M⁻¹ h.
        ws.g.clear();
        ws.g.resize(m * m, 0.0);
        let s = r;
        for (a, sa) in s.iter_mut().enumerate() {
            let w_row = &ws.w[a * n..(a + 1) * n];
            let g_row = &mut ws.g[a * m..(a + 1) * m];
            for (fi, (&mh, mw)) in minv_h.iter().zip(ws.minv_wt.chunks_exact(m)).enumerate() {
                let wa = w_row[free(fi)];
                if wa == 0.0 {
                    continue;
                }
                *sa -= wa * mh;
                for (g, x) in g_row.iter_mut().zip(mw) {
                    *g += wa * x;
                }
            }
        }
        ws.gf.clear();
        ws.gf.extend_from_slice(&ws.g);
        lambda.clear();
        let rank_deficient = match cholesky(m, &mut ws.gf) {
            Some(ratio) if ratio > RANK_TOL => {
                chol_solve(m, &ws.gf, s);
                lambda.extend_from_slice(s);
                false
            }
            _ => {
                lambda.extend(pseudo_solve(m, &ws.g, s));
                true
            }
        };
        // q̈_f = M⁻¹ h + M⁻¹ W_fᵀ λ.
        x.clear();
        x.resize(n, 0.0);
        x[cc] = cmd_value;
        for (fi, (&mh, mw)) in minv_h.iter().zip(ws.minv_wt.chunks_exact(m)).enumerate() {
            let mut v = mh;
            for (a, lk) in mw.iter().zip(lambda.iter()) {
                v += a * lk;
            }
            x[free(fi)] = v;
        }
        Ok(rank_deficient)
    }

    /// Projects a velocity guess `v` onto the constraints: the q̇ closest to
    /// `v` in the kinetic-energy metric (min ½ (q̇ − v)ᵀ M (q̇ − v)) with
    /// W q̇ = 0 and q̇_c = `cmd_rate`. With v = 0 this is the state an
    /// impulsive start from rest reaches (Gauss's principle). Used for
    /// initial conditions; the commanded entry of `v` is ignored.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`] or [`DynamicsError::MassMatrix`].
    pub(crate) fn project_velocity(
        &mut self,
        q: &[f64],
        v: &[f64],
        cmd_rate: f64,
    ) -> Result<Vec<f64>, DynamicsError> {
        self.check_len(q)?;
        self.check_len(v)?;
        let m = self.snake.links();
        let n = m + 2;
        let cc = self.commanded_coord();
        self.build_mass(q);
        self.build_constraints(q);
        // M_ff x_f − W_fᵀ μ = M_ff v_f − M_fc α̇_c,  W_f x_f = −W_c α̇_c.
        let free: Vec<usize> = (0..n).filter(|&i| i != cc).collect();
        let h: Vec<f64> = free
            .iter()
            .map(|&i| {
                free.iter()
                    .map(|&j| self.ws.mass[i * n + j] * v[j])
                    .sum::<f64>()
                    - self.ws.mass[i * n + cc] * cmd_rate
            })
            .collect();
        let mut r: Vec<f64> = (0..m).map(|k| -self.ws.w[k * n + cc] * cmd_rate).collect();
        let (mut x, mut lambda) = (Vec::new(), Vec::new());
        self.solve_kkt(&h, &mut r, cmd_rate, &mut x, Some(&mut lambda))?;
        Ok(x)
    }
}

/// Minimum-norm least-squares solution of the symmetric system G x = s via
/// a truncated eigen-decomposition (eigenvalues below [`RANK_TOL`] times the
/// largest are dropped).
fn pseudo_solve(m: usize, g: &[f64], s: &[f64]) -> Vec<f64> {
    let gm = DMatrix::from_row_slice(m, m, g);
    let eig = gm.symmetric_eigen();
    let top = eig.eigenvalues.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    let sv = DVector::from_column_slice(s);
    let mut x = DVector::zeros(m);
    for (i, &ev) in eig.eigenvalues.iter().enumerate() {
        if ev.abs() > RANK_TOL * top && top > 0.0 {
            let v = eig.eigenvectors.column(i);
            x += v * (v.dot(&sv) / ev);
        }
    }
    x.iter().copied().collect()
}

/// Link length, masses and inertia of a robot whose spring and damper are
/// fitted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotScale {
    /// Link length R, m.
    pub link_length_m: f64,
    /// Link mass M^l, kg.
    pub mass_link_kg: f64,
    /// Joint (servo) point mass M^j, kg.
    pub mass_joint_kg: f64,
    /// Link moment of inertia J, kg·m².
    pub inertia_kg_m2: f64,
}

/// The physically scaled 3-link robot of the spring-and-damper fit and the
/// sweep figures (Table 1, Figs 20–22):
/// Dear et al.'s robot is about 24 inches long, 0.2 m per link; the masses
/// are chosen (the paper gives none): a 0.1 kg link, a 0.05 kg servo, and
/// a uniform 0.1 kg rod's m L²/12 as the inertia.
pub const SCALED_ROBOT: RobotScale = RobotScale {
    link_length_m: 0.2,
    mass_link_kg: 0.1,
    mass_joint_kg: 0.05,
    inertia_kg_m2: 3.3e-4,
};

#[cfg(test)]
mod tests {
    use super::*;

    fn model(m: usize) -> DynamicModel {
        let snake = Snake::new(m, 1.0).unwrap();
        DynamicModel::new(snake, DynamicParams::unit(m - 1), Joint::new(1).unwrap()).unwrap()
    }

    /// W q̇ from the Pfaffian equals the lateral velocity of each wheel
    /// computed from the chain geometry (same sign convention, eq 3).
    #[test]
    fn drift_term_matches_finite_difference_of_pfaffian() {
        let mut md = model(5);
        let q = [0.3, -0.2, 0.7, 0.4, -0.9, 0.2, 1.1];
        let qd = [0.5, -0.3, 0.2, 0.8, -0.4, 0.6, -0.7];
        let wdq = md.constraint_drift_term(&q, &qd).unwrap();
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let wp = md.constraint_matrix(&qp).unwrap();
        let wm = md.constraint_matrix(&qm).unwrap();
        let n = q.len();
        for k in 0..5 {
            let fd: f64 = (0..n)
                .map(|j| (wp[k * n + j] - wm[k * n + j]) / (2.0 * h) * qd[j])
                .sum();
            assert!((fd - wdq[k]).abs() < 1e-7, "row {k}: fd {fd} vs {}", wdq[k]);
        }
    }

    /// The mass matrix equals Σ m J_Pᵀ J_P + J Σ J_ψᵀ J_ψ (eq 15) built from
    /// every point's Jacobian directly.
    #[test]
    fn mass_matrix_matches_point_jacobians() {
        for m in [3, 5, 8] {
            let mut md = model(m);
            let n = m + 2;
            let q: Vec<f64> = (0..n).map(|i| 1.3 * (i as f64 * 2.1 + 0.4).sin()).collect();
            let got = md.mass_matrix(&q).unwrap();
            let mut want = vec![0.0; n * n];
            let (mut psi, mut p) = (q[2], [q[0], q[1]]);
            let mut joints: Vec<[f64; 2]> = Vec::new();
            let mut add = |pt: [f64; 2], joints: &[[f64; 2]]| {
                let mut cols = vec![[0.0; 2]; n];
                cols[0] = [1.0, 0.0];
                cols[1] = [0.0, 1.0];
                cols[2] = perp([pt[0] - q[0], pt[1] - q[1]]);
                for (l, qj) in joints.iter().enumerate() {
                    cols[3 + l] = perp([pt[0] - qj[0], pt[1] - qj[1]]);
                }
                for a in 0..n {
                    for b in 0..n {
                        want[a * n + b] += cols[a][0] * cols[b][0] + cols[a][1] * cols[b][1];
                    }
                }
            };
            for k in 0..m {
                let u = [psi.cos(), psi.sin()];
                if k > 0 {
                    p = [p[0] + 0.5 * u[0], p[1] + 0.5 * u[1]];
                }
                add(p, &joints);
                if k + 1 < m {
                    p = [p[0] + 0.5 * u[0], p[1] + 0.5 * u[1]];
                    add(p, &joints);
                    joints.push(p);
                    psi += q[3 + k];
                }
            }
            // Link k turns with θ and the joints before it (unit inertia).
            for k in 0..m {
                for a in 2..3 + k {
                    for b in 2..3 + k {
                        want[a * n + b] += 1.0;
                    }
                }
            }
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "m {m}: {a} vs {b}");
            }
        }
    }

    /// The walked residual is the largest |W q̇| of the Pfaffian (eq 3).
    #[test]
    fn residual_walk_matches_pfaffian() {
        for m in [3, 5, 8] {
            let mut md = model(m);
            let n = m + 2;
            let q: Vec<f64> = (0..n).map(|i| 0.37 * (i as f64 + 1.0).sin()).collect();
            let qd: Vec<f64> = (0..n).map(|i| 0.8 * (i as f64 * 1.3).cos()).collect();
            let w = md.constraint_matrix(&q).unwrap();
            let want = (0..m)
                .map(|k| (0..n).map(|j| w[k * n + j] * qd[j]).sum::<f64>().abs())
                .fold(0.0, f64::max);
            let got = md.constraint_residual(&q, &qd).unwrap();
            assert!(
                (got - want).abs() < 1e-13 * (1.0 + want),
                "m {m}: {got} vs {want}"
            );
        }
    }

    /// The W rows of the dynamics pass (n_k · J_P) equal the Pfaffian's
    /// (eq 3) to rounding.
    #[test]
    fn chain_constraint_rows_match_pfaffian() {
        for m in [3, 5, 8] {
            let mut md = model(m);
            let n = m + 2;
            let q: Vec<f64> = (0..n).map(|i| 0.37 * (i as f64 + 1.0).sin()).collect();
            let w = md.constraint_matrix(&q).unwrap();
            md.build_dynamics(&q, &vec![0.0; n]);
            for (a, b) in w.iter().zip(&md.ws.w) {
                assert!((a - b).abs() < 1e-14, "m {m}: {a} vs {b}");
            }
        }
    }

    /// The chained solve agrees with the dense one (the oracle) on q̈ and λ
    /// for robots of 3 to 12 links, every commanded joint, random states.
    #[test]
    fn chained_solve_matches_dense() {
        let mut s: u64 = 0x2545_F491_4F6C_DD1D;
        let mut rand = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut checked = 0;
        for m in 3..=12 {
            for c in 1..m {
                let snake = Snake::new(m, 1.0).unwrap();
                let joint = Joint::new(c).unwrap();
                let mut md = DynamicModel::new(snake, DynamicParams::unit(m - 1), joint).unwrap();
                let n = m + 2;
                for _ in 0..4 {
                    let q: Vec<f64> = (0..n)
                        .map(|i| if i < 3 { 2.0 } else { 1.5 } * rand())
                        .collect();
                    let qd: Vec<f64> = (0..n).map(|_| rand()).collect();
                    let cmd = rand();
                    let acc = md.accelerations(&q, &qd, cmd, 10.0).unwrap();
                    let mut bare = Accelerations::default();
                    md.accelerations_qdd_into(&q, &qd, cmd, 10.0, &mut bare)
                        .unwrap();
                    assert_eq!(bare.qdd, acc.qdd);
                    let (h, mut r) = (md.ws.h.clone(), md.ws.r.clone());
                    let ws = &md.ws;
                    let system = chained::Kkt {
                        m,
                        cc: 2 + c,
                        mass: &ws.mass,
                        w: &ws.w,
                        h: &h,
                        r: &r,
                    };
                    let (mut x, mut lambda) = (Vec::new(), Vec::new());
                    let mut sc = chained::Scratch::default();
                    if !chained::solve(&system, &mut sc, acc.qdd[2 + c], &mut x, Some(&mut lambda))
                    {
                        continue;
                    }
                    assert_eq!((&x, &lambda), (&acc.qdd, &acc.lambda));
                    let (mut xd, mut ld) = (Vec::new(), Vec::new());
                    let deficient = md
                        .solve_kkt_dense(&h, &mut r, acc.qdd[2 + c], &mut xd, &mut ld)
                        .unwrap();
                    assert!(!deficient);
                    for (a, b) in x.iter().zip(&xd).chain(lambda.iter().zip(&ld)) {
                        let scale = 1.0 + b.abs();
                        assert!((a - b).abs() < 1e-9 * scale, "m {m} c {c}: {a} vs {b}");
                    }
                    checked += 1;
                }
            }
        }
        assert!(
            checked > 200,
            "only {checked} states took the chained solve"
        );
    }

    /// c(q, q̇) equals Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, checked by finite differences.
    #[test]
    fn coriolis_matches_lagrangian() {
        let mut md = model(4);
        let q = [0.1, 0.2, -0.4, 0.5, -0.3, 0.9];
        let qd = [0.3, -0.1, 0.4, -0.6, 0.2, 0.5];
        let n = q.len();
        md.build_dynamics(&q, &qd);
        let cor = md.ws.coriolis.clone();
        let h = 1e-6;
        let mass_at = |md: &mut DynamicModel, x: &[f64]| md.mass_matrix(x).unwrap();
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let (mp, mm) = (mass_at(&mut md, &qp), mass_at(&mut md, &qm));
        for i in 0..n {
            let mut v: f64 = (0..n)
                .map(|j| (mp[i * n + j] - mm[i * n + j]) / (2.0 * h) * qd[j])
                .sum();
            let mut e = q.to_vec();
            e[i] += h;
            let me = mass_at(&mut md, &e);
            e[i] -= 2.0 * h;
            let mf = mass_at(&mut md, &e);
            let mut dk = 0.0;
            for a in 0..n {
                for b in 0..n {
                    dk += qd[a] * (me[a * n + b] - mf[a * n + b]) / (2.0 * h) * qd[b];
                }
            }
            v -= 0.5 * dk;
            assert!((v - cor[i]).abs() < 1e-6, "coord {i}: {v} vs {}", cor[i]);
        }
    }

    #[test]
    fn negative_parameters_are_rejected() {
        let snake = Snake::new(4, 1.0).unwrap();
        let mut p = DynamicParams::unit(3);
        p.inertia_kg_m2 = -1.0;
        assert!(matches!(
            DynamicModel::new(snake, p, Joint::new(1).unwrap()),
            Err(DynamicsError::Negative { .. })
        ));
        let mut p = DynamicParams::unit(3);
        p.spring_nm_per_rad = vec![1.0, 1.0];
        assert!(DynamicModel::new(snake, p, Joint::new(1).unwrap()).is_err());
        let p = DynamicParams {
            mass_link_kg: 0.0,
            mass_joint_kg: 0.0,
            inertia_kg_m2: 0.0,
            ..DynamicParams::unit(3)
        };
        assert_eq!(
            DynamicModel::new(snake, p, Joint::new(1).unwrap()).unwrap_err(),
            DynamicsError::MassMatrix
        );
    }
}
