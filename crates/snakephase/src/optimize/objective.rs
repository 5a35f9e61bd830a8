//! The objective: a gait simulated on the true passive-joint dynamics for W
//! warm-up and C measured cycles, scored on the last C cycles.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use super::fourier::{check_harmonics, FourierGait, BOUND_SAMPLES};
use super::OptimizeError;
use crate::analysis::kinematic_orbit::{
    describe, newton, KinematicOrbit, KinematicOrbitProblem, SearchOptions,
};
use crate::analysis::orbit::{
    steady_state, OrbitError, OrbitProblem, ShootOptions, SteadyOptions, SteadyState,
};
use crate::analysis::steady::cycles;
use crate::gait::JointInput;
use crate::model::dynamics::DynamicModel;
use crate::model::{Commanded, Snake};
use crate::sim::dynamic::{DynamicRun, DynamicSim, DEFAULT_FOLD_MARGIN_RAD};
use crate::sim::frame::BodyFrame;
use crate::sim::integrator::Options;
use crate::sim::kinematic::{
    simulate, CommandInput, KinematicRun, KinematicSetup, DEFAULT_DET_TOL, DEFAULT_LOCK_TOL,
};
use crate::sim::{relative, SimError, Trajectory};

/// Most warm-up or measured cycles.
pub const MAX_CYCLES: usize = 1000;

/// Base penalty of an infeasible gait: its value is
/// −`PENALTY` · (2 − fraction of the run completed), below any feasible value.
pub const PENALTY: f64 = 1e3;

/// Output samples per gait period (cycle boundaries fall on samples).
pub const SAMPLES_PER_PERIOD: usize = 64;

/// Default feasibility margin D on |det| of the row-normalised constraint
/// matrix (its Hadamard ratio, 0 on the singular set, at most 1) along the
/// whole run. Measured at m = 4, commanded (1, 2), B = 0.7: the
/// full-amplitude centred ellipses that complete under the plain singular
/// event show a sampled min |det| of 5·10⁻⁴ … 2.5·10⁻³ but cross the
/// singular set α₁ = α₂ within one integrator step (det changes sign
/// between samples; their displacement blows up), while the scan's offset
/// ellipses keep 3.7·10⁻³ … 3.8·10⁻², the best of them 7.6·10⁻³; D = 5·10⁻³
/// lies between. For other robots and starts,
/// [`KinematicProblem::scaled_det_min`] carries it over.
pub const DEFAULT_DET_MIN: f64 = 5e-3;

/// Side of the grid over the commanded square [−B, B]² on which
/// [`KinematicProblem::typical_det`] takes its median.
const TYPICAL_DET_GRID: usize = 9;

/// Weight of the exterior penalty −`MARGIN_WEIGHT`·((D − r)/D)² of a run
/// whose smallest sampled |det| is r < D (units of the objective).
pub const MARGIN_WEIGHT: f64 = 10.0;

/// The simulation's hard singular event inside the margin sits at |det| =
/// D · `HARD_FRACTION`: a gait that crosses the margin event is run again
/// to this floor, so that runs a little inside the margin complete and are
/// scored with the smooth penalty instead of a flat one.
pub const HARD_FRACTION: f64 = 0.5;

/// Default margin of a feasible orbit's multipliers from the unit circle:
/// |μ| ≤ 0.95, so a perturbation decays at least 5 % per period (a
/// multiplier closer to 1 is a steady state the robot barely returns to).
pub const DEFAULT_MULTIPLIER_MARGIN: f64 = 0.05;

/// Default distance (rad) a feasible orbit keeps every passive joint from
/// the lock at ±π, where one link folds onto the next (Fig 6).
pub const DEFAULT_ORBIT_FOLD_MARGIN_RAD: f64 = 0.1;

/// A dynamic gait has settled when its passive state (angles in rad, rates
/// in rad/s) repeats to this from one period to the next.
pub const DYNAMIC_SETTLE_TOL: f64 = 1e-6;

/// Most periods a dynamic gait is simulated past its W warm-up periods to
/// settle or to come close enough to its orbit for shooting.
pub const DYNAMIC_SETTLE_PERIODS: usize = 120;

/// Once the period-to-period change of a dynamic run is below this, the
/// orbit is found by shooting from the current state (its multipliers from
/// the monodromy matrix) rather than by simulating until it repeats.
pub const DYNAMIC_SHOOT_BELOW: f64 = 1e-3;

/// Newton's tolerance on the return map of an evaluated gait (rad): the
/// integrator's noise floor at the objective's tolerances is ~1e-10.
const ORBIT_TOL: f64 = 1e-8;

