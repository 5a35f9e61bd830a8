//! The stabilising feedback controller of §4.3 (Fig 16): the offset and the
//! magnitude of the commanded sinusoid α_1 = a + b cos ωt are adjusted, once
//! per gait cycle, until the proximal passive joint α_2 reaches a target
//! offset and magnitude (the others follow down the chain).
//!
//! Law (discrete integral action, one update per period T = 2π/ω): after
//! cycle k the offset Â_2 and first-harmonic magnitude M̂_2 of α_2 over that
//! cycle are measured and
//!   a_{k+1} = a_k + g (A_target − Â_2),  b_{k+1} = b_k + g (M_target − M̂_2),
//! with gain g ∈ (0, 1]. It converges because the balance equations make
//! the passive offset and magnitude follow the input's with a gain close
//! to 1 (§4.2: "magnitude … approximately equal to B1", "A2 generally
//! tracks A1"). Within each cycle the input moves from (a_k, b_k) to
//! (a_{k+1}, b_{k+1}) along the quintic smoothstep, so α_1 stays C² and its
//! acceleration, which drives the dynamics, stays continuous.

use std::sync::Arc;

use super::{JointInput, JointSample};
use crate::analysis::harmonic_balance::first_harmonic;
use crate::model::dynamics::DynamicModel;
use crate::sim::dynamic::DynamicSim;
use crate::sim::integrator::Options;
use crate::sim::SimError;

/// α(t) = a(t) + b(t) cos ωt with a, b blended from `from` to `to` over
/// [t0, t0 + span] by the quintic smoothstep (exact derivatives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlendedSinusoid {
    /// ω (rad/s).
    pub omega: f64,
    /// Start of the blend (s).
    pub t0_secs: f64,
    /// Length of the blend (s, > 0).
    pub span_secs: f64,
    /// (offset, magnitude) at t0 (rad).
    pub from: (f64, f64),
    /// (offset, magnitude) at t0 + span and after (rad).
    pub to: (f64, f64),
}

impl JointInput for BlendedSinusoid {
    fn at(&self, t_secs: f64) -> JointSample {
        let u = ((t_secs - self.t0_secs) / self.span_secs).clamp(0.0, 1.0);
        let inside = t_secs > self.t0_secs && t_secs < self.t0_secs + self.span_secs;
        let (s, ds, dds) = if inside {
            let u2 = u * u;
            (
                u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
                30.0 * u2 * (1.0 - u) * (1.0 - u) / self.span_secs,
                60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (self.span_secs * self.span_secs),
            )
        } else {
            (u, 0.0, 0.0)
        };
        let (da, db) = (self.to.0 - self.from.0, self.to.1 - self.from.1);
        let (a, a1, a2) = (self.from.0 + s * da, ds * da, dds * da);
        let (b, b1, b2) = (self.from.1 + s * db, ds * db, dds * db);
        let w = self.omega;
        let (sn, cs) = (w * t_secs).sin_cos();
        JointSample {
            angle_rad: a + b * cs,
            rate: a1 + b1 * cs - b * w * sn,
            accel: a2 + b2 * cs - 2.0 * b1 * w * sn - b * w * w * cs,
        }
    }
}

/// Targets and gain of the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stabilizing {
    /// Input angular frequency ω (rad/s, > 0).
    pub omega: f64,
    /// Target offset of α_2 (rad).
    pub target_offset_rad: f64,
    /// Target first-harmonic magnitude of α_2 (rad, ≥ 0).
    pub target_magnitude_rad: f64,
    /// Integral gain g per cycle, (0, 1].
    pub gain: f64,
    /// Largest commanded magnitude (rad), a safety clamp.
    pub max_magnitude_rad: f64,
}

/// One controller cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRecord {
    /// Start of the cycle (s).
    pub t_start_secs: f64,
    /// Commanded (offset, magnitude) at the end of the cycle (rad).
    pub command: (f64, f64),
    /// Measured offset of every passive joint is summarised by α_2's (rad).
    pub offset_a2_rad: f64,
    /// Measured magnitude of α_2 (rad).
    pub magnitude_a2_rad: f64,
    /// Measured offset of the last joint (rad), to see the chain follow.
    pub offset_last_rad: f64,
}

impl Stabilizing {
    /// Runs `cycles` controller cycles on `model` (commanded joint a1) from
    /// rest with the input starting at (offset, magnitude) = `start`.
    ///
    /// # Errors
    /// [`SimError::Setup`] for bad gains or targets; simulation failures.
    pub fn run(
        &self,
        model: &DynamicModel,
        start: (f64, f64),
        cycles: usize,
        opts: &Options,
    ) -> Result<Vec<CycleRecord>, SimError> {
        let ok = self.omega.is_finite()
            && self.omega > 0.0
            && self.gain > 0.0
            && self.gain <= 1.0
            && self.target_offset_rad.is_finite()
            && self.target_magnitude_rad.is_finite()
            && self.target_magnitude_rad >= 0.0
            && self.max_magnitude_rad > 0.0;
        if !ok || model.commanded().number() != 1 {
            return Err(SimError::Setup(format!(
                "invalid stabilising controller {self:?}"
            )));
        }
        let period = 2.0 * std::f64::consts::PI / self.omega;
        let joints = model.snake().joints();
        let mut cmd = start;
        let mut next = start;
        let mut records = Vec::with_capacity(cycles);
        let mut y: Option<Vec<f64>> = None;
        let opts = Options {
            dt_out: period / 200.0,
            ..*opts
        };
        for k in 0..cycles {
            let t0 = k as f64 * period;
            let input = Arc::new(BlendedSinusoid {
                omega: self.omega,
                t0_secs: t0,
                span_secs: period,
                from: cmd,
                to: next,
            });
            let mut sim = DynamicSim::new(model.clone(), input);
            let y0 = match y.take() {
                Some(v) => v,
                None => sim.initial_state(t0, [0.0; 3], &vec![0.0; joints])?,
            };
            let run = sim.run(t0, &y0, t0 + period, &opts)?;
            let tr = &run.trajectory;
            let col = |j: usize| tr.b_rad.iter().map(|b| b[j]).collect::<Vec<f64>>();
            let (a2, b2, c2, _) = first_harmonic(&tr.t_secs, &col(1), self.omega);
            let (alast, _, _, _) = first_harmonic(&tr.t_secs, &col(joints - 1), self.omega);
            cmd = next;
            let mag = b2.hypot(c2);
            next = (
                cmd.0 + self.gain * (self.target_offset_rad - a2),
                (cmd.1 + self.gain * (self.target_magnitude_rad - mag))
                    .clamp(0.0, self.max_magnitude_rad),
            );
            records.push(CycleRecord {
                t_start_secs: t0,
                command: cmd,
                offset_a2_rad: a2,
                magnitude_a2_rad: mag,
                offset_last_rad: alast,
            });
            y = Some(run.final_state);
        }
        Ok(records)
    }
}
