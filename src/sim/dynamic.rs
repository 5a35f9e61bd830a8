//! Time-domain simulation of the dynamic model of §4
//! ([`crate::model::dynamics`]): one commanded joint driven by a
//! [`JointInput`], every other joint passive with spring and damper.
//!
//! State y = (q_f, q̇_f) with q_f the free coordinates: the world pose
//! (x, y, θ) of link 1 and the passive joint angles, in joint order. The
//! commanded joint is not integrated: its angle, rate and acceleration are
//! taken exactly from the input at every stage, so it cannot drift. The
//! velocity constraint W q̇ = 0 (eq 3) is held by Baumgarte stabilisation
//! (rate [`DynamicSim::baumgarte_per_sec`]); its largest residual over the
//! output samples is reported in [`Trajectory::constraint_residual`].
//!
//! The run passes through singular configurations (α̇_1 = −α̇_2 at
//! α_1 = α_2, §4.1) because the full constraint matrix keeps its rank there
//! (see the model's docs); no singular event is raised. It always ends
//! [`Ending::Completed`] or with an error.

use std::sync::Arc;

use super::integrator::{integrate, Options, System};
use super::{Ending, SimError, Trajectory};
use crate::gait::JointInput;
use crate::model::dynamics::{DynamicModel, DynamicsError};

/// Default Baumgarte rate β (1/s): constraint drift decays like e^{−βt}.
/// Ten times faster than the joints' natural time scale (~1 s at unit
/// parameters) yet far from making the ODE stiff for Dormand–Prince
/// (its stability limit is h ≲ 3.3/β = 0.33 s, above the accuracy-limited
/// steps at rtol 1e-8).
pub const DEFAULT_BAUMGARTE_PER_SEC: f64 = 10.0;

impl From<DynamicsError> for SimError {
    fn from(e: DynamicsError) -> Self {
        match e {
            DynamicsError::Model(m) => SimError::Model(m),
            other => SimError::Setup(other.to_string()),
        }
    }
}

/// The dynamic model as an ODE [`System`].
#[derive(Debug)]
pub struct DynamicSim {
    /// The model.
    pub model: DynamicModel,
    /// The commanded joint's trajectory.
    pub input: Arc<dyn JointInput>,
    /// Baumgarte rate β (1/s), ≥ 0.
    pub baumgarte_per_sec: f64,
    /// Stages at which the Schur complement was rank deficient.
    pub rank_deficient_evals: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
}

/// Result of a dynamic run.
#[derive(Clone, Debug)]
pub struct DynamicRun {
    /// The sampled trajectory (every joint, including the commanded one).
    pub trajectory: Trajectory,
    /// Full generalised velocity q̇ = (ẋ, ẏ, θ̇, α̇…) per sample (world frame).
    pub qd_world: Vec<Vec<f64>>,
    /// Final state y = (q_f, q̇_f), to continue a run.
    pub final_state: Vec<f64>,
    /// Stages at which the rank-revealing fallback was used.
    pub rank_deficient_evals: usize,
}

impl DynamicSim {
    /// A simulation of `model` driven by `input`, default Baumgarte rate.
    #[must_use]
    pub fn new(model: DynamicModel, input: Arc<dyn JointInput>) -> Self {
        let n = model.coords();
        Self {
            model,
            input,
            baumgarte_per_sec: DEFAULT_BAUMGARTE_PER_SEC,
            rank_deficient_evals: 0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
        }
    }

    /// Writes the full q, q̇ for state `y` at `t` into the scratch buffers.
    fn expand(&mut self, t: f64, y: &[f64]) -> f64 {
        let n = self.model.coords();
        let cc = self.model.commanded_coord();
        let s = self.input.at(t);
        let nf = n - 1;
        for fi in 0..nf {
            let i = if fi < cc { fi } else { fi + 1 };
            self.q[i] = y[fi];
            self.qd[i] = y[nf + fi];
        }
        self.q[cc] = s.angle_rad;
        self.qd[cc] = s.rate;
        s.accel
    }

    /// Full (q, q̇) of state `y` at time `t` (commanded joint from the input).
    #[must_use]
    pub fn full_state(&mut self, t: f64, y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        self.expand(t, y);
        (self.q.clone(), self.qd.clone())
    }

