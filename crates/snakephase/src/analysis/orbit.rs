//! Periodic orbits of the periodically forced dynamic model (§4, eqs 15–18)
//! by shooting, with their Floquet stability, and a period-by-period
//! steady-state search.
//!
//! # The period map
//! The dynamic simulator ([`crate::sim::dynamic`]) integrates the free
//! coordinates: the world pose of link 1 and the passive joints. The pose
//! is cyclic (the equations are invariant under SE(2)), so the state that
//! returns after one input period T is the passive state
//! s = (α_p …, α̇_p …): the passive joint angles, then their rates, in joint
//! order. [`OrbitProblem::lift`] builds a full simulator state from s at
//! time t (pose at the origin, commanded joint from the input, the pose
//! velocity from the wheel constraints of eq 3 by least squares, then the
//! kinetic-energy projection onto W q̇ = 0); the stroboscopic map is
//! P(s) = s(t_0 + T) of the run from t_0. A periodic orbit is a root of
//! P(s) − s = 0.
//!
//! For three links s = (α_2, α̇_2) is exactly the reduced state (away from
//! the singular line α_1 = α_2 the constraints fix ξ from ḃ). For m ≥ 4 the
//! consistent passive rates form a one-dimensional family (one velocity
//! degree of freedom beyond the input), so s over-parametrises the state:
//! the lift projects the rates, and the monodromy matrix carries m − 3
//! extra multipliers at (numerically) zero from that projection.
//!
//! # Shooting
//! Damped Newton on F(s) = P(s) − s with the Jacobian M − I, M the
//! monodromy matrix ∂P/∂s by central finite differences; the step is
//! halved until ‖F‖ decreases. The Floquet multipliers are the eigenvalues
//! of M at the converged orbit (complex pairs allowed); the orbit is stable
//! when every |μ| < 1.
//!
//! # Phase convention
//! `lag_rad` is the phase by which a passive joint's first harmonic lags the
//! commanded joint's: with x(t) ≈ A + B cos ωt + C sin ωt = A + M cos(ωt − φ)
//! over one period ([`first_harmonic`]), lag = wrap(φ_p − φ_c) in (−π, π]
//! (the convention of [`crate::analysis::harmonic_balance`] and Fig 14:
//! lag > 0 means α_p peaks lag/ω seconds after the input).
//!
//! # Mirror orbits
//! With springs at rest angle 0 the model is symmetric under reflection
//! b ↦ −b. When the input is half-wave antisymmetric, α_c(t + T/2) = −α_c(t)
//! (a zero-offset sinusoid), the mirror image of an orbit s(t) is
//! −s(t + T/2); [`find_orbits`] adds the mirror image of every orbit it
//! finds, which completes symmetry-broken pairs.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

use super::harmonic_balance::BalanceSolution;
use crate::gait::JointInput;
use crate::model::dynamics::DynamicModel;
use crate::model::Joint;
use crate::numerics::fourier::first_harmonic;
use crate::numerics::wrap_angle;
use crate::sim::dynamic::{DynamicSim, DEFAULT_BAUMGARTE_PER_SEC};
use crate::sim::frame::BodyFrame;
use crate::sim::integrator::Options;
use crate::sim::{relative, Ending, SimError, Trajectory};

/// Errors of the orbit analysis.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OrbitError {
    /// A bad period, state length or option.
    #[error("invalid orbit setup: {0}")]
    Setup(String),
    /// A run of the simulator failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A run ended by an event (a fold) before the period was over.
    #[error("the run ended {kind} at t = {t_secs:.6} s before the period was over")]
    Stopped {
        /// [`Ending::kind`] of the run.
        kind: &'static str,
        /// Event time (s).
        t_secs: f64,
    },
    /// Newton did not reach the tolerance.
    #[error("shooting did not converge after {iterations} iterations (residual {residual:.3e})")]
    NoConvergence {
        /// ‖P(s) − s‖_∞ at the best iterate.
        residual: f64,
        /// Newton iterations done.
        iterations: usize,
    },
    /// M − I was singular (a multiplier at 1: a bifurcation point).
    #[error("the Newton matrix M - I is singular (a Floquet multiplier is 1)")]
    SingularJacobian,
}

