//! CPU simulation of the snake: the adaptive Dormand–Prince integrator with
//! dense output and events ([`integrator`]), the kinematic model of §3
//! ([`kinematic`]), the dynamic model of §4 (`dynamic`) and the closed-loop
//! run of the stabilising controller of §4.3 ([`closed_loop`]). Owns the shared
//! error type [`SimError`], how a run ended ([`Ending`]) and the sampled
//! output ([`Trajectory`]).

pub mod closed_loop;
pub mod dynamic;
pub mod frame;
pub mod integrator;
#[cfg(test)]
mod integrator_tests;
pub mod kinematic;
pub mod pipeline;

use thiserror::Error;

use crate::model::{Joint, ModelError, Snake};

/// Errors of a simulation run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The robot model rejected a configuration or a parameter.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The constraint system became singular inside a step and no smaller
    /// step avoided it (the kinematic model has no solution there).
    #[error("singular configuration at t = {t_secs:.6} s (normalised det {det:.3e})")]
    Singular {
        /// Time (s).
        t_secs: f64,
        /// Row-normalised determinant.
        det: f64,
    },
    /// A right-hand side, input or state value was NaN or infinite.
    #[error("non-finite value at t = {t_secs:.6} s: {what}")]
    NonFinite {
        /// Time (s).
        t_secs: f64,
        /// What was not finite.
        what: String,
    },
    /// The adaptive step fell below the smallest allowed step.
    #[error("step size {h:.3e} s fell below the minimum at t = {t_secs:.6} s")]
    StepTooSmall {
        /// Time (s).
        t_secs: f64,
        /// The step (s).
        h: f64,
    },
    /// The run needed more steps than allowed.
    #[error("more than {max_steps} steps needed (stopped at t = {t_secs:.6} s)")]
    MaxSteps {
        /// Time reached (s).
        t_secs: f64,
        /// The limit.
        max_steps: usize,
    },
    /// Integrator options or a simulation setup are invalid.
    #[error("invalid simulation setup: {0}")]
    Setup(String),
    /// Writing the samples out as they were taken failed.
    #[error("writing the samples failed: {0}")]
    Output(String),
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ending {
    /// It reached t_end.
    Completed,
    /// The constraint system approached a singular configuration: the
    /// normalised determinant fell to the event threshold at `t_secs`.
    Singular {
        /// Event time (s).
        t_secs: f64,
        /// Normalised determinant at the event.
        det: f64,
    },
    /// A passive joint came within the lock tolerance of ±π at `t_secs`.
    Locked {
        /// Event time (s).
        t_secs: f64,
        /// The joint.
        joint: Joint,
    },
    /// Dynamic model: a passive joint came within the fold margin of ±π at
    /// `t_secs`, folding one link onto the next
    /// ([`dynamic::DynamicSim::fold_margin_rad`]).
    Folded {
        /// Event time (s).
        t_secs: f64,
        /// The joint.
        joint: Joint,
    },
}

impl Ending {
    /// `completed`, `singular`, `locked` or `folded`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Singular { .. } => "singular",
            Self::Locked { .. } => "locked",
            Self::Folded { .. } => "folded",
        }
    }

    /// The event time, if an event stopped the run.
    #[must_use]
    pub fn time_secs(&self) -> Option<f64> {
        match *self {
            Self::Completed => None,
            Self::Singular { t_secs, .. }
            | Self::Locked { t_secs, .. }
            | Self::Folded { t_secs, .. } => Some(t_secs),
        }
    }
}

/// Takes a run's trajectory row by row as its samples are made, to write it
/// out while the run goes on: called with the trajectory so far and the
/// index of the sample just added to it.
pub type RowSink<'a> = dyn FnMut(&Trajectory, usize) -> Result<(), SimError> + Send + 'a;

