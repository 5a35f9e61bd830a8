//! `snakephase simulate dynamic` as a user sees it: files, exit codes.

use std::path::PathBuf;

use crate::common::cli::{assert_usage_error, bin, run_ok};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-dyn-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn fig13_run_writes_csv_and_summary() {
    let (csv, json) = (tmp("fig13.csv"), tmp("fig13.json"));
    run_ok(
        bin()
            .args([
                "simulate",
                "dynamic",
                "--links",
                "4",
                "--gait",
                "a1=0.3*cos(0.5*t)",
            ])
            .args([
                "--spring",
                "1,1,1",
                "--damping",
                "1,1,1",
                "--t-end",
                "20",
                "--dt-out",
                "0.1",
            ])
            .arg("--csv")
            .arg(&csv)
            .arg("--summary")
            .arg(&json),
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "t,x,y,theta,a1,a2,a3,da1,da2,da3");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 201);
    assert!(rows.last().unwrap().starts_with("20,"));
    assert!(!text.contains("NaN"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(s["model"], "dynamic");
    assert_eq!(s["ending"]["kind"], "completed");
    assert!(s["constraint_residual"].as_f64().unwrap() < 1e-7);
    let c = &s["cycles"][0];
    // This loop of α1–α2 encloses the singular line α1 = α2: the corrected
    // estimate (an area integral) is not defined, the BVI is.
    assert!(c["bvi"][0].is_f64() && c["cbvi"].is_null(), "{c}");
    assert!(s["estimates"].as_str().unwrap().contains("a1-a2"));
}

#[test]
fn config_file_gives_every_option_and_rejects_unknown_keys() {
    let cfg = tmp("run.toml");
    let csv = tmp("cfg.csv");
    std::fs::write(
        &cfg,
        format!(
            "links = 3\ngait = [\"a1=0.3*cos(0.5*t)\"]\nspring = [1.0, 1.0]\nt_end = 5.0\ndt_out = 0.5\ncsv = {:?}\n",
            csv.to_str().unwrap()
        ),
    )
    .unwrap();
    run_ok(bin().args(["simulate", "dynamic", "--config"]).arg(&cfg));
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 12);
    std::fs::write(&cfg, "links = 3\nbogus = 1\n").unwrap();
    let out = bin()
        .args(["simulate", "dynamic", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bad_input_is_one_line_exit_2_nothing_written() {
    let cases: &[&[&str]] = &[
        &["--gait", "a1=cos(t)", "--gait", "a2=sin(t)", "--t-end", "5"],
        &["--gait", "a1=cos(t)", "--t-end", "0"],
        &["--gait", "a1=cos(t)", "--t-end", "-3"],
        &["--gait", "a1=cos(t)", "--t-end", "5", "--mass-link", "-1"],
        &[
            "--gait",
            "a1=cos(t)",
            "--t-end",
            "5",
            "--mass-joint",
            "-0.5",
        ],
        &["--gait", "a1=cos(t)", "--t-end", "5", "--inertia", "-2"],
        &["--gait", "a1=cos(t)+", "--t-end", "5"],
        &["--gait", "a1=log(t-10)", "--t-end", "5"],
        &["--gait", "a9=cos(t)", "--t-end", "5"],
        &["--links", "2", "--gait", "a1=cos(t)", "--t-end", "5"],
        &["--gait", "a1=cos(t)", "--t-end", "5", "--spring", "1,2,3"],
        &["--gait", "a1=cos(t)", "--t-end", "5", "--init", "a1=0.2"],
        &["--t-end", "5"],
    ];
    for (i, c) in cases.iter().enumerate() {
        let csv = tmp(&format!("bad{i}.csv"));
        let out = bin()
            .args(["simulate", "dynamic"])
            .args(*c)
            .arg("--csv")
            .arg(&csv)
            .output()
            .unwrap();
        assert_usage_error(&out, "error:", &format!("{c:?}"));
        assert!(!csv.exists(), "{c:?} wrote a file");
    }
}

/// A run that fails part way, after its CSV has been written in part while
/// it ran: exit 1 with one error line, the old file untouched, no partial
/// or temporary file left.
#[test]
fn a_run_failing_midway_leaves_the_old_csv() {
    let dir = std::env::temp_dir().join(format!("snakephase-dyn-midway-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("run.csv");
    std::fs::write(&csv, "old").unwrap();
    // 0/0 at the output sample t = 0.5 s, between the points at which the
    // configuration checks the gait.
    let out = bin()
        .args(["simulate", "dynamic", "--links", "3"])
        .args(["--gait", "a1=0.3*sin(t-0.5)/(t-0.5)", "--t-end", "2.1"])
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("non-finite"), "{err}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "old");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
}

/// `--frame link:2`: the summary's per-cycle displacement in link 2's
/// frame against the CSV's poses moved to link 2 by hand, and the frame's
/// body-velocity integral of θ (its net turn, in any frame) against it.
#[test]
fn frame_displacement_matches_the_transformed_csv() {
    let (csv, json) = (tmp("frame.csv"), tmp("frame.json"));
    let dt = std::f64::consts::TAU / 64.0;
    run_ok(
        bin()
            .args([
                "simulate",
                "dynamic",
                "--links",
                "4",
                "--gait",
                "a1=0.3*cos(t)",
            ])
            .args([
                "--spring",
                "1,1,1",
                "--damping",
                "1,1,1",
                "--frame",
                "link:2",
            ])
            .args(["--t-end", &format!("{}", 3.0 * std::f64::consts::TAU)])
            .args(["--dt-out", &format!("{dt}")])
            .arg("--csv")
            .arg(&csv)
            .arg("--summary")
            .arg(&json),
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // Link 2's pose from link 1's (x, y, θ) and a1 (unit links).
    let link2 = |r: &[f64]| {
        let (th, t1) = (r[3], r[3] + r[4]);
        [
            r[1] + 0.5 * (th.cos() + t1.cos()),
            r[2] + 0.5 * (th.sin() + t1.sin()),
            t1,
        ]
    };
    let rel = |g: [f64; 3], h: [f64; 3]| {
        let (s, c) = g[2].sin_cos();
        let (dx, dy) = (h[0] - g[0], h[1] - g[1]);
        [c * dx + s * dy, -s * dx + c * dy, h[2] - g[2]]
    };
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(s["frame"], "link:2");
    for (c, cyc) in s["cycles"].as_array().unwrap().iter().enumerate() {
        let want = rel(link2(&rows[64 * c]), link2(&rows[64 * (c + 1)]));
        for i in 0..3 {
            let got = cyc["displacement_frame"][i].as_f64().unwrap();
            assert!((got - want[i]).abs() < 1e-7, "cycle {c}: {got} vs {want:?}");
        }
        let turn = cyc["bvi_frame"][2].as_f64().unwrap();
        assert!(
            (turn - want[2]).abs() < 1e-3,
            "cycle {c}: {turn} vs {}",
            want[2]
        );
    }
}

/// Fig 14's 3-link setting (B1 = 0.123077, ω = 0.3): its stable orbit has
/// μ = 0.98, so a run from rest takes many periods to settle; started with
/// `--from-orbit` on the orbit `orbit dynamic --json` found, every period
/// repeats the last from the first one, with the orbit's displacement per
/// period. `--init` and `--init-rate` with the same state give the same run.
#[test]
fn a_run_started_on_an_orbit_is_periodic_from_its_first_cycle() {
    let (orbit, on, rates, rest) = (
        tmp("fig14-orbit.json"),
        tmp("fig14-on.json"),
        tmp("fig14-rates.json"),
        tmp("fig14-rest.json"),
    );
    run_ok(
        bin()
            .args([
                "orbit",
                "dynamic",
                "--amplitude",
                "0.123077",
                "--omega",
                "0.3",
            ])
            .arg("--json")
            .arg(&orbit),
    );
    let o: serde_json::Value = serde_json::from_slice(&std::fs::read(&orbit).unwrap()).unwrap();
    let stable = o["orbits"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["stable"] == true)
        .unwrap();
    assert_eq!(stable["state_names"], serde_json::json!(["a2", "da2"]));
    let s: Vec<f64> = serde_json::from_value(stable["state"].clone()).unwrap();
    let d_orbit = stable["displacement_body"][0].as_f64().unwrap();
    let run = |extra: Vec<String>, summary: &PathBuf| -> serde_json::Value {
        run_ok(
            bin()
                .args(["simulate", "dynamic", "--gait", "a1=0.123077*cos(0.3*t)"])
                .args(["--t-end", "62.8319"])
                .args(extra)
                .arg("--summary")
                .arg(summary),
        );
        serde_json::from_slice(&std::fs::read(summary).unwrap()).unwrap()
    };
    let mismatch =
        |v: &serde_json::Value, k: usize| v["cycles"][k]["joint_mismatch_rad"].as_f64().unwrap();
    let from_orbit = run(
        vec!["--from-orbit".into(), orbit.display().to_string()],
        &on,
    );
    assert_eq!(from_orbit["start"]["from"], "rates");
    assert!(mismatch(&from_orbit, 0) < 1e-5, "{}", from_orbit["cycles"]);
    let dx = from_orbit["cycles"][0]["displacement_body"][0]
        .as_f64()
        .unwrap();
    assert!(
        (dx - d_orbit).abs() < 1e-4 * d_orbit.abs(),
        "{dx} vs the orbit's {d_orbit}"
    );
    let by_rates = run(
        vec![
            "--init".into(),
            format!("a2={}", s[0]),
            "--init-rate".into(),
            format!("a2={}", s[1]),
        ],
        &rates,
    );
    assert_eq!(by_rates["cycles"], from_orbit["cycles"]);
    let from_rest = run(vec![], &rest);
    assert_eq!(from_rest["start"]["from"], "rest");
    assert!(mismatch(&from_rest, 0) > 1e-3, "{}", from_rest["cycles"]);
}

/// What `--from-orbit` and `--init-rate` refuse, each with one line and
/// exit code 2: another gait than the orbit's, a file that is no dynamic
/// orbit, both with `--init`, the commanded joint's rate.
#[test]
fn a_start_on_an_orbit_refuses_what_does_not_match() {
    let orbit = tmp("refuse-orbit.json");
    std::fs::write(
        &orbit,
        r#"{"model": "dynamic", "input": {"A1": 0.0, "B1": 0.2, "omega": 0.5},
            "orbits": [{"stable": true, "state_names": ["a2", "da2"], "state": [0.1, 0.0]}]}"#,
    )
    .unwrap();
    let kin = tmp("refuse-kinematic.json");
    std::fs::write(&kin, r#"{"model": "kinematic", "orbits": []}"#).unwrap();
    let sim = |gait: &str, extra: &[&str]| {
        bin()
            .args(["simulate", "dynamic", "--gait", gait, "--t-end", "1"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = orbit.to_str().unwrap();
    for (gait, extra, needle) in [
        ("a1=0.3*cos(0.5*t)", vec!["--from-orbit", o], "gait"),
        (
            "a1=0.2*cos(0.5*t)",
            vec!["--from-orbit", kin.to_str().unwrap()],
            "orbit dynamic",
        ),
        (
            "a1=0.2*cos(0.5*t)",
            vec!["--from-orbit", o, "--init", "a2=0.1"],
            "--init",
        ),
        (
            "a1=0.2*cos(0.5*t)",
            vec!["--init-rate", "a1=0.1"],
            "commanded",
        ),
        (
            "a1=0.2*cos(0.5*t)",
            vec!["--init-rate", "a2"],
            "--init-rate",
        ),
        (
            "a1=0.2*cos(0.5*t)",
            vec!["--links", "4", "--from-orbit", o],
            "another robot",
        ),
    ] {
        let out = sim(gait, &extra);
        assert_usage_error(&out, needle, &format!("{gait} {extra:?}"));
    }
    // The same gait typed another way is the orbit's gait.
    run_ok(bin().args([
        "simulate",
        "dynamic",
        "--gait",
        "a1 = 0.2*cos(t*0.5)",
        "--t-end",
        "1",
        "--from-orbit",
        o,
    ]));
}
