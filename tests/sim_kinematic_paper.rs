//! The paper's kinematic behaviour (§3, Figs 6, 7, 10, 11) as tests of the
//! general simulator. Initial conditions where the paper is silent are
//! stated at each test.

use std::f64::consts::PI;
use std::sync::Arc;

use snakephase::gait::{shaping::Shaping, FeedbackLaw, JointInput};
use snakephase::model::{Commanded, Snake};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicRun, KinematicSetup};
use snakephase::sim::Ending;

use crate::common::inputs::sin;

fn opts() -> Options {
    Options {
        dt_out: 0.01,
        ..Options::default()
    }
}

fn run(
    links: usize,
    cmd: (usize, usize),
    inputs: [CommandInput; 2],
    init: Vec<f64>,
    t_end: f64,
) -> KinematicRun {
    let snake = Snake::new(links, 1.0).unwrap();
    let c = Commanded::new(&snake, cmd.0, cmd.1).unwrap();
    simulate(KinematicSetup::new(snake, c, inputs, init), t_end, &opts()).unwrap()
}

fn open(a: Arc<dyn JointInput>, b: Arc<dyn JointInput>) -> [CommandInput; 2] {
    [CommandInput::Open(a), CommandInput::Open(b)]
}

/// Mean and half peak-to-peak of joint `j` over samples `range`.
fn mean_amp(r: &KinematicRun, j: usize, range: std::ops::Range<usize>) -> (f64, f64) {
    let v: Vec<f64> = r.trajectory.b_rad[range].iter().map(|b| b[j]).collect();
    let mx = v.iter().copied().fold(f64::MIN, f64::max);
    let mn = v.iter().copied().fold(f64::MAX, f64::min);
    (v.iter().sum::<f64>() / v.len() as f64, 0.5 * (mx - mn))
}

/// Samples per 2π-second gait cycle at dt_out = 0.01.
const CYCLE: usize = 628;

#[test]
fn fig6_lagging_input_locks_a3_at_pi() {
    // α3(0) = 2.8 (the paper: "starts out very close to π").
    let r = run(
        4,
        (1, 2),
        open(sin(0.4, 0.0), sin(-0.4, 4.0 * PI / 3.0)),
        vec![2.8],
        40.0,
    );
    let tr = &r.trajectory;
    match tr.ending {
        Ending::Locked { t_secs, joint } => {
            assert_eq!(joint.number(), 3);
            // Measured 28.1 s with the default 1e-3 rad lock tolerance.
            assert!(t_secs > 10.0 && t_secs < 40.0, "locked at {t_secs}");
            let last = tr.b_rad.last().unwrap()[2];
            assert!((PI - last.abs()).abs() < 1.001e-3, "a3 = {last}");
        }
        e => panic!("expected a lock, got {e:?}"),
    }
    // After 20 s α3 stays within 0.02 rad of π (it creeps toward it).
    for (t, b) in tr.t_secs.iter().zip(&tr.b_rad) {
        if *t > 20.0 {
            assert!(PI - b[2] < 0.02, "t={t} a3={}", b[2]);
        }
    }
    assert!(tr.constraint_residual < 1e-12);
}

#[test]
fn fig6_leading_input_oscillates() {
    let r = run(
        4,
        (1, 2),
        open(sin(0.4, 0.0), sin(-0.4, PI / 6.0)),
        vec![2.8],
        40.0,
    );
    let tr = &r.trajectory;
    assert_eq!(tr.ending, Ending::Completed);
    assert_eq!(*tr.t_secs.last().unwrap(), 40.0);
    // Drawn toward π early (the paper: "initially drawn to it") ...
    let early_max = tr.b_rad[..CYCLE]
        .iter()
        .map(|b| b[2])
        .fold(f64::MIN, f64::max);
    assert!(early_max > 2.9, "early max {early_max}");
    // ... then swinging by well over a radian each cycle, away from π.
    let (_, amp) = mean_amp(&r, 2, tr.len() - CYCLE..tr.len());
    assert!(amp > 0.5, "amplitude {amp}");
    let late_min = tr.b_rad[tr.len() - CYCLE..]
        .iter()
        .map(|b| b[2])
        .fold(f64::MAX, f64::min);
    assert!(late_min < 1.5, "late min {late_min}");
}

