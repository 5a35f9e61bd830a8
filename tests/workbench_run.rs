//! The run figure and animation of `simulate ... --png/--svg/--gif` as the
//! command line makes them (the figure's goldens are the library's unit
//! tests, `plots/run_tests.rs`): the GIF's frame count, and the command
//! line's answers to bad drawing options.

use crate::common::cli::{assert_usage_error, bin_lavapipe};

const GAITS: [&str; 4] = [
    "--gait",
    "a1=0.6+0.4*cos(t)",
    "--gait",
    "a2=-0.6-0.4*sin(t)",
];

fn simulate(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    bin_lavapipe()
        .current_dir(dir)
        .args(["simulate", "kinematic", "--t-end", "7"])
        .args(GAITS)
        .args(extra)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "snakephase-workbench-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn empty(dir: &std::path::Path) -> bool {
    std::fs::read_dir(dir).unwrap().next().is_none()
}

#[test]
fn bad_drawing_options_are_usage_errors_and_write_nothing() {
    let dir = tmp("bad");
    let cases: [(&[&str], &str); 5] = [
        (&["--png", "r.png", "--height", "dJ_3"], "--height"),
        (&["--gif", "r.gif", "--frames", "0"], "--frames"),
        (&["--gif", "r.gif", "--size", "10x"], "--size"),
        (&["--png", "r.gif"], "png"),
        (&["--gif", "r.gif", "--fps", "0"], "--fps"),
    ];
    for (args, needle) in cases {
        let out = simulate(&dir, args);
        assert_usage_error(&out, needle, &args.join(" "));
        assert!(empty(&dir), "{args:?} wrote something");
    }
}

#[test]
fn no_output_prints_one_line_and_png_is_written() {
    let dir = tmp("line");
    let out = simulate(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8_lossy(&out.stdout);
    assert_eq!(line.trim_end().lines().count(), 1, "{line}");
    assert!(
        line.contains("distance per cycle") && line.contains("completed"),
        "{line}"
    );
    assert!(empty(&dir));
    let out = simulate(
        &dir,
        &[
            "--png",
            "r.png",
            "--figure-size",
            "600x300",
            "--height-res",
            "64",
            "--backend",
            "vulkan",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The result line, then the files written.
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(lines[0].contains("distance per cycle"), "{text}");
    assert_eq!(lines[1], "wrote: r.png", "{text}");
    let bytes = std::fs::read(dir.join("r.png")).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"));
}

/// `simulate dynamic --period` defaults to a single sinusoid's 2π/ω.
#[test]
fn single_sinusoid_period_is_found() {
    use snakephase::gait::parse_gait;
    use snakephase::gait::sinusoid_period;
    let p = |s: &str| sinusoid_period(&parse_gait(s).unwrap().input);
    let close = |v: Option<f64>, want: f64| v.is_some_and(|v| (v - want).abs() < 1e-9);
    assert!(close(p("a1=0.3*cos(0.5*t)"), 4.0 * std::f64::consts::PI));
    assert!(close(p("a1=0.2+0.3*sin(2*t+1)"), std::f64::consts::PI));
    assert_eq!(p("a1=0.3*cos(0.5*t)+0.1*cos(t)"), None);
    assert_eq!(p("a1=0.4"), None);
    assert_eq!(p("a1=0.1*t"), None);
}

/// A run writing its CSV to standard output keeps its result lines on
/// standard error: standard output is the CSV alone.
#[test]
fn result_lines_stay_off_a_csv_on_standard_output() {
    let dir = tmp("stdout");
    let out = simulate(&dir, &["--csv", "/dev/stdout"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(csv.starts_with("t,"), "{csv}");
    assert!(!csv.contains("distance per cycle") && !csv.contains("wrote:"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("distance per cycle") && err.contains("wrote: /dev/stdout"),
        "{err}"
    );
}
