//! The stabilising controller of §4.3 (Fig 16) on the dynamic model.

use snakephase::gait::stabilizing::BlendedSinusoid;
use snakephase::gait::JointInput;

/// The blended input is C² with exact derivatives (checked by differences).
#[test]
fn blended_sinusoid_derivatives_are_exact() {
    let s = BlendedSinusoid {
        omega: 0.7,
        t0_secs: 1.0,
        span_secs: 3.0,
        from: (0.1, 0.2),
        to: (-0.3, 0.5),
    };
    let h = 1e-5;
    for t in [0.5, 1.3, 2.5, 3.9, 4.5] {
        let (a, p, m) = (s.at(t), s.at(t + h), s.at(t - h));
        assert!(((p.angle_rad - m.angle_rad) / (2.0 * h) - a.rate).abs() < 1e-8);
        assert!(((p.rate - m.rate) / (2.0 * h) - a.accel).abs() < 1e-8);
    }
}
