//! Harmonic balance (§4.2, eq 20) against the time-domain steady state.

use std::sync::Arc;

use snakephase::analysis::harmonic_balance::{solve, BalanceInput, BalanceOptions};
use snakephase::gait::Sinusoid;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};
use snakephase::numerics::{first_harmonic, wrap_angle, FirstHarmonic};
use snakephase::sim::dynamic::DynamicSim;
use snakephase::sim::integrator::Options;

fn model(m: usize) -> DynamicModel {
    let snake = Snake::new(m, 1.0).unwrap();
    DynamicModel::new(snake, DynamicParams::unit(m - 1), Joint::new(1).unwrap()).unwrap()
}

/// Steady-state first harmonic of every passive joint from a simulation of
/// `periods` input periods, over the last period.
fn time_domain(m: usize, b1: f64, omega: f64, periods: f64) -> Vec<FirstHarmonic> {
    let input = Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: b1,
        omega,
        phase: 0.0,
    });
    let mut s = DynamicSim::new(model(m), input);
    let y0 = s.initial_state(0.0, [0.0; 3], &vec![0.0; m - 1]).unwrap();
    let t_end = periods * 2.0 * std::f64::consts::PI / omega;
    let opts = Options {
        dt_out: 0.02,
        ..Options::default()
    };
    let r = s.run(0.0, &y0, t_end, &opts).unwrap();
    (1..m - 1)
        .map(|j| {
            let v: Vec<f64> = r.trajectory.b_rad.iter().map(|b| b[j]).collect();
            first_harmonic(&r.trajectory.t_secs, &v, omega)
        })
        .collect()
}

/// §4.2 / Fig 14 parameters (all physical parameters 1, α1 = B1 cos ωt):
/// the N = 3 balance's phase lag agrees with the time-domain steady state
/// (60 input periods, first harmonic of the last one) within 0.05 rad, the
/// required tolerance. Measured differences: 4e-4 (3 links, B1 = 0.3,
/// ω = 0.3), 4e-4 (ω = 1), 2e-3 (4 links). The magnitude ≈ B1 (paper:
/// "approximately equal to B1") within 0.01 rad for three links.
#[test]
fn n3_phase_matches_time_domain_steady_state() {
    for (m, b1, w) in [(3, 0.3, 0.3), (3, 0.3, 1.0), (4, 0.3, 1.0)] {
        let td = time_domain(m, b1, w, 60.0);
        let mut md = model(m);
        let input = BalanceInput {
            offset_rad: 0.0,
            amplitude_rad: b1,
            omega: w,
        };
        let opts = BalanceOptions {
            harmonics: 3,
            ..BalanceOptions::default()
        };
        let sol = solve(&mut md, input, &opts, None).unwrap();
        let hb = &sol.joints[0];
        let d = wrap_angle(hb.phase_lag_rad - td[0].phase).abs();
        assert!(
            d < 0.05,
            "m={m} B1={b1} ω={w}: balance {} vs simulation {}",
            hb.phase_lag_rad,
            td[0].phase
        );
        assert!((hb.phase_lag_secs - hb.phase_lag_rad / w).abs() < 1e-12);
        if m == 3 {
            assert!(
                (hb.magnitude_rad - b1).abs() < 0.01,
                "magnitude {}",
                hb.magnitude_rad
            );
        }
        assert!(
            hb.offset_rad.abs() < 1e-6,
            "zero-offset input gives offset {}",
            hb.offset_rad
        );
    }
}

/// A nonzero input offset A1 is tracked by the passive offset A2 (§4.2:
/// "the offset A2 generally tracks the input offset A1"): same sign, and
/// the N = 1 balance converges.
#[test]
fn offset_is_tracked() {
    let mut md = model(3);
    let input = BalanceInput {
        offset_rad: 0.2,
        amplitude_rad: 0.3,
        omega: 0.5,
    };
    let sol = solve(&mut md, input, &BalanceOptions::default(), None).unwrap();
    let a2 = sol.joints[0].offset_rad;
    assert!(a2 > 0.05 && a2 < 0.4, "A2 = {a2}");
    assert!(sol.residual < 1e-8);
}