/// The sampled output of a run: one row per output time.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Sample times (s): evenly spaced by `dt_out` from t0, the last at t_end
    /// exactly, or at the event time if an event stopped the run.
    pub t_secs: Vec<f64>,
    /// World pose g = (x, y, θ) of link 1 per sample (length units of R, rad).
    pub g_world: Vec<[f64; 3]>,
    /// Every joint angle α_1 … α_{m−1} per sample (rad).
    pub b_rad: Vec<Vec<f64>>,
    /// Every joint rate per sample (rad/s).
    pub b_rate: Vec<Vec<f64>>,
    /// How the run ended.
    pub ending: Ending,
    /// Largest constraint residual |ω_ξ ξ + ω_b ḃ|_∞ (eq 3) over the samples.
    pub constraint_residual: f64,
    /// Integrator statistics.
    pub stats: integrator::Stats,
}

/// Hands the last row of `tr` to `rows`, if there is a row sink.
pub(crate) fn hand_last_row(
    rows: &mut Option<&mut RowSink<'_>>,
    tr: &Trajectory,
) -> Result<(), SimError> {
    match rows {
        Some(rows) if !tr.is_empty() => rows(tr, tr.len() - 1),
        _ => Ok(()),
    }
}

impl Trajectory {
    /// The trajectory of a run about to start: no samples, no work, ending
    /// [`Ending::Completed`] until it is known.
    pub(crate) fn started() -> Self {
        Self {
            t_secs: Vec::new(),
            g_world: Vec::new(),
            b_rad: Vec::new(),
            b_rate: Vec::new(),
            ending: Ending::Completed,
            constraint_residual: 0.0,
            stats: integrator::Stats::default(),
        }
    }

    /// Room for `samples` more samples.
    pub(crate) fn reserve(&mut self, samples: usize) {
        self.t_secs.reserve(samples);
        self.g_world.reserve(samples);
        self.b_rad.reserve(samples);
        self.b_rate.reserve(samples);
    }

    /// World poses (x, y, θ) of every link centre at sample `k`: the
    /// body-frame poses of [`Snake::link_poses_body`] composed with g.
    #[must_use]
    pub fn link_poses_world(&self, snake: &Snake, k: usize) -> Vec<[f64; 3]> {
        let g = self.g_world[k];
        snake
            .link_poses_body(&self.b_rad[k])
            .into_iter()
            .map(|p| compose(g, p))
            .collect()
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t_secs.len()
    }

    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t_secs.is_empty()
    }

    /// Appends the run `next` that continues this one: its first sample is
    /// dropped when it repeats this run's last time (within 1e-12 s); the
    /// ending becomes `next`'s, the constraint residual the larger of the
    /// two, and the statistics add up.
    pub(crate) fn append(&mut self, next: Trajectory) {
        let repeats = matches!(
            (self.t_secs.last(), next.t_secs.first()),
            (Some(a), Some(b)) if (a - b).abs() < 1e-12
        );
        let skip = usize::from(repeats).min(next.len());
        self.t_secs.extend_from_slice(&next.t_secs[skip..]);
        self.g_world.extend_from_slice(&next.g_world[skip..]);
        self.b_rad.extend_from_slice(&next.b_rad[skip..]);
        self.b_rate.extend_from_slice(&next.b_rate[skip..]);
        self.ending = next.ending;
        self.constraint_residual = self.constraint_residual.max(next.constraint_residual);
        self.stats.steps += next.stats.steps;
        self.stats.rejected += next.stats.rejected;
        self.stats.rhs_evals += next.stats.rhs_evals;
    }
}

/// SE(2) product g·h of poses (x, y, θ).
#[must_use]
pub(crate) fn compose(g: [f64; 3], h: [f64; 3]) -> [f64; 3] {
    let (s, c) = g[2].sin_cos();
    [
        g[0] + c * h[0] - s * h[1],
        g[1] + s * h[0] + c * h[1],
        g[2] + h[2],
    ]
}

/// SE(2) relative pose g⁻¹·h: h expressed in the frame of g.
#[must_use]
pub(crate) fn relative(g: [f64; 3], h: [f64; 3]) -> [f64; 3] {
    let (s, c) = g[2].sin_cos();
    let (dx, dy) = (h[0] - g[0], h[1] - g[1]);
    [c * dx + s * dy, -s * dx + c * dy, h[2] - g[2]]
}