/// The forced problem: model, input, period and the integrator settings of
/// every run.
#[derive(Clone, Debug)]
pub struct OrbitProblem {
    /// The model (its commanded joint is driven by `input`).
    pub model: DynamicModel,
    /// The commanded joint's input, periodic with `period_secs`.
    pub input: Arc<dyn JointInput>,
    /// Input period T (s).
    pub period_secs: f64,
    /// Phase of the stroboscopic section t_0 (s): P maps s(t_0) to s(t_0 + T).
    pub t0_secs: f64,
    /// Baumgarte rate of the simulator (1/s).
    pub baumgarte_per_sec: f64,
    /// Integrator options of every run (`dt_out` is set per run).
    pub options: Options,
    /// The frame of an orbit's displacement per period.
    pub frame: BodyFrame,
}

impl OrbitProblem {
    /// A problem with t_0 = 0, the default Baumgarte rate and high accuracy
    /// (rtol 1e-10, atol 1e-12), as the shooting needs.
    #[must_use]
    pub fn new(model: DynamicModel, input: Arc<dyn JointInput>, period_secs: f64) -> Self {
        Self {
            model,
            input,
            period_secs,
            t0_secs: 0.0,
            baumgarte_per_sec: DEFAULT_BAUMGARTE_PER_SEC,
            options: Options {
                rtol: 1e-10,
                atol: 1e-12,
                ..Options::default()
            },
            frame: BodyFrame::Head,
        }
    }

    /// The passive joints, in joint order (the order of s).
    #[must_use]
    pub fn passive_joints(&self) -> Vec<Joint> {
        let c = self.model.commanded();
        (1..=self.model.snake().joints())
            .filter_map(|k| Joint::new(k).ok())
            .filter(|&j| j != c)
            .collect()
    }

    /// Length of the passive state s: 2 (m − 2).
    #[must_use]
    pub(crate) fn state_len(&self) -> usize {
        2 * (self.model.snake().joints() - 1)
    }

    fn check(&self, s: &[f64]) -> Result<(), OrbitError> {
        let t = self.period_secs;
        if !(t.is_finite() && t > 0.0 && self.t0_secs.is_finite()) {
            return Err(OrbitError::Setup(format!(
                "need a positive period and a finite t0, got {t} and {}",
                self.t0_secs
            )));
        }
        if s.len() != self.state_len() {
            return Err(OrbitError::Setup(format!(
                "expected a passive state of {} values, got {}",
                self.state_len(),
                s.len()
            )));
        }
        if s.iter().any(|v| !v.is_finite()) {
            return Err(OrbitError::Setup("passive state must be finite".into()));
        }
        Ok(())
    }

    /// A simulator of the problem.
    #[must_use]
    pub fn simulator(&self) -> DynamicSim {
        let mut sim = DynamicSim::new(self.model.clone(), self.input.clone());
        sim.baumgarte_per_sec = self.baumgarte_per_sec;
        sim
    }

    /// The full simulator state y at time `t_secs` for passive state `s`
    /// (see the module docs).
    ///
    /// # Errors
    /// A wrong length, or a model failure.
    pub fn lift(&self, t_secs: f64, s: &[f64]) -> Result<Vec<f64>, OrbitError> {
        self.check(s)?;
        let mut md = self.model.clone();
        let n = md.coords();
        let m = md.snake().links();
        let cc = md.commanded_coord();
        let np = s.len() / 2;
        let inp = self.input.at(t_secs);
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        q[cc] = inp.angle_rad;
        qd[cc] = inp.rate;
        let passive: Vec<usize> = (3..n).filter(|&i| i != cc).collect();
        for (k, &i) in passive.iter().enumerate() {
            q[i] = s[k];
            qd[i] = s[np + k];
        }
        let w = md
            .constraint_matrix(&q)
            .map_err(|e| OrbitError::Sim(e.into()))?;
        let a = DMatrix::from_fn(m, 3, |r, c| w[r * n + c]);
        let rhs = DVector::from_fn(m, |r, _| -(3..n).map(|c| w[r * n + c] * qd[c]).sum::<f64>());
        if let Ok(v) = a.svd(true, true).solve(&rhs, 1e-12) {
            qd[..3].copy_from_slice(v.as_slice());
        }
        let qd = md
            .project_velocity(&q, &qd, inp.rate)
            .map_err(|e| OrbitError::Sim(e.into()))?;
        let mut y: Vec<f64> = (0..n).filter(|&i| i != cc).map(|i| q[i]).collect();
        y.extend((0..n).filter(|&i| i != cc).map(|i| qd[i]));
        Ok(y)
    }