/// What to maximise: per period on the steady orbit (the kinematic
/// objective), or averaged over the C measured cycles (the dynamic one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Objective {
    /// |Δ(x, y)| per cycle in link 1's frame at the cycle start (units of R).
    #[default]
    Displacement,
    /// Signed Δx per cycle, body frame (units of R).
    X,
    /// Signed Δy per cycle, body frame (units of R).
    Y,
    /// Signed net turn Δθ per cycle (rad).
    Rotation,
    /// |Δ(x, y)| per unit time (units of R per second).
    Speed,
}

/// Per-cycle quantities of one evaluated gait, means over the measured cycles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// The maximised value (penalised when infeasible; never NaN).
    pub value: f64,
    /// Whether the run completed without an event and within the bound.
    pub feasible: bool,
    /// Mean |Δ(x, y)| per cycle (units of R).
    pub displacement: f64,
    /// Mean signed Δx per cycle (units of R).
    pub x: f64,
    /// Mean signed Δy per cycle (units of R).
    pub y: f64,
    /// Mean net turn per cycle (rad).
    pub rotation: f64,
    /// Mean |Δ(x, y)| / T (units of R per second).
    pub speed: f64,
    /// Smallest |det| of the row-normalised kinematic constraint matrix over the
    /// output samples (None for the dynamic model or an aborted run).
    pub min_det: Option<f64>,
    /// Largest modulus of the periodic orbit's Floquet multipliers (None
    /// where no orbit was found; 0 without passive joints).
    pub leading_multiplier: Option<f64>,
}

impl Evaluation {
    /// An infeasible run that reached `fraction` of its end time.
    #[must_use]
    pub(crate) fn infeasible(fraction: f64) -> Self {
        let f = if fraction.is_finite() {
            fraction.clamp(0.0, 1.0)
        } else {
            0.0
        };
        Self {
            value: -PENALTY * (2.0 - f),
            feasible: false,
            displacement: 0.0,
            x: 0.0,
            y: 0.0,
            rotation: 0.0,
            speed: 0.0,
            min_det: None,
            leading_multiplier: None,
        }
    }

    /// This evaluation with its value set to `objective`'s quantity
    /// (infeasible where that is not finite).
    fn scored(mut self, objective: Objective) -> Self {
        self.value = match objective {
            Objective::Displacement => self.displacement,
            Objective::X => self.x,
            Objective::Y => self.y,
            Objective::Rotation => self.rotation,
            Objective::Speed => self.speed,
        };
        if self.value.is_finite() {
            self
        } else {
            Self::infeasible(0.0)
        }
    }

    /// The per-period quantities of a steady displacement `d` (x, y, θ
    /// over one period of `period_secs`, in the objective's frame), scored
    /// for `objective`.
    #[must_use]
    pub(crate) fn from_displacement(d: [f64; 3], period_secs: f64, objective: Objective) -> Self {
        let displacement = d[0].hypot(d[1]);
        let e = Self {
            value: 0.0,
            feasible: true,
            displacement,
            x: d[0],
            y: d[1],
            rotation: d[2],
            speed: displacement / period_secs,
            min_det: None,
            leading_multiplier: None,
        };
        e.scored(objective)
    }

    /// The mean per-cycle quantities of the last `measured` cycles of a
    /// completed trajectory, scored for `objective`.
    #[must_use]
    pub fn from_trajectory(
        traj: &Trajectory,
        period_secs: f64,
        measured: usize,
        objective: Objective,
    ) -> Self {
        let Ok(cs) = cycles(traj, None, period_secs) else {
            return Self::infeasible(0.0);
        };
        if cs.len() < measured || measured == 0 {
            return Self::infeasible(0.0);
        }
        let last = &cs[cs.len() - measured..];
        let c = measured as f64;
        let mean = |f: &dyn Fn(&[f64; 3]) -> f64| {
            last.iter().map(|k| f(&k.displacement_body)).sum::<f64>() / c
        };
        let displacement = mean(&|d| d[0].hypot(d[1]));
        let e = Self {
            value: 0.0,
            feasible: true,
            displacement,
            x: mean(&|d| d[0]),
            y: mean(&|d| d[1]),
            rotation: mean(&|d| d[2]),
            speed: displacement / period_secs,
            min_det: None,
            leading_multiplier: None,
        };
        e.scored(objective)
    }
}

