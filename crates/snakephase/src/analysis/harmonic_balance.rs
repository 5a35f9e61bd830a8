//! Harmonic balance for the passive joints of the single-input dynamic
//! model (§4.2, eq 20).
//!
//! Input α_1(t) = A_1 + B_1 cos ωt. Every passive joint α_p (p = 2 … m−1) is
//! a truncated Fourier series with N harmonics (eq 20):
//! α_p(t) = A_p + Σ_k B_{p,k} cos kωt + C_{p,k} sin kωt.
//!
//! # Residual
//! No symbolic expansion. The body velocity ξ = (ξ_x, ξ_y, ξ_θ) of link 1
//! is periodic too and gets its own series; with those, at Q equally spaced
//! quadrature times over one period, the general numerical dynamics give
//! - the m wheel constraints ω_ξ(b) ξ + ω_b(b) ḃ = 0 (eq 3), and
//! - the equation of motion (eqs 17–18) projected on the null vector n of
//!   [W; e_1ᵀ]: nᵀ(M q̈ + c − f) = 0 (`DynamicModel::eom_lhs`); n
//!   annihilates the constraint forces Wᵀλ and the input torque, so this is
//!   eq 19 for α_2 (up to a nonzero factor), with no multipliers left.
//!
//! n is taken as the signed maximal minors of [W; e_1ᵀ], a polynomial in the
//! entries: smooth, and nonzero even on the singular line α_1 = α_2 where
//! the kinematic connection (and eq 19's coefficients) blow up, because the
//! full constraint matrix keeps its rank there. So the residual is smooth
//! and periodic and the trapezoidal rule is spectrally accurate. (A reduced
//! formulation through the connection has poles at D = 0, and clearing
//! them by a power of D admits spurious roots on α_1 = α_2; both were tried.)
//! Unknowns: (m − 2 + 3)(2N + 1); equations: the same number.
//!
//! The Galerkin equations project each residual on 1, cos kωt, sin kωt;
//! they are solved by Levenberg–Marquardt (`numerics::lm`) with a
//! finite-difference Jacobian, from several phase guesses (ξ's series initialised by least
//! squares from the constraints); the smallest residual wins.
//!
//! # Phase convention
//! `phase_lag_rad` is a LAG: α_p's first harmonic is M cos(ωt − φ) with
//! M = √(B²+C²) and φ = atan2(C_{p,1}, B_{p,1}) (taken relative to the
//! input's own phase, 0 for B_1 > 0 and π for B_1 < 0), wrapped to (−π, π].
//! φ > 0 means α_p reaches its peak φ/ω seconds after α_1
//! ([`JointHarmonics::phase_lag_secs`], the unit of Table 1).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use thiserror::Error;

use crate::model::dynamics::{DynamicModel, DynamicsError};
use crate::model::{Commanded, Joint, ModelError};
use crate::numerics::fourier::series_at;
use crate::numerics::lm::{levenberg_marquardt, LmError, LmSolution};
use crate::numerics::wrap_angle;

/// Errors of the harmonic balance.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BalanceError {
    /// The model is not driven at joint a1 (the balance treats α_2 as the
    /// dynamic passive joint next to the input).
    #[error("harmonic balance needs the commanded joint to be a1, got {0}")]
    CommandedJoint(Joint),
    /// An input or option is out of range.
    #[error("invalid harmonic balance setup: {0}")]
    Setup(String),
    /// No start converged.
    #[error("harmonic balance did not converge (best residual {residual:.3e})")]
    NoConvergence {
        /// Best residual norm reached.
        residual: f64,
    },
    /// A model error.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
}

impl From<ModelError> for BalanceError {
    fn from(e: ModelError) -> Self {
        Self::Dynamics(DynamicsError::Model(e))
    }
}

/// The commanded input α_1 = A_1 + B_1 cos ωt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceInput {
    /// A_1 (rad).
    pub offset_rad: f64,
    /// B_1 (rad).
    pub amplitude_rad: f64,
    /// ω (rad/s).
    pub omega: f64,
}

/// Options of the solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceOptions {
    /// Harmonics N per passive joint (default 1, as in the paper).
    pub harmonics: usize,
    /// Quadrature points per period; 0 picks max(64, 16(2N+1)).
    pub quadrature: usize,
    /// Most Levenberg–Marquardt iterations per start (default 60).
    pub max_iter: usize,
    /// Convergence: Galerkin residual norm below this (default 1e-10).
    pub tol: f64,
}

impl Default for BalanceOptions {
    fn default() -> Self {
        Self {
            harmonics: 1,
            quadrature: 0,
            max_iter: 60,
            tol: 1e-10,
        }
    }
}