    /// The passive state s of a full simulator state y.
    #[must_use]
    pub(crate) fn passive_state(&self, y: &[f64]) -> Vec<f64> {
        let nf = y.len() / 2;
        y[3..nf].iter().chain(&y[nf + 3..]).copied().collect()
    }

    /// Runs from full state `y0` at `t0` over `span` seconds, sampling every
    /// `dt_out`; fails unless the run completes.
    fn run_full(
        &self,
        t0: f64,
        y0: &[f64],
        span: f64,
        dt_out: f64,
    ) -> Result<crate::sim::dynamic::DynamicRun, OrbitError> {
        let mut sim = self.simulator();
        let opts = Options {
            dt_out,
            ..self.options
        };
        let run = sim.run(t0, y0, t0 + span, &opts)?;
        match run.trajectory.ending {
            Ending::Completed => Ok(run),
            e => Err(OrbitError::Stopped {
                kind: e.kind(),
                t_secs: e.time_secs().unwrap_or(f64::NAN),
            }),
        }
    }

    /// The stroboscopic map P(s): the passive state one period after
    /// t_0 of the run lifted from `s` at t_0.
    ///
    /// # Errors
    /// A bad state, a failed run, or a fold within the period.
    pub(crate) fn period_map(&self, s: &[f64]) -> Result<Vec<f64>, OrbitError> {
        let y0 = self.lift(self.t0_secs, s)?;
        let t = self.period_secs;
        let run = self.run_full(self.t0_secs, &y0, t, t)?;
        Ok(self.passive_state(&run.final_state))
    }