/// Checks the shared settings of both problems.
fn check_common(
    harmonics: usize,
    bound_rad: f64,
    warmup: usize,
    measured: usize,
    passive_init_rad: &[f64],
    margin_rad: f64,
) -> Result<(), OptimizeError> {
    check_harmonics(harmonics)?;
    if !(bound_rad.is_finite() && bound_rad > 0.0) {
        return Err(OptimizeError::Bound(bound_rad));
    }
    if bound_rad >= PI - margin_rad {
        return Err(OptimizeError::NoFeasibleGait(format!(
            "a commanded joint bounded by {bound_rad} rad reaches the fold at ±pi"
        )));
    }
    for (n, what) in [(warmup, "warm-up"), (measured, "measured")] {
        if n == 0 || n > MAX_CYCLES {
            return Err(OptimizeError::Cycles { what, got: n });
        }
    }
    if let Some(a) = passive_init_rad
        .iter()
        .find(|a| !a.is_finite() || a.abs() >= PI - margin_rad)
    {
        return Err(OptimizeError::NoFeasibleGait(format!(
            "a passive joint starts at {a} rad, locked at ±pi"
        )));
    }
    Ok(())
}

/// Gait optimisation on the kinematic model (§3): two commanded joints, each
/// a [`FourierGait`] of period 2π s, every other joint passive.
#[derive(Clone, Debug)]
pub struct KinematicProblem {
    /// The robot.
    pub snake: Snake,
    /// The two commanded joints.
    pub commanded: Commanded,
    /// Initial angle of every passive joint (rad), ascending joint order.
    pub passive_init_rad: Vec<f64>,
    /// Harmonics N per commanded joint (1..=8).
    pub harmonics: usize,
    /// Bound B (rad): |α(t)| ≤ B for each commanded joint.
    pub bound_rad: f64,
    /// Warm-up cycles W (passive joints settle).
    pub warmup_cycles: usize,
    /// Measured cycles C.
    pub measured_cycles: usize,
    /// What to maximise.
    pub objective: Objective,
    /// Feasibility margin D on |det| of the row-normalised constraint
    /// matrix: a feasible run keeps |det| ≥ D all along (a terminal event
    /// of the simulation; 0 < D < 1). Absolute rather than relative to the
    /// start: a start close to the singular set has a tiny det_0.
    pub det_min: f64,
    /// Floor of the simulation's hard singular event on |det / det_0|; the
    /// event sits at max(`det_tol`, D · [`HARD_FRACTION`] / |det_0|).
    pub det_tol: f64,
    /// Lock tolerance (rad).
    pub lock_tol: f64,
    /// The frame of the objective's displacement.
    pub frame: BodyFrame,
    /// A feasible orbit's multipliers have modulus at most 1 − this.
    pub multiplier_margin: f64,
    /// A feasible orbit keeps every passive joint this far from ±π (rad).
    pub fold_margin_rad: f64,
    /// Integrator options (`dt_out` a divisor of the period).
    pub options: Options,
}

impl KinematicProblem {
    /// A problem with passive joints starting at 0, W = 4, C = 6, the
    /// displacement objective, margin [`DEFAULT_DET_MIN`] (calibrated at
    /// m = 4; see [`scaled_det_min`](Self::scaled_det_min)), default event
    /// thresholds and integrator
    /// tolerances, and [`SAMPLES_PER_PERIOD`] samples per period.
    #[must_use]
    pub fn new(snake: Snake, commanded: Commanded, harmonics: usize, bound_rad: f64) -> Self {
        Self {
            snake,
            commanded,
            passive_init_rad: vec![0.0; snake.joints().saturating_sub(2)],
            harmonics,
            bound_rad,
            warmup_cycles: 4,
            measured_cycles: 6,
            objective: Objective::Displacement,
            det_min: DEFAULT_DET_MIN,
            det_tol: DEFAULT_DET_TOL,
            lock_tol: DEFAULT_LOCK_TOL,
            frame: BodyFrame::Head,
            multiplier_margin: DEFAULT_MULTIPLIER_MARGIN,
            fold_margin_rad: DEFAULT_ORBIT_FOLD_MARGIN_RAD,
            options: Options {
                dt_out: TAU / SAMPLES_PER_PERIOD as f64,
                ..Options::default()
            },
        }
    }

