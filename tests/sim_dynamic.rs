//! Dynamic model of §4 in the time domain: energy, Fig 13, the singular
//! crossing of §4.1, and the 3-link reduced equation (eq 19, Appendix A).

use std::sync::Arc;

use snakephase::gait::{JointInput, Sinusoid};
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};
use snakephase::sim::dynamic::{DynamicRun, DynamicSim};
use snakephase::sim::integrator::Options;

fn sim(m: usize, params: DynamicParams, input: Arc<dyn JointInput>) -> DynamicSim {
    let snake = Snake::new(m, 1.0).unwrap();
    let model = DynamicModel::new(snake, params, Joint::new(1).unwrap()).unwrap();
    DynamicSim::new(model, input)
}

fn fig13_input() -> Arc<dyn JointInput> {
    Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: 0.3,
        omega: 0.5,
        phase: 0.0,
    })
}

fn run(s: &mut DynamicSim, b0: &[f64], t_end: f64, dt_out: f64) -> DynamicRun {
    let y0 = s.initial_state(0.0, [0.0; 3], b0).unwrap();
    let opts = Options {
        dt_out,
        ..Options::default()
    };
    s.run(0.0, &y0, t_end, &opts).unwrap()
}

/// Mean, and half the peak-to-peak, of joint `j` over samples with t ≥ t_from.
fn offset_amplitude(r: &DynamicRun, j: usize, t_from: f64) -> (f64, f64) {
    let v: Vec<f64> = r
        .trajectory
        .t_secs
        .iter()
        .zip(&r.trajectory.b_rad)
        .filter(|(t, _)| **t >= t_from)
        .map(|(_, b)| b[j])
        .collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    (mean, 0.5 * (hi - lo))
}

/// Fig 13 (4 links, α1 = 0.3 cos 0.5t, all parameters 1, t ≤ 80 s). Without
/// springs on the passive joints α2 drifts away from the origin (its mean
/// over the last cycle is −0.61 rad here); with k2 = k3 = 1 both passive
/// joints oscillate about 0 with about α1's amplitude (0.288 and 0.296 rad
/// against 0.3). Thresholds: drift > 0.3 rad (half of the measured), offset
/// < 0.05 rad, amplitude within 15% of 0.3.
#[test]
fn fig13_springs_stabilise_passive_joints() {
    let period = 2.0 * std::f64::consts::PI / 0.5;
    let mut p = DynamicParams::unit(3);
    p.spring_nm_per_rad = vec![1.0, 0.0, 0.0];
    let free = run(&mut sim(4, p, fig13_input()), &[0.0; 3], 80.0, 0.05);
    let (off2, _) = offset_amplitude(&free, 1, 80.0 - period);
    assert!(off2.abs() > 0.3, "k = 0: α2 offset {off2} should drift");
    let sprung = run(
        &mut sim(4, DynamicParams::unit(3), fig13_input()),
        &[0.0; 3],
        80.0,
        0.05,
    );
    for j in [1, 2] {
        let (off, amp) = offset_amplitude(&sprung, j, 80.0 - period);
        assert!(off.abs() < 0.05, "k = 1: a{} offset {off}", j + 1);
        assert!(
            (amp - 0.3).abs() < 0.15 * 0.3,
            "k = 1: a{} amplitude {amp}",
            j + 1
        );
    }
    // Constraint drift stays bounded (rtol 1e-8 per step, Baumgarte 10/s).
    for r in [&free, &sprung] {
        assert!(
            r.trajectory.constraint_residual < 1e-7,
            "{}",
            r.trajectory.constraint_residual
        );
        assert_eq!(r.rank_deficient_evals, 0);
    }
}

