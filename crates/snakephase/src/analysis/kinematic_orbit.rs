//! Periodic orbits of the kinematic model (§3) under a periodic gait of the
//! two commanded joints: the passive joints' return map, its fixed points
//! and their Floquet multipliers, and where the starts that reach no orbit
//! end (a lock at ±π, Fig 6, or the singular set).
//!
//! # The return map
//! The commanded joints follow T-periodic inputs; every other joint is
//! passive, driven by the constraints, ḃ_p = J(b) ḃ_c (eq 4). The pose is
//! cyclic, so the state that returns after one period is the passive
//! angles s = α_p(t₀) alone, in joint order (t₀ = 0: the gaits fix the
//! phase). The return map is P(s) = α_p(T) of the kinematic run from s; a
//! fixed point is a periodic orbit of the whole shape, and the eigenvalues
//! of DP there are its multipliers: the orbit is stable when every |μ| < 1.
//! For one passive joint P is a map of an interval, and the time-reversed
//! gait's map is P⁻¹: the same fixed point, multiplier 1/μ.
//!
//! # How the map is solved
//! P is evaluated by the simulator of [`crate::sim::kinematic`] (its lock
//! and singular events tell a start's fate). Fixed points by damped Newton
//! on P(s) − s with a forward-difference Jacobian; the multipliers of a
//! fixed point from the variational equation Φ̇ = ∂f/∂s Φ along the orbit
//! (classical RK4 on the reduced passive dynamics f = J ḃ_c, ∂f/∂s by
//! central differences of the connection) — a second computation beside
//! the finite differences of the map that the tests compare it with.

use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

pub use super::orbit::multipliers;
use super::orbit::FloquetMultiplier;
use crate::gait::JointInput;
use crate::model::{Commanded, Snake};
use crate::numerics::rk4::{rk4_step, Rk4Work};
use crate::sim::frame::BodyFrame;
use crate::sim::integrator::Options;
use crate::sim::kinematic::{
    simulate, CommandInput, KinematicSetup, DEFAULT_DET_TOL, DEFAULT_LOCK_TOL,
};
use crate::sim::{relative, Ending, SimError, Trajectory};

/// Samples per period of the runs whose samples are read (min |det|,
/// joint ranges, the orbit's loop).
pub const SAMPLES_PER_PERIOD: usize = 128;

/// RK4 steps per period of the variational equation (error ~(T/N)⁴).
pub const VARIATIONAL_STEPS: usize = 2048;

/// Why a run of the return map did not complete a period.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Fate {
    /// A passive joint reached the lock at ±π (Fig 6).
    Locked {
        /// The joint, e.g. `a4`.
        joint: String,
        /// Time from the start of the first period (s).
        t_secs: f64,
    },
    /// The constraint system became singular.
    Singular {
        /// Time from the start of the first period (s).
        t_secs: f64,
    },
    /// The simulation failed otherwise (a start already locked or
    /// singular, integrator failure).
    Failed {
        /// What failed.
        reason: String,
    },
}

impl std::fmt::Display for Fate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Locked { joint, t_secs } => write!(f, "{joint} locked at t = {t_secs:.4} s"),
            Self::Singular { t_secs } => write!(f, "singular configuration at t = {t_secs:.4} s"),
            Self::Failed { reason } => write!(f, "{reason}"),
        }
    }
}

/// The periodic kinematic problem: robot, commanded pair, gaits, period
/// and the simulator's settings.
#[derive(Clone, Debug)]
pub struct KinematicOrbitProblem {
    /// The robot.
    pub snake: Snake,
    /// The commanded pair.
    pub commanded: Commanded,
    /// Inputs of `commanded.first` and `commanded.second`, T-periodic.
    pub inputs: [Arc<dyn JointInput>; 2],
    /// Gait period T (s).
    pub period_secs: f64,
    /// The frame of the reported displacement.
    pub frame: BodyFrame,
    /// Singular event on |det / det₀| (see [`KinematicSetup::det_tol`]).
    pub det_tol: f64,
    /// An absolute floor on |det| of the row-normalised constraint matrix:
    /// each run's singular event sits at max(`det_tol`, floor / |det₀|),
    /// det₀ at the run's own start (`None`: `det_tol` alone).
    pub det_floor: Option<f64>,
    /// Lock event: distance from ±π (rad).
    pub lock_tol: f64,
    /// Integrator options (`dt_out` is set per run).
    pub options: Options,
}