#[test]
fn fig7_passive_joints_zigzag_and_decay() {
    // 6 links (Fig 7 shows α3, α4, α5 passive); inputs of Fig 6, φ = π/6;
    // passive joints start in a zig-zag 0.4, −0.4, 0.4 (the paper gives no
    // initial values; a straight chain is singular). Steady state: the
    // last cycle of 60 s.
    let r = run(
        6,
        (1, 2),
        open(sin(0.4, 0.0), sin(-0.4, PI / 6.0)),
        vec![0.4, -0.4, 0.4],
        60.0,
    );
    let n = r.trajectory.len();
    let s: Vec<(f64, f64)> = (2..5).map(|j| mean_amp(&r, j, n - CYCLE..n)).collect();
    // Offsets alternate in sign: +, −, + (α3 near α1's side, α4 opposite).
    assert!(s[0].0 > 0.2 && s[1].0 < -0.2 && s[2].0 > 0.2, "{s:?}");
    // Down the chain the last passive joint has the smallest swing and a
    // smaller offset than its predecessor (measured amp 0.82, 0.86, 0.60;
    // offsets 0.63, −0.74, 0.58). Note α4 swings slightly more than α3:
    // the decay is not monotone at the first passive joint.
    assert!(s[2].1 < s[0].1 && s[2].1 < s[1].1, "{s:?}");
    assert!(s[2].0.abs() < s[1].0.abs(), "{s:?}");
    // The chained form: α3 and α4 of a 5-link robot are those of the 6-link.
    let r5 = run(
        5,
        (1, 2),
        open(sin(0.4, 0.0), sin(-0.4, PI / 6.0)),
        vec![0.4, -0.4],
        20.0,
    );
    for (a, b) in r5.trajectory.b_rad.iter().zip(&r.trajectory.b_rad) {
        assert!((a[2] - b[2]).abs() < 1e-6 && (a[3] - b[3]).abs() < 1e-6);
    }
}

#[test]
fn fig10_non_adjacent_stable_and_singular() {
    // α2(0) = −0.4, the offset the stable case settles to (the paper is
    // silent); with it the singular case stops at 2.94 s (paper: t = 2.9).
    let r = run(
        4,
        (1, 3),
        open(sin(0.4, 0.0), sin(0.5, -PI / 3.0)),
        vec![-0.4],
        40.0,
    );
    assert_eq!(r.trajectory.ending, Ending::Completed);
    let n = r.trajectory.len();
    let (m2, amp2) = mean_amp(&r, 1, n - CYCLE..n);
    let (m1, _) = mean_amp(&r, 0, n - CYCLE..n);
    let (m3, _) = mean_amp(&r, 2, n - CYCLE..n);
    assert!(m1 > 0.0 && m3 > 0.0 && m2 < -0.1, "offsets {m1} {m2} {m3}");
    assert!(amp2 > 0.1, "α2 oscillates: {amp2}");

    let r = run(
        4,
        (1, 3),
        open(sin(0.4, 0.0), sin(0.5, PI / 3.0)),
        vec![-0.4],
        40.0,
    );
    match r.trajectory.ending {
        Ending::Singular { t_secs, .. } => {
            assert!((t_secs - 2.9).abs() < 0.2, "singular at {t_secs}");
            // There α2 has reached ½(α1 + α3) (eq 13's denominator).
            let b = r.trajectory.b_rad.last().unwrap();
            assert!((b[1] - 0.5 * (b[0] + b[2])).abs() < 0.02, "{b:?}");
        }
        e => panic!("expected a singular ending, got {e:?}"),
    }
}

fn shaping_run(a_d: f64) -> (KinematicRun, Shaping) {
    let a1 = sin(0.4, 0.0);
    let law = Shaping::eq14(a1.clone(), a_d, PI / 6.0, 0.3).unwrap();
    let inputs = [
        CommandInput::Open(a1),
        CommandInput::Feedback(Arc::new(law.clone())),
    ];
    (run(4, (1, 3), inputs, vec![-0.4], 4.0 * 2.0 * PI), law)
}