    /// The monodromy matrix ∂P/∂s at `s` by central differences with
    /// relative step `step` (per component h = step·max(1, |s_j|)).
    ///
    /// # Errors
    /// As [`OrbitProblem::period_map`].
    pub(crate) fn monodromy(&self, s: &[f64], step: f64) -> Result<DMatrix<f64>, OrbitError> {
        let n = s.len();
        let mut mat = DMatrix::zeros(n, n);
        for j in 0..n {
            let h = step * s[j].abs().max(1.0);
            let (mut sp, mut sm) = (s.to_vec(), s.to_vec());
            sp[j] += h;
            sm[j] -= h;
            let (fp, fm) = (self.period_map(&sp)?, self.period_map(&sm)?);
            for i in 0..n {
                mat[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        Ok(mat)
    }

    /// Whether the input is half-wave antisymmetric, α_c(t + T/2) = −α_c(t)
    /// (checked at 64 times over one period to 1e-9 rad): then mirror
    /// orbits exist.
    #[must_use]
    pub(crate) fn input_is_antisymmetric(&self) -> bool {
        let t = self.period_secs;
        (0..64).all(|k| {
            let tk = self.t0_secs + t * k as f64 / 64.0;
            let (a, b) = (
                self.input.at(tk).angle_rad,
                self.input.at(tk + 0.5 * t).angle_rad,
            );
            (a + b).abs() <= 1e-9 * (1.0 + a.abs())
        })
    }

    /// The mirror image at t_0 of the trajectory through `s`: −s(t_0 + T/2)
    /// (exact for an orbit when the input is half-wave antisymmetric).
    ///
    /// # Errors
    /// As [`OrbitProblem::period_map`].
    pub(crate) fn mirror(&self, s: &[f64]) -> Result<Vec<f64>, OrbitError> {
        let y0 = self.lift(self.t0_secs, s)?;
        let half = 0.5 * self.period_secs;
        let run = self.run_full(self.t0_secs, &y0, half, half)?;
        Ok(self
            .passive_state(&run.final_state)
            .iter()
            .map(|v| -v)
            .collect())
    }
}

/// Options of the shooting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShootOptions {
    /// Most Newton iterations (default 30).
    pub max_iter: usize,
    /// Convergence: ‖P(s) − s‖_∞ below this (rad, rad/s; default 1e-8).
    pub tol: f64,
    /// Relative finite-difference step of the monodromy (default 1e-5).
    pub fd_step: f64,
    /// Two orbits are the same when their states differ by less than this
    /// (∞-norm; default 1e-4).
    pub dedupe_tol: f64,
    /// Samples per period for the harmonics of an orbit (default 256).
    pub samples: usize,
}

impl Default for ShootOptions {
    fn default() -> Self {
        Self {
            max_iter: 30,
            tol: 1e-8,
            fd_step: 1e-5,
            dedupe_tol: 1e-4,
            samples: 256,
        }
    }
}

/// One Floquet multiplier μ: an eigenvalue of the monodromy matrix.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FloquetMultiplier {
    /// Re μ.
    pub re: f64,
    /// Im μ.
    pub im: f64,
    /// |μ|: perturbations grow by this factor per period.
    pub modulus: f64,
}

/// The multipliers of a monodromy matrix (its eigenvalues, complex pairs
/// allowed), largest modulus first; none for an empty matrix.
#[must_use]
pub fn multipliers(m: &DMatrix<f64>) -> Vec<FloquetMultiplier> {
    if m.is_empty() {
        return Vec::new();
    }
    let mut out: Vec<FloquetMultiplier> = m
        .complex_eigenvalues()
        .iter()
        .map(|z| FloquetMultiplier {
            re: z.re,
            im: z.im,
            modulus: z.norm(),
        })
        .collect();
    out.sort_by(|a, b| b.modulus.total_cmp(&a.modulus));
    out
}

/// First harmonic of one passive joint on an orbit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrbitJoint {
    /// The joint, e.g. `a2`.
    pub joint: String,
    /// Mean angle A over the period (rad).
    pub offset_rad: f64,
    /// First-harmonic magnitude √(B² + C²) (rad).
    pub magnitude_rad: f64,
    /// Lag of the first harmonic behind the commanded joint's (rad,
    /// (−π, π]; see the module docs).
    pub lag_rad: f64,
}

/// A periodic orbit of the forced dynamic model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Orbit {
    /// Passive state s at t_0 (angles in rad, then rates in rad/s).
    pub state: Vec<f64>,
    /// Section time t_0 (s).
    pub t0_secs: f64,
    /// Period (s).
    pub period_secs: f64,
    /// Lag of the first passive joint (α_2 when a1 is commanded) behind the
    /// commanded joint (rad, (−π, π]).
    pub lag_rad: f64,
    /// Per passive joint, in joint order.
    pub joints: Vec<OrbitJoint>,
    /// Eigenvalues of the monodromy matrix, largest modulus first.
    pub floquet: Vec<FloquetMultiplier>,
    /// Whether every |μ| < 1.
    pub stable: bool,
    /// Displacement (x, y in units of R's length, θ in rad) over one
    /// period in the frame `frame` at the period's start.
    pub displacement_body: [f64; 3],
    /// The frame of `displacement_body`.
    pub frame: String,
    /// ‖P(s) − s‖_∞ at the orbit.
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// Newton's iterate: (s, ‖F‖, iterations).
fn newton(
    pb: &OrbitProblem,
    start: &[f64],
    opts: &ShootOptions,
) -> Result<(Vec<f64>, f64, usize), OrbitError> {
    let n = start.len();
    let mut s = start.to_vec();
    let residual = |s: &[f64]| -> Result<Vec<f64>, OrbitError> {
        let p = pb.period_map(s)?;
        Ok(p.iter().zip(s).map(|(a, b)| a - b).collect())
    };
    let mut f = residual(&s)?;
    let mut norm = norm_inf(&f);
    let mut it = 0;
    while norm > opts.tol {
        if it >= opts.max_iter {
            return Err(OrbitError::NoConvergence {
                residual: norm,
                iterations: it,
            });
        }
        it += 1;
        let jac = pb.monodromy(&s, opts.fd_step)? - DMatrix::identity(n, n);
        let mut step = jac
            .lu()
            .solve(&-DVector::from_column_slice(&f))
            .ok_or(OrbitError::SingularJacobian)?;
        // No step longer than 1 (rad or rad/s): Newton from far away.
        let len = step.amax();
        if len > 1.0 {
            step /= len;
        }
        let mut lam = 1.0;
        let mut accepted = false;
        for _ in 0..10 {
            let trial: Vec<f64> = s
                .iter()
                .zip(step.iter())
                .map(|(a, d)| a + lam * d)
                .collect();
            if let Ok(ft) = residual(&trial) {
                let nt = norm_inf(&ft);
                if nt < norm {
                    (s, f, norm) = (trial, ft, nt);
                    accepted = true;
                    break;
                }
            }
            lam *= 0.5;
        }
        if !accepted {
            // At the noise floor of the integrator, accept a residual
            // within 100× of the tolerance.
            if norm <= 100.0 * opts.tol {
                break;
            }
            return Err(OrbitError::NoConvergence {
                residual: norm,
                iterations: it,
            });
        }
    }
    Ok((s, norm, it))
}