/// One period run from a passive state.
#[derive(Clone, Debug)]
pub struct PeriodRun {
    /// Passive angles at the period's end (rad, joint order).
    pub end: Vec<f64>,
    /// The samples of the period.
    pub trajectory: Trajectory,
}

impl KinematicOrbitProblem {
    /// A problem with the simulator's default events, displacement in
    /// link 1's frame and tight tolerances (rtol 1e-10, atol 1e-12), as
    /// the fixed-point search needs.
    #[must_use]
    pub fn new(
        snake: Snake,
        commanded: Commanded,
        inputs: [Arc<dyn JointInput>; 2],
        period_secs: f64,
    ) -> Self {
        Self {
            snake,
            commanded,
            inputs,
            period_secs,
            frame: BodyFrame::Head,
            det_tol: DEFAULT_DET_TOL,
            det_floor: None,
            lock_tol: DEFAULT_LOCK_TOL,
            options: Options {
                rtol: 1e-10,
                atol: 1e-12,
                ..Options::default()
            },
        }
    }

    /// 0-based passive joints, ascending (the order of s).
    #[must_use]
    pub fn passive(&self) -> Vec<usize> {
        let c = self.commanded;
        (0..self.snake.joints())
            .filter(|&l| l != c.first.index() && l != c.second.index())
            .collect()
    }

    /// Names of the passive joints (`a3`, …), the order of s.
    #[must_use]
    pub fn passive_names(&self) -> Vec<String> {
        self.passive()
            .iter()
            .map(|p| format!("a{}", p + 1))
            .collect()
    }

    /// Whether every input repeats after one period: angle and rate at 64
    /// times over [0, 2T] against a period later, to 1e-9 (relative).
    #[must_use]
    pub fn inputs_are_periodic(&self) -> bool {
        let t = self.period_secs;
        if !(t.is_finite() && t > 0.0) {
            return false;
        }
        self.inputs.iter().all(|inp| {
            (0..64).all(|k| {
                let tk = 2.0 * t * f64::from(k) / 64.0 + 0.0137;
                let (a0, r0) = inp.angle_rate(tk);
                let (a1, r1) = inp.angle_rate(tk + t);
                let close = |p: f64, q: f64| (p - q).abs() <= 1e-9 * (1.0 + p.abs().max(q.abs()));
                close(a0, a1) && close(r0, r1)
            })
        })
    }

    fn setup(&self, s: &[f64]) -> KinematicSetup {
        let inputs = self.inputs.clone().map(CommandInput::Open);
        let mut setup = KinematicSetup::new(self.snake, self.commanded, inputs, s.to_vec());
        setup.det_tol = self.det_tol;
        if let Some(floor) = self.det_floor {
            let mut b = vec![0.0; self.snake.joints()];
            for (&p, v) in self.passive().iter().zip(s) {
                b[p] = *v;
            }
            b[self.commanded.first.index()] = self.inputs[0].angle_rate(0.0).0;
            b[self.commanded.second.index()] = self.inputs[1].angle_rate(0.0).0;
            if let Ok(c) = self.snake.connection(self.commanded, &b) {
                let d0 = c.det_normalized.abs();
                if d0 > 0.0 {
                    setup.det_tol = self.det_tol.max(floor / d0).min(0.999);
                }
            }
        }
        setup.lock_tol = self.lock_tol;
        setup
    }

    /// Runs `periods` periods from passive state `s` at t = 0 with
    /// `samples` samples per period.
    ///
    /// # Errors
    /// The [`Fate`] of a run that did not complete.
    pub fn run(&self, s: &[f64], periods: usize, samples: usize) -> Result<PeriodRun, Fate> {
        let t = self.period_secs;
        let opts = Options {
            dt_out: t / samples.max(1) as f64,
            ..self.options
        };
        let run = simulate(self.setup(s), t * periods.max(1) as f64, &opts).map_err(fate_of)?;
        let tr = run.trajectory;
        match tr.ending {
            Ending::Completed => {}
            Ending::Locked { t_secs, joint } | Ending::Folded { t_secs, joint } => {
                return Err(Fate::Locked {
                    joint: joint.to_string(),
                    t_secs,
                })
            }
            Ending::Singular { t_secs, .. } => return Err(Fate::Singular { t_secs }),
        }
        let passive = self.passive();
        let end = tr
            .b_rad
            .last()
            .map(|b| passive.iter().map(|&p| b[p]).collect())
            .ok_or_else(|| Fate::Failed {
                reason: "the run produced no samples".into(),
            })?;
        Ok(PeriodRun {
            end,
            trajectory: tr,
        })
    }

