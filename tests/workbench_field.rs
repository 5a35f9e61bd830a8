//! `snakephase field` as a gait-design tool: loops from `--gait`
//! expressions and from trajectory CSVs, their numbers in `--summary`
//! (BVI of eq 10 against the Stokes estimate of eq 11), and bad input.

use std::path::{Path, PathBuf};

use crate::common::cli::{assert_usage_error, bin};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-wbfield-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn empty(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().next().is_none()
}

fn field(dir: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .current_dir(dir)
        .args([
            "field",
            "--cpu",
            "--component",
            "dA_x,dA_theta",
            "--range=-2:2",
        ])
        .args(extra)
        .output()
        .unwrap()
}

/// Asserts that `out` succeeded and reads its `s.json` summary in `dir`.
fn summary_of(out: &std::process::Output, dir: &Path) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    summary(dir)
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("s.json")).unwrap()).unwrap()
}

/// 3 links: for loops clear of the singular line α1 = α2 the x row of
/// the body-velocity integral equals the Stokes integral of dA_x over the
/// enclosed region, and the θ rows vanish (measured at 512²: differences
/// 1.3e-5 to 2.5e-5).
#[test]
fn bvi_equals_stokes_for_loops_clear_of_the_singular_line() {
    let dir = tmp("stokes");
    for (a1, a2) in [
        ("a1=0.8+0.3*cos(t)", "a2=-0.8+0.3*sin(t)"),
        ("a1=1+0.5*cos(t)", "a2=-1+0.5*sin(t)"),
    ] {
        let out = field(
            &dir,
            &[
                "--res",
                "512",
                "--gait",
                a1,
                "--gait",
                a2,
                "--summary",
                "s.json",
            ],
        );
        let s = summary_of(&out, &dir);
        let l = &s["loops"][0];
        let bvi_x = l["bvi"][0].as_f64().unwrap();
        let st_x = l["stokes"]["dA_x"].as_f64().unwrap();
        let st_th = l["stokes"]["dA_theta"].as_f64().unwrap();
        assert!(
            (bvi_x - st_x).abs() < 1e-4,
            "{a1} {a2}: bvi {bvi_x} stokes {st_x}"
        );
        assert!(st_th.abs() < 1e-4, "{st_th}");
        assert!(bvi_x.abs() > 0.1);
        // The corrected estimate adds the rotation effect: the same θ row
        // (exact in both), an x row near the BVI's.
        let cbvi = |k: usize| l["cbvi"][k].as_f64().unwrap();
        assert!((cbvi(2) - st_th).abs() < 1e-4, "{l}");
        assert!((cbvi(0) - bvi_x).abs() < 0.1 * bvi_x.abs(), "{l}");
        assert!(l["area"].as_f64().unwrap() > 0.0, "counter-clockwise");
        assert!(l["warning"].is_null());
    }
}

#[test]
fn a_loop_across_the_singular_line_has_no_stokes_value() {
    let dir = tmp("singular");
    let out = field(
        &dir,
        &[
            "--res",
            "128",
            "--loop",
            "0,1,0,1,pi/2",
            "--summary",
            "s.json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning") && err.contains("singular"), "{err}");
    let s = summary(&dir);
    let l = &s["loops"][0];
    assert!(l["stokes"]["dA_x"].is_null() && l["stokes"]["dA_theta"].is_null());
    assert!(l["cbvi"].is_null());
    assert!(l["bvi"][0].is_f64());
    assert!(
        (l["area"].as_f64().unwrap() + std::f64::consts::PI).abs() < 1e-3,
        "clockwise unit circle"
    );
}