/// Offset, magnitude and phase atan2(C, B) of the first harmonic of every
/// joint (commanded first) over one period of the orbit through `s`, and
/// the displacement over the period in the problem's frame.
fn harmonics(
    pb: &OrbitProblem,
    s: &[f64],
    samples: usize,
) -> Result<(Vec<[f64; 3]>, [f64; 3]), OrbitError> {
    let t = pb.period_secs;
    let omega = std::f64::consts::TAU / t;
    let y0 = pb.lift(pb.t0_secs, s)?;
    let run = pb.run_full(pb.t0_secs, &y0, t, t / samples.max(16) as f64)?;
    let tr = &run.trajectory;
    let cc = pb.model.commanded().index();
    let joints: Vec<usize> = std::iter::once(cc)
        .chain(pb.passive_joints().iter().map(|j| j.index()))
        .collect();
    let harmonics = joints
        .iter()
        .map(|&j| {
            let v: Vec<f64> = tr.b_rad.iter().map(|b| b[j]).collect();
            let h = first_harmonic(&tr.t_secs, &v, omega);
            [h.offset, h.magnitude, h.phase]
        })
        .collect();
    let (g0, g1) = (tr.g_world[0], tr.g_world[tr.len() - 1]);
    let delta = pb
        .frame
        .conjugate(pb.model.snake(), &tr.b_rad[0], relative(g0, g1));
    Ok((harmonics, delta))
}

/// Finds the periodic orbit nearest (in Newton's sense) to the passive
/// state `start` at t_0, with its harmonics and Floquet multipliers.
///
/// # Errors
/// [`OrbitError::NoConvergence`] (with the residual reached),
/// [`OrbitError::SingularJacobian`], a bad setup, or a run that fails or
/// folds at the converged state.
pub fn shoot(pb: &OrbitProblem, start: &[f64], opts: &ShootOptions) -> Result<Orbit, OrbitError> {
    pb.check(start)?;
    if !(opts.tol > 0.0 && opts.fd_step > 0.0 && opts.dedupe_tol > 0.0) {
        return Err(OrbitError::Setup(
            "tolerances and the finite-difference step must be positive".into(),
        ));
    }
    let (s, residual, iterations) = newton(pb, start, opts)?;
    let floquet = multipliers(&pb.monodromy(&s, opts.fd_step)?);
    let (h, displacement_body) = harmonics(pb, &s, opts.samples)?;
    let joints: Vec<OrbitJoint> = pb
        .passive_joints()
        .iter()
        .zip(&h[1..])
        .map(|(j, p)| OrbitJoint {
            joint: j.to_string(),
            offset_rad: p[0],
            magnitude_rad: p[1],
            lag_rad: wrap_angle(p[2] - h[0][2]),
        })
        .collect();
    Ok(Orbit {
        state: s,
        t0_secs: pb.t0_secs,
        period_secs: pb.period_secs,
        lag_rad: joints.first().map_or(f64::NAN, |j| j.lag_rad),
        joints,
        stable: floquet.iter().all(|m| m.modulus < 1.0),
        floquet,
        displacement_body,
        frame: pb.frame.to_string(),
        residual,
        iterations,
    })
}

