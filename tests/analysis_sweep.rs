//! Sweeps of the dynamic model (Table 1, Figs 20–22).

use crate::common::cli::run_ok;
use snakephase::analysis::sweep::{self, Sweep, SweepPoint};
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};
use snakephase::sim::integrator::Options;

fn sweep(points: Vec<SweepPoint>) -> Sweep {
    let snake = Snake::new(3, 1.0).unwrap();
    let model = DynamicModel::new(snake, DynamicParams::unit(2), Joint::new(1).unwrap()).unwrap();
    Sweep {
        model,
        offset_rad: 0.0,
        steady_tol: 1e-5,
        max_cycles: 8,
        samples_per_cycle: 100,
        options: Options::default(),
        points,
        keep_trajectory: false,
    }
}

/// Frequency sweep at 30°: like Table 1's frequency rows (0.2 Hz: 1.10 s =
/// 1.38 rad; 0.4 Hz: 0.666 s = 1.67 rad) the lag in radians grows with
/// frequency, and the slower gait moves faster here (0.38 vs 0.12 R/s
/// measured at 0.05 and 0.2 Hz). Results keep the input order, and the lag
/// in seconds is the lag in radians over ω.
#[test]
fn frequency_sweep_trends_and_units() {
    let pts: Vec<SweepPoint> = [0.05, 0.1, 0.2]
        .iter()
        .map(|&f| SweepPoint {
            amplitude_rad: 30f64.to_radians(),
            frequency_hz: f,
        })
        .collect();
    let sw = sweep(pts.clone());
    let res: Vec<_> = sweep::run(&sw, &|| {})
        .into_iter()
        .map(Result::unwrap)
        .collect();
    for (p, r) in pts.iter().zip(&res) {
        assert_eq!(r.point, *p);
        let w = 2.0 * std::f64::consts::PI * p.frequency_hz;
        assert!((r.phase_shift_secs * w - r.phase_shift_rad).abs() < 1e-12);
        assert!(r.constraint_residual < 1e-7);
        assert!(r.net_displacement > 0.0 && r.mean_forward_speed > 0.0);
    }
    assert!(
        res[0].phase_shift_rad < res[1].phase_shift_rad
            && res[1].phase_shift_rad < res[2].phase_shift_rad
    );
    assert!(res[0].mean_forward_speed > 2.0 * res[2].mean_forward_speed);
    let csv = sweep::csv_text(&sw.points, &sweep::run(&sw, &|| {}));
    assert_eq!(csv.lines().count(), 4);
    assert!(res.iter().all(|r| r.trajectory.is_none()));
    // Kept trajectories: the same metrics, and the whole run at
    // samples_per_cycle samples a period.
    let kept = Sweep {
        keep_trajectory: true,
        points: pts[..1].to_vec(),
        ..sw.clone()
    };
    let r = sweep::run_point(&kept, pts[0]).unwrap();
    let tr = r.trajectory.as_ref().unwrap();
    assert_eq!(tr.len(), 8 * 100 + 1);
    assert_eq!(r.phase_shift_rad, res[0].phase_shift_rad);
    assert_eq!(r.mean_forward_speed, res[0].mean_forward_speed);
    assert!(csv.starts_with("amplitude_deg,amplitude_rad,frequency_hz,mean_forward_speed_length_per_s,net_displacement_length,lag_a2_behind_a1_s,lag_a2_behind_a1_rad,constraint_residual,periods,last_change,fold_time_s,status"), "{csv}");
    // Capped at 8 periods with tolerance 1e-5: every run reports its
    // periods and whether it settled.
    for r in &res {
        assert!(r.periods <= 8);
        assert_eq!(r.status == sweep::PointStatus::Steady, r.change < 1e-5);
    }
}