    /// Parameters per commanded joint (2N + 1).
    #[must_use]
    pub(crate) fn params_per_joint(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// The scale of |det| for this robot and start: its median over a
    /// 9 × 9 grid of the commanded square [−B, B]², the passive joints at
    /// their initial angles. The row-normalised determinant is a product
    /// of one factor per link, so it falls about tenfold per link added
    /// (median 4.8·10⁻² at m = 4, 5.9·10⁻⁴ at m = 6, 2.5·10⁻⁶ at m = 8 on
    /// a ±0.5 rad zigzag start).
    #[must_use]
    pub(crate) fn typical_det(&self) -> f64 {
        let n = TYPICAL_DET_GRID;
        let at = |k: usize| self.bound_rad * (2.0 * k as f64 / (n - 1) as f64 - 1.0);
        let mut dets = Vec::with_capacity(n * n);
        for u in 0..n {
            for v in 0..n {
                dets.push(self.det_at(&self.angles_at(at(u), at(v))));
            }
        }
        dets.sort_by(f64::total_cmp);
        dets[dets.len() / 2]
    }

    /// [`DEFAULT_DET_MIN`] carried over to this robot and start: the
    /// default margin was calibrated on the 4-link robot, commanded (1, 2),
    /// B = 0.7, a₃ = 0, and is lowered here by the ratio of this problem's
    /// `typical_det` to that one's when the ratio is
    /// below 1, so that it keeps the same distance from the singular set
    /// relative to how well conditioned the robot is (at m ≥ 6 the
    /// absolute 5·10⁻³ lies above almost every shape). Never raised: on
    /// the 3-link robot, whose |det| is larger, 5·10⁻³ is what separates
    /// the optimum from the Fig 15 gait that crosses the singular set (the
    /// optimisation figure). Equal to [`DEFAULT_DET_MIN`] on the
    /// calibration problem.
    #[must_use]
    pub fn scaled_det_min(&self) -> f64 {
        let Ok(snake) = Snake::new(4, self.snake.link_length()) else {
            return DEFAULT_DET_MIN;
        };
        let Ok(commanded) = Commanded::new(&snake, 1, 2) else {
            return DEFAULT_DET_MIN;
        };
        let reference = Self::new(snake, commanded, 1, 0.7).typical_det();
        DEFAULT_DET_MIN * (self.typical_det() / reference).min(1.0)
    }

    /// Checks the problem.
    ///
    /// # Errors
    /// See [`OptimizeError`].
    pub fn validate(&self) -> Result<(), OptimizeError> {
        let c = self.commanded;
        if c.first == c.second {
            return Err(OptimizeError::RepeatedJoint(c.first.number()));
        }
        for j in [c.first, c.second] {
            self.snake
                .joint(j.number())
                .map_err(|e| OptimizeError::Parameter(e.to_string()))?;
        }
        if !(self.det_min.is_finite() && self.det_min > 0.0 && self.det_min < 1.0) {
            return Err(OptimizeError::NoFeasibleGait(format!(
                "the determinant margin must be in (0, 1), got {}",
                self.det_min
            )));
        }
        let np = self.snake.joints() - 2;
        if self.passive_init_rad.len() != np {
            return Err(OptimizeError::Parameter(format!(
                "{np} passive joints need {np} initial angles, got {}",
                self.passive_init_rad.len()
            )));
        }
        check_common(
            self.harmonics,
            self.bound_rad,
            self.warmup_cycles,
            self.measured_cycles,
            &self.passive_init_rad,
            self.lock_tol,
        )
    }

    /// The two gaits of a parameter vector (2 · (2N + 1) values), scaled
    /// down to the bound if they exceed it.
    #[must_use]
    pub(crate) fn gaits(&self, params: &[f64]) -> [FourierGait; 2] {
        let k = self.params_per_joint();
        [0, 1].map(|j| {
            bounded(
                FourierGait::from_params(&params[j * k..(j + 1) * k], 1.0),
                self.bound_rad,
            )
        })
    }

    /// Scores the gaits on their steady motion: the passive joints' stable
    /// periodic orbit ([`crate::analysis::kinematic_orbit`]), reached by
    /// W periods of simulation from the problem's start and Newton on the
    /// return map from there. Infeasible: a run that stops (lock, singular
    /// set) before the orbit is found, no orbit, an orbit whose leading
    /// multiplier is within [`Self::multiplier_margin`] of 1, one that
    /// comes within [`Self::fold_margin_rad`] of a lock at ±π, or one that
    /// crosses the singular set; an orbit whose |det| falls below the
    /// margin D (at a sample, or between samples: D is a continuous event
    /// of one more period's run) is infeasible with the smooth exterior
    /// penalty −`MARGIN_WEIGHT`·((D − r)/D)², r its smallest sampled |det|.
    /// The value is the objective per period on the orbit, in the
    /// problem's frame.
    #[must_use]
    pub fn evaluate(&self, gaits: &[FourierGait; 2]) -> Evaluation {
        match self.steady(gaits, false) {
            Ok((_, e)) => e,
            Err(e) => e,
        }
    }

    /// The return-map problem of two gaits, with the margin's hard floor
    /// D · [`HARD_FRACTION`] as each run's singular event.
    #[must_use]
    pub fn orbit_problem(&self, gaits: &[FourierGait; 2]) -> KinematicOrbitProblem {
        let inputs = gaits.clone().map(|g| Arc::new(g) as Arc<dyn JointInput>);
        let mut pb = KinematicOrbitProblem::new(self.snake, self.commanded, inputs, TAU);
        pb.frame = self.frame;
        pb.det_tol = self.det_tol;
        pb.det_floor = Some(self.det_min * HARD_FRACTION);
        pb.lock_tol = self.lock_tol;
        pb.options = Options {
            dt_out: TAU,
            ..self.options
        };
        pb
    }

    /// The steady orbit of two gaits and its evaluation (see
    /// [`Self::evaluate`]); with `variational`, the multipliers come from
    /// the variational equation rather than Newton's Jacobian (for the
    /// reported optimum).
    ///
    /// # Errors
    /// The (infeasible) evaluation of gaits without a usable orbit.
    pub fn steady(
        &self,
        gaits: &[FourierGait; 2],
        variational: bool,
    ) -> Result<(KinematicOrbit, Evaluation), Evaluation> {
        if gaits
            .iter()
            .any(|g| g.max_abs() > self.bound_rad * (1.0 + 1e-9))
        {
            return Err(Evaluation::infeasible(0.0));
        }
        if self.start_det(gaits) <= self.det_min * HARD_FRACTION {
            return Err(Evaluation::infeasible(0.0));
        }
        let pb = self.orbit_problem(gaits);
        let w = self.warmup_cycles.max(1);
        let mut s = self.passive_init_rad.clone();
        if !s.is_empty() {
            for k in 0..w {
                s = pb
                    .period_map(&s)
                    .map_err(|_| Evaluation::infeasible(0.5 * k as f64 / w as f64))?;
            }
        }
        let opts = SearchOptions {
            tol: ORBIT_TOL,
            max_newton: 12,
            variational,
            ..SearchOptions::default()
        };
        let (fixed, residual, iterations, jac) = if s.is_empty() {
            (s, 0.0, 0, nalgebra::DMatrix::zeros(0, 0))
        } else {
            newton(&pb, &s, &opts).map_err(|_| Evaluation::infeasible(0.5))?
        };
        let mono = (!variational).then_some(&jac);
        let (orbit, tr) = describe(&pb, &fixed, residual, iterations, mono)
            .map_err(|_| Evaluation::infeasible(0.5))?;
        let mu = orbit.leading_modulus();
        let mut e = Evaluation::from_displacement(orbit.displacement_body, TAU, self.objective);
        e.min_det = Some(orbit.min_det);
        e.leading_multiplier = Some(mu);
        if mu >= 1.0 - self.multiplier_margin {
            // Graded by how far the orbit is from stable: a search can
            // climb towards stability.
            let f = 0.5 + 0.4 * ((1.0 - self.multiplier_margin) / mu).min(1.0);
            let mut bad = Evaluation::infeasible(f);
            bad.leading_multiplier = Some(mu);
            return Err(bad);
        }
        if orbit.lock_margin_rad < self.fold_margin_rad {
            let mut bad = Evaluation::infeasible(0.9);
            bad.leading_multiplier = Some(mu);
            return Err(bad);
        }
        if self.crosses(&tr) {
            e.min_det = Some(0.0);
            e.feasible = false;
            e.value -= MARGIN_WEIGHT;
            return Err(e);
        }
        if orbit.min_det < self.det_min {
            return Err(self.inside_margin(e, &tr));
        }
        // The margin as a continuous event along the orbit's period: a dip
        // below D between two samples is inside the margin too.
        let mut strict = pb.clone();
        strict.det_floor = Some(self.det_min);
        if strict.run(&fixed, 1, 1).is_err() {
            let mut bad = self.inside_margin(e, &tr);
            bad.min_det = Some(orbit.min_det.min(self.det_min));
            return Err(bad);
        }
        Ok((orbit, e))
    }

    /// (W + C) · 2π (s): the length of an evaluated run.
    #[must_use]
    pub(crate) fn t_end_secs(&self) -> f64 {
        (self.warmup_cycles + self.measured_cycles) as f64 * TAU
    }

    /// Simulates (W + C) periods of the two gaits with the singular event
    /// at |det / det_0| = `det_tol` (the run [`Self::evaluate`] scores, for
    /// plots and checks).
    ///
    /// # Errors
    /// Simulation failures (a singular or locked start, integrator errors).
    pub fn run(&self, gaits: &[FourierGait; 2], det_tol: f64) -> Result<KinematicRun, SimError> {
        let inputs = gaits
            .clone()
            .map(|g| CommandInput::Open(Arc::new(g) as Arc<dyn JointInput>));
        let mut setup = KinematicSetup::new(
            self.snake,
            self.commanded,
            inputs,
            self.passive_init_rad.clone(),
        );
        setup.det_tol = det_tol;
        setup.lock_tol = self.lock_tol;
        simulate(setup, self.t_end_secs(), &self.options)
    }

    /// The event threshold on |det / det_0| of the margin D for gaits
    /// starting at |det| = `det0` (D / `det0`, at least `det_tol`).
    #[must_use]
    pub fn margin_det_tol(&self, det0: f64) -> f64 {
        self.det_tol.max(self.det_min / det0)
    }

    /// |det| of the row-normalised constraint matrix at the gaits' start.
    #[must_use]
    pub fn start_det(&self, gaits: &[FourierGait; 2]) -> f64 {
        self.det_at(&self.initial_angles(gaits))
    }

    /// Every joint angle at t = 0 (rad): the gaits' and the passive ones.
    fn initial_angles(&self, gaits: &[FourierGait; 2]) -> Vec<f64> {
        self.angles_at(gaits[0].angle(0.0), gaits[1].angle(0.0))
    }

    /// Every joint angle (rad): the commanded pair at (`first`, `second`),
    /// the passive joints at their initial angles.
    fn angles_at(&self, first: f64, second: f64) -> Vec<f64> {
        let mut b = vec![0.0; self.snake.joints()];
        let mut passive = self.passive_init_rad.iter();
        for (i, v) in b.iter_mut().enumerate() {
            if i == self.commanded.first.index() {
                *v = first;
            } else if i == self.commanded.second.index() {
                *v = second;
            } else {
                *v = passive.next().copied().unwrap_or(0.0);
            }
        }
        b
    }

    /// |det| of the row-normalised constraint matrix at joint angles `b`.
    #[must_use]
    pub(crate) fn det_at(&self, b: &[f64]) -> f64 {
        match self.snake.connection(self.commanded, b) {
            Ok(c) => c.det_normalized.abs(),
            Err(crate::model::ModelError::Singular { det_normalized }) => det_normalized.abs(),
            Err(_) => 0.0,
        }
    }

    /// Whether the signed det of the row-normalised constraint matrix
    /// changes sign (or vanishes) between samples of a trajectory: the run
    /// crossed the singular set.
    #[must_use]
    pub(crate) fn crosses(&self, traj: &Trajectory) -> bool {
        let det = |b: &[f64]| match self.snake.connection(self.commanded, b) {
            Ok(c) => c.det_normalized,
            Err(crate::model::ModelError::Singular { det_normalized }) => det_normalized,
            Err(_) => 0.0,
        };
        let mut prev: Option<f64> = None;
        for b in &traj.b_rad {
            let d = det(b);
            if d == 0.0 || prev.is_some_and(|p| p * d < 0.0) {
                return true;
            }
            prev = Some(d);
        }
        false
    }

    /// Smallest |det| of the row-normalised constraint matrix over the
    /// samples of a trajectory.
    #[must_use]
    pub(crate) fn min_det(&self, traj: &Trajectory) -> f64 {
        traj.b_rad
            .iter()
            .map(|b| self.det_at(b))
            .fold(f64::INFINITY, f64::min)
    }

    /// A completed run that crossed the margin event: infeasible, its
    /// value lowered by `MARGIN_WEIGHT`·((D − r)/D)² with r the smaller of
    /// its smallest sampled |det| and D (smooth at r = D).
    fn inside_margin(&self, mut e: Evaluation, traj: &Trajectory) -> Evaluation {
        let r = self.min_det(traj);
        e.min_det = Some(r);
        e.feasible = false;
        let d = (self.det_min - r.min(self.det_min)) / self.det_min;
        e.value -= MARGIN_WEIGHT * d * d;
        e
    }
}

/// Gait optimisation on the dynamic model (§4): one commanded joint, a
/// [`FourierGait`] of frequency ω, every other joint passive with spring and
/// damper.
#[derive(Clone, Debug)]
pub struct DynamicProblem {
    /// The model (robot, parameters, commanded joint).
    pub model: DynamicModel,
    /// Fundamental frequency ω (rad/s).
    pub omega: f64,
    /// Initial angle of every joint (rad, m − 1 entries; the commanded one
    /// is replaced by the gait's value).
    pub joints_init_rad: Vec<f64>,
    /// Harmonics N (1..=8).
    pub harmonics: usize,
    /// Bound B (rad) on |α_c(t)|.
    pub bound_rad: f64,
    /// Warm-up cycles W.
    pub warmup_cycles: usize,
    /// Measured cycles C.
    pub measured_cycles: usize,
    /// What to maximise.
    pub objective: Objective,
    /// Fold margin (rad): a passive joint at |α| ≥ π − margin has folded.
    pub fold_margin_rad: f64,
    /// A feasible gait's passive state contracts per period by at most
    /// 1 − this.
    pub multiplier_margin: f64,
    /// The frame of the objective's displacement.
    pub frame: BodyFrame,
    /// Integrator options.
    pub options: Options,
}

impl DynamicProblem {
    /// A problem with every joint starting at 0, W = 4, C = 6, the speed
    /// objective and [`SAMPLES_PER_PERIOD`] samples per period.
    #[must_use]
    pub fn new(model: DynamicModel, omega: f64, harmonics: usize, bound_rad: f64) -> Self {
        let n = model.snake().joints();
        Self {
            model,
            omega,
            joints_init_rad: vec![0.0; n],
            harmonics,
            bound_rad,
            warmup_cycles: 4,
            measured_cycles: 6,
            objective: Objective::Speed,
            fold_margin_rad: DEFAULT_FOLD_MARGIN_RAD,
            multiplier_margin: DEFAULT_MULTIPLIER_MARGIN,
            frame: BodyFrame::Head,
            options: Options {
                dt_out: TAU / omega / SAMPLES_PER_PERIOD as f64,
                ..Options::default()
            },
        }
    }