#[test]
fn trajectory_loop_matches_its_gait() {
    let dir = tmp("traj");
    let sim = bin()
        .current_dir(&dir)
        .args([
            "simulate",
            "kinematic",
            "--t-end",
            "6.3",
            "--dt-out",
            "0.005",
        ])
        .args([
            "--gait",
            "a1=0.8+0.3*cos(t)",
            "--gait",
            "a2=-0.8+0.3*sin(t)",
            "--csv",
            "run.csv",
        ])
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let out = field(
        &dir,
        &[
            "--res",
            "256",
            "--trajectory",
            "run.csv",
            "--gait",
            "a1=0.8+0.3*cos(t)",
            "--gait",
            "a2=-0.8+0.3*sin(t)",
            "--summary",
            "s.json",
        ],
    );
    let s = summary_of(&out, &dir);
    let (g, t) = (&s["loops"][0], &s["loops"][1]);
    assert_eq!(t["label"], "run.csv");
    let d = (g["bvi"][0].as_f64().unwrap() - t["bvi"][0].as_f64().unwrap()).abs();
    assert!(d < 1e-3, "{g} {t}");
}

/// Several loops: gaits grouped in order (a `;` pair, then two flags) and
/// two trajectories, each with its legend entry and summary entry.
#[test]
fn several_loops_each_get_an_entry() {
    let dir = tmp("several");
    let sim = bin()
        .current_dir(&dir)
        .args(["simulate", "kinematic", "--t-end", "6.3"])
        .args(["--gait", "a1=1+0.5*cos(t)", "--gait", "a2=-1+0.5*sin(t)"])
        .args(["--csv", "run.csv"])
        .output()
        .unwrap();
    assert!(sim.status.success());
    std::fs::copy(dir.join("run.csv"), dir.join("again.csv")).unwrap();
    let out = field(
        &dir,
        &[
            "--res",
            "128",
            "--gait",
            "a1=0.8+0.3*cos(t);a2=-0.8+0.3*sin(t)",
            "--gait",
            "a1=1+0.5*cos(t)",
            "--gait",
            "a2=-1+0.5*sin(t)",
            "--trajectory",
            "run.csv",
            "--trajectory",
            "again.csv",
            "--summary",
            "s.json",
            "--png",
            "f.png",
        ],
    );
    let s = summary_of(&out, &dir);
    let labels: Vec<&str> = s["loops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["gait 1", "gait 2", "run.csv", "again.csv"]);
    let bvi = |k: usize| s["loops"][k]["bvi"][0].as_f64().unwrap();
    assert!((bvi(1) - bvi(2)).abs() < 1e-3, "{s}");
    assert!(bvi(1) > bvi(0), "the larger loop goes further");
    assert!(dir.join("f.png").exists());
}

#[test]
fn bad_loops_are_usage_errors_and_write_nothing() {
    let dir = tmp("bad");
    std::fs::write(
        dir.join("bad.csv"),
        "t,x,y,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n",
    )
    .unwrap();
    let cases: [(&[&str], &str); 5] = [
        (
            &["--trajectory", "bad.csv", "--summary", "s.json"],
            "no column a1",
        ),
        (
            &[
                "--links",
                "4",
                "--gait",
                "a3=cos(t)",
                "--gait",
                "a1=sin(t)",
                "--summary",
                "s.json",
            ],
            "not commanded",
        ),
        (&["--gait", "a1=cos(t)", "--summary", "s.json"], "--gait"),
        (
            &["--gait", "a1=cos(t);a1=sin(t)", "--summary", "s.json"],
            "two gaits",
        ),
        (&["--period", "2", "--summary", "s.json"], "--period"),
    ];
    for (args, needle) in cases {
        let out = field(&dir, args);
        assert_usage_error(&out, needle, &args.join(" "));
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{args:?} wrote {names:?}");
    }
    assert!(!empty(&dir));
}

#[test]
fn npy_of_several_components_names_its_files() {
    let dir = tmp("npy");
    let out = field(&dir, &["--res", "16", "--npy", "f.npy"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines,
        ["wrote: f_dA_x.npy, f_dA_x_mask.npy, f_dA_x.json, \
          f_dA_theta.npy, f_dA_theta_mask.npy, f_dA_theta.json"],
        "{text}"
    );
    for f in lines[0].trim_start_matches("wrote: ").split(", ") {
        assert!(dir.join(f).exists(), "{f}");
    }
}

/// `--slice-from run.csv` holds a3 at its mean over the run's last period,
/// and a trajectory loop's body-velocity integral is taken along the run's
/// own joints: it equals the sum of the run summary's per-cycle BVIs (the
/// integral of the body velocity along the simulated path).
#[test]
fn slice_from_a_run_and_its_own_path() {
    let dir = tmp("slicefrom");
    let sim = bin()
        .current_dir(&dir)
        .args(["simulate", "kinematic", "--links", "4", "--t-end"])
        .arg(format!("{}", 4.0 * std::f64::consts::TAU))
        .args(["--dt-out", "0.002", "--init", "a3=0.3"])
        .args([
            "--gait",
            "a1=0.4+0.3*cos(t)",
            "--gait",
            "a2=-0.4+0.3*cos(t+2*pi/3)",
        ])
        .args(["--csv", "run.csv", "--summary", "run.json"])
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let out = field(
        &dir,
        &[
            "--links",
            "4",
            "--res",
            "64",
            "--trajectory",
            "run.csv",
            "--slice-from",
            "run.csv",
            "--summary",
            "s.json",
        ],
    );
    let s = summary_of(&out, &dir);
    // The mean of a3 over the last period, from the CSV.
    let text = std::fs::read_to_string(dir.join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (ti, ai) = (
        header.iter().position(|h| *h == "t").unwrap(),
        header.iter().position(|h| *h == "a3").unwrap(),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let t_last = rows.last().unwrap()[ti];
    let last: Vec<f64> = rows
        .iter()
        .filter(|r| r[ti] >= t_last - std::f64::consts::TAU - 1e-9)
        .map(|r| r[ai])
        .collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    let c0 = s["slices"]["a3"]["c0"].as_f64().unwrap();
    assert!((c0 - mean).abs() < 1e-12, "{c0} vs {mean}");
    let l = &s["loops"][0];
    assert_eq!(l["bvi_along"], "trajectory", "{l}");
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("run.json")).unwrap()).unwrap();
    for i in 0..3 {
        let total: f64 = run["cycles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["bvi"][i].as_f64().unwrap())
            .sum();
        let got = l["bvi"][i].as_f64().unwrap();
        assert!((got - total).abs() < 1e-4, "row {i}: {got} vs {total}");
    }
    // An orbit file: a3 at its mean over the stable orbit.
    let orb = bin()
        .current_dir(&dir)
        .args(["orbit", "kinematic", "--links", "4", "--starts", "1"])
        .args([
            "--gait",
            "a1=0.4+0.3*cos(t)",
            "--gait",
            "a2=-0.4+0.3*cos(t+2*pi/3)",
        ])
        .args(["--json", "o.json"])
        .output()
        .unwrap();
    assert!(
        orb.status.success(),
        "{}",
        String::from_utf8_lossy(&orb.stderr)
    );
    let o: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("o.json")).unwrap()).unwrap();
    let want = o["orbits"][0]["passive_mean_rad"][0].as_f64().unwrap();
    let out = field(
        &dir,
        &[
            "--links",
            "4",
            "--res",
            "32",
            "--slice-from",
            "o.json",
            "--summary",
            "s.json",
        ],
    );
    let s = summary_of(&out, &dir);
    assert_eq!(s["slices"]["a3"]["c0"].as_f64().unwrap(), want);
    // The run, four periods from a3 = 0.3, has nearly settled on the orbit
    // (multiplier 0.31: 1 % of the start's offset is left).
    assert!((want - mean).abs() < 1e-2, "{want} vs {mean}");
    // A file that is not a run or an orbit is refused.
    std::fs::write(dir.join("bad.json"), "{}").unwrap();
    let out = field(
        &dir,
        &[
            "--links",
            "4",
            "--slice-from",
            "bad.json",
            "--summary",
            "t.json",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!dir.join("t.json").exists());
}
