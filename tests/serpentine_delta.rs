//! δ_opt(N) and the supplement's approximations (Sec. I, eqs 2–4), and the
//! `serpentine delta` command.

use std::process::Command;

use crate::common::cli::run_ok;

const EXE: &str = env!("CARGO_BIN_EXE_snakephase");

#[test]
fn cli_writes_the_table_and_summary() {
    let dir = std::env::temp_dir().join(format!("snakephase-delta-{}", std::process::id()));
    let csv = dir.join("delta.csv");
    let out = run_ok(
        Command::new(EXE)
            .args(["serpentine", "delta", "--links", "3:100", "--csv"])
            .arg(&csv),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("2.7156 % at N = 11"), "{stdout}");
    assert!(stdout.contains("holds"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "N,delta_exact,delta_taylor2,delta_taylor4,delta_asym,err_taylor2,err_taylor4,err_asym"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 98);
    assert_eq!(rows[0][0], 3.0);
    assert!((rows[0][1] - std::f64::consts::FRAC_PI_2).abs() < 1e-10);
    for r in &rows {
        assert_eq!(r.len(), 8);
        assert!(r.iter().all(|v| v.is_finite()));
        assert!(((r[4] - r[1]).abs() / r[1] - r[7]).abs() < 1e-15);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_bad_input_is_one_line_exit_2_nothing_written() {
    let dir = std::env::temp_dir().join(format!("snakephase-delta-bad-{}", std::process::id()));
    let csv = dir.join("d.csv");
    for links in ["2:10", "10:5", "x", "3:"] {
        let out = Command::new(EXE)
            .args(["serpentine", "delta", "--links", links, "--csv"])
            .arg(&csv)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "--links {links}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.starts_with("error:"), "{err}");
        assert!(!csv.exists());
    }
}