    /// Checks the problem.
    ///
    /// # Errors
    /// See [`OptimizeError`].
    pub fn validate(&self) -> Result<(), OptimizeError> {
        if !(self.omega.is_finite() && self.omega > 0.0) {
            return Err(OptimizeError::Parameter(format!(
                "frequency must be positive, got {}",
                self.omega
            )));
        }
        let n = self.model.snake().joints();
        if self.joints_init_rad.len() != n {
            return Err(OptimizeError::Parameter(format!(
                "{n} joints need {n} initial angles, got {}",
                self.joints_init_rad.len()
            )));
        }
        let c = self.model.commanded().index();
        let passive: Vec<f64> = (0..n)
            .filter(|&i| i != c)
            .map(|i| self.joints_init_rad[i])
            .collect();
        check_common(
            self.harmonics,
            self.bound_rad,
            self.warmup_cycles,
            self.measured_cycles,
            &passive,
            self.fold_margin_rad,
        )
    }

    /// The gait of a parameter vector (2N + 1 values), scaled to the bound.
    #[must_use]
    pub(crate) fn gait(&self, params: &[f64]) -> FourierGait {
        bounded(FourierGait::from_params(params, self.omega), self.bound_rad)
    }

    /// Scores the gait on its steady motion: simulated period after period
    /// from the problem's start until the passive state (angles and rates)
    /// changes by less than [`DYNAMIC_SHOOT_BELOW`], then its periodic orbit
    /// by shooting from there (or until it repeats to [`DYNAMIC_SETTLE_TOL`]),
    /// at most W + [`DYNAMIC_SETTLE_PERIODS`] periods; scored per period on
    /// the orbit. Infeasible: a fold or another event first, a run that has
    /// not settled by the cap, or an orbit whose leading Floquet multiplier
    /// (or the run's contraction per period, where it settled without
    /// shooting) is within [`Self::multiplier_margin`] of 1.
    #[must_use]
    pub fn evaluate(&self, gait: &FourierGait) -> Evaluation {
        match self.steady(gait) {
            Ok((_, e)) => e,
            Err(e) => e,
        }
    }

