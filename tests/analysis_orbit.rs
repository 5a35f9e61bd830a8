//! Periodic orbits of the 3-link dynamic model by shooting (eqs 15–19, all
//! physical parameters 1, α1 = B1 cos ωt): lags, offsets and Floquet
//! multipliers against values measured with an independent implementation
//! of the same equations, and the period-by-period steady state.

use std::f64::consts::TAU;
use std::sync::Arc;

use snakephase::analysis::harmonic_balance::{solve, BalanceInput, BalanceOptions};
use snakephase::analysis::orbit::{
    find_orbits, shoot, start_from_balance, steady_state, Orbit, OrbitProblem, ShootOptions,
    SteadyOptions,
};
use snakephase::gait::Sinusoid;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};

fn model() -> DynamicModel {
    DynamicModel::new(
        Snake::new(3, 1.0).unwrap(),
        DynamicParams::unit(2),
        Joint::new(1).unwrap(),
    )
    .unwrap()
}

fn problem(b1: f64, omega: f64) -> OrbitProblem {
    let input = Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: b1,
        omega,
        phase: 0.0,
    });
    OrbitProblem::new(model(), input, TAU / omega)
}

/// The harmonic-balance solution (N = 3) as a start at t = 0.
fn balance_start(b1: f64, omega: f64) -> Vec<f64> {
    let input = BalanceInput {
        offset_rad: 0.0,
        amplitude_rad: b1,
        omega,
    };
    let opts = BalanceOptions {
        harmonics: 3,
        ..BalanceOptions::default()
    };
    let sol = solve(&mut model(), input, &opts, None).unwrap();
    start_from_balance(&sol, omega, 0.0)
}

fn describe(o: &Orbit) -> String {
    format!(
        "lag {:.5} offset {:.5} mag {:.5} |mu| {:?} res {:.1e} it {}",
        o.lag_rad,
        o.joints[0].offset_rad,
        o.joints[0].magnitude_rad,
        o.floquet.iter().map(|m| m.modulus).collect::<Vec<_>>(),
        o.residual,
        o.iterations
    )
}

/// Fig 14's setting B1 = 0.123077, ω = 0.3: one periodic orbit, stable but
/// slow (independent value: multiplier 0.983 per period), lag 0.56971 rad.
#[test]
fn fig14_setting_has_one_slow_stable_orbit() {
    let (b1, w) = (0.123077, 0.3);
    let pb = problem(b1, w);
    let starts = vec![balance_start(b1, w), vec![0.0, 0.0]];
    let found = find_orbits(&pb, &starts, &ShootOptions::default()).unwrap();
    for o in &found.orbits {
        eprintln!("{}", describe(o));
    }
    assert!(found.failed.is_empty(), "{:?}", found.failed);
    assert_eq!(found.orbits.len(), 1);
    let o = &found.orbits[0];
    assert!(o.stable);
    assert!((o.lag_rad - 0.56971).abs() < 2e-3, "lag {}", o.lag_rad);
    let mu = o.floquet[0].modulus;
    assert!((mu - 0.983).abs() < 5e-3, "leading multiplier {mu}");
    // Symmetric orbit: no offset.
    assert!(o.joints[0].offset_rad.abs() < 1e-6);
}

/// A first-harmonic guess α2 = M cos(ωt − φ) at t = 0, as a start.
fn harmonic_guess(magnitude: f64, lag: f64, omega: f64) -> Vec<f64> {
    vec![magnitude * lag.cos(), magnitude * omega * lag.sin()]
}