    /// The return map P(s): the passive angles one period after s.
    ///
    /// # Errors
    /// The [`Fate`] of a run that did not complete the period.
    pub(crate) fn period_map(&self, s: &[f64]) -> Result<Vec<f64>, Fate> {
        Ok(self.run(s, 1, 1)?.end)
    }

    /// ∂P/∂s by central differences of the map, step `h` (rad).
    ///
    /// # Errors
    /// A run that did not complete.
    #[cfg(test)]
    pub(crate) fn monodromy_fd(&self, s: &[f64], h: f64) -> Result<DMatrix<f64>, Fate> {
        let n = s.len();
        let mut m = DMatrix::zeros(n, n);
        for j in 0..n {
            let (mut sp, mut sm) = (s.to_vec(), s.to_vec());
            sp[j] += h;
            sm[j] -= h;
            let (fp, fm) = (self.period_map(&sp)?, self.period_map(&sm)?);
            for i in 0..n {
                m[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        Ok(m)
    }

    /// The reduced passive dynamics f(t, s) = J(b) ḃ_c (eq 4) into `out`;
    /// `passive` is [`Self::passive`].
    fn passive_rates(
        &self,
        passive: &[usize],
        t: f64,
        s: &[f64],
        b: &mut [f64],
        out: &mut [f64],
    ) -> bool {
        let c = self.commanded;
        let (a0, r0) = self.inputs[0].angle_rate(t);
        let (a1, r1) = self.inputs[1].angle_rate(t);
        for (&p, v) in passive.iter().zip(s) {
            b[p] = *v;
        }
        b[c.first.index()] = a0;
        b[c.second.index()] = a1;
        match self.snake.connection(c, b) {
            Ok(conn) => {
                for (o, row) in out.iter_mut().zip(&conn.jac) {
                    *o = row[0] * r0 + row[1] * r1;
                }
                true
            }
            Err(_) => false,
        }
    }

    /// The monodromy matrix of the orbit through `s` from the variational
    /// equation (see the module docs), `steps` RK4 steps over the period.
    ///
    /// # Errors
    /// [`Fate::Singular`] where the constraint solve fails along the way.
    pub(crate) fn monodromy_variational(
        &self,
        s: &[f64],
        steps: usize,
    ) -> Result<DMatrix<f64>, Fate> {
        let n = s.len();
        let steps = steps.max(16);
        let dt = self.period_secs / steps as f64;
        let mut y = s.to_vec();
        for i in 0..n {
            y.extend((0..n).map(|j| if i == j { 1.0 } else { 0.0 }));
        }
        let passive = self.passive();
        let mut b = vec![0.0; self.snake.joints()];
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        let mut ok = true;
        let h = 1e-6;
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
            let (st, phi) = y.split_at(n);
            ok &= self.passive_rates(&passive, t, st, &mut b, &mut dy[..n]);
            // D = ∂f/∂s, column by column; Φ stored row-major: Φ̇ = D Φ.
            let mut d = vec![0.0; n * n];
            let mut sh = st.to_vec();
            for j in 0..n {
                sh[j] = st[j] + h;
                ok &= self.passive_rates(&passive, t, &sh, &mut b, &mut fp);
                sh[j] = st[j] - h;
                ok &= self.passive_rates(&passive, t, &sh, &mut b, &mut fm);
                sh[j] = st[j];
                for i in 0..n {
                    d[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
                }
            }
            for i in 0..n {
                for j in 0..n {
                    dy[n + i * n + j] = (0..n).map(|k| d[i * n + k] * phi[k * n + j]).sum();
                }
            }
        };
        let mut w = Rk4Work::new(y.len());
        for k in 0..steps {
            rk4_step(&mut f, k as f64 * dt, &mut y, dt, &mut w);
        }
        if !ok || y.iter().any(|v| !v.is_finite()) {
            return Err(Fate::Singular { t_secs: f64::NAN });
        }
        Ok(DMatrix::from_row_slice(n, n, &y[n..]))
    }
}

/// Converts a simulator error into a fate.
fn fate_of(e: SimError) -> Fate {
    match e {
        SimError::Singular { t_secs, .. } => Fate::Singular { t_secs },
        e => Fate::Failed {
            reason: e.to_string(),
        },
    }
}

/// Options of the fixed-point search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchOptions {
    /// Converged when ‖P(s) − s‖_∞ is below this (rad; default 1e-9).
    pub tol: f64,
    /// Most Newton iterations from one start (default 25).
    pub max_newton: usize,
    /// Forward-difference step of Newton's Jacobian (rad; default 1e-6).
    pub fd_step: f64,
    /// Most periods a start is iterated to learn its fate (default 400).
    pub max_periods: usize,
    /// Two orbits are one when their states differ by less (default 1e-6).
    pub dedupe_tol: f64,
    /// Multipliers from the variational equation (`true`, default) or
    /// from Newton's last Jacobian (cheaper, for the optimiser).
    pub variational: bool,
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            tol: 1e-9,
            max_newton: 25,
            fd_step: 1e-6,
            max_periods: 400,
            dedupe_tol: 1e-6,
            variational: true,
        }
    }
}

