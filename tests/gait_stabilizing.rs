//! The stabilising controller of §4.3 (Fig 16) on the dynamic model.

use snakephase::gait::stabilizing::BlendedSinusoid;
use snakephase::gait::JointInput;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};
use snakephase::sim::closed_loop;
use snakephase::sim::integrator::Options;

/// Fig 16: a four-link robot starts with α1 centred near 0.2 rad with about
/// that magnitude; the controller moves α2 to the third quadrant with a
/// larger magnitude (target offset −0.2, magnitude 0.4). After 80 cycles α2
/// is within 0.01 rad of both targets, and α3 follows with a negative
/// offset.
#[test]
fn controller_converges_to_target_offset_and_magnitude() {
    let snake = Snake::new(4, 1.0).unwrap();
    let model = DynamicModel::new(snake, DynamicParams::unit(3), Joint::new(1).unwrap()).unwrap();
    // The controller of Fig 16.
    let ctrl = snakephase::figures::fig16::CONTROLLER;
    let run = closed_loop::run(&ctrl, &model, (0.2, 0.2), 80, &Options::default()).unwrap();
    let rec = &run.cycles;
    let first = rec[0];
    assert!(
        first.offset_a2_rad > 0.05,
        "starts in the first quadrant: {first:?}"
    );
    let last = rec.last().unwrap();
    // The stitched trajectory covers every cycle, 200 samples a period.
    let period = 2.0 * std::f64::consts::PI;
    assert_eq!(run.trajectory.len(), 80 * 200 + 1);
    assert!((run.trajectory.t_secs.last().unwrap() - 80.0 * period).abs() < 1e-9);
    assert!((last.offset_a2_rad + 0.2).abs() < 0.01, "{last:?}");
    assert!((last.magnitude_a2_rad - 0.4).abs() < 0.01, "{last:?}");
    assert!(last.offset_last_rad < -0.1, "α3 follows: {last:?}");
    // The command itself moved: larger magnitude, lower offset (Fig 16 top).
    assert!(last.command.0 < 0.0 && last.command.1 > 0.3, "{last:?}");
}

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