    /// The shooting problem of a gait (its runs at the problem's options).
    #[must_use]
    pub(crate) fn orbit_problem(&self, gait: &FourierGait) -> OrbitProblem {
        let mut pb = OrbitProblem::new(
            self.model.clone(),
            Arc::new(gait.clone()),
            self.period_secs(),
        );
        pb.options = self.options;
        pb.frame = self.frame;
        pb
    }

    /// The settled run of a gait (see [`Self::evaluate`]) and its
    /// evaluation.
    ///
    /// # Errors
    /// The (infeasible) evaluation of a gait that does not settle.
    pub fn steady(&self, gait: &FourierGait) -> Result<(SteadyState, Evaluation), Evaluation> {
        if gait.max_abs() > self.bound_rad * (1.0 + 1e-9) {
            return Err(Evaluation::infeasible(0.0));
        }
        let mut sim = DynamicSim::new(self.model.clone(), Arc::new(gait.clone()));
        sim.fold_margin_rad = self.fold_margin_rad;
        let Ok(y0) = sim.initial_state(0.0, [0.0; 3], &self.joints_init_rad) else {
            return Err(Evaluation::infeasible(0.0));
        };
        let pb = self.orbit_problem(gait);
        let cap = self.warmup_cycles + DYNAMIC_SETTLE_PERIODS;
        let opts = SteadyOptions {
            tol: DYNAMIC_SETTLE_TOL,
            max_periods: cap,
            shoot_below: Some(DYNAMIC_SHOOT_BELOW),
            shoot: ShootOptions {
                max_iter: 8,
                // The noise floor of a period run at the objective's
                // tolerances (rtol 1e-8) is ~1e-9.
                tol: 1e-7,
                ..ShootOptions::default()
            },
            samples_per_period: Some(1),
        };
        let t_cap = cap as f64 * self.period_secs();
        let r = match steady_state(&pb, &y0, &opts) {
            Ok(r) => r,
            Err(OrbitError::Stopped { t_secs, .. }) => {
                return Err(Evaluation::infeasible(0.5 * t_secs / t_cap))
            }
            Err(_) => return Err(Evaluation::infeasible(0.0)),
        };
        let mu = match &r.orbit {
            Some(o) => o.floquet.first().map_or(0.0, |m| m.modulus),
            None if r.contraction.is_finite() => r.contraction,
            None => 0.0,
        };
        if !r.converged || mu >= 1.0 - self.multiplier_margin {
            let f = 0.5 + 0.4 * ((1.0 - self.multiplier_margin) / mu.max(1e-12)).min(1.0);
            let mut bad = Evaluation::infeasible(if r.converged { f } else { 0.5 });
            bad.leading_multiplier = Some(mu);
            return Err(bad);
        }
        let Some(tr) = r.trajectory.as_ref().filter(|t| t.len() >= 2) else {
            return Err(Evaluation::infeasible(0.5));
        };
        let n = tr.len();
        let d = match &r.orbit {
            Some(o) => o.displacement_body,
            None => self.frame.conjugate(
                self.model.snake(),
                &tr.b_rad[n - 2],
                relative(tr.g_world[n - 2], tr.g_world[n - 1]),
            ),
        };
        let mut e = Evaluation::from_displacement(d, self.period_secs(), self.objective);
        e.leading_multiplier = Some(mu);
        Ok((r, e))
    }