    /// The initial state at `t0`: joint angles `b0_rad` (m − 1 entries; the
    /// commanded one is replaced by the input's value), pose `g0_world`, and
    /// velocities from an impulsive start (the least-kinetic-energy q̇ with
    /// the input's rate, [`DynamicModel::project_velocity`]).
    ///
    /// # Errors
    /// Wrong lengths or a model failure.
    pub fn initial_state(
        &mut self,
        t0: f64,
        g0_world: [f64; 3],
        b0_rad: &[f64],
    ) -> Result<Vec<f64>, SimError> {
        let zeros = vec![0.0; self.model.coords()];
        self.initial_state_moving(t0, g0_world, b0_rad, &zeros)
    }

    /// As [`DynamicSim::initial_state`], but with velocities projected from
    /// the guess `qd_guess` (m + 2 entries, world frame; its commanded entry
    /// is replaced by the input's rate): the consistent q̇ nearest to it in
    /// the kinetic-energy metric.
    ///
    /// # Errors
    /// Wrong lengths or a model failure.
    pub fn initial_state_moving(
        &mut self,
        t0: f64,
        g0_world: [f64; 3],
        b0_rad: &[f64],
        qd_guess: &[f64],
    ) -> Result<Vec<f64>, SimError> {
        let n = self.model.coords();
        if b0_rad.len() != n - 3 {
            return Err(SimError::Setup(format!(
                "expected {} initial joint angles, got {}",
                n - 3,
                b0_rad.len()
            )));
        }
        let cc = self.model.commanded_coord();
        let s = self.input.at(t0);
        let mut q = Vec::with_capacity(n);
        q.extend_from_slice(&g0_world);
        q.extend_from_slice(b0_rad);
        q[cc] = s.angle_rad;
        let qd = self.model.project_velocity(&q, qd_guess, s.rate)?;
        let mut y: Vec<f64> = (0..n).filter(|&i| i != cc).map(|i| q[i]).collect();
        y.extend((0..n).filter(|&i| i != cc).map(|i| qd[i]));
        Ok(y)
    }

    /// Integrates from (t0, y0) to `t_end`, sampling every `opts.dt_out`.
    ///
    /// # Errors
    /// Integrator or model failures.
    pub fn run(
        &mut self,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        opts: &Options,
    ) -> Result<DynamicRun, SimError> {
        self.rank_deficient_evals = 0;
        let sol = integrate(self, t0, y0, t_end, opts)?;
        let mut traj = Trajectory {
            t_secs: Vec::with_capacity(sol.t_secs.len()),
            g_world: Vec::with_capacity(sol.t_secs.len()),
            b_rad: Vec::with_capacity(sol.t_secs.len()),
            b_rate: Vec::with_capacity(sol.t_secs.len()),
            ending: Ending::Completed,
            constraint_residual: 0.0,
            stats: sol.stats,
        };
        let mut qd_world = Vec::with_capacity(sol.t_secs.len());
        for (&t, y) in sol.t_secs.iter().zip(&sol.y) {
            let (q, qd) = self.full_state(t, y);
            let res = self.model.constraint_residual(&q, &qd)?;
            traj.constraint_residual = traj.constraint_residual.max(res);
            traj.t_secs.push(t);
            traj.g_world.push([q[0], q[1], q[2]]);
            traj.b_rad.push(q[3..].to_vec());
            traj.b_rate.push(qd[3..].to_vec());
            qd_world.push(qd);
        }
        Ok(DynamicRun {
            trajectory: traj,
            qd_world,
            final_state: sol.y.last().cloned().unwrap_or_else(|| y0.to_vec()),
            rank_deficient_evals: self.rank_deficient_evals,
        })
    }
}

impl System for DynamicSim {
    fn dim(&self) -> usize {
        2 * (self.model.coords() - 1)
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), SimError> {
        let accel = self.expand(t, y);
        let nf = self.model.coords() - 1;
        let cc = self.model.commanded_coord();
        let acc = self
            .model
            .accelerations(&self.q, &self.qd, accel, self.baumgarte_per_sec)?;
        if acc.rank_deficient {
            self.rank_deficient_evals += 1;
        }
        dydt[..nf].copy_from_slice(&y[nf..]);
        for fi in 0..nf {
            let i = if fi < cc { fi } else { fi + 1 };
            let v = acc.qdd[i];
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    t_secs: t,
                    what: format!("acceleration of coordinate {i}"),
                });
            }
            dydt[nf + fi] = v;
        }
        Ok(())
    }
}