/// A start that did not lead to an orbit.
#[derive(Clone, Debug, PartialEq)]
pub struct FailedStart {
    /// Index into the starts given (mirror images are not counted).
    pub start: usize,
    /// Why.
    pub error: OrbitError,
}

/// The distinct orbits found from a list of starts.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitSearch {
    /// Distinct orbits, in the order found (mirror images follow their
    /// originals).
    pub orbits: Vec<Orbit>,
    /// Starts that failed.
    pub failed: Vec<FailedStart>,
}

/// Shoots from every start (passive states at t_0), adds the mirror image
/// of every orbit found when the input is half-wave antisymmetric (see the
/// module docs), and keeps the distinct orbits.
///
/// # Errors
/// [`OrbitError::Setup`] for a start of the wrong length; failures of
/// single starts are listed in [`OrbitSearch::failed`].
pub fn find_orbits(
    pb: &OrbitProblem,
    starts: &[Vec<f64>],
    opts: &ShootOptions,
) -> Result<OrbitSearch, OrbitError> {
    for s in starts {
        pb.check(s)?;
    }
    let known = |orbits: &[Orbit], s: &[f64]| {
        orbits.iter().any(|o| {
            o.state
                .iter()
                .zip(s)
                .all(|(a, b)| (a - b).abs() < opts.dedupe_tol)
        })
    };
    let mirrors = pb.input_is_antisymmetric();
    let mut out = OrbitSearch {
        orbits: Vec::new(),
        failed: Vec::new(),
    };
    for (k, s0) in starts.iter().enumerate() {
        let orbit = match shoot(pb, s0, opts) {
            Ok(o) => o,
            Err(error) => {
                out.failed.push(FailedStart { start: k, error });
                continue;
            }
        };
        if known(&out.orbits, &orbit.state) {
            continue;
        }
        let image = if mirrors {
            pb.mirror(&orbit.state).ok()
        } else {
            None
        };
        out.orbits.push(orbit);
        if let Some(m) = image.filter(|m| !known(&out.orbits, m)) {
            if let Ok(o) = shoot(pb, &m, opts) {
                if !known(&out.orbits, &o.state) {
                    out.orbits.push(o);
                }
            }
        }
    }
    Ok(out)
}

/// The passive state at `t_secs` of a harmonic-balance solution (eq 20):
/// every passive joint's series and its derivative, angles then rates — a
/// start for [`shoot`]. `omega` is the input's ω (rad/s).
#[must_use]
pub fn start_from_balance(sol: &BalanceSolution, omega: f64, t_secs: f64) -> Vec<f64> {
    let (mut angles, mut rates) = (Vec::new(), Vec::new());
    for j in &sol.joints {
        let (mut v, mut dv) = (j.offset_rad, 0.0);
        for (k, (b, c)) in j.cos_rad.iter().zip(&j.sin_rad).enumerate() {
            let kw = (k + 1) as f64 * omega;
            let (sn, cs) = (kw * t_secs).sin_cos();
            v += b * cs + c * sn;
            dv += kw * (c * cs - b * sn);
        }
        angles.push(v);
        rates.push(dv);
    }
    angles.extend(rates);
    angles
}

/// Options of [`steady_state`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyOptions {
    /// Settled when the period-to-period change ‖s_{k+1} − s_k‖_∞ is below
    /// this (default 1e-6).
    pub tol: f64,
    /// Most periods to simulate (default 400).
    pub max_periods: usize,
    /// Acceleration: once the change is below this, shoot from the current
    /// state and finish on the orbit if Newton converges (default `None`:
    /// simulate only).
    pub shoot_below: Option<f64>,
    /// Options of that shooting.
    pub shoot: ShootOptions,
    /// Keep the sampled run, this many samples per period
    /// ([`SteadyState::trajectory`]; default `None`: keep nothing).
    pub samples_per_period: Option<usize>,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        Self {
            tol: 1e-6,
            max_periods: 400,
            shoot_below: None,
            shoot: ShootOptions::default(),
            samples_per_period: None,
        }
    }
}

