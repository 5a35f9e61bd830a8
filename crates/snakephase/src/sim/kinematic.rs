//! The kinematic model of §3: two commanded joints b_c = (α_i, α_j), every
//! other joint passive and driven by the constraints.
//!
//! State y = (x, y, θ, ζ_x, ζ_y, ζ_θ, passive α…, feedback-driven α…):
//! - ξ = −A(b) ḃ_c and ḃ_p = J(b) ḃ_c come from [`Snake::connection`], the
//!   general m×m solve of eq 4 (the single source of truth);
//! - ġ = T_e L_g ξ: ẋ = cos θ ξ_x − sin θ ξ_y, ẏ = sin θ ξ_x + cos θ ξ_y,
//!   θ̇ = ξ_θ;
//! - ζ̇ = ξ: the body-velocity integral of eq 10 integrated alongside, so
//!   ζ_θ = θ − θ_0 holds to rounding;
//! - a commanded joint driven by a [`FeedbackLaw`] (eq 14) is a state; its
//!   rate is the law differentiated along the trajectory, solved together
//!   with the passive rates (they depend on it through J).
//!
//! Terminal events: the normalised determinant of the constraint system,
//! relative to its value at the initial configuration, falling to `det_tol`
//! (the denominators of eqs 9, 12 and 13 vanish there). Relative, because the
//! row-normalised determinant (the Hadamard ratio) of the general solve
//! shrinks roughly like (m!)^(-3/2) with the number of links even far from
//! any singularity (measured: 5e-2 at m = 4, 3e-6 at m = 8 for a zig-zag),
//! so no absolute threshold suits every m;
//! and a passive joint coming within `lock_tol` of ±π (the equilibria of
//! eqs 12 and 13, Fig 6).

use std::f64::consts::PI;
use std::sync::Arc;

use super::integrator::{Options, SampleSink, System};
use super::pipeline::integrate_sampled;
use super::{hand_last_row, Ending, RowSink, SimError, Trajectory};
use crate::gait::{FeedbackLaw, JointInput};
use crate::model::{Commanded, Connection, ConnectionWork, ModelError, Snake};
use crate::numerics::wrap_angle;

/// Default event threshold on |det / det_0| of the row-normalised constraint
/// matrix (det_0 at the initial configuration).
pub const DEFAULT_DET_TOL: f64 = 1e-3;

/// Default distance from ±π (rad) at which a passive joint counts as locked.
pub const DEFAULT_LOCK_TOL: f64 = 1e-3;

/// How a commanded joint is driven.
#[derive(Clone, Debug)]
pub enum CommandInput {
    /// An open-loop trajectory α(t).
    Open(Arc<dyn JointInput>),
    /// A state-feedback law α = L(t, b) (eq 14).
    Feedback(Arc<dyn FeedbackLaw>),
}

/// A kinematic run's setup.
#[derive(Clone, Debug)]
pub struct KinematicSetup {
    /// The robot.
    pub snake: Snake,
    /// The two commanded joints.
    pub commanded: Commanded,
    /// Inputs of `commanded.first` and `commanded.second`.
    pub inputs: [CommandInput; 2],
    /// Initial angle of every passive joint (rad), in ascending joint order.
    pub passive_init_rad: Vec<f64>,
    /// Initial world pose g_0 = (x, y, θ) of link 1.
    pub g0_world: [f64; 3],
    /// Singular-configuration event threshold on |det_normalized / det_0|.
    pub det_tol: f64,
    /// Locking event tolerance: |α_p| ≥ π − `lock_tol` (rad).
    pub lock_tol: f64,
}

impl KinematicSetup {
    /// A setup with g_0 = e and the default event thresholds.
    #[must_use]
    pub fn new(
        snake: Snake,
        commanded: Commanded,
        inputs: [CommandInput; 2],
        passive_init_rad: Vec<f64>,
    ) -> Self {
        Self {
            snake,
            commanded,
            inputs,
            passive_init_rad,
            g0_world: [0.0; 3],
            det_tol: DEFAULT_DET_TOL,
            lock_tol: DEFAULT_LOCK_TOL,
        }
    }