/// A periodic orbit of the kinematic model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KinematicOrbit {
    /// Passive angles at t₀ = 0 (rad), in joint order.
    pub state: Vec<f64>,
    /// Their names (`a3`, …).
    pub joints: Vec<String>,
    /// Whether every |μ| < 1.
    pub stable: bool,
    /// Eigenvalues of DP, largest modulus first.
    pub floquet: Vec<FloquetMultiplier>,
    /// Displacement (x, y in units of R's length, θ in rad) over one
    /// period in the frame `frame` at the period's start.
    pub displacement_body: [f64; 3],
    /// The frame of `displacement_body`.
    pub frame: String,
    /// Smallest |det| of the row-normalised constraint matrix along the
    /// orbit (its Hadamard ratio; 0 on the singular set).
    pub min_det: f64,
    /// Smallest distance of a passive joint from the lock at ±π along
    /// the orbit (rad).
    pub lock_margin_rad: f64,
    /// Per passive joint, its range over the orbit [min, max] (rad).
    pub passive_range_rad: Vec<[f64; 2]>,
    /// Per passive joint, its mean over the orbit's period (rad): the
    /// slice of a height map on which the robot moves.
    pub passive_mean_rad: Vec<f64>,
    /// ‖P(s) − s‖_∞ at the orbit (rad).
    pub residual: f64,
    /// Newton iterations from the start that found it.
    pub iterations: usize,
}

impl KinematicOrbit {
    /// The leading multiplier's modulus (0 without passive joints).
    #[must_use]
    pub fn leading_modulus(&self) -> f64 {
        self.floquet.first().map_or(0.0, |m| m.modulus)
    }
}

/// Why Newton from a start found no orbit.
#[derive(Clone, Debug, PartialEq)]
pub enum NewtonFailure {
    /// A run from the start or an iterate did not complete.
    Run(Fate),
    /// The residual stopped decreasing (or the cap was hit).
    NoConvergence {
        /// ‖P(s) − s‖_∞ reached.
        residual: f64,
    },
    /// P − I was singular (a multiplier at 1).
    Singular,
}

/// Newton's fixed point: state, residual, iterations and the last
/// forward-difference Jacobian of P (near the fixed point).
pub type NewtonPoint = (Vec<f64>, f64, usize, DMatrix<f64>);

