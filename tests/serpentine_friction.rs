//! The N-link snake on anisotropic viscous friction (Liljebäck-style), the
//! wheeled-snake limit c_n/c_t → ∞, δ_opt in simulation, and the
//! `serpentine friction-sweep` command. Simulations here are short (N ≤ 6,
//! coarse δ grids); the CLI does the full sweep.

// Tests index several arrays in step.
#![allow(clippy::needless_range_loop)]

use std::process::Command;

use snakephase::model::{Commanded, Snake};
use snakephase::serpentine::delta_opt::delta_opt;
use snakephase::serpentine::friction::*;

#[path = "common/cli.rs"]
mod cli;

use cli::{assert_rejected, run_ok};

const EXE: &str = env!("CARGO_BIN_EXE_snakephase");

/// Positions of the chain are the model's `link_poses_body`; its velocities
/// and accelerations are the time derivatives of its positions (central
/// differences, h = 1e-5 s: truncation ~1e-10, rounding ~1e-11).
#[test]
fn body_chain_matches_model_and_differences() {
    let gait = Undulation {
        alpha_rad: 0.6,
        omega_rad_s: 1.3,
        delta_rad: 0.8,
    };
    let snake = Snake::new(6, 0.3).unwrap();
    let at = |t: f64| {
        let (mut b, mut bd, mut bdd) = (vec![0.0; 5], vec![0.0; 5], vec![0.0; 5]);
        gait.joints(t, &mut b, &mut bd, &mut bdd);
        (b.clone(), body_chain(0.3, &b, &bd, &bdd))
    };
    let (t, h) = (0.7, 1e-5);
    let (b, chain) = at(t);
    let poses = snake.link_poses_body(&b);
    let (_, before) = at(t - h);
    let (_, after) = at(t + h);
    for k in 0..6 {
        for c in 0..2 {
            assert!((chain[k].r[c] - poses[k][c]).abs() < 1e-14);
            let fd = (after[k].r[c] - before[k].r[c]) / (2.0 * h);
            assert!((chain[k].rd[c] - fd).abs() < 1e-8, "link {k}");
            let fdd = (after[k].rd[c] - before[k].rd[c]) / (2.0 * h);
            assert!((chain[k].rdd[c] - fdd).abs() < 1e-8, "link {k}");
        }
        assert!((chain[k].beta - poses[k][2]).abs() < 1e-14);
    }
}

