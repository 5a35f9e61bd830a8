//! The N-link snake on anisotropic viscous friction (Liljebäck-style), the
//! wheeled-snake limit c_n/c_t → ∞, δ_opt in simulation, and the
//! `serpentine friction-sweep` command. Simulations here are short (N ≤ 6,
//! coarse δ grids); the CLI does the full sweep.

// Tests index several arrays in step.
#![allow(clippy::needless_range_loop)]

use std::process::Command;

use crate::common::cli::{assert_rejected, run_ok};

const EXE: &str = env!("CARGO_BIN_EXE_snakephase");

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