/// Damped Newton on P(s) − s from `start` (steps capped at 0.5 rad,
/// halved until the residual decreases).
///
/// # Errors
/// [`NewtonFailure`].
pub(crate) fn newton(
    pb: &KinematicOrbitProblem,
    start: &[f64],
    opts: &SearchOptions,
) -> Result<NewtonPoint, NewtonFailure> {
    let n = start.len();
    let mut s = start.to_vec();
    let mut p = pb.period_map(&s).map_err(NewtonFailure::Run)?;
    let norm = |p: &[f64], s: &[f64]| {
        p.iter()
            .zip(s)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
    };
    let mut res = norm(&p, &s);
    let mut jac = DMatrix::zeros(n, n);
    for it in 0..=opts.max_newton {
        if res <= opts.tol && it > 0 {
            return Ok((s, res, it, jac));
        }
        if it == opts.max_newton {
            break;
        }
        for j in 0..n {
            let mut sp = s.clone();
            sp[j] += opts.fd_step;
            let fp = pb.period_map(&sp).map_err(NewtonFailure::Run)?;
            for i in 0..n {
                jac[(i, j)] = (fp[i] - p[i]) / opts.fd_step;
            }
        }
        if res <= opts.tol {
            return Ok((s, res, it, jac));
        }
        let f = DVector::from_iterator(n, p.iter().zip(&s).map(|(a, b)| a - b));
        let mut step = (jac.clone() - DMatrix::identity(n, n))
            .lu()
            .solve(&-f)
            .ok_or(NewtonFailure::Singular)?;
        let len = step.amax();
        if len > 0.5 {
            step *= 0.5 / len;
        }
        let mut lam = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            let trial: Vec<f64> = s
                .iter()
                .zip(step.iter())
                .map(|(a, d)| a + lam * d)
                .collect();
            if trial.iter().all(|v| v.abs() < PI) {
                if let Ok(pt) = pb.period_map(&trial) {
                    let rt = norm(&pt, &trial);
                    if rt < res {
                        (s, p, res) = (trial, pt, rt);
                        accepted = true;
                        break;
                    }
                }
            }
            lam *= 0.5;
        }
        if !accepted {
            // At the integrator's noise floor: accept within 100× the tolerance.
            if res <= 100.0 * opts.tol {
                return Ok((s, res, it + 1, jac));
            }
            return Err(NewtonFailure::NoConvergence { residual: res });
        }
    }
    Err(NewtonFailure::NoConvergence { residual: res })
}

/// The orbit through the fixed point `s` (residual and iterations from
/// Newton): one sampled period for the displacement, |det| and ranges, and
/// the multipliers from `monodromy` (the variational equation when
/// `None`); the sampled period comes with it.
///
/// # Errors
/// The [`Fate`] of a period run that did not complete.
pub fn describe(
    pb: &KinematicOrbitProblem,
    s: &[f64],
    residual: f64,
    iterations: usize,
    monodromy: Option<&DMatrix<f64>>,
) -> Result<(KinematicOrbit, Trajectory), Fate> {
    let run = pb.run(s, 1, SAMPLES_PER_PERIOD)?;
    let floquet = match monodromy {
        Some(m) => multipliers(m),
        None if s.is_empty() => Vec::new(),
        None => multipliers(&pb.monodromy_variational(s, VARIATIONAL_STEPS)?),
    };
    let orbit = orbit_from_run(pb, s, &run.trajectory, floquet, residual, iterations);
    Ok((orbit, run.trajectory))
}

/// The orbit's numbers read off one sampled period from `s`.
fn orbit_from_run(
    pb: &KinematicOrbitProblem,
    s: &[f64],
    tr: &Trajectory,
    floquet: Vec<FloquetMultiplier>,
    residual: f64,
    iterations: usize,
) -> KinematicOrbit {
    let passive = pb.passive();
    let (g0, g1) = (tr.g_world[0], tr.g_world[tr.len() - 1]);
    let b0 = &tr.b_rad[0];
    let delta = pb.frame.conjugate(&pb.snake, b0, relative(g0, g1));
    let min_det = tr
        .b_rad
        .iter()
        .map(|b| match pb.snake.connection(pb.commanded, b) {
            Ok(c) => c.det_normalized.abs(),
            Err(_) => 0.0,
        })
        .fold(f64::INFINITY, f64::min);
    let mut range = vec![[f64::INFINITY, f64::NEG_INFINITY]; passive.len()];
    for b in &tr.b_rad {
        for (r, &p) in range.iter_mut().zip(&passive) {
            r[0] = r[0].min(b[p]);
            r[1] = r[1].max(b[p]);
        }
    }
    // The samples span [0, T] with both ends: the mean over the period
    // leaves the repeated end out.
    let inner = &tr.b_rad[..tr.len().saturating_sub(1).max(1)];
    let passive_mean_rad = passive
        .iter()
        .map(|&p| inner.iter().map(|b| b[p]).sum::<f64>() / inner.len() as f64)
        .collect();
    let lock_margin_rad = range
        .iter()
        .map(|r| PI - r[0].abs().max(r[1].abs()))
        .fold(PI, f64::min);
    KinematicOrbit {
        state: s.to_vec(),
        joints: pb.passive_names(),
        stable: floquet.iter().all(|m| m.modulus < 1.0),
        floquet,
        displacement_body: delta,
        frame: pb.frame.to_string(),
        min_det,
        lock_margin_rad,
        passive_range_rad: range,
        passive_mean_rad,
        residual,
        iterations,
    }
}

