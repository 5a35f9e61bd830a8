//! The shaping controller of eq 14 (§3.2, Fig 11): on a robot whose outer
//! joints α_1 and α_3 are commanded and α_2 is passive, α_3 is driven so that
//! α_2 is pushed toward an offset a_d with a phase φ_2:
//!
//! α_3(t) = α_1(t − 2φ_2) + k_p (½(α_1(t) − α_2(t)) − a_d).
//!
//! It is a [`FeedbackLaw`]: the law reads the current α_1 and α_2 from the
//! state, and its exact partials (∂/∂t = α̇_1^in(t − 2φ_2), ∂/∂α_1 = k_p/2,
//! ∂/∂α_2 = −k_p/2) let the simulator differentiate it along the trajectory.

use std::sync::Arc;

use super::{FeedbackLaw, GaitError, JointInput};

/// The shaping law of eq 14 for commanded joint α_`driven`.
#[derive(Clone, Debug)]
pub struct Shaping {
    /// The open-loop input of the first commanded joint, α_1(t).
    pub reference: Arc<dyn JointInput>,
    /// 0-based index of the joint whose current angle enters as α_1(t).
    pub reference_joint: usize,
    /// 0-based index of the shaped passive joint α_2.
    pub shaped_joint: usize,
    /// Desired offset a_d of the shaped joint (rad).
    pub offset_rad: f64,
    /// Desired phase φ_2 (rad; the law delays α_1 by 2φ_2 seconds at ω = 1).
    pub phase_rad: f64,
    /// Proportional gain k_p (dimensionless).
    pub gain: f64,
}

impl Shaping {
    /// The controller of eq 14 on the standard layout: α_1 commanded by
    /// `reference`, α_2 shaped, the law driving α_3.
    ///
    /// # Errors
    /// [`GaitError::Parameter`] when a_d, φ_2 or k_p is not finite.
    pub fn eq14(
        reference: Arc<dyn JointInput>,
        offset_rad: f64,
        phase_rad: f64,
        gain: f64,
    ) -> Result<Self, GaitError> {
        if ![offset_rad, phase_rad, gain].iter().all(|v| v.is_finite()) {
            return Err(GaitError::Parameter(
                "shaping controller a_d, phi_2 and k_p must be finite".into(),
            ));
        }
        Ok(Self {
            reference,
            reference_joint: 0,
            shaped_joint: 1,
            offset_rad,
            phase_rad,
            gain,
        })
    }
}

impl FeedbackLaw for Shaping {
    fn eval(&self, t_secs: f64, b_rad: &[f64], grad: &mut [f64]) -> (f64, f64) {
        let delayed = self.reference.at(t_secs - 2.0 * self.phase_rad);
        let (a1, a2) = (b_rad[self.reference_joint], b_rad[self.shaped_joint]);
        grad.iter_mut().for_each(|g| *g = 0.0);
        grad[self.reference_joint] += 0.5 * self.gain;
        grad[self.shaped_joint] -= 0.5 * self.gain;
        (
            delayed.angle_rad + self.gain * (0.5 * (a1 - a2) - self.offset_rad),
            delayed.rate,
        )
    }
}
