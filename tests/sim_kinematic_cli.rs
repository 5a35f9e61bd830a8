//! `snakephase simulate kinematic`: files, summary, config files, and bad
//! input (one line, exit 2, nothing written).

use std::path::{Path, PathBuf};

use crate::common::cli::{assert_rejected, bin, run_ok};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-simkin-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

const FIG6: [&str; 10] = [
    "simulate",
    "kinematic",
    "--links",
    "4",
    "--commanded",
    "1,2",
    "--gait",
    "a1=0.3*cos(t)+0.4",
    "--gait",
    "a2=0.3*cos(t+pi/6)-0.4",
];

/// 3 links, a small loop clear of the singular line: per cycle the
/// corrected estimate (total Lie bracket) is closer to the simulated
/// displacement than the body-velocity integral, which leaves out the
/// body frame's rotation during the cycle.
#[test]
fn cbvi_is_closer_than_bvi_for_a_small_loop() {
    let d = tmp("cbvi");
    let js = d.join("s.json");
    run_ok(
        bin()
            .args(["simulate", "kinematic", "--t-end", "12.6"])
            .args([
                "--gait",
                "a1=0.8+0.25*cos(t)",
                "--gait",
                "a2=-0.8+0.25*sin(t)",
            ])
            .arg("--summary")
            .arg(&js),
    );
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&js).unwrap()).unwrap();
    let cycles = s["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2);
    for c in cycles {
        let v = |k: &str| -> Vec<f64> {
            c[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let (d, b, cb) = (v("displacement_body"), v("bvi"), v("cbvi"));
        let err = |e: &[f64]| (0..3).map(|k| (e[k] - d[k]).powi(2)).sum::<f64>().sqrt();
        assert!(err(&cb) < err(&b), "disp {d:?} bvi {b:?} cbvi {cb:?}");
        assert_eq!(c["closer"], "cbvi");
    }
    assert!(s["estimates"].as_str().unwrap().contains("cbvi"));
}

#[test]
fn writes_csv_npy_and_summary() {
    let d = tmp("ok");
    let (csv, js, npy) = (d.join("r.csv"), d.join("r.json"), d.join("r.npy"));
    run_ok(
        bin()
            .args(FIG6)
            .args([
                "--init", "a3=2.8", "--t-end", "12.345", "--dt-out", "0.1", "--rates",
            ])
            .arg("--csv")
            .arg(&csv)
            .arg("--summary")
            .arg(&js)
            .arg("--npy")
            .arg(&npy),
    );
    let (h, rows) = read_csv(&csv);
    assert_eq!(&h[..7], &["t", "x", "y", "theta", "a1", "a2", "a3"]);
    assert_eq!(h.len(), 4 + 3 + 3);
    // Evenly spaced, the last row at t_end exactly.
    assert_eq!(rows.len(), 125);
    for (k, r) in rows[..124].iter().enumerate() {
        assert!((r[0] - 0.1 * k as f64).abs() < 1e-12);
    }
    assert_eq!(rows[124][0], 12.345);
    // The commanded columns are the gaits.
    let t = rows[50][0];
    assert!((rows[50][4] - (0.3 * t.cos() + 0.4)).abs() < 1e-12);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    assert_eq!(s["ending"]["kind"], "completed");
    assert!(s["constraint_residual"].as_f64().unwrap() < 1e-12);
    assert_eq!(s["cycles"].as_array().unwrap().len(), 1);
    assert!(s["cycles"][0]["displacement_body"][0].as_f64().unwrap() < 0.0);
    let bytes = std::fs::read(&npy).unwrap();
    assert!(bytes.starts_with(b"\x93NUMPY"));
    let text = String::from_utf8_lossy(&bytes[..128]);
    assert!(text.contains("(125, 19"), "{text}");
}

#[test]
fn summary_reports_a_lock_and_the_csv_stops_there() {
    let d = tmp("lock");
    let (csv, js) = (d.join("r.csv"), d.join("r.json"));
    let out = run_ok(
        bin()
            .args([
                "simulate",
                "kinematic",
                "--links",
                "4",
                "--gait",
                "a1=0.3*cos(t)+0.4",
            ])
            .args([
                "--gait",
                "a2=0.3*cos(t+4*pi/3)-0.4",
                "--init",
                "a3=2.8",
                "--t-end",
                "40",
            ])
            .args(["--lock-tol", "0.01"])
            .arg("--csv")
            .arg(&csv)
            .arg("--summary")
            .arg(&js),
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    assert_eq!(s["ending"]["kind"], "locked");
    assert_eq!(s["ending"]["joint"], "a3");
    let t_lock = s["ending"]["t"].as_f64().unwrap();
    let (_, rows) = read_csv(&csv);
    // serde_json parses floats to within an ulp.
    assert!((rows.last().unwrap()[0] - t_lock).abs() < 1e-12);
    assert!((std::f64::consts::PI - rows.last().unwrap()[6]).abs() < 0.0100001);
    assert!(String::from_utf8_lossy(&out.stderr).contains("locked"));
}

#[test]
fn example_configs_run_and_flags_override() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, kind) in [("fig06_lag", "locked"), ("fig10_stable", "completed")] {
        let d = tmp(name);
        let (csv, js) = (d.join("r.csv"), d.join("r.json"));
        let out = bin()
            .args(["simulate", "kinematic", "--config"])
            .arg(root.join(format!("examples/{name}.toml")))
            .arg("--csv")
            .arg(&csv)
            .arg("--summary")
            .arg(&js)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
        assert_eq!(s["ending"]["kind"], kind, "{name}");
        assert!(csv.exists());
    }
    // A flag overrides the file: a shorter run.
    let d = tmp("override");
    let js = d.join("r.json");
    let out = bin()
        .args(["simulate", "kinematic", "--config"])
        .arg(root.join("examples/fig10_stable.toml"))
        .args(["--t-end", "3", "--csv"])
        .arg(d.join("r.csv"))
        .arg("--summary")
        .arg(&js)
        .output()
        .unwrap();
    assert!(out.status.success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    assert_eq!(s["t_last"], 3.0);
}

fn bad(args: &[&str], expect: &str) {
    let d = tmp("bad");
    let csv = d.join("never.csv");
    assert_rejected(args, expect, &csv);
}

#[test]
fn bad_input_is_one_line_exit_2_and_writes_nothing() {
    let g1 = "a1=0.3*cos(t)+0.4";
    let g2 = "a2=0.3*cos(t)-0.4";
    let base = ["simulate", "kinematic", "--t-end", "5"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        base.iter().copied().chain(extra.iter().copied()).collect()
    };
    bad(
        &with(&["--links", "2", "--gait", g1, "--gait", g2]),
        "3 to 32 links",
    );
    bad(
        &with(&["--links", "4", "--gait", g1, "--gait", g2, "--gait", "a3=t"]),
        "passive",
    );
    bad(&with(&["--links", "4", "--gait", g1]), "needs a gait");
    bad(
        &with(&["--gait", g1, "--gait", "a2=0.3*cos(t"]),
        "cannot parse",
    );
    bad(
        &with(&["--gait", g1, "--gait", "a2=log(t-1)"]),
        "not finite",
    );
    bad(
        &with(&["--gait", g1, "--gait", "a2=cos(x)"]),
        "unknown variable",
    );
    bad(
        &with(&["--gait", g1, "--gait", g2, "--commanded", "1,1"]),
        "must differ",
    );
    bad(
        &with(&[
            "--links", "4", "--gait", g1, "--gait", g2, "--init", "a1=0.2",
        ]),
        "commanded",
    );
    bad(
        &with(&[
            "--links", "4", "--gait", g1, "--gait", g2, "--init", "a3=oops",
        ]),
        "unknown variable",
    );
    bad(
        &with(&["--gait", g1, "--gait", g2, "--dt-out", "0"]),
        "dt-out",
    );
    for t_end in ["0", "-1"] {
        let args = ["simulate", "kinematic", "--t-end", t_end];
        bad(
            &[&args[..], &["--gait", g1, "--gait", g2]].concat(),
            "t-end",
        );
    }
    bad(
        &["simulate", "kinematic", "--gait", g1, "--gait", g2],
        "t-end is required",
    );
    // A singular start (commanded α1 = α2 at t = 0 on the 3-link robot).
    bad(
        &with(&["--gait", "a1=0.2+0.1*sin(t)", "--gait", "a2=0.2"]),
        "singular",
    );
    // Config files: unknown keys, bad values.
    let d = tmp("cfg");
    let p = d.join("bad.toml");
    std::fs::write(&p, "links = 4\nt_end = 3\nwobble = 1\n").unwrap();
    bad(
        &["simulate", "kinematic", "--config", p.to_str().unwrap()],
        "wobble",
    );
    std::fs::write(&p, "links = \"four\"\n").unwrap();
    bad(
        &["simulate", "kinematic", "--config", p.to_str().unwrap()],
        "config",
    );
    bad(
        &["simulate", "kinematic", "--config", "/nonexistent/x.toml"],
        "cannot read config",
    );
}

#[test]
fn commanded_takes_names_and_csv_has_the_one_schema() {
    let d = tmp("schema");
    let mut headers = Vec::new();
    for pair in ["1,2", "a1,a2"] {
        let csv = d.join(format!("{}.csv", pair.replace(',', "_")));
        run_ok(
            bin()
                .args(["simulate", "kinematic", "--commanded", pair])
                .args([
                    "--gait",
                    "a1=0.3*cos(t)+0.4",
                    "--gait",
                    "a2=0.3*cos(t+pi/6)-0.4",
                ])
                .args(["--t-end", "1", "--rates", "--csv"])
                .arg(&csv),
        );
        headers.push(read_csv(&csv).0);
    }
    assert_eq!(
        headers[0],
        ["t", "x", "y", "theta", "a1", "a2", "da1", "da2"]
    );
    assert_eq!(headers[0], headers[1]);
}

/// SE(2) pose of link `k` (1-based) of a 4-link robot of unit links, from
/// link 1's world pose and the joint angles of a CSV row.
fn link_pose(row: &[f64], k: usize) -> [f64; 3] {
    let (mut x, mut y, mut th) = (row[1], row[2], row[3]);
    for a in &row[4..4 + k - 1] {
        let t1 = th + a;
        x += 0.5 * (th.cos() + t1.cos());
        y += 0.5 * (th.sin() + t1.sin());
        th = t1;
    }
    [x, y, th]
}

/// g⁻¹ h of SE(2) poses.
fn rel(g: [f64; 3], h: [f64; 3]) -> [f64; 3] {
    let (s, c) = g[2].sin_cos();
    let (dx, dy) = (h[0] - g[0], h[1] - g[1]);
    [c * dx + s * dy, -s * dx + c * dy, h[2] - g[2]]
}

/// `--frame link:3`: the summary's per-cycle displacement in link 3's
/// frame against the CSV's poses transformed to link 3 by hand, and its
/// body-velocity integral close to it on the settled orbit.
#[test]
fn frame_displacement_matches_the_transformed_csv() {
    let d = tmp("frame");
    let (csv, summary) = (d.join("r.csv"), d.join("s.json"));
    let dt = std::f64::consts::TAU / 64.0;
    run_ok(
        bin()
            .args(FIG6)
            .args(["--t-end", &format!("{}", 6.0 * std::f64::consts::TAU)])
            .args(["--dt-out", &format!("{dt}"), "--frame", "link:3"])
            .arg("--csv")
            .arg(&csv)
            .arg("--summary")
            .arg(&summary),
    );
    let (_, rows) = read_csv(&csv);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["frame"], "link:3");
    let cycles = s["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 6);
    for (c, cyc) in cycles.iter().enumerate() {
        let want = rel(
            link_pose(&rows[64 * c], 3),
            link_pose(&rows[64 * (c + 1)], 3),
        );
        let got: Vec<f64> = cyc["displacement_frame"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for i in 0..3 {
            // The CSV's cells carry ~1e-9 of rounding.
            assert!(
                (got[i] - want[i]).abs() < 1e-7,
                "cycle {c}: {got:?} vs {want:?}"
            );
        }
        let bvi: Vec<f64> = cyc["bvi_frame"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(
            (bvi[2] - want[2]).abs() < 1e-6,
            "rotation is exact in any frame: {bvi:?}"
        );
    }
    let out = bin()
        .args(FIG6)
        .args(["--t-end", "1", "--frame", "link:5", "--summary"])
        .arg(d.join("never.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.join("never.json").exists());
}
