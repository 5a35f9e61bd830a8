//! Gait optimisation on the passive-joint kinematics (§3, Dear et al.,
//! IJRR 2020): the optimised Fourier gait beats the best single-harmonic
//! ellipse, runs lock-free inside its bound, and its expression reproduces
//! the objective through the gait parser and the plain simulator.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;
use std::time::Instant;

use crate::analysis::steady::cycles;
use crate::gait::{parse_gait, JointInput};
use crate::model::dynamics::{DynamicModel, DynamicParams};
use crate::model::{Commanded, Joint, Snake};
use crate::optimize::{
    optimize_dynamic, optimize_kinematic, DynamicProblem, FourierGait, KinematicProblem,
    OptimizeError, SearchSettings, DEFAULT_DET_MIN,
};
use crate::sim::kinematic::{simulate, CommandInput, KinematicSetup};
use crate::sim::Ending;

const B: f64 = 0.7;

fn problem(links: usize) -> KinematicProblem {
    let snake = Snake::new(links, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    KinematicProblem::new(snake, cmd, 3, B)
}

/// α₁ = A cos t, α₂ = A cos(t + φ) with N = 3 zero-padded harmonics.
fn ellipse(a: f64, phi: f64) -> [FourierGait; 2] {
    let z = vec![0.0; 3];
    let mut c2 = z.clone();
    let mut s2 = z.clone();
    c2[0] = a * phi.cos();
    s2[0] = -a * phi.sin();
    let mut c1 = z.clone();
    c1[0] = a;
    [
        FourierGait::new(0.0, c1, z, 1.0).unwrap(),
        FourierGait::new(0.0, c2, s2, 1.0).unwrap(),
    ]
}

/// α₁ = o + A cos t, α₂ = −o + A cos(t + φ) with N = 3 zero-padded harmonics.
fn offset_ellipse(o: f64, a: f64, phi: f64) -> [FourierGait; 2] {
    let [g1, g2] = ellipse(a, phi);
    [
        FourierGait::new(o, g1.cos, g1.sin, 1.0).unwrap(),
        FourierGait::new(-o, g2.cos, g2.sin, 1.0).unwrap(),
    ]
}

/// The margin D = DEFAULT_DET_MIN separates the gaits: with a negligible
/// margin (1e-7) no full-amplitude centred ellipse α₁ = B cos t,
/// α₂ = B cos(t + φ) is feasible: each stops at the singular event — also
/// those that cross the singular set within one integrator step, which the
/// signed event function det / det_0 − tol catches (with |det| alone 7 of
/// the 24 completed across it, their displacement blown up), while the
/// scan's offset ellipses α₁ = ±B/2 + 0.45 B cos t, α₂ = ∓B/2 + 0.45 B cos(t + φ)
/// keep |det| > D at φ = 2π/3.
#[test]
fn margin_keeps_offset_ellipses_and_drops_knife_edges() {
    let mut p = problem(4);
    p.det_min = 1e-7;
    let mut crossings = 0;
    for k in 0..24 {
        let phi = TAU * k as f64 / 24.0;
        let e = p.evaluate(&ellipse(B, phi));
        let o = p.evaluate(&offset_ellipse(0.5 * B, 0.45 * B, phi));
        let o2 = p.evaluate(&offset_ellipse(-0.5 * B, 0.45 * B, phi));
        eprintln!(
            "phi {k:2}/24: centred {:.5} feasible {} min det {:?}; offset+ {:.5} {} {:?}; offset- {:.5} {} {:?}",
            e.value, e.feasible, e.min_det, o.value, o.feasible, o.min_det, o2.value, o2.feasible, o2.min_det
        );
        assert!(!e.feasible, "centred {k}");
        if e.min_det == Some(0.0) {
            crossings += 1;
        }
        if k == 8 {
            assert!(o.min_det.unwrap() > DEFAULT_DET_MIN && o.value > 1.0);
        }
    }
    eprintln!("centred ellipses completing across the singular set: {crossings}");
    assert_eq!(crossings, 0, "a run crossed the singular set unnoticed");
}

/// m = 4, commanded (1, 2), B = 0.7, N = 3, W = 4, C = 6, margin D: the
/// optimiser improves on its own start; no full-amplitude centred ellipse
/// α₁ = B cos t, α₂ = B cos(t + φ) (24 phases) keeps the margin (none is
/// even free of the singular set, see above), and the
/// optimum beats the best single-harmonic ellipse that does (centred at
/// amplitude B, offset ±B/2 at 0.45 B) by ≥ 5 %; the optimum
/// has a stable orbit; its expressions, re-parsed and simulated 100
/// periods from the orbit, complete without an event inside the bound
/// with |det| ≥ D all along (a continuous event at D), the passive joints
/// periodic, and reproduce the objective per period to 1e-5.
#[test]
fn kinematic_optimum_beats_ellipses_and_round_trips() {
    let p = problem(4);
    let best = |gs: &mut dyn Iterator<Item = [FourierGait; 2]>| {
        gs.map(|g| p.evaluate(&g))
            .filter(|e| e.feasible)
            .map(|e| e.value)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let phase = |k: usize| TAU * k as f64 / 24.0;
    let full = best(&mut (0..24).map(|k| ellipse(B, phase(k))));
    assert_eq!(
        full,
        f64::NEG_INFINITY,
        "a centred ellipse at A = B keeps the margin"
    );
    let scan_best = best(&mut (0..48).map(|k| {
        let o = if k < 24 { 0.5 * B } else { -0.5 * B };
        offset_ellipse(o, 0.45 * B, phase(k % 24))
    }));
    assert!(scan_best > 1.0, "best single-harmonic ellipse {scan_best}");
    let settings = SearchSettings::default();
    let t = Instant::now();
    let res = optimize_kinematic(&p, &settings, &|_| {}).unwrap();
    let wall = t.elapsed();
    let ratio = res.evaluation.value / scan_best;
    let own = res.ratio.unwrap();
    eprintln!(
        "ellipses at A = B: {scan_best:.6}; start {:.6} (min det {:?}); optimum {:.6} (min det {:?}); \
         optimum/start {own:.4}; optimum/ellipses {ratio:.4}; {} simulations in {wall:?}",
        res.start.value,
        res.start.min_det,
        res.evaluation.value,
        res.evaluation.min_det,
        res.evaluations
    );
    for g in &res.start_gaits {
        eprintln!("  start a = {}", g.to_expression());
    }
    for g in &res.gaits {
        eprintln!("  a = {}", g.to_expression());
    }
    for l in &res.log {
        eprintln!(
            "  it {} evals {} best {:.6} mean {:.6} feasible {}",
            l.iteration, l.evaluations, l.best, l.mean, l.feasible
        );
    }
    assert!(res.evaluations <= settings.budget);
    assert!(res.start.feasible && res.evaluation.feasible);
    assert!(own >= 1.05, "optimum/start {own}");
    assert!(ratio >= 1.05, "optimum/ellipses {ratio}");
    assert!(res.evaluation.min_det.unwrap() >= p.det_min);
    for g in &res.gaits {
        let m = (0..8192)
            .map(|k| g.angle(TAU * k as f64 / 8192.0).abs())
            .fold(0.0, f64::max);
        assert!(m <= B * (1.0 + 1e-6), "max |a| {m}");
    }
    let inputs = || {
        [0, 1].map(|j| {
            let spec = parse_gait(&format!("a{}={}", j + 1, res.gaits[j].to_expression())).unwrap();
            assert_eq!(spec.joint, j + 1);
            CommandInput::Open(Arc::new(spec.input) as Arc<dyn JointInput>)
        })
    };
    // Started on its steady orbit, the re-parsed gait runs 100 periods
    // without an event, |det| >= D all along (a continuous event at D),
    // the passive joints periodic and the last period's displacement the
    // objective's value.
    let (orbit, _) = p
        .steady(&[res.gaits[0].clone(), res.gaits[1].clone()], true)
        .unwrap();
    assert!(orbit.stable && orbit.leading_modulus() <= 1.0 - p.multiplier_margin);
    let mut b0 = vec![res.gaits[0].angle(0.0), res.gaits[1].angle(0.0)];
    b0.extend(&orbit.state);
    let det0 = p.det_at(&b0);
    let mut setup = KinematicSetup::new(p.snake, p.commanded, inputs(), orbit.state.clone());
    setup.det_tol = p.det_min / det0;
    let periods = 100;
    let run = simulate(setup, periods as f64 * TAU, &p.options).unwrap();
    assert_eq!(
        run.trajectory.ending,
        Ending::Completed,
        "lock-free, |det| >= D throughout"
    );
    let cs = cycles(&run.trajectory, None, TAU).unwrap();
    assert_eq!(cs.len(), periods);
    let last = cs[periods - 1];
    assert!(
        last.joint_mismatch_rad < 1e-6,
        "not periodic: {}",
        last.joint_mismatch_rad
    );
    let d = last.displacement_body[0].hypot(last.displacement_body[1]);
    assert!(
        (d - res.evaluation.value).abs() < 1e-5,
        "{d} vs {}",
        res.evaluation.value
    );
}

/// A gait and its derivatives: closed form against central differences, and
/// the expression against the gait at sample times.
#[test]
fn fourier_gait_derivatives_and_expression() {
    let g = FourierGait::new(0.1, vec![0.3, -0.05], vec![-0.2, 1e-3], 0.5).unwrap();
    let e = parse_gait(&format!("a1={}", g.to_expression()))
        .unwrap()
        .input;
    for k in 0..40 {
        let t = 0.77 * k as f64 - 3.0;
        let h = 1e-5;
        let (a, b, c) = (g.at(t - h), g.at(t), g.at(t + h));
        assert!(((c.angle_rad - a.angle_rad) / (2.0 * h) - b.rate).abs() < 1e-8);
        assert!(((c.rate - a.rate) / (2.0 * h) - b.accel).abs() < 1e-8);
        let x = e.at(t);
        assert!((x.angle_rad - b.angle_rad).abs() < 1e-15);
        assert!((x.rate - b.rate).abs() < 1e-14);
        assert!((x.accel - b.accel).abs() < 1e-14);
    }
}

/// The same seed gives the same result; a 3-link robot has no passive joint.
#[test]
fn search_is_deterministic() {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let mut p = KinematicProblem::new(snake, cmd, 2, 0.6);
    p.warmup_cycles = 1;
    p.measured_cycles = 1;
    let s = SearchSettings {
        budget: 72 + 6 + 2 * 6 + 2 * 4,
        particles: 6,
        scan_amplitudes: 1,
        swarm_share: 18.0 / 26.0,
        refine_seeds: 1,
        offspring: 4,
        ..SearchSettings::default()
    };
    let a = optimize_kinematic(&p, &s, &|_| {}).unwrap();
    let b = optimize_kinematic(&p, &s, &|_| {}).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.evaluations, s.budget);
    assert_eq!(a.log.len(), 6);
}

/// The dynamic model: one commanded joint; the optimum is never below the
/// best single-harmonic start.
#[test]
fn dynamic_search_runs() {
    let snake = Snake::new(3, 1.0).unwrap();
    let model = DynamicModel::new(snake, DynamicParams::unit(2), Joint::new(1).unwrap()).unwrap();
    let mut p = DynamicProblem::new(model, 1.0, 2, 0.5);
    p.warmup_cycles = 1;
    p.measured_cycles = 1;
    let s = SearchSettings {
        budget: 24 + 4 + 4,
        particles: 4,
        scan_amplitudes: 1,
        ..SearchSettings::default()
    };
    let r = optimize_dynamic(&p, &s, &|_| {}).unwrap();
    assert!(r.evaluation.feasible && r.evaluation.value >= r.start.value);
    assert!(r.evaluation.speed > 0.0);
}

#[test]
fn validation_errors() {
    let s = SearchSettings::default();
    let run =
        |p: &KinematicProblem, s: &SearchSettings| optimize_kinematic(p, s, &|_| {}).unwrap_err();
    let mut p = problem(4);
    p.harmonics = 0;
    assert_eq!(run(&p, &s), OptimizeError::Harmonics(0));
    p.harmonics = 9;
    assert_eq!(run(&p, &s), OptimizeError::Harmonics(9));
    for b in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut p = problem(4);
        p.bound_rad = b;
        assert!(matches!(run(&p, &s), OptimizeError::Bound(_)), "{b}");
    }
    let mut p = problem(4);
    p.bound_rad = PI;
    assert!(matches!(run(&p, &s), OptimizeError::NoFeasibleGait(_)));
    let mut p = problem(4);
    p.passive_init_rad = vec![PI];
    assert!(matches!(run(&p, &s), OptimizeError::NoFeasibleGait(_)));
    let mut p = problem(4);
    let j = p.commanded.first;
    p.commanded = Commanded {
        first: j,
        second: j,
    };
    assert_eq!(run(&p, &s), OptimizeError::RepeatedJoint(1));
    let p = problem(4);
    let zero = SearchSettings { budget: 0, ..s };
    assert!(matches!(
        run(&p, &zero),
        OptimizeError::Budget { got: 0, .. }
    ));
    for (w, c) in [(0, 6), (4, 0), (4, 1_000_000), (1_000_000, 6)] {
        let mut p = problem(4);
        p.warmup_cycles = w;
        p.measured_cycles = c;
        assert!(
            matches!(run(&p, &s), OptimizeError::Cycles { .. }),
            "{w} {c}"
        );
    }
    assert!(FourierGait::new(0.0, vec![], vec![], 1.0).is_err());
    assert!(FourierGait::new(0.0, vec![0.0; 9], vec![0.0; 9], 1.0).is_err());
}

