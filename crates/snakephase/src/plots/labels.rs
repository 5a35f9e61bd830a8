//! Axis and title labels of model quantities, in figure markup.

/// The axis name of a joint: `α_3` (renders as α₃).
#[must_use]
pub fn joint_label(joint_number: usize) -> String {
    format!("α_{{{joint_number}}}")
}
