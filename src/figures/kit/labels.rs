//! Axis and title labels of model quantities, in figure markup.

use crate::field::Component;

/// The display name of a field component in figure markup: `dA_x`,
/// `dA_θ`, `A_θ`, `dJ_3`, `det`.
#[must_use]
pub fn component_label(c: Component) -> String {
    c.name().replace("theta", "θ")
}

/// The axis name of a joint: `α_3` (renders as α₃).
#[must_use]
pub fn joint_label(joint_number: usize) -> String {
    format!("α_{{{joint_number}}}")
}
