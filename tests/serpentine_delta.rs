//! δ_opt(N) and the supplement's approximations (Sec. I, eqs 2–4), and the
//! `serpentine delta` command.

use std::process::Command;

use snakephase::serpentine::delta_opt::*;
use snakephase::serpentine::kdelta::{eq3_residual, k_delta_derivative, k_delta_sum};

#[path = "common/cli.rs"]
mod cli;

use cli::run_ok;

const EXE: &str = env!("CARGO_BIN_EXE_snakephase");

#[test]
fn three_links_gives_half_pi() {
    let d = delta_opt(3).unwrap();
    assert!((d - std::f64::consts::FRAC_PI_2).abs() < 1e-10, "{d}");
}

/// δ_opt is a stationary point to rounding, satisfies eq 3 (the supplement's
/// condition), and is the global maximum on (0, π) against a fine grid;
/// N = 300 and 2000 exercise the csc³ bracketing used above N = 200.
#[test]
fn delta_opt_is_the_maximum() {
    for n in [4, 5, 7, 10, 17, 30, 64, 100, 300, 2000] {
        let d = delta_opt(n).unwrap();
        if n <= 100 {
            // Magnitudes: k' sums O(N³) terms, eq 3 O(N²) ones; at the root
            // both are rounding plus slope × 1e-10 (which grows like N⁴,
            // so larger N rely on the sign test below).
            let scale = (n * n * n) as f64;
            assert!(k_delta_derivative(n, d).abs() < 1e-11 * scale, "N={n}");
            assert!(eq3_residual(n, d).abs() < 1e-9 * (n * n) as f64, "N={n}");
        }
        let best = k_delta_sum(n, d);
        for i in 1..4000 {
            let x = std::f64::consts::PI * i as f64 / 4000.0;
            assert!(
                k_delta_sum(n, x) <= best + 1e-12 * best.abs(),
                "N={n} x={x}"
            );
        }
        // Moving off by 1e-10 changes the derivative's sign: the root is
        // located to the stated tolerance.
        let lo = k_delta_derivative(n, d - 2e-10);
        let hi = k_delta_derivative(n, d + 2e-10);
        assert!(lo > 0.0 && hi < 0.0, "N={n}: {lo} {hi}");
    }
    assert!(delta_opt(2).is_err());
}

/// The printed Taylor forms are the roots of the truncated series of eq 3:
/// c₄ + c₆u = 0 (2nd order) and c₄ + c₆u + c₈u² = 0, δ = Re √u (4th order).
#[test]
fn taylor_forms_match_the_truncated_series() {
    for n in 3..=100 {
        let [c4, c6, c8] = eq3_taylor_coefficients(n);
        let t2 = (-c4 / c6).sqrt();
        assert!((t2 - delta_taylor2(n)).abs() < 1e-12 * t2, "N={n}");
        // Complex roots u = (−c₆ ± i√(4c₄c₈ − c₆²))/(2c₈); Re √u is the same
        // for both conjugates.
        let disc = 4.0 * c4 * c8 - c6 * c6;
        assert!(disc > 0.0, "the 4th-order roots are complex for N={n}");
        let (re, im) = (-c6 / (2.0 * c8), disc.sqrt() / (2.0 * c8));
        let t4 = (0.5 * (re.hypot(im) + re)).sqrt();
        assert!(
            (t4 - delta_taylor4(n)).abs() < 1e-9 * t4,
            "N={n}: {t4} vs {}",
            delta_taylor4(n)
        );
    }
    // Eq 4's leading coefficient: 2√(21/5) = 4.0988 ≈ 4.10.
    assert!((2.0 * (21.0f64 / 5.0).sqrt() - 4.10).abs() < 1.3e-3);
}

/// The supplement: eq 4 is within 2.75 % of the exact δ for 3 ≤ N ≤ 100.
/// True: the largest error is 2.7156 % at N = 11 (measured here; the
/// maximiser is exact to 1e-10, so the error is known to ~1e-9).
#[test]
fn eq4_within_2_75_percent_for_n_3_to_100() {
    let rows = delta_table(3, 100).unwrap();
    let [t2, t4, asym] = max_errors(&rows);
    assert!(asym.0 < 0.0275, "claim fails: {asym:?}");
    assert_eq!(asym.1, 11);
    assert!((asym.0 - 0.027_156).abs() < 1e-5, "{asym:?}");
    // The Taylor forms are worse: 22.0 % (N = 3) and 4.88 % (N = 100).
    assert_eq!(t2.1, 3);
    assert!((t2.0 - 0.2203).abs() < 1e-3, "{t2:?}");
    assert_eq!(t4.1, 100);
    assert!((t4.0 - 0.0488).abs() < 1e-3, "{t4:?}");
}

#[test]
fn fig1_series_covers_3_to_30() {
    let s = fig1_series();
    assert_eq!(s.len(), 28);
    assert_eq!(s[0].0, 3.0);
    assert_eq!(s[27].0, 30.0);
    for (n, exact, approx) in s {
        assert!((exact - approx).abs() / exact < 0.0275, "N={n}");
    }
}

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