/// Where iterating the map from a start ends.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "end", rename_all = "snake_case")]
pub enum StartEnd {
    /// It settled on orbit `orbit` (index into [`KinematicSearch::orbits`]).
    Orbit {
        /// Index of the orbit.
        orbit: usize,
        /// Periods simulated before the orbit was identified.
        periods: usize,
    },
    /// A run stopped (lock or singular configuration) or failed.
    Stopped {
        /// What stopped it.
        fate: Fate,
    },
    /// The period cap was hit before the state settled.
    Unsettled {
        /// Periods simulated.
        periods: usize,
        /// Last period-to-period change ‖s_{k+1} − s_k‖_∞ (rad).
        change: f64,
    },
}

/// One start and where it ends.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StartFate {
    /// Passive angles at t₀ (rad, joint order).
    pub start: Vec<f64>,
    /// Whether this is the user's initial state.
    pub initial: bool,
    /// Where forward iteration of the map ends.
    #[serde(flatten)]
    pub end: StartEnd,
}

/// The orbits found and every start's fate.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicSearch {
    /// Distinct orbits, stable ones first.
    pub orbits: Vec<KinematicOrbit>,
    /// Every start, in the order given.
    pub starts: Vec<StartFate>,
}

/// Evenly spaced starts over the passive angles: `per_axis` values on
/// [−(π − 0.5), π − 0.5] per passive joint, every combination.
#[must_use]
pub fn lattice_starts(passive: usize, per_axis: usize) -> Vec<Vec<f64>> {
    let lim = PI - 0.5;
    let vals: Vec<f64> = if per_axis <= 1 {
        vec![0.0]
    } else {
        (0..per_axis)
            .map(|k| -lim + 2.0 * lim * k as f64 / (per_axis - 1) as f64)
            .collect()
    };
    let mut out = vec![Vec::new()];
    for _ in 0..passive {
        out = out
            .into_iter()
            .flat_map(|s| {
                vals.iter().map(move |v| {
                    let mut t = s.clone();
                    t.push(*v);
                    t
                })
            })
            .collect();
    }
    out
}

/// Finds the orbits from `starts` (the first is the user's initial state
/// when `first_is_initial`): Newton from every start, and every start
/// iterated forward (a simulation, period after period) until it settles
/// on an orbit, stops at a lock or singularity, or hits the cap. A
/// settling iterate is polished by Newton, so an orbit the simulation
/// reaches is found even where Newton from the start itself fails.
///
/// # Errors
/// [`Fate::Failed`] when the problem has no passive joints and its one
/// period run fails (with passive joints, single failures are fates).
pub fn find_orbits(
    pb: &KinematicOrbitProblem,
    starts: &[Vec<f64>],
    first_is_initial: bool,
    opts: &SearchOptions,
) -> Result<KinematicSearch, Fate> {
    let np = pb.passive().len();
    if np == 0 {
        let (o, _) = describe(pb, &[], 0.0, 0, None)?;
        return Ok(KinematicSearch {
            orbits: vec![o],
            starts: vec![StartFate {
                start: Vec::new(),
                initial: true,
                end: StartEnd::Orbit {
                    orbit: 0,
                    periods: 1,
                },
            }],
        });
    }
    let mut orbits: Vec<KinematicOrbit> = Vec::new();
    let same = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() < opts.dedupe_tol)
    };
    let mut add = |orbits: &mut Vec<KinematicOrbit>, pt: NewtonPoint| -> Option<usize> {
        if let Some(k) = orbits.iter().position(|o| same(&o.state, &pt.0)) {
            return Some(k);
        }
        let mono = (!opts.variational).then_some(&pt.3);
        let (o, _) = describe(pb, &pt.0, pt.1, pt.2, mono).ok()?;
        orbits.push(o);
        Some(orbits.len() - 1)
    };
    let mut fates = Vec::with_capacity(starts.len());
    for (k, s0) in starts.iter().enumerate() {
        if let Ok(pt) = newton(pb, s0, opts) {
            add(&mut orbits, pt);
        }
        let end = iterate_to_fate(pb, s0, opts, &mut orbits, &mut add);
        fates.push(StartFate {
            start: s0.clone(),
            initial: first_is_initial && k == 0,
            end,
        });
    }
    // Stable orbits first, then by leading multiplier; start fates follow
    // the new order.
    let mut order: Vec<usize> = (0..orbits.len()).collect();
    order.sort_by(|&a, &b| {
        orbits[b].stable.cmp(&orbits[a].stable).then(
            orbits[a]
                .leading_modulus()
                .total_cmp(&orbits[b].leading_modulus()),
        )
    });
    let mut new_index = vec![0; orbits.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old] = new;
    }
    for f in &mut fates {
        if let StartEnd::Orbit { orbit, .. } = &mut f.end {
            *orbit = new_index[*orbit];
        }
    }
    let orbits = order.iter().map(|&k| orbits[k].clone()).collect();
    Ok(KinematicSearch {
        orbits,
        starts: fates,
    })
}

