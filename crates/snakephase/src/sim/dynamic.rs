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
//! (see the model's docs); no singular event is raised.
//!
//! Folding is a terminal event: a passive joint reaching
//! |α_p| = π − [`DynamicSim::fold_margin_rad`] lays one link onto the next
//! (the kinematic model's lock at ±π, Fig 6), which the wheel model cannot
//! pass through physically. The event is located on the dense output and the
//! run ends [`Ending::Folded`] there, unless [`DynamicSim::allow_fold`] is
//! set (then there is no event and the angle may pass ±π). Otherwise a run
//! ends [`Ending::Completed`] or with an error.

use std::f64::consts::PI;
use std::sync::Arc;

use super::integrator::{Options, SampleSink, System};
use super::pipeline::integrate_sampled;
use super::{hand_last_row, Ending, RowSink, SimError, Trajectory};
use crate::gait::{JointInput, JointSample};
use crate::model::dynamics::{Accelerations, DynamicModel, DynamicsError};
use crate::numerics::wrap_angle;

/// Default Baumgarte rate β (1/s): constraint drift decays like e^{−βt}.
/// Ten times faster than the joints' natural time scale (~1 s at unit
/// parameters) yet far from making the ODE stiff for Dormand–Prince
/// (its stability limit is h ≲ 3.3/β = 0.33 s, above the accuracy-limited
/// steps at rtol 1e-8).
pub const DEFAULT_BAUMGARTE_PER_SEC: f64 = 10.0;

/// Default fold margin (rad): a passive joint with |α_p| ≥ π − margin has
/// folded; the same value as the kinematic model's lock tolerance
/// ([`super::kinematic::DEFAULT_LOCK_TOL`]).
pub const DEFAULT_FOLD_MARGIN_RAD: f64 = 1e-3;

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
    /// Fold margin (rad, in (0, π)): the run ends [`Ending::Folded`] when a
    /// passive joint reaches |α_p| = π − margin. Default
    /// [`DEFAULT_FOLD_MARGIN_RAD`].
    pub fold_margin_rad: f64,
    /// Let passive joints pass ±π without a fold event (default `false`).
    pub allow_fold: bool,
    /// Stages at which the Schur complement was rank deficient.
    pub rank_deficient_evals: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Buffers of the equations-of-motion solve, reused by every
    /// right-hand side.
    acc: Accelerations,
    /// The input's last sample, its time and which input (its address):
    /// a step's last two stages are at the same time, and an input is a
    /// function of time only.
    last_input: Option<(usize, f64, JointSample)>,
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
            fold_margin_rad: DEFAULT_FOLD_MARGIN_RAD,
            allow_fold: false,
            rank_deficient_evals: 0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            acc: Accelerations::default(),
            last_input: None,
        }
    }

    /// Writes the full q, q̇ for state `y` at `t` into the scratch buffers.
    fn expand(&mut self, t: f64, y: &[f64]) -> f64 {
        let which = input_id(&self.input);
        let s = input_at(&*self.input, which, &mut self.last_input, t);
        expand_into(&self.model, s, y, &mut self.q, &mut self.qd)
    }

    /// The initial state at `t0`: joint angles `b0_rad` (m − 1 entries; the
    /// commanded one is replaced by the input's value), pose `g0_world`, and
    /// velocities from an impulsive start (the least-kinetic-energy q̇ with
    /// the input's rate, `DynamicModel::project_velocity`).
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

    /// The 0-based joint index of free coordinate `fi` of the state, if it
    /// is a passive joint (the first three free coordinates are the pose).
    fn passive_joint_of(&self, fi: usize) -> Option<usize> {
        let cc = self.model.commanded_coord();
        let i = if fi < cc { fi } else { fi + 1 };
        i.checked_sub(3)
    }

    /// Integrates from (t0, y0) to `t_end`, sampling every `opts.dt_out`;
    /// stops early at a fold (see the module docs).
    ///
    /// # Errors
    /// Integrator or model failures; [`SimError::Setup`] for a fold margin
    /// outside (0, π) or a start already folded (unless
    /// [`DynamicSim::allow_fold`]).
    pub fn run(
        &mut self,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        opts: &Options,
    ) -> Result<DynamicRun, SimError> {
        self.run_with(t0, y0, t_end, opts, None)
    }

    /// [`Self::run`], handing every output sample to `rows` as soon as it
    /// is in the trajectory (to write it out while the run goes on). With
    /// `rows`, the samples are made on a second thread while this one
    /// integrates (`super::pipeline::integrate_pipelined`); the trajectory is
    /// the same.
    ///
    /// # Errors
    /// As [`Self::run`], and the errors of `rows`.
    pub fn run_with(
        &mut self,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        opts: &Options,
        rows: Option<&mut RowSink<'_>>,
    ) -> Result<DynamicRun, SimError> {
        self.rank_deficient_evals = 0;
        if !self.allow_fold {
            let mg = self.fold_margin_rad;
            if !(mg.is_finite() && mg > 0.0 && mg < PI) {
                return Err(SimError::Setup(format!(
                    "fold margin must be in (0, pi), got {mg}"
                )));
            }
            let mut g = vec![0.0; self.n_events()];
            if y0.len() == self.dim() {
                self.events(t0, y0, &mut g)?;
            }
            if let Some(k) = g.iter().position(|&v| v <= 0.0) {
                let j = self.passive_joint_of(3 + k).unwrap_or(0);
                return Err(SimError::Setup(format!(
                    "passive joint a{} starts within {mg} rad of ±pi (folded)",
                    j + 1
                )));
            }
        }
        let n = self.model.coords();
        let pipelined = rows.is_some();
        let mut samples = DynamicSamples {
            model: self.model.clone(),
            input: self.input.clone(),
            last_input: None,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            traj: Trajectory::started(),
            qd_world: Vec::new(),
            last_y: None,
            rows,
        };
        let out = integrate_sampled(self, (t0, y0, t_end), opts, &mut samples, pipelined)?;
        let mut traj = samples.traj;
        traj.stats = out.stats;
        if let Some(ev) = &out.event {
            traj.ending = Ending::Folded {
                t_secs: ev.t_secs,
                joint: self
                    .model
                    .snake()
                    .joint(self.passive_joint_of(3 + ev.index).unwrap_or(0) + 1)?,
            };
        }
        Ok(DynamicRun {
            trajectory: traj,
            qd_world: samples.qd_world,
            final_state: samples.last_y.unwrap_or_else(|| y0.to_vec()),
            rank_deficient_evals: self.rank_deficient_evals,
        })
    }
}