    /// 0-based passive joints, ascending.
    #[must_use]
    pub fn passive(&self) -> Vec<usize> {
        let c = self.commanded;
        (0..self.snake.joints())
            .filter(|&l| l != c.first.index() && l != c.second.index())
            .collect()
    }
}

/// The kinematic model as an ODE [`System`].
#[derive(Debug)]
pub struct KinematicSystem {
    setup: KinematicSetup,
    passive: Vec<usize>,
    /// Commanded slots (0 = first, 1 = second) driven by feedback, in state
    /// order.
    feedback_slots: Vec<usize>,
    b: Vec<f64>,
    grad: Vec<f64>,
    /// det_normalized at the initial configuration, signed: the event
    /// function det / det_0 − tol also changes sign where a step crosses
    /// the singular set (det changing sign) within one step.
    det0: f64,
    /// Rates of the open-loop commanded joints at the last `fill_angles`.
    open_rates: [f64; 2],
    /// Buffers of the connection solve, reused by every right-hand side
    /// and event evaluation.
    work: ConnectionWork,
    /// The last successful right-hand side's (t, y) and normalised
    /// determinant: the integrator evaluates the events at the state its
    /// last stage was evaluated at, where the solve need not be repeated.
    last_rhs: Option<(f64, Vec<f64>, f64)>,
}

/// Everything the model says at one (t, y).
#[derive(Clone, Debug)]
pub struct Eval {
    /// All joint angles (rad).
    pub b_rad: Vec<f64>,
    /// All joint rates (rad/s).
    pub b_rate: Vec<f64>,
    /// Body velocity ξ = (ξ_x, ξ_y, ξ_θ) of link 1.
    pub xi_body: [f64; 3],
    /// The connection at b.
    pub connection: Connection,
}

/// Index of the first joint-angle entry in the state.
const JOINTS_AT: usize = 6;

