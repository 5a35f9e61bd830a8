//! `snakephase orbit` as a user sees it: the periodic orbits of the 3-link
//! dynamic model (all physical parameters 1, α1 = B1 cos ωt) against values
//! from an independent implementation of the same equations.

#[path = "common/cli.rs"]
mod cli;

use cli::{assert_usage_error, bin};

fn orbits(b1: &str, omega: &str, tag: &str) -> (Vec<serde_json::Value>, String) {
    let dir = std::env::temp_dir().join(format!("snakephase-orbit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (json, csv) = (dir.join("o.json"), dir.join("o.csv"));
    let out = bin()
        .args([
            "orbit",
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
            .arg("orbit")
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
