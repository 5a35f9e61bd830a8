//! `snakephase optimize kinematic`: the best gait file reproduces the
//! reported objective through `simulate kinematic --config`; bad input is
//! one line, exit 2, nothing written; an optimisation in which every
//! candidate is infeasible exits 1 and writes nothing.

use std::f64::consts::TAU;
use std::path::PathBuf;

use crate::common::cli::{assert_usage_error, bin, bin_lavapipe, run_ok};

/// Runs `simulate MODEL --config best --t-end T --summary summary`.
fn simulate_config(model: &str, best: &std::path::Path, t_end: f64, summary: &std::path::Path) {
    let mut cmd = bin();
    cmd.args(["simulate", model, "--config"])
        .arg(best)
        .arg("--t-end")
        .arg(format!("{t_end}"))
        .arg("--summary")
        .arg(summary);
    run_ok(&mut cmd);
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-optcli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const BASE: [&str; 12] = [
    "optimize",
    "kinematic",
    "--links",
    "4",
    "--commanded",
    "1,2",
    "--harmonics",
    "2",
    "--amplitude-max",
    "0.7",
    "--warmup",
    "1",
];

/// Parses `name: VALUE …` from the command's stdout (the value is the
/// first word).
fn printed(stdout: &str, name: &str) -> f64 {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{name}: ")))
        .unwrap_or_else(|| panic!("no {name} in {stdout}"))
        .split_whitespace()
        .next()
        .and_then(|w| w.trim_end_matches(',').parse().ok())
        .unwrap_or_else(|| panic!("no number for {name} in {stdout}"))
}

#[test]
fn best_gait_file_reproduces_the_objective() {
    let d = tmp("ok");
    let best = d.join("best.toml");
    let log = d.join("log.csv");
    let png = d.join("opt.png");
    let out = bin_lavapipe()
        .args(BASE)
        .args(["--cycles", "2", "--budget", "200", "--seed", "3"])
        .args(["--link-length", "1", "--backend", "vulkan"])
        .arg("--out")
        .arg(&best)
        .arg("--log")
        .arg(&log)
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let optimum = printed(&stdout, "optimum");
    let start = printed(&stdout, "single-harmonic start");
    let ratio = printed(&stdout, "ratio");
    eprintln!("{stdout}");
    assert!(optimum >= start && (ratio - optimum / start).abs() < 1e-6 * ratio);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("iteration,evaluations,best,mean,feasible,stage"));
    assert!(text.lines().count() > 2);
    for stage in ["scan", "refine"] {
        assert!(text.contains(&format!(",{stage}\n")), "{stage} in {text}");
    }
    let img = std::fs::read(&png).unwrap();
    assert!(img.starts_with(b"\x89PNG"), "a PNG");
    let toml = std::fs::read_to_string(&best).unwrap();
    assert!(
        toml.contains("# Steady orbit") && toml.contains("multipliers"),
        "{toml}"
    );
    assert!(
        stdout.contains("per period on the steady orbit"),
        "{stdout}"
    );
    // The file starts the passive joints on the orbit: every period of the
    // run is the optimum's, from the first.
    let summary = d.join("s.json");
    simulate_config("kinematic", &best, 3.0 * TAU, &summary);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let cycles = s["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 3);
    for c in cycles {
        let v = c["displacement_body"].as_array().unwrap();
        let d = v[0].as_f64().unwrap().hypot(v[1].as_f64().unwrap());
        assert!((d - optimum).abs() < 1e-5, "{d} vs {optimum}");
    }
}

/// [`BASE`] with the flag-value pair `extra` replacing or extending it.
fn bad(extra: &[&str], expect: &str) {
    let d = tmp("bad");
    let best = d.join("never.toml");
    let mut args: Vec<&str> = BASE.to_vec();
    match args.iter().position(|a| *a == extra[0]) {
        Some(k) => args[k + 1] = extra[1],
        None => args.extend_from_slice(extra),
    }
    let out = bin().args(&args).arg("--out").arg(&best).output().unwrap();
    assert_usage_error(&out, expect, &format!("{extra:?}"));
    assert!(!best.exists(), "{extra:?} wrote a file");
}

#[test]
fn bad_input_is_one_line_exit_2_and_writes_nothing() {
    bad(&["--harmonics", "0"], "harmonics");
    bad(&["--harmonics", "9"], "harmonics");
    bad(&["--amplitude-max", "0"], "bound");
    bad(&["--amplitude-max", "-1"], "bound");
    bad(&["--amplitude-max", "3.2"], "no feasible gait");
    bad(&["--commanded", "2,2"], "");
    bad(&["--budget", "0"], "budget");
    bad(&["--budget", "10"], "budget");
    bad(&["--det-min", "1.5"], "margin");
    bad(&["--objective", "speed"], "speed");
    bad(&["--frame", "link:9"], "link:9");
    bad(&["--multiplier-margin", "1"], "multiplier-margin");
    bad(&["--link-length", "-1"], "");
    bad(&["--png", "figure.jpg"], "--png");
}

#[test]
fn all_infeasible_exits_1_and_writes_nothing() {
    let d = tmp("infeasible");
    let best = d.join("never.toml");
    let out = bin()
        .args(BASE)
        .args(["--det-min", "0.9", "--budget", "200"])
        .arg("--out")
        .arg(&best)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no steady gait"), "{err}");
    assert!(!best.exists());
}

/// A passive joint ahead of the commanded pair and one behind it: one of
/// them always leads, so no gait has a stable orbit; the optimiser says
/// so, exits 1 and writes nothing.
#[test]
fn no_steady_gait_is_refused() {
    let d = tmp("nosteady");
    let best = d.join("never.toml");
    let out = bin()
        .args([
            "optimize",
            "kinematic",
            "--links",
            "5",
            "--commanded",
            "2,3",
        ])
        .args([
            "--harmonics",
            "1",
            "--amplitude-max",
            "0.7",
            "--budget",
            "200",
        ])
        .arg("--out")
        .arg(&best)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no steady gait"), "{err}");
    assert!(!best.exists());
}

/// `optimize dynamic`: a small search for the signed Δx objective from a
/// given passive start writes a `simulate dynamic --config` file, started
/// on the optimum's orbit and recording its multipliers, that runs; the
/// commanded joint's start is rejected.
#[test]
fn dynamic_best_gait_file_runs() {
    let d = tmp("dyn");
    let best = d.join("best.toml");
    let out = bin()
        .args(["optimize", "dynamic", "--links", "3", "--omega", "1"])
        .args([
            "--amplitude-max",
            "0.5",
            "--harmonics",
            "2",
            "--warmup",
            "1",
        ])
        .args([
            "--cycles",
            "1",
            "--budget",
            "110",
            "--spring",
            "1",
            "--damping",
            "1",
            "--objective",
            "x",
            "--init",
            "a2=0.1",
        ])
        .arg("--out")
        .arg(&best)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(printed(&stdout, "optimum") >= printed(&stdout, "single-harmonic start"));
    let text = std::fs::read_to_string(&best).unwrap();
    assert!(
        text.contains("dx (link lengths) per period once settled"),
        "{text}"
    );
    assert!(
        text.contains("# Steady orbit (shooting)") && text.contains("Floquet"),
        "{text}"
    );
    assert!(text.contains("init = [\"a2="), "{text}");
    let summary = d.join("s.json");
    simulate_config("dynamic", &best, 2.0 * TAU, &summary);
    assert!(summary.exists());
    let out = bin()
        .args(["optimize", "dynamic", "--links", "3", "--omega", "1"])
        .args(["--amplitude-max", "0.5", "--init", "a1=0.2"])
        .arg("--out")
        .arg(d.join("never.toml"))
        .output()
        .unwrap();
    assert_usage_error(&out, "commanded", "--init a1");
}
