//! Displacement per cycle three ways (§3, eqs 10 and 11): the simulated
//! displacement, the body-velocity integral, and the Stokes area estimate
//! from the field engine; plus steady-state detection.

use std::f64::consts::PI;

use snakephase::analysis::{bvi, steady};
use snakephase::field::area::{area_integral_refined, Height};
use snakephase::field::FieldError;
use snakephase::model::{Commanded, Snake};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicRun, KinematicSetup};

use crate::common::inputs::sin;

/// 4 links, α1, α2 commanded as in Fig 6 (φ = π/6), α3(0) = 2.8.
fn fig6(t_end: f64) -> (Snake, Commanded, KinematicRun) {
    let snake = Snake::new(4, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let setup = KinematicSetup::new(
        snake,
        cmd,
        [
            CommandInput::Open(sin(0.4, 0.0)),
            CommandInput::Open(sin(-0.4, PI / 6.0)),
        ],
        vec![2.8],
    );
    let o = Options {
        rtol: 1e-10,
        atol: 1e-12,
        dt_out: 0.01,
        ..Options::default()
    };
    (snake, cmd, simulate(setup, t_end, &o).unwrap())
}

#[test]
fn bvi_stokes_and_simulated_displacement_agree() {
    let (snake, cmd, run) = fig6(2.0 * PI);
    let cyc = steady::cycles(&run.trajectory, Some(&run.zeta), 2.0 * PI).unwrap();
    assert_eq!(cyc.len(), 1);
    let (disp, zeta) = (cyc[0].displacement_body, cyc[0].bvi.unwrap());
    // ζ_θ is the true rotation exactly (θ̇ = ξ_θ, integrated alongside).
    assert!((zeta[2] - disp[2]).abs() < 1e-12, "{zeta:?} {disp:?}");
    // The commanded path as a closed loop (the chained form: ξ depends on
    // α1, α2 only, so the passive α3 may stay at any value).
    let n = 4000;
    let path: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / n as f64;
            vec![
                sin(0.4, 0.0).at(t).angle_rad,
                sin(-0.4, PI / 6.0).at(t).angle_rad,
                2.8,
            ]
        })
        .collect();
    let line = bvi::loop_integral(&snake, cmd, &path).unwrap();
    // Midpoint rule with 4000 segments: error ~ (2π/4000)² · |A''| ≈ 1e-6.
    for r in 0..3 {
        assert!(
            (line[r] - zeta[r]).abs() < 1e-5,
            "row {r}: {line:?} vs {zeta:?}"
        );
    }
    assert!(line[1].abs() < 1e-12, "no lateral body velocity: {line:?}");
    // Stokes: area integral of the height functions on a 200² grid.
    let lp: Vec<[f64; 2]> = path.iter().map(|b| [b[0], b[1]]).collect();
    let area = area_integral_refined(&snake, cmd, &lp, &[(2, 2.8)], 200, Height::Curl, 1).unwrap();
    // Cell-centre quadrature with winding-number weights: boundary cells
    // give an O(h) error, measured 4e-4 relative at 200² (2e-4 at 400²); bound 2e-3.
    // ζ_θ ≈ 0 here (the loop is nearly symmetric about α1 = −α2, where
    // dA_θ is antisymmetric), so both rows are compared against |ζ_x|.
    for r in [0, 2] {
        let rel = (area[r] - zeta[r]).abs() / zeta[0].abs();
        assert!(rel < 2e-3, "row {r}: stokes {area:?} vs bvi {zeta:?}");
    }
    // The true forward displacement differs from ζ_x at second order in
    // the amplitude (the Lie bracket term); it is close but not equal.
    let rel_x = (disp[0] - zeta[0]).abs() / zeta[0].abs();
    println!("disp {disp:?} bvi {zeta:?} stokes {area:?} rel_x {rel_x:e}");
    // Measured: Δx = −0.2068, ζ_x = −0.2395 (14 % apart), Δy = −0.128
    // against ζ_y = 0.
    assert!(rel_x < 0.2, "{disp:?} vs {zeta:?}");
    // φ = π/6: α2 leads α1, a clockwise loop, negative body-x (Fig 4).
    assert!(zeta[0] < 0.0 && disp[0] < 0.0);
}

#[test]
fn stokes_rejects_loops_across_the_singular_line() {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    // A circle about the origin crosses α1 = α2.
    let lp: Vec<[f64; 2]> = (0..200)
        .map(|k| {
            let s = 2.0 * PI * k as f64 / 200.0;
            [0.3 * s.cos(), 0.3 * s.sin()]
        })
        .collect();
    assert!(matches!(
        area_integral_refined(&snake, cmd, &lp, &[], 64, Height::Curl, 1),
        Err(FieldError::SingularInside { .. })
    ));
    // The same circle moved off the line is accepted, and reversing it
    // flips the sign.
    let off: Vec<[f64; 2]> = lp.iter().map(|p| [p[0] + 0.5, p[1] - 0.5]).collect();
    let a = area_integral_refined(&snake, cmd, &off, &[], 64, Height::Curl, 1).unwrap();
    let rev: Vec<[f64; 2]> = off.iter().rev().copied().collect();
    let b = area_integral_refined(&snake, cmd, &rev, &[], 64, Height::Curl, 1).unwrap();
    assert!(a[0] > 0.0 && (a[0] + b[0]).abs() < 1e-12, "{a:?} {b:?}");
}

#[test]
fn steady_state_is_detected_for_the_oscillating_passive_joint() {
    // Fig 10 stable case: α2 settles onto a periodic orbit.
    let snake = Snake::new(4, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 3).unwrap();
    let setup = KinematicSetup::new(
        snake,
        cmd,
        [
            CommandInput::Open(sin(0.4, 0.0)),
            CommandInput::Open(sin(0.5, -PI / 3.0)),
        ],
        vec![-0.4],
    );
    let run = simulate(setup, 30.0 * PI, &Options::default()).unwrap();
    let cyc = steady::cycles(&run.trajectory, Some(&run.zeta), 2.0 * PI).unwrap();
    assert_eq!(cyc.len(), 15);
    // The return map contracts slowly: α2's mismatch after one cycle
    // falls 0.078, 0.055, 0.045, 0.038, 0.034, 0.031, 0.029, … 0.019 rad.
    let first = steady::steady_from(&cyc, 0.03).expect("settles");
    assert_eq!(first, 6, "steady from cycle {first}");
    assert!(cyc[first - 1].joint_mismatch_rad >= 0.03);
    // Once steady, the per-cycle displacement repeats.
    let (a, b) = (cyc[13].displacement_body, cyc[14].displacement_body);
    assert!(
        (a[0] - b[0]).abs() < 1e-2 && (a[2] - b[2]).abs() < 1e-2,
        "{a:?} {b:?}"
    );
    assert!(cyc[14].mean_speed > 0.0);
    // A run that never repeats (the first cycles) is not called steady at
    // a tolerance it misses.
    assert_eq!(steady::steady_from(&cyc[..2], 1e-9), None);
}