/// Iterates the map from `s0` until it settles, stops or hits the cap.
fn iterate_to_fate(
    pb: &KinematicOrbitProblem,
    s0: &[f64],
    opts: &SearchOptions,
    orbits: &mut Vec<KinematicOrbit>,
    add: &mut impl FnMut(&mut Vec<KinematicOrbit>, NewtonPoint) -> Option<usize>,
) -> StartEnd {
    let mut s = s0.to_vec();
    let mut change = f64::INFINITY;
    // Once the change is this small the iterate is polished by Newton.
    let mut polish_below = 1e-3;
    for k in 1..=opts.max_periods {
        let next = match pb.period_map(&s) {
            Ok(p) => p,
            Err(fate) => {
                return StartEnd::Stopped {
                    fate: shifted(fate, (k - 1) as f64 * pb.period_secs),
                }
            }
        };
        change = next
            .iter()
            .zip(&s)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        s = next;
        if change < polish_below {
            if let Ok(pt) = newton(pb, &s, opts) {
                let dist =
                    pt.0.iter()
                        .zip(&s)
                        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                if let Some(i) = add(orbits, pt) {
                    // Settled on a stable orbit when the iterate is close
                    // to it compared to how far it still moves.
                    if orbits[i].stable && dist < 100.0 * change.max(opts.tol) {
                        return StartEnd::Orbit {
                            orbit: i,
                            periods: k,
                        };
                    }
                }
            }
            polish_below = change * 1e-2;
        }
    }
    StartEnd::Unsettled {
        periods: opts.max_periods,
        change,
    }
}

/// A fate with its time counted from `t0` earlier.
fn shifted(f: Fate, t0: f64) -> Fate {
    match f {
        Fate::Locked { joint, t_secs } => Fate::Locked {
            joint,
            t_secs: t_secs + t0,
        },
        Fate::Singular { t_secs } => Fate::Singular {
            t_secs: t_secs + t0,
        },
        f => f,
    }
}

impl KinematicSearch {
    /// Where the starts ended, in words: e.g. `4 settled on orbit 1, 1 locked (a4)`.
    #[must_use]
    pub fn fates_summary(&self) -> String {
        let s = self;
        let mut settled = vec![0usize; s.orbits.len()];
        let (mut stopped, mut unsettled) = (Vec::new(), 0usize);
        for f in &s.starts {
            match &f.end {
                StartEnd::Orbit { orbit, .. } => settled[*orbit] += 1,
                StartEnd::Stopped { fate } => stopped.push(fate.to_string()),
                StartEnd::Unsettled { .. } => unsettled += 1,
            }
        }
        let mut parts: Vec<String> = settled
            .iter()
            .enumerate()
            .filter(|(_, &n)| n > 0)
            .map(|(k, n)| format!("{n} settled on orbit {}", k + 1))
            .collect();
        if !stopped.is_empty() {
            let locks = stopped.iter().filter(|t| t.contains("locked")).count();
            let sing = stopped.iter().filter(|t| t.contains("singular")).count();
            let other = stopped.len() - locks - sing;
            if locks > 0 {
                parts.push(format!("{locks} ran to a lock at ±pi"));
            }
            if sing > 0 {
                parts.push(format!("{sing} reached the singular set"));
            }
            if other > 0 {
                parts.push(format!("{other} could not be simulated"));
            }
        }
        if unsettled > 0 {
            parts.push(format!("{unsettled} had not settled at the period cap"));
        }
        parts.join(", ")
    }
}
