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
//!
//! This module holds the input and the law; the closed-loop run itself is
//! `sim::closed_loop`.

use super::{JointInput, JointSample};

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

impl Stabilizing {
    /// Checks ω > 0, gain in (0, 1], finite targets, a non-negative target
    /// magnitude and a positive magnitude clamp; the error names the
    /// controller.
    ///
    /// # Errors
    /// A message describing the invalid controller.
    pub fn validate(&self) -> Result<(), String> {
        let ok = self.omega.is_finite()
            && self.omega > 0.0
            && self.gain > 0.0
            && self.gain <= 1.0
            && self.target_offset_rad.is_finite()
            && self.target_magnitude_rad.is_finite()
            && self.target_magnitude_rad >= 0.0
            && self.max_magnitude_rad > 0.0;
        if ok {
            Ok(())
        } else {
            Err(format!("invalid stabilising controller {self:?}"))
        }
    }

    /// The input period T = 2π/ω (s): one controller update per period.
    #[must_use]
    pub fn period_secs(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    /// The integral law: the next commanded (offset, magnitude) (rad) from
    /// the current one and α_2's measured offset and first-harmonic
    /// magnitude over the cycle just run (rad); the magnitude is clamped to
    /// [0, `max_magnitude_rad`].
    #[must_use]
    pub(crate) fn update(
        &self,
        command: (f64, f64),
        offset_rad: f64,
        magnitude_rad: f64,
    ) -> (f64, f64) {
        (
            command.0 + self.gain * (self.target_offset_rad - offset_rad),
            (command.1 + self.gain * (self.target_magnitude_rad - magnitude_rad))
                .clamp(0.0, self.max_magnitude_rad),
        )
    }
}
