//! `snakephase compare` (the golden tests' FLIP check as a command) and
//! `snakephase info` (adapters per backend).

#[path = "common/cli.rs"]
mod cli;

use cli::{assert_usage_error, bin, run_ok};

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