/// An input's identity: its address (the field [`DynamicSim::input`] may be
/// replaced between runs).
fn input_id(input: &Arc<dyn JointInput>) -> usize {
    Arc::as_ptr(input).cast::<()>() as usize
}

/// The input `which` at `t`, from `cache` when it was the last one asked
/// for at exactly `t` (a step's last two stages share their time, and an
/// input is a function of time only).
fn input_at(
    input: &dyn JointInput,
    which: usize,
    cache: &mut Option<(usize, f64, JointSample)>,
    t: f64,
) -> JointSample {
    match *cache {
        Some((w, tl, s)) if w == which && tl.to_bits() == t.to_bits() => s,
        _ => {
            let s = input.at(t);
            *cache = Some((which, t, s));
            s
        }
    }
}

/// The full q, q̇ of free state `y` with the commanded joint's sample `s`
/// into `q`, `qd`; returns the commanded acceleration.
fn expand_into(
    model: &DynamicModel,
    s: JointSample,
    y: &[f64],
    q: &mut [f64],
    qd: &mut [f64],
) -> f64 {
    let n = model.coords();
    let cc = model.commanded_coord();
    let nf = n - 1;
    for fi in 0..nf {
        let i = if fi < cc { fi } else { fi + 1 };
        q[i] = y[fi];
        qd[i] = y[nf + fi];
    }
    q[cc] = s.angle_rad;
    qd[cc] = s.rate;
    s.accel
}

/// The output samples of a dynamic run made into its trajectory: the full
/// state, the largest constraint residual, q̇ per sample.
struct DynamicSamples<'r, 'a> {
    model: DynamicModel,
    input: Arc<dyn JointInput>,
    last_input: Option<(usize, f64, JointSample)>,
    q: Vec<f64>,
    qd: Vec<f64>,
    traj: Trajectory,
    qd_world: Vec<Vec<f64>>,
    last_y: Option<Vec<f64>>,
    rows: Option<&'r mut RowSink<'a>>,
}

impl SampleSink for DynamicSamples<'_, '_> {
    fn expect(&mut self, samples: usize) {
        self.traj.reserve(samples);
        self.qd_world.reserve(samples);
    }

    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        let which = input_id(&self.input);
        let s = input_at(&*self.input, which, &mut self.last_input, t);
        expand_into(&self.model, s, y, &mut self.q, &mut self.qd);
        let (q, qd) = (&self.q, &self.qd);
        // The commanded joint is sampled from its input at the output time
        // itself, which the integrator may never have visited (e.g. a
        // removable singularity such as sin(t−c)/(t−c)).
        if q.iter().chain(qd).any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                t_secs: t,
                what: "state at an output sample (the commanded input is not finite there)".into(),
            });
        }
        let res = self.model.constraint_residual(q, qd)?;
        let tr = &mut self.traj;
        tr.constraint_residual = tr.constraint_residual.max(res);
        tr.t_secs.push(t);
        tr.g_world.push([q[0], q[1], q[2]]);
        tr.b_rad.push(q[3..].to_vec());
        tr.b_rate.push(qd[3..].to_vec());
        self.qd_world.push(qd.clone());
        match &mut self.last_y {
            Some(last) => last.copy_from_slice(y),
            none => *none = Some(y.to_vec()),
        }
        hand_last_row(&mut self.rows, tr)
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
        let acc = &mut self.acc;
        self.model
            .accelerations_qdd_into(&self.q, &self.qd, accel, self.baumgarte_per_sec, acc)?;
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

    /// One fold event per passive joint (none with
    /// [`DynamicSim::allow_fold`]).
    fn n_events(&self) -> usize {
        if self.allow_fold {
            0
        } else {
            self.model.coords() - 4
        }
    }

    /// g_p = (π − margin) − |wrap(α_p)| per passive joint, in state order:
    /// it falls through zero as α_p reaches ±(π − margin).
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> Result<(), SimError> {
        // The passive angles are the free coordinates after the pose.
        for (k, gk) in g.iter_mut().enumerate() {
            *gk = (PI - self.fold_margin_rad) - wrap_angle(y[3 + k]).abs();
        }
        Ok(())
    }
}