/// Result of [`steady_state`].
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyState {
    /// Passive state at the end (at t_0 + periods·T; the orbit's state when
    /// shooting finished the search).
    pub state: Vec<f64>,
    /// Full simulator state at the end of the last simulated period.
    pub final_state: Vec<f64>,
    /// Periods simulated.
    pub periods: usize,
    /// Last period-to-period change ‖s_{k+1} − s_k‖_∞.
    pub change: f64,
    /// Mean contraction of the change per period over the last (up to) ten
    /// periods, (Δ_k / Δ_{k−10})^{1/10}: an estimate of the leading Floquet
    /// multiplier's modulus once the run is in the linear regime (NaN
    /// after a single period).
    pub contraction: f64,
    /// Whether the change fell below the tolerance (or shooting converged);
    /// `false` means the period cap was hit: not settled.
    pub converged: bool,
    /// The orbit, when the search finished by shooting.
    pub orbit: Option<Orbit>,
    /// The whole sampled run from t_0, when
    /// [`SteadyOptions::samples_per_period`] is set.
    pub trajectory: Option<Trajectory>,
}

/// Runs the problem period after period from the full simulator state `y0`
/// at t_0 until the passive state repeats to `opts.tol`, or the cap is hit
/// (then `converged` is false); optionally finishes by shooting.
///
/// # Errors
/// A bad setup, a failed run or a fold.
pub fn steady_state(
    pb: &OrbitProblem,
    y0: &[f64],
    opts: &SteadyOptions,
) -> Result<SteadyState, OrbitError> {
    if y0.len() != pb.state_len() + 6 {
        return Err(OrbitError::Setup(format!(
            "expected a simulator state of {} values, got {}",
            pb.state_len() + 6,
            y0.len()
        )));
    }
    pb.check(&pb.passive_state(y0))?;
    let t = pb.period_secs;
    let mut y = y0.to_vec();
    let mut s = pb.passive_state(&y);
    let mut changes: Vec<f64> = Vec::new();
    let done = |y: Vec<f64>, s: Vec<f64>, changes: &[f64]| {
        let k = changes.len();
        let back = (k.max(1) - 1).min(10);
        let change = changes.last().copied().unwrap_or(f64::NAN);
        SteadyState {
            state: s,
            final_state: y,
            periods: k,
            change,
            contraction: if back == 0 {
                f64::NAN
            } else {
                (change / changes[k - 1 - back]).powf(1.0 / back as f64)
            },
            converged: true,
            orbit: None,
            trajectory: None,
        }
    };
    let dt_out = opts
        .samples_per_period
        .map_or(t, |n| t / n.clamp(1, 100_000) as f64);
    let mut kept: Option<Trajectory> = None;
    let mut shoot_below = opts.shoot_below;
    for k in 0..opts.max_periods {
        let t0 = pb.t0_secs + k as f64 * t;
        let run = pb.run_full(t0, &y, t, dt_out)?;
        y = run.final_state;
        if opts.samples_per_period.is_some() {
            match kept.as_mut() {
                Some(k) => k.append(run.trajectory),
                None => kept = Some(run.trajectory),
            }
        }
        let s_new = pb.passive_state(&y);
        let change = s_new
            .iter()
            .zip(&s)
            .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        changes.push(change);
        s = s_new;
        if change < opts.tol {
            let mut r = done(y, s, &changes);
            r.trajectory = kept;
            return Ok(r);
        }
        // The input is T-periodic, so the section at t0 + (k+1)T is the
        // problem's own section t_0. A failed shooting is tried again only
        // once the change has fallen a hundredfold.
        if shoot_below.is_some_and(|b| change < b) {
            if let Ok(o) = shoot(pb, &s, &opts.shoot) {
                let mut r = done(y, o.state.clone(), &changes);
                r.orbit = Some(o);
                r.trajectory = kept;
                return Ok(r);
            }
            shoot_below = Some(change * 1e-2);
        }
    }
    let mut r = done(y, s, &changes);
    r.converged = false;
    r.trajectory = kept;
    Ok(r)
}
