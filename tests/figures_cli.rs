//! `snakephase figures` as a user runs it: a bad id is one error line, exit
//! code 2 and nothing written; a good id writes its PNG, its data and the
//! gallery, and the summary table names the claim status.

use std::path::PathBuf;

use crate::common::cli::bin;

fn workdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "snakephase-cli-figures-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_input_is_one_line_exit_2_and_writes_nothing() {
    let d = workdir("bad");
    let out_dir = d.join("figs");
    let cases: [&[&str]; 8] = [
        &["figures", "fig99"],
        &["figures", "fig04", "nope"],
        &["figures"],
        &["figures", "fig04", "--res", "3"],
        &["figures", "fig04", "--scale", "nan"],
        &["figures", "fig04", "--backend", "metal"],
        &["figures", "fig04", "--dpi", "5"],
        &["figures", "fig04", "--width-in", "0"],
    ];
    for args in cases {
        let o = bin()
            .args(args)
            .arg("--out-dir")
            .arg(&out_dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error:"), "{args:?}: {err}");
        assert!(!out_dir.exists(), "{args:?} wrote {}", out_dir.display());
    }
}

#[test]
fn one_figure_writes_png_data_and_gallery() {
    let d = workdir("fig04");
    let o = bin()
        .args([
            "figures", "fig04", "--res", "48", "--scale", "0.5", "--quick",
        ])
        .args(["--width-in", "4", "--height-in", "3", "--dpi", "50"])
        .args(["--backend", "vulkan", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(d.join("fig04.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // 4 × 3 in at 50 dpi: the IHDR width and height (big endian).
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    assert_eq!((be(&png[16..20]), be(&png[20..24])), (200, 150));
    let csv = std::fs::read_to_string(d.join("fig04_dA_x.csv")).unwrap();
    assert!(csv.starts_with("a1,a2,dA_x\n"), "{csv:.40}");
    assert!(csv.lines().count() > 48 * 40, "too few rows");
    assert!(d.join("fig04_dA_theta.csv").exists());
    let html = std::fs::read_to_string(d.join("index.html")).unwrap();
    assert!(html.contains("<img src=\"fig04.png\""), "{html:.300}");
    assert!(html.contains("dA<sub>x</sub> &gt; 0 everywhere"), "{html}");
    assert!(
        html.contains("<a href=\"#fig04\">fig04</a>"),
        "no summary link"
    );
    assert!(html.contains("snakephase figures fig04 --res 48 --scale 0.5 --quick --backend vulkan"));
    assert!(
        html.contains("<td>adapter</td><td>lavapipe (Vulkan)</td>"),
        "{html}"
    );
    assert!(html.contains("PASS"));
    assert!(
        stdout.contains("fig04") && stdout.contains("ok"),
        "{stdout}"
    );
    // No temporary files are left behind by the atomic writes.
    for e in std::fs::read_dir(&d).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.ends_with(".tmp"), "left {n}");
    }
}

/// Runs `figures <id> --quick --strict` into a fresh folder; returns the
/// exit code, stdout and stderr.
fn strict_run(id: &str) -> (Option<i32>, String, String) {
    let d = workdir(&format!("strict-{id}"));
    let o = bin()
        .args(["figures", id, "--res", "32", "--scale", "0.25", "--quick"])
        .args(["--strict", "--backend", "vulkan", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn strict_exits_0_when_every_claim_holds_and_1_when_one_fails() {
    let (code, stdout, stderr) = strict_run("fig04");
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("dax-positive"), "{stdout}");
    // fig20's displacement trend is on the known-failing list of the golden test.
    let (code, stdout, stderr) = strict_run("fig20");
    assert_eq!(code, Some(1), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("displacement-grows") && stdout.contains("FAIL"),
        "{stdout}"
    );
    assert!(stderr.contains("--strict"), "{stderr}");
    // The table still names every claim, its columns aligned on the ids.
    let header = stdout.lines().next().unwrap_or_default();
    let row = stdout
        .lines()
        .find(|l| l.contains("displacement-grows"))
        .unwrap_or_default();
    assert_eq!(header.find("status"), row.find("FAIL"), "{stdout}");
}
