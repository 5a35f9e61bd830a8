//! `snakephase orbit` as a user sees it: the periodic orbits of the 3-link
//! dynamic model (all physical parameters 1, α1 = B1 cos ωt) against values
//! from an independent implementation of the same equations, and the
//! kinematic model's return-map orbits (stable behind the commanded pair,
//! unstable ahead of it or under the time-reversed gait).

use crate::common::cli::{assert_usage_error, bin, bin_lavapipe};

fn orbits(b1: &str, omega: &str, tag: &str) -> (Vec<serde_json::Value>, String) {
    let dir = std::env::temp_dir().join(format!("snakephase-orbit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (json, csv) = (dir.join("o.json"), dir.join("o.csv"));
    let out = bin()
        .args([
            "orbit",
            "dynamic",
            "--amplitude",
            b1,
            "--omega",
            omega,
            "--starts",
            "1",
        ])
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["lag_convention"].as_str().unwrap().contains("(-pi, pi]"));
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert!(csv.starts_with("orbit,stable,leading_multiplier"), "{csv}");
    assert!(csv.contains("lag_a2_rad_passive_minus_a1"), "{csv}");
    let list = v["orbits"].as_array().unwrap().clone();
    assert_eq!(csv.lines().count(), list.len() + 1, "{csv}");
    (list, String::from_utf8_lossy(&out.stdout).into_owned())
}

fn num(o: &serde_json::Value, key: &str) -> f64 {
    o[key].as_f64().unwrap()
}

fn a2_offset(o: &serde_json::Value) -> f64 {
    o["joints"][0]["offset_rad"].as_f64().unwrap()
}

/// Fig 14's setting B1 = 0.123077, ω = 0.3: one orbit, stable, lag 0.56971.
#[test]
fn fig14_setting_has_one_stable_orbit() {
    let (list, text) = orbits("0.123077", "0.3", "fig14");
    assert_eq!(list.len(), 1, "{text}");
    assert!(list[0]["stable"].as_bool().unwrap(), "{text}");
    assert!((num(&list[0], "lag_rad") - 0.5697).abs() < 2e-3, "{text}");
    assert!(text.contains("lag"), "{text}");
}

/// B1 = 0.3, ω = 1.951282: a stable mirror pair (lag −3.1141, α2 offset
/// ±0.2438) and the symmetric orbit (lag −2.5066) flagged unstable.
#[test]
fn symmetry_broken_pair_and_unstable_symmetric_orbit() {
    let (list, text) = orbits("0.3", "1.951282", "pair");
    let stable: Vec<_> = list
        .iter()
        .filter(|o| o["stable"].as_bool().unwrap())
        .collect();
    assert_eq!(stable.len(), 2, "{text}");
    for o in &stable {
        assert!((num(o, "lag_rad") + 3.114).abs() < 0.01, "{text}");
        assert!((a2_offset(o).abs() - 0.244).abs() < 0.01, "{text}");
    }
    assert!(a2_offset(stable[0]) * a2_offset(stable[1]) < 0.0, "{text}");
    let symmetric = list
        .iter()
        .find(|o| (num(o, "lag_rad") + 2.5066).abs() < 0.01)
        .unwrap_or_else(|| panic!("no symmetric orbit: {text}"));
    assert!(!symmetric["stable"].as_bool().unwrap(), "{text}");
    assert!(a2_offset(symmetric).abs() < 1e-4, "{text}");
    assert!(text.contains("UNSTABLE"), "{text}");
}

#[test]
fn orbit_rejects_bad_input_with_one_line() {
    let dir = std::env::temp_dir().join(format!("snakephase-orbit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("bad.json");
    for (args, needle) in [
        (["--amplitude", "0.3", "--omega", "0"], "omega"),
        (["--amplitude", "-0.1", "--omega", "0.3"], "amplitude"),
        (["--amplitude", "NaN", "--omega", "0.3"], "amplitude"),
        (["--amplitude", "0.3", "--omega", "inf"], "omega"),
    ] {
        let out = bin()
            .args(["orbit", "dynamic"])
            .args(args)
            .arg("--json")
            .arg(&json)
            .output()
            .unwrap();
        assert_usage_error(&out, needle, &format!("{args:?}"));
        assert!(!json.exists());
    }
    let out = bin()
        .args([
            "orbit",
            "dynamic",
            "--amplitude",
            "0.3",
            "--omega",
            "0.3",
            "--starts",
            "0",
        ])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert_usage_error(&out, "starts", "--starts 0");
    assert!(!json.exists());
}

/// The same sinusoid given as a `--gait` expression finds the same orbit
/// (no harmonic-balance seeds: the simulated starts find it), with its
/// displacement per period.
#[test]
fn dynamic_gait_expression_matches_the_sinusoid() {
    let dir = std::env::temp_dir().join(format!("snakephase-orbit-gait-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("g.json");
    let out = bin()
        .args([
            "orbit",
            "dynamic",
            "--gait",
            "a1=0.123077*cos(0.3*t)",
            "--starts",
            "1",
        ])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let list = v["orbits"].as_array().unwrap();
    assert_eq!(list.len(), 1, "{v}");
    assert!((num(&list[0], "lag_rad") - 0.5697).abs() < 2e-3, "{v}");
    assert!((v["input"]["period"].as_f64().unwrap() - std::f64::consts::TAU / 0.3).abs() < 1e-9);
    assert_eq!(list[0]["state_names"], serde_json::json!(["a2", "da2"]));
    let d = list[0]["displacement_body"].as_array().unwrap();
    assert_eq!(d.len(), 3);
    assert!(d.iter().all(|x| x.as_f64().unwrap().is_finite()));
    // Not periodic: refused before any work.
    let out = bin()
        .args(["orbit", "dynamic", "--gait", "a1=0.2*cos(t)+0.01*t"])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert_usage_error(&out, "not periodic", "a drifting gait");
}

fn kinematic(args: &[&str], tag: &str) -> (serde_json::Value, String) {
    let dir = std::env::temp_dir().join(format!("snakephase-korbit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (json, csv) = (dir.join("k.json"), dir.join("k.csv"));
    let out = bin()
        .args(["orbit", "kinematic"])
        .args(args)
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert!(
        csv.starts_with("orbit,stable,leading_multiplier,dx_per_period"),
        "{csv}"
    );
    assert_eq!(
        csv.lines().count(),
        v["orbits"].as_array().unwrap().len() + 1
    );
    (v, String::from_utf8_lossy(&out.stdout).into_owned())
}

const A1: &str = "a1=0.4+0.3*cos(t)";

/// m = 4, commanded 1,2, an offset loop: one orbit, stable, every start
/// settles on it; the time-reversed gait has the same fixed point with the
/// reciprocal multiplier (its map is the inverse map) and every start runs
/// to the lock; the displacement per period reverses.
#[test]
fn kinematic_orbit_and_its_time_reversal() {
    let (fwd, text) = kinematic(
        &[
            "--links",
            "4",
            "--gait",
            A1,
            "--gait",
            "a2=-0.4+0.3*cos(t+2*pi/3)",
        ],
        "fwd",
    );
    let (rev, rtext) = kinematic(
        &[
            "--links",
            "4",
            "--gait",
            A1,
            "--gait",
            "a2=-0.4+0.3*cos(t-2*pi/3)",
        ],
        "rev",
    );
    let (fo, ro) = (&fwd["orbits"][0], &rev["orbits"][0]);
    assert_eq!(fwd["orbits"].as_array().unwrap().len(), 1, "{text}");
    assert!(fo["stable"].as_bool().unwrap(), "{text}");
    assert!(!ro["stable"].as_bool().unwrap(), "{rtext}");
    let (sf, sr) = (
        fo["state"][0].as_f64().unwrap(),
        ro["state"][0].as_f64().unwrap(),
    );
    assert!((sf - sr).abs() < 1e-7, "{sf} {sr}");
    let (mf, mr) = (
        fo["floquet"][0]["modulus"].as_f64().unwrap(),
        ro["floquet"][0]["modulus"].as_f64().unwrap(),
    );
    assert!(mf > 0.05 && mf < 0.95, "{mf}");
    assert!((mf * mr - 1.0).abs() < 1e-5, "{mf} * {mr}");
    for s in fwd["starts"].as_array().unwrap() {
        assert_eq!(s["end"], "orbit", "{s}");
    }
    for s in rev["starts"].as_array().unwrap() {
        assert_eq!(s["end"], "stopped", "{s}");
        assert_eq!(s["fate"]["kind"], "locked", "{s}");
    }
    for i in 0..2 {
        let (a, b) = (
            fo["displacement_body"][i].as_f64().unwrap(),
            ro["displacement_body"][i].as_f64().unwrap(),
        );
        assert!(a.abs() > 1e-3 && (a + b).abs() < 1e-6, "{a} {b}");
    }
    assert!(
        text.contains("stable") && text.contains("settled on orbit 1"),
        "{text}"
    );
}

/// m = 5 with the same commanded gait on 1,2: both passive joints trail
/// and the orbit is stable in both; commanded 2,3 puts a1 ahead of the
/// pair: its orbit is unstable and every start runs to a lock.
#[test]
fn kinematic_orbit_trailing_and_leading_passive_joints() {
    let (v, text) = kinematic(
        &[
            "--links",
            "5",
            "--starts",
            "3",
            "--gait",
            A1,
            "--gait",
            "a2=-0.4+0.3*cos(t+2*pi/3)",
        ],
        "m5",
    );
    let o = &v["orbits"][0];
    assert!(o["stable"].as_bool().unwrap(), "{text}");
    assert_eq!(o["joints"], serde_json::json!(["a3", "a4"]));
    assert_eq!(o["floquet"].as_array().unwrap().len(), 2);
    let (w, wtext) = kinematic(
        &[
            "--links",
            "5",
            "--commanded",
            "2,3",
            "--starts",
            "3",
            "--gait",
            "a2=0.4+0.3*cos(t)",
            "--gait",
            "a3=-0.4+0.3*cos(t+2*pi/3)",
        ],
        "lead",
    );
    assert!(
        w["orbits"]
            .as_array()
            .unwrap()
            .iter()
            .all(|o| !o["stable"].as_bool().unwrap()),
        "{wtext}"
    );
    assert!(
        w["starts"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["end"] == "stopped"),
        "{wtext}"
    );
}

/// A non-periodic gait, a frame beyond the robot, a commanded --init and
/// one file named twice are refused before any work.
#[test]
fn kinematic_orbit_rejects_bad_input() {
    let dir = std::env::temp_dir().join(format!("snakephase-korbit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("bad.json");
    let base = ["orbit", "kinematic", "--links", "4", "--gait", A1];
    for (extra, needle) in [
        (vec!["--gait", "a2=0.3*cos(t)+0.01*t"], "not periodic"),
        (
            vec!["--gait", "a2=0.3*cos(t)", "--frame", "link:5"],
            "link:5",
        ),
        (vec!["--gait", "a2=0.3*cos(t)", "--frame", "tail"], "frame"),
        (
            vec!["--gait", "a2=0.3*cos(t)", "--init", "a1=0.2"],
            "commanded",
        ),
        (vec!["--gait", "a2=0.3*cos(t)", "--starts", "0"], "starts"),
        (
            vec!["--gait", "a2=0.3*cos(t)", "--period", "3"],
            "not periodic",
        ),
    ] {
        let out = bin()
            .args(base)
            .args(&extra)
            .arg("--json")
            .arg(&json)
            .output()
            .unwrap();
        assert_usage_error(&out, needle, &format!("{extra:?}"));
        assert!(!json.exists());
    }
    let out = bin()
        .args(base)
        .args(["--gait", "a2=0.3*cos(t)"])
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!json.exists());
}

/// `--png` and `--svg` on both models draw the search: a PNG and an SVG of
/// the same figure, written with the JSON in one commit; `--gif` (here on
/// the kinematic model) animates the robot on the orbit over 3 periods at
/// 24 frames a period.
#[test]
fn orbit_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("snakephase-orbit-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (model, args) in [
        (
            "dynamic",
            vec!["--amplitude", "0.123077", "--omega", "0.3", "--starts", "1"],
        ),
        (
            "kinematic",
            vec![
                "--links",
                "4",
                "--gait",
                A1,
                "--gait",
                "a2=-0.4+0.3*cos(t+2*pi/3)",
                "--starts",
                "3",
            ],
        ),
    ] {
        let gif = dir.join(format!("{model}.gif"));
        let (png, svg, json) = (
            dir.join(format!("{model}.png")),
            dir.join(format!("{model}.svg")),
            dir.join(format!("{model}.json")),
        );
        let out = bin_lavapipe()
            .args(["orbit", model])
            .args(&args)
            .args(["--backend", "vulkan"])
            .arg("--png")
            .arg(&png)
            .arg("--svg")
            .arg(&svg)
            .arg("--json")
            .arg(&json)
            .args(if model == "kinematic" {
                vec!["--gif".to_string(), gif.display().to_string()]
            } else {
                vec![]
            })
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{model}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{model}");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("Periodic orbits of the"),
            "{model}"
        );
        assert!(json.exists());
        if model == "kinematic" {
            let bytes = std::fs::read(&gif).unwrap();
            assert!(bytes.starts_with(b"GIF89a"));
            // One graphic control extension a frame.
            let frames = bytes.windows(3).filter(|w| w == b"\x21\xf9\x04").count();
            assert!(frames >= 72, "{frames} frames");
        }
    }
}
