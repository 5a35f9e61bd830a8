//! Area error of an N-link linkage fitted to a half-period sinusoid (the
//! supplement's Sec. III), and the `serpentine linkage` command.

use std::process::Command;

use snakephase::serpentine::linkage::*;

use crate::common::cli::run_ok;

const EXE: &str = env!("CARGO_BIN_EXE_snakephase");

fn wave() -> Sinusoid {
    Sinusoid::new(1.0, 4.0).unwrap()
}

/// N = 2 inscribed: the triangle (0,0), (λ/4, A), (λ/2, 0), area Aλ/4.
#[test]
fn two_links_is_the_triangle() {
    let s = wave();
    let f = fit(&s, 2, Fit::Inscribed).unwrap();
    let want = s.area() - 0.25 * s.amplitude * s.wavelength;
    assert!(
        (f.area_error - want).abs() < 1e-12,
        "{} vs {want}",
        f.area_error
    );
    assert!((f.joints[1][0] - 1.0).abs() < 1e-12 && (f.joints[1][1] - 1.0).abs() < 1e-12);
}

/// Geometry of the fits: equal links, joints on the curve (inscribed),
/// total length equal to the arc length (tangent).
#[test]
fn fits_have_equal_links() {
    let s = wave();
    for n in [3, 7, 32] {
        let f = fit(&s, n, Fit::Inscribed).unwrap();
        for w in f.joints.windows(2) {
            let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            assert!((l - f.link_length).abs() < 1e-12, "N={n}");
        }
        for p in &f.joints {
            assert!((s.point(p[0])[1] - p[1]).abs() < 1e-12);
        }
        assert!(f.link_length * (n as f64) < s.arc_length(2.0));
        let t = fit(&s, n, Fit::Tangent).unwrap();
        assert!((t.link_length * n as f64 - s.arc_length(2.0)).abs() < 1e-12);
    }
}

/// Sec. III: doubling the links improves the fit; the error sits above the
/// supplement's Ω(1/N²) bound πAλ/(48N_d²), and for N = 2..256 the log-log
/// slope is −2 (inscribed −1.9966 over 2..256, −2.0001 over 16..256): the
/// fit attains the 1/N² end of the supplement's O(1/N)…Ω(1/N²) range.
#[test]
fn error_falls_as_one_over_n_squared() {
    for (s, how) in [
        (wave(), Fit::Inscribed),
        (wave(), Fit::Tangent),
        (Sinusoid::new(0.3, 2.0).unwrap(), Fit::Inscribed),
    ] {
        let series = linkage_series(&s, 2, 256, how).unwrap();
        // The supplement's monotonicity argument is for the inscribed
        // (nested) construction; the tangent fit's signed error changes
        // sign once at small N, so only doubling is checked for it.
        for w in series.windows(2) {
            if how == Fit::Inscribed {
                assert!(w[1].1 < w[0].1, "{how:?}: not decreasing at N={}", w[1].0);
            }
        }
        for i in 4..128usize {
            assert!(
                series[2 * i - 2].1 < series[i - 2].1,
                "{how:?}: doubling N={i}"
            );
        }
        for &(n, e) in &series {
            assert!(e >= supplement_lower_bound(&s, n as usize), "{how:?} N={n}");
        }
        let (slope, _) = loglog_slope(&series).unwrap();
        assert!((slope + 2.0).abs() < 0.01, "{how:?}: slope {slope}");
        let (tail, _) = loglog_slope(&series[14..]).unwrap();
        assert!((tail + 2.0).abs() < 0.002, "{how:?}: tail slope {tail}");
    }
}

#[test]
fn cli_writes_csv_and_slope() {
    let dir = std::env::temp_dir().join(format!("snakephase-link-{}", std::process::id()));
    let csv = dir.join("l.csv");
    let out = run_ok(
        Command::new(EXE)
            .args(["serpentine", "linkage", "--links", "2:64", "--csv"])
            .arg(&csv),
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("log-log slope -1.9"));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("N,link_length,total_length,area_error,relative_error,lower_bound\n"));
    assert_eq!(text.lines().count(), 64);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_bad_input() {
    for args in [
        vec!["--links", "1:10"],
        vec!["--links", "9:3"],
        vec!["--amplitude", "0"],
        vec!["--wavelength", "-2"],
        vec!["--fit", "best"],
    ] {
        let out = Command::new(EXE)
            .args(["serpentine", "linkage"])
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr)
                .trim_end()
                .lines()
                .count(),
            1
        );
    }
}