impl KinematicSystem {
    /// Builds the system and its initial state.
    ///
    /// # Errors
    /// [`SimError::Setup`] when the passive initial values have the wrong
    /// length or are not finite, or the thresholds are not positive.
    pub fn new(setup: KinematicSetup) -> Result<(Self, Vec<f64>), SimError> {
        let passive = setup.passive();
        if setup.passive_init_rad.len() != passive.len() {
            return Err(SimError::Setup(format!(
                "{} passive joints need {} initial angles, got {}",
                passive.len(),
                passive.len(),
                setup.passive_init_rad.len()
            )));
        }
        if setup
            .passive_init_rad
            .iter()
            .chain(&setup.g0_world)
            .any(|v| !v.is_finite())
        {
            return Err(SimError::Setup("initial state must be finite".into()));
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(setup.det_tol)
            || setup.det_tol >= 1.0
            || !pos(setup.lock_tol)
            || setup.lock_tol >= PI
        {
            return Err(SimError::Setup(format!(
                "event thresholds must be positive (det below 1, lock below pi), got det {} lock {}",
                setup.det_tol, setup.lock_tol
            )));
        }
        let feedback_slots: Vec<usize> = (0..2)
            .filter(|&s| matches!(setup.inputs[s], CommandInput::Feedback(_)))
            .collect();
        let m1 = setup.snake.joints();
        let mut sys = Self {
            setup,
            passive,
            feedback_slots,
            b: vec![0.0; m1],
            grad: vec![0.0; m1],
            det0: 1.0,
            open_rates: [0.0; 2],
            work: ConnectionWork::default(),
            last_rhs: None,
        };
        let mut y0 = Vec::with_capacity(sys.dim());
        y0.extend_from_slice(&sys.setup.g0_world);
        y0.extend_from_slice(&[0.0; 3]);
        y0.extend_from_slice(&sys.setup.passive_init_rad);
        // Feedback joints start on their law: α_c(0) = L(0, b(0)), iterated
        // in case a law reads the joint it drives.
        y0.extend(std::iter::repeat_n(0.0, sys.feedback_slots.len()));
        for _ in 0..4 {
            sys.fill_angles(0.0, &y0);
            for (k, &s) in sys.feedback_slots.clone().iter().enumerate() {
                if let CommandInput::Feedback(law) = &sys.setup.inputs[s] {
                    let (v, _) = law.eval(0.0, &sys.b, &mut sys.grad);
                    y0[JOINTS_AT + sys.passive.len() + k] = v;
                }
            }
        }
        if y0.iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                t_secs: 0.0,
                what: "initial commanded angle".into(),
            });
        }
        sys.fill_angles(0.0, &y0);
        sys.det0 = match sys.setup.snake.connection(sys.setup.commanded, &sys.b) {
            Ok(c) => c.det_normalized,
            Err(ModelError::Singular { det_normalized }) => {
                return Err(SimError::Setup(format!(
                    "the initial configuration is singular (normalised det {det_normalized:.3e})"
                )))
            }
            Err(e) => return Err(e.into()),
        };
        Ok((sys, y0))
    }

    fn slot_joint(&self, s: usize) -> usize {
        if s == 0 {
            self.setup.commanded.first.index()
        } else {
            self.setup.commanded.second.index()
        }
    }

    /// [`Self::fill_angles`], then refuses a non-finite joint angle.
    fn fill_finite_angles(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        self.fill_angles(t, y);
        if self.b.iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                t_secs: t,
                what: "joint angle".into(),
            });
        }
        Ok(())
    }

    /// Writes every joint angle at (t, y) into `self.b` (and the open-loop
    /// commanded rates into `self.open_rates`).
    fn fill_angles(&mut self, t: f64, y: &[f64]) {
        for (k, &p) in self.passive.iter().enumerate() {
            self.b[p] = y[JOINTS_AT + k];
        }
        let mut fb = 0;
        for s in 0..2 {
            let j = self.slot_joint(s);
            self.b[j] = match &self.setup.inputs[s] {
                CommandInput::Open(inp) => {
                    let (a, r) = inp.angle_rate(t);
                    self.open_rates[s] = r;
                    a
                }
                CommandInput::Feedback(_) => {
                    fb += 1;
                    y[JOINTS_AT + self.passive.len() + fb - 1]
                }
            };
        }
    }

    /// Joint angles, rates, body velocity and connection at (t, y).
    ///
    /// # Errors
    /// [`SimError::Singular`] where the constraint solve fails,
    /// [`SimError::NonFinite`] for a non-finite input.
    pub fn evaluate(&mut self, t: f64, y: &[f64]) -> Result<Eval, SimError> {
        self.fill_finite_angles(t, y)?;
        let conn = self
            .setup
            .snake
            .connection(self.setup.commanded, &self.b)
            .map_err(singular_at(t))?;
        let u = self.commanded_rates(t, &conn)?;
        let (b_rate, xi) = self.joint_and_body_rates(u, &conn);
        Ok(Eval {
            b_rad: self.b.clone(),
            b_rate,
            xi_body: xi,
            connection: conn,
        })
    }

    /// ḃ_c (after `fill_angles` at the same t): open inputs give their rate; a feedback law gives
    /// u_s = ∂L/∂t + Σ_{s'} (∂L/∂α_{c_s'} + Σ_p ∂L/∂α_p J_{p,s'}) u_{s'},
    /// a 2×2 linear system.
    /// Every joint's rate (rad/s) and the body velocity ξ = −A u for the
    /// commanded rates `u` through the connection `conn`.
    fn joint_and_body_rates(&self, u: [f64; 2], conn: &Connection) -> (Vec<f64>, [f64; 3]) {
        let mut b_rate = vec![0.0; self.b.len()];
        b_rate[self.slot_joint(0)] = u[0];
        b_rate[self.slot_joint(1)] = u[1];
        for (k, &p) in self.passive.iter().enumerate() {
            b_rate[p] = conn.jac[k][0] * u[0] + conn.jac[k][1] * u[1];
        }
        (b_rate, body_velocity(conn, u))
    }

    /// The connection at the current joint angles, solved in `work`, and
    /// the commanded joints' rates at `t`.
    fn connection_and_rates<'w>(
        &mut self,
        t: f64,
        work: &'w mut ConnectionWork,
    ) -> Result<(&'w Connection, [f64; 2]), SimError> {
        let conn = self
            .setup
            .snake
            .connection_with(self.setup.commanded, &self.b, work)
            .map_err(singular_at(t))?;
        let u = self.commanded_rates(t, conn)?;
        Ok((conn, u))
    }

    fn commanded_rates(&mut self, t: f64, conn: &Connection) -> Result<[f64; 2], SimError> {
        let mut mat = [[1.0, 0.0], [0.0, 1.0]];
        let mut rhs = [0.0; 2];
        for s in 0..2 {
            match &self.setup.inputs[s] {
                CommandInput::Open(_) => rhs[s] = self.open_rates[s],
                CommandInput::Feedback(law) => {
                    let (_, dldt) = law.eval(t, &self.b, &mut self.grad);
                    rhs[s] = dldt;
                    for (s2, m) in mat[s].iter_mut().enumerate() {
                        let mut coef = self.grad[self.slot_joint(s2)];
                        for (k, &p) in self.passive.iter().enumerate() {
                            coef += self.grad[p] * conn.jac[k][s2];
                        }
                        *m -= coef;
                    }
                }
            }
        }
        let det = mat[0][0] * mat[1][1] - mat[0][1] * mat[1][0];
        let u = [
            (rhs[0] * mat[1][1] - mat[0][1] * rhs[1]) / det,
            (mat[0][0] * rhs[1] - mat[1][0] * rhs[0]) / det,
        ];
        if !(u[0].is_finite() && u[1].is_finite()) {
            return Err(SimError::NonFinite {
                t_secs: t,
                what: "commanded joint rate (input or feedback law)".into(),
            });
        }
        Ok(u)
    }
}