/// The Fourier coefficients of one passive joint (eq 20).
#[derive(Clone, Debug, PartialEq)]
pub struct JointHarmonics {
    /// The joint.
    pub joint: Joint,
    /// A_p (rad).
    pub offset_rad: f64,
    /// B_{p,k}, k = 1 … N (rad).
    pub cos_rad: Vec<f64>,
    /// C_{p,k}, k = 1 … N (rad).
    pub sin_rad: Vec<f64>,
    /// First-harmonic magnitude √(B_{p,1}² + C_{p,1}²) (rad).
    pub magnitude_rad: f64,
    /// Phase lag of the first harmonic behind α_1 (rad, (−π, π]; see the
    /// module docs).
    pub phase_lag_rad: f64,
    /// The same lag in seconds, φ/ω.
    pub phase_lag_secs: f64,
}

/// A converged balance.
#[derive(Clone, Debug, PartialEq)]
pub struct BalanceSolution {
    /// One entry per passive joint, a2 first.
    pub joints: Vec<JointHarmonics>,
    /// Norm of the Galerkin residual at the solution.
    pub residual: f64,
    /// Levenberg–Marquardt iterations of the winning start.
    pub iterations: usize,
    /// The raw unknowns (per joint: A, B_1..B_N, C_1..C_N), for warm starts.
    pub unknowns: Vec<f64>,
}

struct Problem<'a> {
    model: &'a mut DynamicModel,
    input: BalanceInput,
    n_harm: usize,
    quad: usize,
}

impl Problem<'_> {
    fn passive(&self) -> usize {
        self.model.snake().joints() - 1
    }

    fn unknowns(&self) -> usize {
        self.series() * (2 * self.n_harm + 1)
    }

    /// Number of Fourier series: the passive joints and ξ_x, ξ_y, ξ_θ.
    fn series(&self) -> usize {
        self.passive() + 3
    }

    /// Value, rate and acceleration of series `c` (A, B_1..B_N, C_1..C_N) at t.
    fn eval(&self, c: &[f64], t: f64) -> (f64, f64, f64) {
        series_at(c, self.input.omega, t)
    }

    /// Joint angles, rates and accelerations at t (input and passive series).
    fn joints_at(&self, x: &[f64], t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let per = 2 * self.n_harm + 1;
        let w = self.input.omega;
        let joints = self.model.snake().joints();
        let (mut b, mut bd, mut bdd) = (vec![0.0; joints], vec![0.0; joints], vec![0.0; joints]);
        let (s1, c1) = (w * t).sin_cos();
        b[0] = self.input.offset_rad + self.input.amplitude_rad * c1;
        bd[0] = -self.input.amplitude_rad * w * s1;
        bdd[0] = -self.input.amplitude_rad * w * w * c1;
        for p in 0..self.passive() {
            let (v, dv, ddv) = self.eval(&x[p * per..(p + 1) * per], t);
            b[p + 1] = v;
            bd[p + 1] = dv;
            bdd[p + 1] = ddv;
        }
        (b, bd, bdd)
    }

    /// Galerkin residual vector for unknowns `x`: per quadrature time the m
    /// wheel constraints ω_ξ ξ + ω_b ḃ = 0 (eq 3) and the equation of motion
    /// projected on the null vector n of [W; e_1ᵀ] (which annihilates the
    /// constraint forces and the input torque), nᵀ(M q̈ + c − f) = 0; each
    /// projected on 1, cos kωt, sin kωt.
    fn residual(&mut self, x: &[f64]) -> Result<Vec<f64>, BalanceError> {
        let nh = self.n_harm;
        let per = 2 * nh + 1;
        let w = self.input.omega;
        let period = 2.0 * std::f64::consts::PI / w;
        let snake = *self.model.snake();
        let m = snake.links();
        let n = m + 2;
        let xo = self.passive() * per;
        let mut out = vec![0.0; x.len()];
        let mut r = vec![0.0; m + 1];
        for iq in 0..self.quad {
            let t = period * iq as f64 / self.quad as f64;
            let (b, bd, bdd) = self.joints_at(x, t);
            let mut xi = [0.0; 3];
            let mut xid = [0.0; 3];
            for c in 0..3 {
                let (v, dv, _) = self.eval(&x[xo + c * per..xo + (c + 1) * per], t);
                xi[c] = v;
                xid[c] = dv;
            }
            let mut q = vec![0.0; n];
            q[3..].copy_from_slice(&b);
            let mut qd = vec![xi[0], xi[1], xi[2]];
            qd.extend_from_slice(&bd);
            // World accelerations at θ = 0 of g with body velocity ξ.
            let mut qdd = vec![xid[0] - xi[2] * xi[1], xid[1] + xi[2] * xi[0], xid[2]];
            qdd.extend_from_slice(&bdd);
            let wm = self.model.constraint_matrix(&q)?;
            for k in 0..m {
                r[k] = (0..n).map(|j| wm[k * n + j] * qd[j]).sum();
            }
            let lhs = self.model.eom_lhs(&q, &qd, &qdd)?;
            let nv = null_vector(m + 1, n, &wm, 3);
            r[m] = nv.iter().zip(&lhs).map(|(a, b)| a * b).sum();
            // Equation order: dynamics first (pairs with α_2), then wheels.
            for e in 0..=m {
                let re = if e == 0 { r[m] } else { r[e - 1] };
                let o = &mut out[e * per..(e + 1) * per];
                o[0] += re;
                for k in 1..=nh {
                    let (s, co) = (k as f64 * w * t).sin_cos();
                    o[k] += 2.0 * re * co;
                    o[nh + k] += 2.0 * re * s;
                }
            }
        }
        let scale = 1.0 / self.quad as f64;
        out.iter_mut().for_each(|v| *v *= scale);
        Ok(out)
    }

    /// Initial ξ series for given passive series: ξ(t) by least squares from
    /// the wheel constraints at each quadrature time, projected on the
    /// harmonics.
    fn xi_guess(&mut self, x: &mut [f64]) -> Result<(), BalanceError> {
        let nh = self.n_harm;
        let per = 2 * nh + 1;
        let w = self.input.omega;
        let period = 2.0 * std::f64::consts::PI / w;
        let xo = self.passive() * per;
        let rl = self.model.snake().link_length();
        for v in &mut x[xo..] {
            *v = 0.0;
        }
        for iq in 0..self.quad {
            let t = period * iq as f64 / self.quad as f64;
            let (b, bd, _) = self.joints_at(x, t);
            let (w_xi, w_b) = crate::model::kinematics::pfaffian(rl, &b);
            let m = w_xi.len();
            let a = DMatrix::from_fn(m, 3, |i, j| w_xi[i][j]);
            let rhs = DVector::from_fn(m, |i, _| {
                -w_b[i].iter().zip(&bd).map(|(p, q)| p * q).sum::<f64>()
            });
            let xi = a
                .svd(true, true)
                .solve(&rhs, 1e-9)
                .unwrap_or_else(|_| DVector::zeros(3));
            for c in 0..3 {
                let o = &mut x[xo + c * per..xo + (c + 1) * per];
                o[0] += xi[c] / self.quad as f64;
                for k in 1..=nh {
                    let (s, co) = (k as f64 * w * t).sin_cos();
                    o[k] += 2.0 * xi[c] * co / self.quad as f64;
                    o[nh + k] += 2.0 * xi[c] * s / self.quad as f64;
                }
            }
        }
        Ok(())
    }

    /// Levenberg–Marquardt from `x0` ([`levenberg_marquardt`]); returns the
    /// best point whether or not it met `tol` (the caller judges it).
    fn solve_from(
        &mut self,
        x0: Vec<f64>,
        max_iter: usize,
        tol: f64,
    ) -> Result<LmSolution, BalanceError> {
        match levenberg_marquardt(|x| self.residual(x), x0, max_iter, tol) {
            Ok(sol) | Err(LmError::NoConvergence(sol)) => Ok(sol),
            Err(LmError::Residual(e)) => Err(e),
        }
    }
}