#[test]
fn fig11_shaping_controller_moves_a2_offset() {
    // Eq 14 with φ2 = π/6 (α3 lags α1 by π/3, the stable phasing of
    // Fig 10), k_p = 0.3, a_d = 0; α2(0) = −0.4. Parameters are ours: the
    // paper does not give them.
    let (r, law) = shaping_run(0.0);
    let tr = &r.trajectory;
    assert_eq!(tr.ending, Ending::Completed);
    let cyc: Vec<(f64, f64)> = (0..4)
        .map(|c| {
            let (m2, _) = mean_amp(&r, 1, c * CYCLE..(c + 1) * CYCLE);
            let dth = tr.g_world[(c + 1) * CYCLE][2] - tr.g_world[c * CYCLE][2];
            (m2, dth)
        })
        .collect();
    // α2's offset decreases every cycle (measured −0.15, −0.23, −0.28, −0.33) ...
    assert!(cyc.windows(2).all(|w| w[1].0 < w[0].0 - 0.02), "{cyc:?}");
    // ... and the rotation per cycle goes from negative to about zero
    // (measured −0.138 → −0.007), as the paper reads off Fig 4.
    assert!(cyc[0].1 < -0.1 && cyc[3].1.abs() < 0.03, "{cyc:?}");
    // The integrated α3 stays on the law: the rate is the law's exact
    // derivative along the trajectory (drift ≤ integrator tolerance).
    let mut grad = vec![0.0; 3];
    for (t, b) in tr.t_secs.iter().zip(&tr.b_rad) {
        let (v, _) = law.eval(*t, b, &mut grad);
        assert!((v - b[2]).abs() < 1e-6, "t={t}: {v} vs {}", b[2]);
    }
    // A lower a_d pushes α2's offset further down.
    let (r2, _) = shaping_run(-0.2);
    let n = r2.trajectory.len();
    assert!(mean_amp(&r2, 1, n - CYCLE..n).0 < cyc[3].0 - 0.05);
}

/// Rows handed out while the run goes on (the samples made on a second
/// thread) leave the run as it is, bit for bit: an open-loop run that locks
/// (Fig 6) and a feedback-driven one (Fig 11), each row once and in order.
#[test]
fn streamed_rows_are_the_run() {
    use snakephase::sim::kinematic::simulate_with;
    use snakephase::sim::Trajectory;
    let a1 = sin(0.4, 0.0);
    let law = Shaping::eq14(a1.clone(), 0.2, PI / 6.0, 0.3).unwrap();
    let cases = [
        (
            4,
            (1, 2),
            open(sin(0.4, 0.0), sin(-0.4, 4.0 * PI / 3.0)),
            vec![2.8],
            40.0,
        ),
        (
            4,
            (1, 3),
            [
                CommandInput::Open(a1),
                CommandInput::Feedback(Arc::new(law)),
            ],
            vec![-0.4],
            8.0 * PI,
        ),
    ];
    for (links, cmd, inputs, init, t_end) in cases {
        let snake = Snake::new(links, 1.0).unwrap();
        let c = Commanded::new(&snake, cmd.0, cmd.1).unwrap();
        let setup = KinematicSetup::new(snake, c, inputs, init);
        let plain = simulate(setup.clone(), t_end, &opts()).unwrap();
        let mut times = Vec::new();
        let mut rows = |tr: &Trajectory, i: usize| {
            assert_eq!(i + 1, tr.len());
            times.push(tr.t_secs[i]);
            Ok(())
        };
        let streamed = simulate_with(setup, t_end, &opts(), Some(&mut rows)).unwrap();
        assert_eq!(plain, streamed);
        assert_eq!(times, plain.trajectory.t_secs);
    }
    let locked = simulate(
        {
            let snake = Snake::new(4, 1.0).unwrap();
            let c = Commanded::new(&snake, 1, 2).unwrap();
            KinematicSetup::new(
                snake,
                c,
                open(sin(0.4, 0.0), sin(-0.4, 4.0 * PI / 3.0)),
                vec![2.8],
            )
        },
        40.0,
        &opts(),
    )
    .unwrap();
    assert!(matches!(locked.trajectory.ending, Ending::Locked { .. }));
}
