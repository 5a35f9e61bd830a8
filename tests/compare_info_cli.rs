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
    let out = cli::bin_lavapipe()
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
