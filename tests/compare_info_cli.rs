//! `snakephase compare` (the golden tests' FLIP check as a command) and
//! `snakephase info` (adapters per backend), provenance in outputs, and the
//! help texts of every command.

use crate::common::cli::{assert_usage_error, bin, run_ok};

fn png(path: &std::path::Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) {
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            rgba.extend_from_slice(&f(x, y));
        }
    }
    let bytes = snakephase::export::encode_png(w, h, &rgba, &[]).unwrap();
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn compare_exit_codes_and_diff() {
    let d = std::env::temp_dir().join(format!("snakephase-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let (a, b, small) = (d.join("a.png"), d.join("b.png"), d.join("small.png"));
    let base = |x: u32, y: u32| [(x * 3) as u8, (y * 4) as u8, 90, 255];
    png(&a, 64, 48, base);
    png(&b, 64, 48, |x, y| {
        if x > 30 {
            [255, 255, 255, 255]
        } else {
            base(x, y)
        }
    });
    png(&small, 8, 8, base);
    let same = bin().arg("compare").arg(&a).arg(&a).output().unwrap();
    assert_eq!(
        same.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&same.stderr)
    );
    assert!(String::from_utf8_lossy(&same.stdout).contains("within"));
    let diff = d.join("diff.png");
    let out = bin()
        .arg("compare")
        .arg(&a)
        .arg(&b)
        .arg("--diff")
        .arg(&diff)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(diff.exists(), "the difference map is written");
    // Loose thresholds accept the same pair.
    let loose = bin()
        .arg("compare")
        .arg(&a)
        .arg(&b)
        .args(["--mean", "1", "--p999", "1"])
        .output()
        .unwrap();
    assert_eq!(loose.status.code(), Some(0));
    let sizes = bin().arg("compare").arg(&a).arg(&small).output().unwrap();
    assert_usage_error(&sizes, "differ in size", "different sizes");
    let missing = bin()
        .arg("compare")
        .arg(&a)
        .arg(d.join("none.png"))
        .output()
        .unwrap();
    assert_usage_error(&missing, "cannot read", "a missing file");
    let bad = bin()
        .arg("compare")
        .arg(&a)
        .arg(&a)
        .args(["--mean", "2"])
        .output()
        .unwrap();
    assert_usage_error(&bad, "--mean", "a threshold outside 0..1");
}

#[test]
fn info_lists_adapters_as_json() {
    // Without a runtime folder in the environment, as on a bare machine.
    let mut cmd = bin();
    cmd.env_remove("XDG_RUNTIME_DIR").args(["info", "--json"]);
    let out = run_ok(&mut cmd);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["adapters"].is_array() && v["shader_cache"].is_string());
    // A successful run prints no error line (the EGL probe stays quiet).
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.lines().any(|l| l.starts_with("error:")), "{err}");
}

/// The text chunks of a PNG, key → value.
fn png_text(path: &std::path::Path) -> std::collections::HashMap<String, String> {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = dec.read_info().unwrap();
    let info = reader.info();
    let mut m = std::collections::HashMap::new();
    for t in &info.uncompressed_latin1_text {
        m.insert(t.keyword.clone(), t.text.clone());
    }
    for t in &info.utf8_text {
        m.insert(t.keyword.clone(), t.get_text().unwrap_or_default());
    }
    m
}

