//! Inputs that once crashed, hung, wrote NaN or half a result, replayed
//! through the binary: each must end within seconds with exit 0, 1 or 2,
//! write no non-finite number, and on failure leave no file behind (the
//! files there before intact).

mod outputs;

use std::time::Duration;

use crate::common::cli::bin_lavapipe;
use crate::common::run::{assert_reliable, run_bounded, scratch, Ended};

/// The kinematic run of the reproducers: two joints, a gait of each.
const K: [&str; 6] = [
    "simulate",
    "kinematic",
    "--gait",
    "a1=0.3*cos(t)+0.4",
    "--gait",
    "a2=0.3*cos(t+4*pi/3)-0.4",
];

/// Runs one case in a fresh folder holding `old.csv` (an earlier result
/// that a failed run must not touch); returns how it ended.
fn case(name: &str, args: &[&str], limit_s: u64) -> Ended {
    let dir = scratch(name);
    let old = dir.join("old.csv");
    let before = b"t,x\n0,1\n".to_vec();
    std::fs::write(&old, &before).unwrap();
    let mut cmd = bin_lavapipe();
    cmd.args(args);
    let e = run_bounded(cmd, &dir, Duration::from_secs(limit_s));
    assert_reliable(name, &e, &dir, &[(old, before)]);
    let _ = std::fs::remove_dir_all(&dir);
    e
}

fn k(extra: &[&str]) -> Vec<String> {
    K.iter().chain(extra).map(|s| (*s).to_string()).collect()
}

/// K with a CSV, a summary and the given `--period`.
fn period(p: &str) -> Vec<String> {
    k(&[
        "--t-end",
        "1",
        "--csv",
        "o.csv",
        "--summary",
        "o.json",
        "--period",
        p,
    ])
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn gait_a1(text: &str) -> Vec<String> {
    let mut v = k(&["--t-end", "1", "--csv", "o.csv"]);
    v[3] = format!("a1={text}");
    v
}

#[test]
fn expressions_deep_long_or_overflowing() {
    let fourier: Vec<String> = (1..=100).map(|k| format!("0.01*cos({k}*t)")).collect();
    let fourier = format!("0.4+{}", fourier.join("+"));
    let e = case("fourier", &strs(&gait_a1(&fourier)), 30);
    assert_eq!(e.code, Some(0), "{}", e.stderr);
    let tower = vec!["t"; 40].join("^");
    case("tower", &strs(&gait_a1(&tower)), 30);
    let minus = format!("{}t", "-".repeat(5000));
    case("minus", &strs(&gait_a1(&minus)), 30);
    let deep = format!("0.3*{}t{}+0.4", "sin(".repeat(49), ")".repeat(49));
    case("deep", &strs(&gait_a1(&deep)), 30);
}

#[test]
fn field_ranges_of_any_finite_size() {
    for (i, range) in [
        "--range=-1e6:1e6",
        "--range=-1e15:1e15",
        "--range=-1e308:1e308",
        "--range=0:5e-324",
    ]
    .iter()
    .enumerate()
    {
        let e = case(
            &format!("range{i}"),
            &["field", range, "--res", "16", "--png", "f.png"],
            60,
        );
        assert!(e.code != Some(101), "{range}");
    }
}

#[test]
fn outputs_checked_before_work() {
    let e = case(
        "same",
        &strs(&k(&["--t-end", "1", "--csv", "same", "--summary", "same"])),
        30,
    );
    assert_eq!(e.code, Some(2), "{}", e.stderr);
    let e = case("nosub", &[], 30);
    assert_eq!(e.code, Some(2), "{}", e.stderr);
    let e = case(
        "devzero",
        &["simulate", "kinematic", "--config", "/dev/zero"],
        30,
    );
    assert_eq!(e.code, Some(2), "{}", e.stderr);
}

#[test]
fn sample_interval_far_over_the_run() {
    let dir = scratch("dtout");
    let mut cmd = bin_lavapipe();
    cmd.args(k(&["--t-end", "1", "--dt-out", "1e10", "--csv", "o.csv"]));
    let e = run_bounded(cmd, &dir, Duration::from_secs(30));
    assert_reliable("dtout", &e, &dir, &[]);
    let text = std::fs::read_to_string(dir.join("o.csv")).unwrap_or_default();
    let t: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or(""))
        .collect();
    assert_eq!(t, ["0", "1"], "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn serpentine_extreme_parameters_end_in_seconds() {
    let sweep = |extra: &[&str]| -> Vec<String> {
        [
            "serpentine",
            "friction-sweep",
            "--links",
            "3:4",
            "--grid",
            "6",
            "--csv",
            "o.csv",
        ]
        .iter()
        .chain(extra)
        .map(|s| (*s).to_string())
        .collect()
    };
    for (i, extra) in [
        &["--refine-tol", "1e-16"][..],
        &["--ct", "1e308"],
        &["--mass", "1e-320"],
        &["--settle", "18446744073709551615"],
    ]
    .iter()
    .enumerate()
    {
        let e = case(&format!("friction{i}"), &strs(&sweep(extra)), 30);
        assert_eq!(e.code, Some(2), "{extra:?}: {}", e.stderr);
    }
    let e = case(
        "linkage",
        &[
            "serpentine",
            "linkage",
            "--wavelength",
            "1e308",
            "--csv",
            "o.csv",
        ],
        30,
    );
    assert_eq!(e.code, Some(2), "{}", e.stderr);
    let e = case(
        "pd",
        &["serpentine", "pd", "--alpha", "1e308", "--csv", "o.csv"],
        30,
    );
    assert_eq!(e.code, Some(2), "{}", e.stderr);
}

/// Cases that need a one-line validation call in the `field`, `simulate`
/// and `balance` commands (the validators are in `crate::common::cli::parse`).
#[test]
fn bounded_by_the_command_validators() {
    let strict: &[(&str, Vec<String>)] = &[
        (
            "contours",
            [
                "field",
                "--res",
                "32",
                "--contours",
                "100000",
                "--png",
                "o.png",
            ]
            .map(String::from)
            .to_vec(),
        ),
        ("period-tiny", period("1e-320")),
        ("period-small", period("1e-9")),
        (
            "offset",
            ["balance", "--offset", "1e308"].map(String::from).to_vec(),
        ),
        (
            "budget",
            [
                "field",
                "--res",
                "16",
                "--memory-budget-mib",
                "17592186044416",
                "--png",
                "o.png",
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            "scale",
            ["field", "--res", "16", "--scale", "1e-30", "--png", "o.png"]
                .map(String::from)
                .to_vec(),
        ),
        (
            "res",
            ["field", "--res", "32768", "--png", "o.png"]
                .map(String::from)
                .to_vec(),
        ),
    ];
    for (name, args) in strict {
        let e = case(name, &strs(args), 10);
        assert_eq!(e.code, Some(2), "{name}: {}", e.stderr);
    }
    // Nesting 49 deep must parse (the expression nesting cap is 32).
    let deep = format!("0.3*{}t{}+0.4", "sin(".repeat(49), ")".repeat(49));
    let e = case("deep-works", &strs(&gait_a1(&deep)), 30);
    assert_eq!(e.code, Some(0), "{}", e.stderr);
}
