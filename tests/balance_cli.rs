//! `snakephase balance` as a user sees it.

use crate::common::cli::{bin, run_ok};

#[test]
fn balance_prints_lag_convention_and_writes_map() {
    let dir = std::env::temp_dir().join(format!("snakephase-balance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (json, map) = (dir.join("b.json"), dir.join("map.csv"));
    let out = run_ok(
        bin()
            .args(["balance", "--amplitude", "0.3", "--omega", "0.3", "--json"])
            .arg(&json)
            .args([
                "--map-amplitudes",
                "0.2:0.4:2",
                "--map-omegas",
                "0.3:0.6:2",
                "--map-csv",
            ])
            .arg(&map),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("lag"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let lag = v["joints"][0]["phase_lag_rad"].as_f64().unwrap();
    // N = 1 at Fig 14's B1 = 0.3, ω = 0.3: 0.56 rad (N = 3: 0.575).
    assert!((lag - 0.56).abs() < 0.02, "{lag}");
    let csv = std::fs::read_to_string(&map).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",ok")), "{csv}");
}

#[test]
fn balance_bad_input_exits_2_without_files() {
    let dir = std::env::temp_dir().join(format!("snakephase-balance-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("map.csv");
    for bad in [
        vec!["--omega", "0"],
        vec!["--harmonics", "0"],
        vec!["--mass-link", "-1"],
        vec!["--links", "2"],
        vec!["--map-amplitudes", "0.1:0.2:2"],
    ] {
        let out = bin()
            .arg("balance")
            .args(&bad)
            .arg("--map-csv")
            .arg(&map)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        assert!(!map.exists());
    }
}

#[test]
fn balance_json_carries_every_solution_with_its_stability() {
    let dir = std::env::temp_dir().join(format!("snakephase-balance-st-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("b.json");
    let out = run_ok(
        bin()
            .args(["balance", "--amplitude", "0.3", "--omega", "0.3", "--json"])
            .arg(&json),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("# solution 1: stable"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let sols = v["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    let st = &sols[0]["stability"];
    assert_eq!(st["verdict"], "stable", "{st}");
    let mu = st["floquet"][0]["modulus"].as_f64().unwrap();
    assert!(mu > 0.0 && mu < 1.0, "{mu}");
    // A bad output path is refused before any work, nothing written.
    let out = bin()
        .args(["balance", "--json"])
        .arg(dir.join("b.txt"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.join("b.txt").exists());
}

/// `snakephase fit` (the least squares of steady-state phase shifts) shares
/// this binary.
#[test]
fn fit_bad_input_exits_2_without_files() {
    let dir = std::env::temp_dir().join(format!("snakephase-fit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (empty, cfg) = (dir.join("empty.csv"), dir.join("fit.toml"));
    std::fs::write(&empty, "amplitude_deg,frequency_hz,phase_shift_s\n").unwrap();
    for bad in [
        vec!["--data".to_string(), empty.display().to_string()],
        vec!["--spring-fit".into(), "-1:10:0.5".into()],
        vec!["--damping-fit".into(), "0.1:0.01:0.05".into()],
    ] {
        let out = bin()
            .arg("fit")
            .args(&bad)
            .arg("--config-out")
            .arg(&cfg)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!cfg.exists());
    }
}

#[test]
fn fit_writes_a_config_that_simulate_reads() {
    let dir = std::env::temp_dir().join(format!("snakephase-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (data, cfg) = (dir.join("d.csv"), dir.join("fit.toml"));
    std::fs::write(
        &data,
        "amplitude_deg,frequency_hz,phase_shift_s\n30,0.3,1.4\n",
    )
    .unwrap();
    let out = run_ok(
        bin()
            .args(["fit", "--max-iter", "1", "--max-cycles", "6", "--data"])
            .arg(&data)
            .arg("--config-out")
            .arg(&cfg),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("RMS residual"), "{text}");
    assert!(cfg.exists());
    run_ok(
        bin()
            .args(["simulate", "dynamic", "--t-end", "0.5", "--config"])
            .arg(&cfg),
    );
}

/// `balance --png --svg` draws what it solved: without a map the steady
/// states (caption with each solution's verdict), with a map along ω its
/// curves; the stdout lists the files, and a figure path with the wrong
/// extension is refused before any solve.
#[test]
fn balance_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("snakephase-balance-fig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (png, svg) = (dir.join("b.png"), dir.join("b.svg"));
    let out = run_ok(
        crate::common::cli::bin_lavapipe()
            .args(["balance", "--amplitude", "0.3", "--omega", "0.3", "--png"])
            .arg(&png)
            .arg("--svg")
            .arg(&svg),
    );
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("steady states") && text.contains("Solution 1: stable"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("b.png, ") && stdout.contains("b.svg"),
        "{stdout}"
    );
    let (map, svg) = (dir.join("m.csv"), dir.join("m.svg"));
    run_ok(
        bin()
            .args(["balance", "--map-amplitudes", "0.3:0.3:1"])
            .args(["--map-omegas", "0.3:1.8:6", "--map-csv"])
            .arg(&map)
            .arg("--svg")
            .arg(&svg),
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("phase map") && text.contains("ω (rad/s)"));
    // Fig 14's pitchfork near ω = 1.6: stable below, unstable above.
    assert!(text.contains("balance, stable orbit") && text.contains("balance, unstable"));
    let bad = dir.join("b.jpg");
    let out = bin()
        .args(["balance", "--json"])
        .arg(dir.join("never.json"))
        .arg("--png")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!bad.exists() && !dir.join("never.json").exists());
}