impl KinematicSystem {
    /// The right-hand side after `fill_angles` at (t, y), the connection
    /// solved in `work`: what [`Eval`] holds, written straight into `dydt`.
    fn rhs_in(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        work: &mut ConnectionWork,
    ) -> Result<(), SimError> {
        let (conn, u) = self.connection_and_rates(t, work)?;
        let xi = body_velocity(conn, u);
        let (s, c) = y[2].sin_cos();
        dydt[0] = c * xi[0] - s * xi[1];
        dydt[1] = s * xi[0] + c * xi[1];
        dydt[2] = xi[2];
        dydt[3..6].copy_from_slice(&xi);
        for (k, row) in conn.jac.iter().enumerate() {
            dydt[JOINTS_AT + k] = row[0] * u[0] + row[1] * u[1];
        }
        let np = self.passive.len();
        for (k, &s) in self.feedback_slots.iter().enumerate() {
            dydt[JOINTS_AT + np + k] = u[s];
        }
        Ok(())
    }
}

/// The body velocity ξ = −A u of commanded rates `u` (eq 4).
fn body_velocity(conn: &Connection, u: [f64; 2]) -> [f64; 3] {
    [0, 1, 2].map(|r| conn.neg_a[r][0] * u[0] + conn.neg_a[r][1] * u[1])
}

/// One output sample: joint angles and rates (rad, rad/s), ξ, and the
/// largest |row| of eq 3 applied to them.
type Sample = (Vec<f64>, Vec<f64>, [f64; 3], f64);