/// B1 = 0.3, ω = 1.951282, past the symmetry-breaking pitchfork: the
/// symmetric orbit (lag −2.5066) is unstable (multiplier ≈ 6.1); the stable
/// steady states are a mirror pair with α2 offset ±0.2438 and lag −3.1141.
/// The harmonic balance (N = 1, 3, 5) lands on a third zero-offset orbit
/// near lag 0.23 rad, unstable too (|μ| ≈ 1.003).
#[test]
fn symmetry_breaking_pair_and_unstable_symmetric_orbit() {
    let (b1, w) = (0.3, 1.951282);
    let pb = problem(b1, w);
    let mut sim = pb.simulator();
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let settled = steady_state(
        &pb,
        &y0,
        &SteadyOptions {
            max_periods: 15,
            tol: 1e-12,
            ..SteadyOptions::default()
        },
    )
    .unwrap();
    let starts = vec![
        balance_start(b1, w),
        harmonic_guess(0.3, -2.5, w),
        settled.state.clone(),
    ];
    let found = find_orbits(&pb, &starts, &ShootOptions::default()).unwrap();
    for o in &found.orbits {
        eprintln!("{}", describe(o));
    }
    let stable: Vec<&Orbit> = found.orbits.iter().filter(|o| o.stable).collect();
    assert_eq!(stable.len(), 2, "a stable mirror pair");
    let mut offsets: Vec<f64> = stable.iter().map(|o| o.joints[0].offset_rad).collect();
    offsets.sort_by(f64::total_cmp);
    assert!((offsets[0] + 0.2438).abs() < 0.01, "{offsets:?}");
    assert!((offsets[1] - 0.2438).abs() < 0.01, "{offsets:?}");
    for o in &stable {
        assert!((o.lag_rad + 3.1141).abs() < 0.01, "lag {}", o.lag_rad);
        // The pair's multipliers are equal (mirror images).
        let d = o.floquet[0].modulus - stable[0].floquet[0].modulus;
        assert!(d.abs() < 1e-5, "{d}");
    }
    let sym: Vec<&Orbit> = found
        .orbits
        .iter()
        .filter(|o| (o.lag_rad + 2.5066).abs() < 0.01)
        .collect();
    assert_eq!(sym.len(), 1, "the symmetric orbit");
    assert!(sym[0].joints[0].offset_rad.abs() < 1e-4);
    assert!(!sym[0].stable);
    let mu = sym[0].floquet[0].modulus;
    assert!(mu > 1.0 && (mu - 6.1).abs() < 0.3, "multiplier {mu}");
    // Every orbit besides the pair is unstable.
    assert_eq!(
        found.orbits.iter().filter(|o| !o.stable).count(),
        found.orbits.len() - 2
    );
}

/// The simulated steady state agrees with the shooting orbit: from rest at
/// B1 = 0.3, ω = 1.951282 the run settles (|μ| ≈ 0.87 per period) onto one
/// of the mirror pair; shooting from the last state, or accelerating the
/// search by shooting once the change is below 1e-2, gives the same orbit.
#[test]
fn steady_state_agrees_with_shooting() {
    let pb = problem(0.3, 1.951282);
    let mut sim = pb.simulator();
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let plain = SteadyOptions {
        tol: 1e-9,
        ..SteadyOptions::default()
    };
    let st = steady_state(&pb, &y0, &plain).unwrap();
    eprintln!(
        "{} periods, change {:.1e}, contraction {:.4}",
        st.periods, st.change, st.contraction
    );
    assert!(st.converged && st.orbit.is_none());
    // The pair's multipliers are a complex pair (|μ| ≈ 0.870): the change
    // shrinks by about that per period, with a rotation.
    assert!(
        st.contraction > 0.7 && st.contraction < 0.95,
        "{}",
        st.contraction
    );
    let o = shoot(&pb, &st.state, &ShootOptions::default()).unwrap();
    let gap = o
        .state
        .iter()
        .zip(&st.state)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(gap < 1e-7, "steady state {gap} from the orbit");
    assert!(o.stable && (o.joints[0].offset_rad.abs() - 0.2438).abs() < 0.01);
    let fast = steady_state(
        &pb,
        &y0,
        &SteadyOptions {
            shoot_below: Some(1e-2),
            ..plain
        },
    )
    .unwrap();
    eprintln!("accelerated: {} periods", fast.periods);
    let fo = fast.orbit.as_ref().expect("shooting finished the search");
    assert!(fast.converged && fast.periods < st.periods / 3);
    let gap = fo
        .state
        .iter()
        .zip(&o.state)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(gap < 1e-6, "{gap}");
}

/// Fig 14's setting is slow to settle (leading multiplier 0.983): 30
/// periods from rest hit the cap, still about 10 % of the orbit's size
/// away from it (measured: 0.011 against |s*| = 0.105), with the change
/// shrinking by only ~0.93 per period over the last ten; shooting from
/// there lands on the orbit.
#[test]
fn fig14_setting_settles_slowly() {
    let pb = problem(0.123077, 0.3);
    let mut sim = pb.simulator();
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let st = steady_state(
        &pb,
        &y0,
        &SteadyOptions {
            max_periods: 30,
            tol: 1e-9,
            ..SteadyOptions::default()
        },
    )
    .unwrap();
    assert!(!st.converged && st.periods == 30);
    let o = shoot(&pb, &st.state, &ShootOptions::default()).unwrap();
    let norm = |s: &[f64]| s.iter().map(|v| v * v).sum::<f64>().sqrt();
    let gap: Vec<f64> = st.state.iter().zip(&o.state).map(|(p, q)| p - q).collect();
    let left = norm(&gap) / norm(&o.state);
    eprintln!(
        "30 periods: change {:.2e}, contraction {:.4}, distance {left:.3} of |s*|",
        st.change, st.contraction
    );
    assert!(left > 0.05, "{left}");
    assert!(
        st.contraction > 0.9 && st.contraction < 0.99,
        "{}",
        st.contraction
    );
    assert!((o.lag_rad - 0.56971).abs() < 2e-3);
}