/// The default margin keeps its meaning on longer robots: equal to
/// DEFAULT_DET_MIN on the 4-link calibration problem (and on the 3-link
/// robot), and lowered with the robot's typical |det| (which falls about
/// tenfold per link), so that a 6-link robot's shapes are not all inside it.
#[test]
fn default_margin_scales_with_the_robot() {
    let p4 = problem(4);
    assert_eq!(p4.scaled_det_min(), DEFAULT_DET_MIN);
    // Never raised for a better-conditioned robot.
    assert!(problem(3).typical_det() > p4.typical_det());
    assert_eq!(problem(3).scaled_det_min(), DEFAULT_DET_MIN);
    let mut p6 = problem(6);
    p6.passive_init_rad = vec![0.5, -0.5, 0.5];
    let d6 = p6.scaled_det_min();
    let typical = p6.typical_det();
    eprintln!("m = 6: typical |det| {typical:.3e}, margin {d6:.3e}");
    assert!(d6 < DEFAULT_DET_MIN / 20.0 && d6 > 0.0, "{d6}");
    assert!(d6 < typical, "the margin lies below the typical shape");
    // The same start gait is feasible under the scaled margin and not
    // under the 4-link one.
    let g = offset_ellipse(0.5 * B, 0.45 * B, TAU / 3.0);
    p6.det_min = d6;
    assert!(p6.evaluate(&g).feasible);
    p6.det_min = DEFAULT_DET_MIN;
    assert!(!p6.evaluate(&g).feasible);
}