impl KinematicSystem {
    /// What [`Self::evaluate`] gives at (t, y), computed in the solve's
    /// buffers, with the constraint residual: the largest |row k| of
    /// ω_ξ ξ + ω_b ḃ (eq 3), from the Pfaffian entries independently of
    /// the solve that produced the rates.
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<Sample, SimError> {
        self.fill_finite_angles(t, y)?;
        let mut work = std::mem::take(&mut self.work);
        let out = self.sample_in(t, &mut work);
        self.work = work;
        out
    }

    fn sample_in(&mut self, t: f64, work: &mut ConnectionWork) -> Result<Sample, SimError> {
        let (conn, u) = self.connection_and_rates(t, work)?;
        let (b_rate, xi) = self.joint_and_body_rates(u, conn);
        let worst = work.geometry().constraint_residual(xi, &b_rate);
        Ok((self.b.clone(), b_rate, xi, worst))
    }
}

impl System for KinematicSystem {
    fn dim(&self) -> usize {
        JOINTS_AT + self.passive.len() + self.feedback_slots.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), SimError> {
        self.fill_finite_angles(t, y)?;
        // The buffers move out for the solve so that the connection they
        // hold can be read while `self` computes the commanded rates.
        let mut work = std::mem::take(&mut self.work);
        let out = self.rhs_in(t, y, dydt, &mut work);
        let det = work.last_connection().det_normalized;
        self.work = work;
        match (&out, &mut self.last_rhs) {
            (Ok(()), Some((lt, ly, ld))) => {
                *lt = t;
                ly.clear();
                ly.extend_from_slice(y);
                *ld = det;
            }
            (Ok(()), last @ None) => *last = Some((t, y.to_vec(), det)),
            (Err(_), last) => *last = None,
        }
        out
    }

    fn n_events(&self) -> usize {
        1 + self.passive.len()
    }

    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) -> Result<(), SimError> {
        let same = |(lt, ly, _): &(f64, Vec<f64>, f64)| {
            lt.to_bits() == t.to_bits()
                && ly.len() == y.len()
                && ly.iter().zip(y).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let det = match &self.last_rhs {
            // The solve at exactly this (t, y) was the last right-hand
            // side's; only the passive angles are read below.
            Some(last) if same(last) => {
                let det = last.2;
                for (k, &p) in self.passive.iter().enumerate() {
                    self.b[p] = y[JOINTS_AT + k];
                }
                det
            }
            _ => {
                self.fill_angles(t, y);
                match self.setup.snake.connection_with(
                    self.setup.commanded,
                    &self.b,
                    &mut self.work,
                ) {
                    Ok(c) => c.det_normalized,
                    Err(ModelError::Singular { det_normalized }) => det_normalized,
                    Err(e) => return Err(e.into()),
                }
            }
        };
        // Signed: |det| alone has no sign change where det passes through 0
        // between two step ends, and such a crossing would go unnoticed.
        g[0] = det / self.det0 - self.setup.det_tol;
        for (k, &p) in self.passive.iter().enumerate() {
            g[1 + k] = (PI - wrap_angle(self.b[p]).abs()) - self.setup.lock_tol;
        }
        Ok(())
    }
}

/// A model error at time `t` (s) as a simulation error: a singular
/// configuration becomes the singular event at `t`.
fn singular_at(t: f64) -> impl Fn(ModelError) -> SimError {
    move |e| match e {
        ModelError::Singular { det_normalized } => SimError::Singular {
            t_secs: t,
            det: det_normalized,
        },
        e => e.into(),
    }
}

/// The output of a kinematic run.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicRun {
    /// Samples of g, b, ḃ, the ending and the constraint residual.
    pub trajectory: Trajectory,
    /// Body-velocity integral ζ(t) = ∫ξ dt of eq 10 per sample.
    pub zeta: Vec<[f64; 3]>,
    /// Body velocity ξ per sample.
    pub xi_body: Vec<[f64; 3]>,
}

