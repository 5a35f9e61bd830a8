//! Joint inputs shared by the kinematic tests.

use std::sync::Arc;

use snakephase::gait::{JointInput, Sinusoid};

/// α(t) = offset + 0.3 cos(t + phase) (rad), the inputs of Figs 6–10.
pub fn sin(offset: f64, phase: f64) -> Arc<dyn JointInput> {
    Arc::new(Sinusoid {
        offset,
        amplitude: 0.3,
        omega: 1.0,
        phase,
    })
}