    /// Gait period 2π/ω (s).
    #[must_use]
    pub fn period_secs(&self) -> f64 {
        TAU / self.omega
    }

    /// (W + C) periods (s): the length of an evaluated run.
    #[must_use]
    pub fn t_end_secs(&self) -> f64 {
        (self.warmup_cycles + self.measured_cycles) as f64 * self.period_secs()
    }

    /// Simulates (W + C) periods of the gait from the problem's initial
    /// angles (the run [`Self::evaluate`] scores, for plots and checks).
    ///
    /// # Errors
    /// Simulation failures.
    pub fn run(&self, gait: &FourierGait) -> Result<DynamicRun, SimError> {
        let mut sim = DynamicSim::new(self.model.clone(), Arc::new(gait.clone()));
        sim.fold_margin_rad = self.fold_margin_rad;
        let y0 = sim.initial_state(0.0, [0.0; 3], &self.joints_init_rad)?;
        sim.run(0.0, &y0, self.t_end_secs(), &self.options)
    }
}

/// `g` scaled down so that max |α(t)| ≤ `bound` for every t: a degree-N
/// trigonometric polynomial whose samples at M evenly spaced points
/// (M = [`BOUND_SAMPLES`] > 2N) are at most s in size is at most
/// s / cos(πN/M) everywhere (Ehlich–Zeller), so the sampled maximum is held
/// to `bound`·cos(πN/M).
fn bounded(g: FourierGait, bound: f64) -> FourierGait {
    let cap = bound * (PI * g.harmonics() as f64 / BOUND_SAMPLES as f64).cos();
    let m = g.max_abs();
    if m > cap {
        g.scaled(cap / m)
    } else {
        g
    }
}