/// Energy conservation: no springs, no dampers, commanded joint held still
/// (α1 = 0.3 constant), passive joints moving. Constraint forces and the
/// actuator do no work, so ½ q̇ᵀMq̇ is constant. Measured relative drift
/// over 20 s at rtol 1e-8: about 1e-8; the bound 1e-6 is 100× rtol, room for
/// the accumulation of per-step errors over ~10³ steps.
#[test]
fn energy_is_conserved_without_springs_dampers_or_input() {
    let mut p = DynamicParams::unit(3);
    p.spring_nm_per_rad = vec![0.0; 3];
    p.damping_nms_per_rad = vec![0.0; 3];
    let still = Arc::new(Sinusoid {
        offset: 0.3,
        amplitude: 0.0,
        omega: 1.0,
        phase: 0.0,
    });
    let mut s = sim(4, p, still);
    let guess = [0.2, -0.1, 0.5, 0.0, 0.8, -0.6];
    let y0 = s
        .initial_state_moving(0.0, [0.0; 3], &[0.3, 0.2, -0.4], &guess)
        .unwrap();
    let opts = Options {
        dt_out: 0.5,
        ..Options::default()
    };
    let r = s.run(0.0, &y0, 20.0, &opts).unwrap();
    let mut energies = Vec::new();
    for (k, _) in r.trajectory.t_secs.iter().enumerate() {
        let mut q = vec![
            r.trajectory.g_world[k][0],
            r.trajectory.g_world[k][1],
            r.trajectory.g_world[k][2],
        ];
        q.extend(&r.trajectory.b_rad[k]);
        energies.push(s.model.energy(&q, &r.qd_world[k]).unwrap());
    }
    let e0 = energies[0];
    assert!(e0 > 0.01, "the robot must move: E0 = {e0}");
    let worst = energies
        .iter()
        .map(|e| ((e - e0) / e0).abs())
        .fold(0.0, f64::max);
    eprintln!("energy drift {worst:e}");
    assert!(worst < 1e-7, "relative energy drift {worst}");
    // The passive joints really moved.
    let last = r.trajectory.b_rad.last().unwrap();
    assert!((last[1] - 0.2).abs() > 0.1, "α2 stayed at {}", last[1]);
}

/// §4.1: a 3-link robot with one commanded joint crosses the singular line
/// α1 = α2 and satisfies α̇1 = −α̇2 there, with bounded forces (no
/// rank-deficient fallback needed) and a small constraint residual.
#[test]
fn three_link_passes_singular_configurations_with_opposite_rates() {
    let mut s = sim(3, DynamicParams::unit(2), fig13_input());
    let r = run(&mut s, &[0.0; 2], 60.0, 0.01);
    let tr = &r.trajectory;
    let mut crossings = 0;
    let max_rate = tr.b_rate.iter().map(|b| b[0].abs()).fold(0.0, f64::max);
    for k in 1..tr.len() {
        let (d0, d1) = (
            tr.b_rad[k - 1][0] - tr.b_rad[k - 1][1],
            tr.b_rad[k][0] - tr.b_rad[k][1],
        );
        if d0 * d1 < 0.0 {
            let w = d0 / (d0 - d1);
            let sum = |j: usize| tr.b_rate[j][0] + tr.b_rate[j][1];
            let at = sum(k - 1) + w * (sum(k) - sum(k - 1));
            // Linear interpolation over 0.01 s: error ~ (0.01)² × rate curvature.
            assert!(
                at.abs() < 1e-3 * max_rate,
                "t ≈ {}: α̇1 + α̇2 = {at}",
                tr.t_secs[k]
            );
            crossings += 1;
        }
    }
    assert!(crossings >= 6, "only {crossings} crossings");
    assert!(tr.constraint_residual < 1e-7);
    assert_eq!(r.rank_deficient_evals, 0);
}

/// Folding is a terminal event: `simulate dynamic --links 3 --gait
/// 'a1=0.9599*cos(2*pi*0.8*t)' --t-end 30` (all parameters 1) drives α2 to
/// ±π, where link 3 folds onto link 2; the run stops there, located to the
/// fold margin. With `allow_fold` the run goes on to t_end.
#[test]
fn large_fast_input_folds_a_passive_joint() {
    use snakephase::gait::parse_gait;
    use snakephase::sim::dynamic::DEFAULT_FOLD_MARGIN_RAD;
    use snakephase::sim::Ending;
    let gait = parse_gait("a1=0.9599*cos(2*pi*0.8*t)").unwrap();
    let input: Arc<dyn JointInput> = Arc::new(gait.input);
    let mut s = sim(3, DynamicParams::unit(2), input.clone());
    let r = run(&mut s, &[0.0; 2], 30.0, 0.01);
    let tr = &r.trajectory;
    match tr.ending {
        Ending::Folded { t_secs, joint } => {
            eprintln!("folded {joint} at t = {t_secs}");
            assert_eq!(joint.number(), 2);
            assert!(t_secs > 0.0 && t_secs < 30.0);
            assert_eq!(tr.t_secs.last().copied(), Some(t_secs));
            let a2 = tr.b_rad.last().unwrap()[1];
            let gap = std::f64::consts::PI - a2.abs();
            assert!(
                (gap - DEFAULT_FOLD_MARGIN_RAD).abs() < 1e-9,
                "|pi - |a2|| = {gap}"
            );
        }
        e => panic!("expected a fold, got {e:?}"),
    }
    assert_eq!(tr.ending.kind(), "folded");
    let mut free = sim(3, DynamicParams::unit(2), input);
    free.allow_fold = true;
    let y0 = free.initial_state(0.0, [0.0; 3], &[0.0; 2]).unwrap();
    let opts = Options {
        dt_out: 0.1,
        ..Options::default()
    };
    let r = free.run(0.0, &y0, 30.0, &opts).unwrap();
    assert_eq!(r.trajectory.ending, Ending::Completed);
}