/// Runs the kinematic model from t = 0 to `t_end_secs`.
///
/// # Errors
/// [`SimError::Setup`] for a bad setup, or when the initial configuration is
/// already singular or locked; integrator failures otherwise.
pub fn simulate(
    setup: KinematicSetup,
    t_end_secs: f64,
    opts: &Options,
) -> Result<KinematicRun, SimError> {
    simulate_with(setup, t_end_secs, opts, None)
}

/// [`simulate`], handing every output sample to `rows` as soon as it is in
/// the trajectory (to write it out while the run goes on). With `rows`, the
/// samples are made on a second thread while this one integrates
/// (`super::pipeline::integrate_pipelined`); the run is the same.
///
/// # Errors
/// As [`simulate`], and the errors of `rows`.
pub fn simulate_with(
    setup: KinematicSetup,
    t_end_secs: f64,
    opts: &Options,
    rows: Option<&mut RowSink<'_>>,
) -> Result<KinematicRun, SimError> {
    let (mut sys, y0) = KinematicSystem::new(setup.clone())?;
    let mut g = vec![0.0; sys.n_events()];
    sys.events(0.0, &y0, &mut g)?;
    if let Some(k) = g[1..].iter().position(|&v| v <= 0.0) {
        return Err(SimError::Setup(format!(
            "passive joint a{} starts within {} rad of ±pi (locked)",
            sys.passive[k] + 1,
            sys.setup.lock_tol
        )));
    }
    let pipelined = rows.is_some();
    let mut samples = KinematicSamples {
        sys: KinematicSystem::new(setup)?.0,
        traj: Trajectory::started(),
        zeta: Vec::new(),
        xi_body: Vec::new(),
        rows,
    };
    let span = (0.0, y0.as_slice(), t_end_secs);
    let out = integrate_sampled(&mut sys, span, opts, &mut samples, pipelined)?;
    let ending = match &out.event {
        None => Ending::Completed,
        Some(ev) if ev.index == 0 => {
            sys.fill_angles(ev.t_secs, &ev.y);
            let det = match sys.setup.snake.connection(sys.setup.commanded, &sys.b) {
                Ok(c) => c.det_normalized,
                Err(ModelError::Singular { det_normalized }) => det_normalized,
                Err(e) => return Err(e.into()),
            };
            Ending::Singular {
                t_secs: ev.t_secs,
                det,
            }
        }
        Some(ev) => Ending::Locked {
            t_secs: ev.t_secs,
            joint: sys.setup.snake.joint(sys.passive[ev.index - 1] + 1)?,
        },
    };
    let mut traj = samples.traj;
    traj.ending = ending;
    traj.stats = out.stats;
    Ok(KinematicRun {
        trajectory: traj,
        zeta: samples.zeta,
        xi_body: samples.xi_body,
    })
}

/// The output samples of a kinematic run made into its trajectory: the
/// joint angles and rates, ζ and ξ, the largest constraint residual. Its
/// system is its own: the samples may be made on another thread than the
/// integration.
struct KinematicSamples<'r, 'a> {
    sys: KinematicSystem,
    traj: Trajectory,
    zeta: Vec<[f64; 3]>,
    xi_body: Vec<[f64; 3]>,
    rows: Option<&'r mut RowSink<'a>>,
}

impl SampleSink for KinematicSamples<'_, '_> {
    fn expect(&mut self, samples: usize) {
        self.traj.reserve(samples);
        self.zeta.reserve(samples);
        self.xi_body.reserve(samples);
    }

    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        let (b_rad, b_rate, xi, residual) = self.sys.sample(t, y)?;
        let tr = &mut self.traj;
        tr.constraint_residual = tr.constraint_residual.max(residual);
        tr.t_secs.push(t);
        tr.g_world.push([y[0], y[1], y[2]]);
        tr.b_rad.push(b_rad);
        tr.b_rate.push(b_rate);
        self.zeta.push([y[3], y[4], y[5]]);
        self.xi_body.push(xi);
        hand_last_row(&mut self.rows, tr)
    }
}