/// Solves the harmonic balance of `model` (commanded joint a1) for `input`.
/// `warm` (unknowns of a previous solution with the same N) is tried first.
///
/// # Errors
/// [`BalanceError::CommandedJoint`], [`BalanceError::Setup`] for a
/// non-finite input, ω ≤ 0 or N = 0, [`BalanceError::NoConvergence`].
pub fn solve(
    model: &mut DynamicModel,
    input: BalanceInput,
    opts: &BalanceOptions,
    warm: Option<&[f64]>,
) -> Result<BalanceSolution, BalanceError> {
    if model.commanded().number() != 1 {
        return Err(BalanceError::CommandedJoint(model.commanded()));
    }
    if !(input.omega.is_finite() && input.omega > 0.0) {
        return Err(BalanceError::Setup(format!(
            "omega must be positive, got {}",
            input.omega
        )));
    }
    if !(input.offset_rad.is_finite() && input.amplitude_rad.is_finite()) {
        return Err(BalanceError::Setup(
            "input offset and amplitude must be finite".into(),
        ));
    }
    if opts.harmonics == 0 || opts.harmonics > 32 {
        return Err(BalanceError::Setup(format!(
            "harmonics must be 1..=32, got {}",
            opts.harmonics
        )));
    }
    let nh = opts.harmonics;
    let quad = if opts.quadrature == 0 {
        (16 * (2 * nh + 1)).max(64)
    } else {
        opts.quadrature.max(4 * nh + 2)
    };
    let snake = *model.snake();
    let cmd = Commanded::new(&snake, 1, 2)?;
    let mut pb = Problem {
        model,
        input,
        n_harm: nh,
        quad,
    };
    let per = 2 * nh + 1;
    let n = pb.unknowns();
    let mut starts: Vec<Vec<f64>> = Vec::new();
    if let Some(w) = warm.filter(|w| w.len() == n) {
        starts.push(w.to_vec());
    }
    for phi0 in [1.0, 2.0, 0.4, 2.8, -0.5] {
        let mut x = vec![0.0; n];
        for p in 0..pb.passive() {
            let lag = phi0 * (p + 1) as f64;
            x[p * per] = input.offset_rad;
            x[p * per + 1] = input.amplitude_rad * lag.cos();
            x[p * per + nh + 1] = input.amplitude_rad * lag.sin();
        }
        pb.xi_guess(&mut x)?;
        starts.push(x);
    }
    let scale = 1.0 + input.amplitude_rad.abs() * input.omega * input.omega;
    let tol = opts.tol * scale;
    let mut best: Option<LmSolution> = None;
    for x0 in starts {
        let sol = pb.solve_from(x0, opts.max_iter, tol)?;
        if best
            .as_ref()
            .is_none_or(|b| sol.residual_norm < b.residual_norm)
        {
            best = Some(sol);
        }
        if best.as_ref().is_some_and(|b| b.residual_norm <= tol) {
            break;
        }
    }
    let Some(LmSolution {
        x,
        residual_norm: norm,
        iterations: it,
    }) = best
    else {
        return Err(BalanceError::NoConvergence { residual: f64::NAN });
    };
    // Accept a residual within 1e3 of the tolerance (finite-difference
    // Jacobian limits the last digits); otherwise report failure.
    if norm.is_nan() || norm > 1e3 * tol {
        return Err(BalanceError::NoConvergence { residual: norm });
    }
    let input_phase = if input.amplitude_rad < 0.0 {
        std::f64::consts::PI
    } else {
        0.0
    };
    let joints = (0..pb.passive())
        .map(|p| {
            // α_p's series (the ξ series follow them in `x`).
            let c = &x[p * per..(p + 1) * per];
            let (b1, c1) = (c[1], c[nh + 1]);
            let lag = wrap_angle(c1.atan2(b1) - input_phase);
            JointHarmonics {
                joint: Joint::new(p + 2).unwrap_or(cmd.second),
                offset_rad: c[0],
                cos_rad: c[1..=nh].to_vec(),
                sin_rad: c[nh + 1..].to_vec(),
                magnitude_rad: b1.hypot(c1),
                phase_lag_rad: lag,
                phase_lag_secs: lag / input.omega,
            }
        })
        .collect();
    Ok(BalanceSolution {
        joints,
        residual: norm,
        iterations: it,
        unknowns: x,
    })
}