#[test]
fn a_field_png_carries_its_provenance() {
    let d = std::env::temp_dir().join(format!("snakephase-provenance-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let out = crate::common::cli::bin_lavapipe()
        .current_dir(&d)
        .args([
            "field",
            "--res",
            "16",
            "--backend",
            "vulkan",
            "--precision",
            "f32",
        ])
        .args(["--png", "f.png", "--npy", "f.npy"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = png_text(&d.join("f.png"));
    assert_eq!(
        text.get("adapter").map(String::as_str),
        Some("lavapipe (Vulkan)"),
        "{text:?}"
    );
    assert_eq!(text.get("backend").map(String::as_str), Some("Vulkan"));
    assert_eq!(text.get("precision").map(String::as_str), Some("f32"));
    assert!(text.contains_key("driver"), "{text:?}");
    assert_eq!(
        text.get("snakephase-commit").map(String::as_str),
        snakephase::export::BUILD_COMMIT,
        "{text:?}"
    );
    let in_checkout = std::process::Command::new("git")
        .args(["-C", env!("CARGO_MANIFEST_DIR"), "rev-parse", "HEAD"])
        .output()
        .is_ok_and(|o| o.status.success());
    if in_checkout {
        assert!(
            snakephase::export::BUILD_COMMIT.is_some_and(|c| c.len() == 40),
            "built from a checkout: the commit is recorded"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `snakephase <path> --help`.
fn help(path: &[&str]) -> String {
    let o = bin().args(path).arg("--help").output().unwrap();
    assert!(o.status.success(), "{path:?}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The subcommand names listed under `Commands:` (without `help`).
fn subcommands(text: &str) -> Vec<String> {
    let Some(rest) = text.split("Commands:\n").nth(1) else {
        return Vec::new();
    };
    rest.lines()
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|n| *n != "help")
        .map(str::to_string)
        .collect()
}

/// Every leaf command, as its path of names.
fn leaf_commands() -> Vec<Vec<String>> {
    let mut todo: Vec<Vec<String>> = vec![Vec::new()];
    let mut leaves = Vec::new();
    while let Some(path) = todo.pop() {
        let refs: Vec<&str> = path.iter().map(String::as_str).collect();
        let subs = subcommands(&help(&refs));
        if subs.is_empty() {
            leaves.push(path);
        } else {
            for s in subs {
                let mut p = path.clone();
                p.push(s);
                todo.push(p);
            }
        }
    }
    leaves
}

/// The option blocks of a help text: flag name → its description.
fn options(text: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        let indent = line.len() - t.len();
        let flag = t
            .split([' ', ','])
            .find(|w| w.starts_with("--"))
            .filter(|_| (2..=6).contains(&indent) && t.starts_with('-'));
        match flag {
            Some(f) => out.push((f.to_string(), t.to_string())),
            None => {
                if let Some(last) = out.last_mut() {
                    last.1.push(' ');
                    last.1.push_str(t);
                }
            }
        }
    }
    out
}

#[test]
fn help_texts_state_each_default_once_and_every_link_range() {
    let leaves = leaf_commands();
    assert!(leaves.len() >= 14, "{leaves:?}");
    let mut bad = Vec::new();
    let mut flags = 0;
    for path in &leaves {
        let refs: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(&refs);
        for (flag, desc) in options(&text) {
            flags += 1;
            let n = desc.to_ascii_lowercase().matches("default").count();
            if n > 1 {
                bad.push(format!("{path:?} {flag}: default stated {n} times: {desc}"));
            }
            let ranged = desc.contains("..=") || desc.contains('≤');
            if flag == "--links" && !ranged {
                bad.push(format!("{path:?} --links shows no range: {desc}"));
            }
            if flag == "--link-length" && !desc.contains(", m") {
                bad.push(format!("{path:?} --link-length has no unit: {desc}"));
            }
            if ["--mass", "--length"].contains(&flag.as_str()) {
                bad.push(format!("{path:?} {flag}: use --mass-link / --link-length"));
            }
        }
    }
    assert!(flags > 150, "only {flags} options read");
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn png_outputs_refuse_other_extensions() {
    let cases: [&[&str]; 4] = [
        &["field", "--cpu", "--res", "16", "--png", "a.jpg"],
        &[
            "simulate",
            "kinematic",
            "--gait=a1=cos(t)",
            "--gait=a2=sin(t)",
        ],
        &["simulate", "dynamic", "--gait=a1=cos(t)"],
        &["compare", "a.png", "b.png", "--diff", "a.jpg"],
    ];
    let d = std::env::temp_dir().join(format!("snakephase-pngext-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for args in cases {
        let mut c = bin();
        c.current_dir(&d).args(args);
        if args[0] == "simulate" {
            c.args(["--t-end", "1", "--png", "a.jpg"]);
        }
        let o = c.output().unwrap();
        assert_usage_error(&o, "must end in .png", &format!("{args:?}"));
    }
    assert!(std::fs::read_dir(&d).unwrap().next().is_none());
    let _ = std::fs::remove_dir_all(&d);
}

/// The `[default: …]` that `text` (a help text) states for `flag`.
fn stated_default(text: &str, flag: &str) -> Option<String> {
    options(text)
        .into_iter()
        .find(|(f, _)| f == flag)
        .and_then(|(_, desc)| {
            let v = desc.split("[default: ").nth(1)?.split(']').next()?;
            Some(v.to_string())
        })
}

/// The robot defaults `fit --help` states are the robot the fit really
/// simulates: the one its config file records.
#[test]
fn fit_help_states_the_robot_it_fits() {
    let text = help(&["fit"]);
    let d = std::env::temp_dir().join(format!("snakephase-fit-help-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let (data, cfg) = (d.join("d.csv"), d.join("fit.toml"));
    std::fs::write(
        &data,
        "amplitude_deg,frequency_hz,phase_shift_s\n30,0.3,1.4\n",
    )
    .unwrap();
    let _ = std::fs::remove_file(&cfg);
    run_ok(
        bin()
            .args([
                "fit",
                "--max-iter",
                "1",
                "--max-cycles",
                "4",
                "--starts",
                "1",
                "--data",
            ])
            .arg(&data)
            .arg("--config-out")
            .arg(&cfg),
    );
    let written: toml::Table = std::fs::read_to_string(&cfg).unwrap().parse().unwrap();
    for (flag, key) in [
        ("--mass-link", "mass_link"),
        ("--mass-joint", "mass_joint"),
        ("--inertia", "inertia"),
        ("--link-length", "link_length"),
    ] {
        let stated: f64 = stated_default(&text, flag)
            .unwrap_or_else(|| panic!("{flag} states no default: {text}"))
            .parse()
            .unwrap();
        let used = written[key].as_float().unwrap();
        assert_eq!(
            stated, used,
            "{flag}: help says {stated}, the fit used {used}"
        );
    }
    // Its spring and damper are the unknowns: no options for them.
    assert!(stated_default(&text, "--spring").is_none(), "{text}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `field --component` lists every component `field` evaluates, the total
/// Lie bracket included.
#[test]
fn field_help_lists_every_component() {
    let text = help(&["field"]);
    let (_, desc) = options(&text)
        .into_iter()
        .find(|(f, _)| f == "--component")
        .unwrap();
    for c in [
        "A_x", "A_y", "A_theta", "dA_x", "dA_y", "dA_theta", "DA_x", "DA_y", "DA_theta", "J_k",
        "dJ_k", "det",
    ] {
        assert!(
            desc.split([' ', ',', '(', ')']).any(|w| w == c),
            "--component does not list {c}: {desc}"
        );
    }
}

/// The robot every command gets without `--links`, `--commanded` or
/// `--link-length` is the one its help states: the runs record it (the
/// simulation summaries, the kinematic orbit JSON), and every command with
/// a robot states the same `--links` default.
#[test]
fn robot_defaults_in_help_are_what_runs_use() {
    let d = std::env::temp_dir().join(format!("snakephase-robot-help-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let read = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let stated = |path: &[&str], flag: &str| {
        stated_default(&help(path), flag)
            .unwrap_or_else(|| panic!("{path:?} {flag} states no default"))
    };
    let links = stated(&["simulate", "kinematic"], "--links");
    for path in leaf_commands() {
        let refs: Vec<&str> = path.iter().map(String::as_str).collect();
        if refs[0] == "serpentine" {
            continue;
        }
        if let Some(v) = stated_default(&help(&refs), "--links") {
            assert_eq!(v, links, "{refs:?} --links");
        }
    }

    let s = d.join("kin.json");
    run_ok(
        bin()
            .args(["simulate", "kinematic", "--gait", "a1=0.3*cos(t)"])
            .args(["--gait", "a2=0.3*sin(t)", "--t-end", "0.5", "--summary"])
            .arg(&s),
    );
    let kin = read(&s);
    assert_eq!(kin["links"].to_string(), links, "{kin}");
    let pair = stated(&["simulate", "kinematic"], "--commanded");
    let recorded: Vec<String> = kin["commanded"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap().trim_start_matches('a').to_string())
        .collect();
    assert_eq!(recorded.join(","), pair, "{kin}");

    let s = d.join("dyn.json");
    run_ok(
        bin()
            .args(["simulate", "dynamic", "--gait", "a1=0.3*cos(t)"])
            .args(["--t-end", "0.5", "--summary"])
            .arg(&s),
    );
    let dynamic = read(&s);
    assert_eq!(dynamic["links"].to_string(), links, "{dynamic}");
    let length: f64 = stated(&["simulate", "dynamic"], "--link-length")
        .parse()
        .unwrap();
    assert_eq!(
        dynamic["parameters"]["link_length"].as_f64(),
        Some(length),
        "{dynamic}"
    );

    let s = d.join("orbit.json");
    run_ok(
        bin()
            .args(["orbit", "kinematic", "--gait", "a1=0.4+0.3*cos(t)"])
            .args([
                "--gait",
                "a2=-0.4+0.3*cos(t+2*pi/3)",
                "--starts",
                "1",
                "--json",
            ])
            .arg(&s),
    );
    let orbit = read(&s);
    assert_eq!(orbit["robot"]["links"].to_string(), links, "{orbit}");
    let _ = std::fs::remove_dir_all(&d);
}