/// An input with a removable singularity at an output time (0/0 at
/// t = 0.5 s, a sample of dt_out = 0.01) is an error, never a NaN row.
#[test]
fn non_finite_input_at_a_sample_is_an_error() {
    let g = snakephase::gait::parse_gait("a1=0.3*sin(t-0.5)/(t-0.5)").unwrap();
    let mut s = sim(3, DynamicParams::unit(2), Arc::new(g.input));
    let y0 = s.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let opts = Options {
        dt_out: 0.01,
        ..Options::default()
    };
    let err = s.run(0.0, &y0, 2.0, &opts).unwrap_err();
    assert!(
        matches!(err, snakephase::sim::SimError::NonFinite { .. }),
        "{err}"
    );
}

/// Rows handed out while the run goes on (the samples made on a second
/// thread): the same trajectory, q̇ and final state as a run without them,
/// bit for bit, each row once and in order; through a fold too.
#[test]
fn streamed_rows_are_the_run() {
    use snakephase::sim::Trajectory;
    for (gait, t_end) in [
        ("a1=0.3*cos(0.5*t)", 20.0),
        ("a1=0.9599*cos(2*pi*0.8*t)", 30.0),
    ] {
        let g = snakephase::gait::parse_gait(gait).unwrap();
        let input: Arc<dyn JointInput> = Arc::new(g.input);
        let mut s = sim(3, DynamicParams::unit(2), input);
        let y0 = s.initial_state(0.0, [0.0; 3], &[0.1, -0.1]).unwrap();
        let opts = Options::default();
        let plain = s.run(0.0, &y0, t_end, &opts).unwrap();
        let mut seen = Vec::new();
        let mut rows = |tr: &Trajectory, i: usize| {
            assert_eq!(i + 1, tr.len());
            seen.push((tr.t_secs[i], tr.b_rad[i].clone()));
            Ok(())
        };
        let streamed = s.run_with(0.0, &y0, t_end, &opts, Some(&mut rows)).unwrap();
        assert_eq!(plain.trajectory, streamed.trajectory, "{gait}");
        assert_eq!(plain.qd_world, streamed.qd_world);
        assert_eq!(plain.final_state, streamed.final_state);
        assert_eq!(seen.len(), plain.trajectory.len());
        for (k, (t, b)) in seen.iter().enumerate() {
            assert_eq!(*t, plain.trajectory.t_secs[k]);
            assert_eq!(*b, plain.trajectory.b_rad[k]);
        }
    }
}

/// A row sink's error stops the run and is the run's error; a failure at a
/// sample is reported as itself when the samples are made on a second
/// thread.
#[test]
fn streamed_errors_are_the_runs() {
    use snakephase::sim::{SimError, Trajectory};
    let mut s = sim(3, DynamicParams::unit(2), fig13_input());
    let y0 = s.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let opts = Options::default();
    let mut rows = |tr: &Trajectory, _: usize| match tr.len() {
        500 => Err(SimError::Output("disk full".into())),
        _ => Ok(()),
    };
    let err = s
        .run_with(0.0, &y0, 40.0, &opts, Some(&mut rows))
        .unwrap_err();
    assert_eq!(err, SimError::Output("disk full".into()));
    let g = snakephase::gait::parse_gait("a1=0.3*sin(t-0.5)/(t-0.5)").unwrap();
    let mut s = sim(3, DynamicParams::unit(2), Arc::new(g.input));
    let y0 = s.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let mut rows = |_: &Trajectory, _: usize| Ok(());
    let err = s
        .run_with(0.0, &y0, 2.0, &opts, Some(&mut rows))
        .unwrap_err();
    assert!(matches!(err, SimError::NonFinite { .. }), "{err}");
}