#[test]
fn sweep_cli_writes_csv_and_rejects_bad_lists() {
    let dir = std::env::temp_dir().join(format!("snakephase-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("amp.csv");
    run_ok(
        std::process::Command::new(env!("CARGO_BIN_EXE_snakephase"))
            .args([
                "sweep",
                "amplitude",
                "--amplitudes-deg",
                "20:40:3",
                "--frequency-hz",
                "0.1",
                "--cycles",
                "3",
                "--csv",
            ])
            .arg(&csv),
    );
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 4);
    for bad in [
        ["--amplitudes-deg", "20:x:3"],
        ["--amplitudes-deg", "1,,2"],
        ["--frequency-hz", "-1"],
    ] {
        let csv = dir.join("bad.csv");
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_snakephase"));
        c.args(["sweep", "amplitude"]).args(bad);
        if bad[0] != "--amplitudes-deg" {
            c.args(["--amplitudes-deg", "20"]);
        }
        let out = c.arg("--csv").arg(&csv).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        assert!(!csv.exists());
    }
}

/// A large fast point folds (α_2 reaches ±π): reported as folded, with
/// its fold time and no measurements, not as a completed run.
#[test]
fn folded_run_is_reported_as_folded() {
    let p = SweepPoint {
        amplitude_rad: 55f64.to_radians(),
        frequency_hz: 0.8,
    };
    let sw = Sweep {
        max_cycles: 6,
        ..sweep(vec![p])
    };
    let r = sweep::run_point(&sw, p).unwrap();
    let sweep::PointStatus::Folded { t_secs } = r.status else {
        panic!("expected a fold, got {:?}", r.status);
    };
    assert!(t_secs > 0.0 && t_secs < 6.0 / 0.8, "{t_secs}");
    assert!(r.phase_shift_rad.is_nan() && r.trajectory.is_none());
    let csv = sweep::csv_text(&sw.points, &[Ok(r)]);
    assert!(csv.lines().nth(1).unwrap().ends_with(",folded"), "{csv}");
}

/// `sweep --png --svg --gif` draws the runs it writes: the CSV is the same
/// bytes as without the figure (the kept trajectories change no number),
/// the PNG and SVG hold the sweep's figure, the GIF 24 frames a run, and a
/// figure path with the wrong extension is refused before any run, writing
/// nothing.
#[test]
fn sweep_figure_is_drawn_from_the_same_runs() {
    let dir = std::env::temp_dir().join(format!("snakephase-sweep-fig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let args = [
        "sweep",
        "frequency",
        "--frequencies-hz",
        "0.2,0.3",
        "--max-cycles",
        "40",
    ];
    let (plain, drawn) = (dir.join("plain.csv"), dir.join("drawn.csv"));
    let (png, svg, gif) = (dir.join("s.png"), dir.join("s.svg"), dir.join("s.gif"));
    run_ok(
        crate::common::cli::bin()
            .args(args)
            .arg("--csv")
            .arg(&plain),
    );
    let out = run_ok(
        crate::common::cli::bin_lavapipe()
            .args(args)
            .arg("--csv")
            .arg(&drawn)
            .arg("--png")
            .arg(&png)
            .arg("--svg")
            .arg(&svg)
            .arg("--gif")
            .arg(&gif),
    );
    let strip = |p: &std::path::Path| std::fs::read(p).unwrap();
    assert_eq!(strip(&plain), strip(&drawn));
    assert!(strip(&png).starts_with(b"\x89PNG"));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("Frequency sweep of the dynamic robot"),
        "{text:.200}"
    );
    assert!(text.contains("0.2 Hz") && text.contains("0.3 Hz"));
    let bytes = strip(&gif);
    assert!(bytes.starts_with(b"GIF89a"));
    // One graphic control extension a frame.
    let frames = bytes.windows(3).filter(|w| w == b"\x21\xf9\x04").count();
    assert!((48..52).contains(&frames), "{frames} frames");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("s.png") && stdout.contains("s.svg"),
        "{stdout}"
    );
    let (csv, bad) = (dir.join("never.csv"), dir.join("s.txt"));
    let out = crate::common::cli::bin()
        .args(args)
        .arg("--csv")
        .arg(&csv)
        .arg("--png")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!csv.exists() && !bad.exists());
}
