//! The one gait syntax of every command that takes gaits (`simulate
//! kinematic`, `simulate dynamic`, `field`): `aK=EXPR`, several joined by
//! `;`, errors in the user's spelling, and gaits a joint cannot follow
//! refused before any work.

use crate::common::cli::{assert_rejected, assert_usage_error, bin, run_ok};

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-gait-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const FIVE: [&str; 6] = [
    "simulate",
    "kinematic",
    "--links",
    "5",
    "--commanded",
    "2,3",
];

#[test]
fn a_joint_that_would_jump_is_refused_by_every_command() {
    let d = temp("jump");
    let csv = d.join("run.csv");
    for f in ["signum", "floor", "round", "ceil", "trunc", "fract"] {
        let a2 = format!("a2=0.7+0.4*{f}(sin(t))");
        let mut args = FIVE.to_vec();
        args.extend([
            "--gait",
            &a2,
            "--gait",
            "a3=-0.7+0.5*cos(t)",
            "--t-end",
            "10",
        ]);
        assert_rejected(&args, &format!("uses {f}"), &csv);
        let a1 = format!("a1=0.5*{f}(sin(t))");
        assert_rejected(
            &["simulate", "dynamic", "--gait", &a1, "--t-end", "10"],
            &format!("uses {f}"),
            &csv,
        );
        let out = bin()
            .current_dir(&d)
            .args(["field", "--cpu", "--res", "8", "--gait"])
            .arg(format!("a1={f}(cos(t));a2=sin(t)"))
            .args(["--png", "f.png"])
            .output()
            .unwrap();
        assert_usage_error(&out, &format!("uses {f}"), "field");
        assert!(!d.join("f.png").exists());
    }
    // A pole between the samples: the numeric guard finds the jump.
    let mut args = FIVE.to_vec();
    args.extend([
        "--gait",
        "a2=0.7+0.1*tan(t)",
        "--gait",
        "a3=cos(t)",
        "--t-end",
        "10",
    ]);
    assert_rejected(&args, "jumps", &csv);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_kink_is_a_rate_jump_the_dynamic_model_refuses() {
    let d = temp("kink");
    let csv = d.join("run.csv");
    assert_rejected(
        &[
            "simulate",
            "dynamic",
            "--gait",
            "a1=0.5*abs(sin(t))",
            "--t-end",
            "10",
        ],
        "uses abs",
        &csv,
    );
    // The same kink with no kinked function: found along the run.
    assert_rejected(
        &[
            "simulate",
            "dynamic",
            "--gait",
            "a1=0.5*((sin(t)-0.3)^2)^0.5",
            "--t-end",
            "10",
        ],
        "rate jumps",
        &csv,
    );
    // The kinematic model is first order: a kink only makes the body
    // velocity jump.
    let mut args = FIVE.to_vec();
    args.extend([
        "--gait",
        "a2=0.7+0.4*abs(sin(t))",
        "--gait",
        "a3=cos(t)",
        "--t-end",
        "5",
    ]);
    run_ok(bin().args(&args).arg("--csv").arg(&csv));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn gaits_joined_by_semicolons_are_the_same_gaits() {
    let d = temp("join");
    let (one, two) = (d.join("one.csv"), d.join("two.csv"));
    let mut args = FIVE.to_vec();
    args.extend([
        "--t-end",
        "3",
        "--gait",
        "a2=0.7+0.4*cos(t); a3=-0.7+0.5*sin(t+pi/3)",
    ]);
    run_ok(bin().args(&args).arg("--csv").arg(&one));
    let mut args = FIVE.to_vec();
    args.extend([
        "--t-end",
        "3",
        "--gait",
        "a2=0.7+0.4*cos(t)",
        "--gait",
        "a3=-0.7+0.5*sin(t+pi/3)",
    ]);
    run_ok(bin().args(&args).arg("--csv").arg(&two));
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());
    // An error quotes the user's spelling: `pi`, never exmex's `PI`.
    let mut args = FIVE.to_vec();
    args.extend(["--t-end", "3", "--gait", "a2=0.7;a3=pi*+"]);
    let out = bin().args(&args).arg("--csv").arg(&one).output().unwrap();
    assert_usage_error(&out, "'pi*+'", "pi spelled");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("PI"));
    let _ = std::fs::remove_dir_all(&d);
}