/// One cell of a phase map.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseCell {
    /// B_1 (rad).
    pub amplitude_rad: f64,
    /// ω (rad/s).
    pub omega: f64,
    /// The solution, or why there is none.
    pub solution: Result<BalanceSolution, BalanceError>,
}

/// Phase map over (B_1, ω) like Fig 14: rows of amplitudes solved in
/// parallel, each row swept in ω with warm starts.
#[must_use]
pub fn phase_map(
    model: &DynamicModel,
    offset_rad: f64,
    amplitudes_rad: &[f64],
    omegas: &[f64],
    opts: &BalanceOptions,
) -> Vec<PhaseCell> {
    amplitudes_rad
        .par_iter()
        .flat_map_iter(|&b1| {
            let mut md = model.clone();
            let mut warm: Option<Vec<f64>> = None;
            omegas
                .iter()
                .map(|&w| {
                    let input = BalanceInput {
                        offset_rad,
                        amplitude_rad: b1,
                        omega: w,
                    };
                    let sol = solve(&mut md, input, opts, warm.as_deref());
                    if let Ok(s) = &sol {
                        warm = Some(s.unknowns.clone());
                    }
                    PhaseCell {
                        amplitude_rad: b1,
                        omega: w,
                        solution: sol,
                    }
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Null vector of the (rows × cols) matrix [W; e_cᵀ] with rows = cols − 1
/// (W given row-major with `cols` columns, e_c the unit row of column `c`),
/// by signed maximal minors: n_j = (−1)^j det(A without column j). Smooth
/// in the entries and nonzero wherever the matrix has full rank.
fn null_vector(rows: usize, cols: usize, w: &[f64], c: usize) -> Vec<f64> {
    let mut a = DMatrix::zeros(rows, cols);
    for i in 0..rows - 1 {
        for j in 0..cols {
            a[(i, j)] = w[i * cols + j];
        }
    }
    a[(rows - 1, c)] = 1.0;
    (0..cols)
        .map(|j| {
            let minor = a.clone().remove_column(j);
            let d = minor.determinant();
            if j % 2 == 0 {
                d
            } else {
                -d
            }
        })
        .collect()
}