/// As c_n/c_t grows, the quasi-static friction snake's body velocity tends
/// to the wheeled snake's ξ = −A ḃ from the general constraint solve
/// (`Snake::connection`, eq 4) for N = 3, and the lateral slip of the
/// contacts tends to 0, both like c_t/c_n once c_n/c_t ≳ 100. Configurations with a
/// normalised det below 0.05 (near the singular line α₁ = α₂) are skipped.
#[test]
fn large_normal_friction_gives_the_wheeled_snake() {
    let l = 0.14;
    let wheeled = Snake::new(3, l).unwrap();
    let cmd = Commanded::new(&wheeled, 1, 2).unwrap();
    let mut errs = Vec::new();
    let mut slips = Vec::new();
    for ratio in [10.0, 100.0, 1000.0, 10_000.0, 100_000.0] {
        let fs = FrictionSnake::new(3, l, 0.0, 1.0, ratio).unwrap();
        let (mut worst, mut worst_slip, mut used) = (0.0f64, 0.0f64, 0);
        for i in 0..9 {
            for j in 0..9 {
                let b = [-1.0 + 0.25 * i as f64, -0.9 + 0.25 * j as f64];
                let bd = [0.4 - 0.1 * j as f64, -0.3 + 0.07 * i as f64];
                let Ok(conn) = wheeled.connection(cmd, &b) else {
                    continue;
                };
                if conn.det_normalized.abs() < 0.05 {
                    continue;
                }
                used += 1;
                let want: Vec<f64> = (0..3)
                    .map(|r| conn.neg_a[r][0] * bd[0] + conn.neg_a[r][1] * bd[1])
                    .collect();
                let got = fs.quasi_static_xi(&b, &bd);
                // Compare (ξ_x, ξ_y, L·ξ_θ), all in m/s.
                let scale = [1.0, 1.0, l];
                let diff: f64 = (0..3)
                    .map(|r| ((got[r] - want[r]) * scale[r]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let norm: f64 = (0..3)
                    .map(|r| (want[r] * scale[r]).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    .max(1e-3 * l);
                worst = worst.max(diff / norm);
                worst_slip = worst_slip.max(fs.lateral_slip_ratio(&b, &bd));
            }
        }
        assert!(used > 40, "only {used} configurations");
        errs.push(worst);
        slips.push(worst_slip);
    }
    // Measured: errors 0.91, 0.50, 0.091, 0.010, 0.0010; slips 0.72, 0.11,
    // 0.011, 0.0011, 0.00011. Monotone throughout; from c_n/c_t = 100 on
    // (the asymptotic regime; nearer the singular line it starts later)
    // each decade cuts both by about 10.
    for w in errs.windows(2).chain(slips.windows(2)) {
        assert!(w[1] < w[0], "errors {errs:?} slips {slips:?}");
    }
    for i in 2..5 {
        assert!(errs[i] < 0.2 * errs[i - 1], "errors {errs:?}");
        assert!(slips[i] < 0.2 * slips[i - 1], "slips {slips:?}");
    }
    assert!(errs[4] < 2e-3, "errors {errs:?}");
    assert!(slips[4] < 2e-4, "slips {slips:?}");
}

/// A light snake (m = 0.01 kg; friction time m/c_t = 0.01 s against a 6.3 s
/// period) moves like the quasi-static one: speeds agree to 1 %.
#[test]
fn small_mass_approaches_quasi_static() {
    let gait = Undulation {
        alpha_rad: 0.5,
        omega_rad_s: 1.0,
        delta_rad: 1.2,
    };
    let qs = FrictionSnake::new(4, 0.14, 0.0, 1.0, 10.0).unwrap();
    let dy = FrictionSnake::new(4, 0.14, 0.01, 1.0, 10.0).unwrap();
    let v0 = qs.average_speed(&gait, 1, 2, 200);
    let v1 = dy.average_speed(&gait, 1, 2, 200);
    assert!(v0 > 0.0);
    assert!((v1 - v0).abs() < 0.01 * v0, "{v1} vs {v0}");
}

fn sim_optimum(links: usize, alpha: f64) -> f64 {
    let snake = FrictionSnake::new(links, 0.14, 0.0, 1.0, 10.0).unwrap();
    let speed = |d: f64| {
        let g = Undulation {
            alpha_rad: alpha,
            omega_rad_s: 1.0,
            delta_rad: d,
        };
        snake.average_speed(&g, 1, 1, 100)
    };
    let grid = 16;
    let (k, _) = (1..=grid)
        .map(|k| (k, speed(grid_delta(k, grid))))
        .fold((1, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    refine_maximum(speed, k, grid, 1e-3).unwrap().0
}

/// Liljebäck's δ_opt is a small-amplitude result: at α = 0.05 rad the
/// simulated speed-maximising δ is within 1 % of δ_opt(N) (N = 3, 5);
/// at α = 0.5 rad it lies clearly below it (more than 10 % for N = 5).
#[test]
fn small_amplitude_optimum_is_delta_opt() {
    for n in [3, 5] {
        let d = sim_optimum(n, 0.05);
        let want = delta_opt(n).unwrap();
        assert!((d - want).abs() < 0.01 * want, "N={n}: {d} vs {want}");
    }
    let d5 = sim_optimum(5, 0.5);
    let want = delta_opt(5).unwrap();
    assert!(d5 < 0.9 * want, "{d5} vs {want}");
}

#[test]
fn cli_sweep_writes_csvs() {
    let dir = std::env::temp_dir().join(format!("snakephase-fric-{}", std::process::id()));
    let (csv, sweep) = (dir.join("opt.csv"), dir.join("sweep.csv"));
    run_ok(
        Command::new(EXE)
            .args([
                "serpentine",
                "friction-sweep",
                "--links",
                "3:4",
                "--grid",
                "12",
                "--settle",
                "1",
                "--periods",
                "1",
                "--steps",
                "60",
                "--mass",
                "0",
                "--csv",
            ])
            .arg(&csv)
            .arg("--sweep-csv")
            .arg(&sweep),
    );
    let opt = std::fs::read_to_string(&csv).unwrap();
    let mut lines = opt.lines();
    assert_eq!(
        lines.next().unwrap(),
        "N,delta_sim,delta_opt,diff,rel_diff,speed_max,speed_at_delta_opt"
    );
    assert_eq!(lines.count(), 2);
    let grid = std::fs::read_to_string(&sweep).unwrap();
    assert!(grid.starts_with("N,delta,speed\n"));
    assert_eq!(grid.lines().count(), 1 + 2 * 12);
    assert!(!grid.contains("NaN") && !opt.contains("NaN"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_bad_input_is_exit_2_and_writes_nothing() {
    let dir = std::env::temp_dir().join(format!("snakephase-fric-bad-{}", std::process::id()));
    let csv = dir.join("opt.csv");
    for args in [
        vec!["--links", "2:5"],
        vec!["--links", "6:4"],
        vec!["--ct", "0"],
        vec!["--cn", "-1"],
        vec!["--mass", "-1"],
        vec!["--omega", "0"],
        vec!["--links", "3:99"],
    ] {
        let all: Vec<&str> = ["serpentine", "friction-sweep"]
            .into_iter()
            .chain(args)
            .collect();
        assert_rejected(&all, "", &csv);
    }
}

/// The library sweep (the friction-sweep figure's data): one grid row per
/// (N, δ) in order, one optimum per N, and one tick per simulation batch.
#[test]
fn sweep_returns_plain_data() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let ground = FrictionSnake::new(3, 0.14, 0.0, 1.0, 10.0).unwrap();
    let st = SweepSettings {
        grid: 8,
        settle_periods: 1,
        measure_periods: 1,
        steps_per_period: 60,
        refine_tol_rad: 1e-2,
    };
    let ticks = AtomicUsize::new(0);
    let (grid, optima) = sweep(3, 4, &ground, 0.3, 1.0, st, &|| {
        ticks.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(grid.len(), 16);
    assert_eq!(grid[0].0, 3);
    assert_eq!(grid[15].0, 4);
    assert!(grid.windows(2).take(7).all(|w| w[1].1 > w[0].1));
    assert_eq!(optima.len(), 2);
    assert_eq!(ticks.load(Ordering::Relaxed), 2 * 9);
    for o in &optima {
        assert!(o.speed_max >= o.speed_at_delta_opt * (1.0 - 1e-9));
        assert!(o.delta_sim > 0.0 && o.delta_sim < std::f64::consts::PI);
    }
    assert!(sweep(2, 4, &ground, 0.3, 1.0, st, &|| {}).is_err());
    assert!(sweep(3, 4, &ground, 0.0, 1.0, st, &|| {}).is_err());
}
