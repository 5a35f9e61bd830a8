//! `snakephase field` as a user runs it: outputs, shapes, and every kind of
//! bad input answered by one error line, exit code 2 and no file written.

use std::path::{Path, PathBuf};

use crate::common::cli::{bin, run_ok};

/// A fresh, empty working folder for one test.
fn workdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "snakephase-cli-field-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files_in(d: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in walk(d) {
        out.push(e.strip_prefix(d).unwrap().display().to_string());
    }
    out
}

fn walk(d: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(d) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                v.extend(walk(&p));
            } else {
                v.push(p);
            }
        }
    }
    v
}

fn npy_header(path: &Path) -> (String, Vec<u64>) {
    let bytes = std::fs::read(path).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let dtype = match npy.header().dtype() {
        npyz::DType::Plain(t) => t.to_string(),
        other => format!("{other:?}"),
    };
    (dtype, npy.shape().to_vec())
}

#[test]
fn bad_input_is_one_line_exit_2_and_writes_nothing() {
    let cases: &[&[&str]] = &[
        &["--links", "2"],
        &["--links", "33"],
        &["--commanded", "1,1"],
        &["--commanded", "1,5"],
        &["--commanded", "x"],
        &["--set", "a1=0.2"],
        &["--set", "a9=0.1"],
        &["--links", "4", "--set", "a3=sin(a1)"],
        &["--links", "4", "--set", "a3=a1+"],
        &["--links", "4", "--set", "a3=a4"],
        &["--range=nan:1"],
        &["--range=1:0"],
        &["--range=abc"],
        &["--range=0:1,2:3,4:5"],
        &["--res", "1"],
        &["--res", "0x5"],
        &["--res", "many"],
        &["--component", "foo"],
        &["--component", "dJ_1"],
        &["--component", "J_7"],
        &["--arctan", "-1"],
        &["--npy-scaled", "s.npy"],
        &["--vmin", "1", "--vmax", "-1"],
        &["--vmax", "nan"],
        &["--res", "4096", "--memory-budget-mib", "1", "--no-tiling"],
        &["--precision", "f64", "--backend", "gl"],
        &["--backend", "metal2"],
        &["--precision", "f16"],
        &["--no-such-flag"],
    ];
    for (k, args) in cases.iter().enumerate() {
        let d = workdir(&format!("bad{k}"));
        let out = bin()
            .current_dir(&d)
            .arg("field")
            .args(*args)
            .args(["--npy", "x.npy", "--png", "x.png"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: stderr {stderr}");
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{args:?}: not one line: {stderr}"
        );
        assert!(stderr.starts_with("error"), "{args:?}: {stderr}");
        assert!(files_in(&d).is_empty(), "{args:?} wrote {:?}", files_in(&d));
    }
}

#[test]
fn npy_shapes_and_dtypes() {
    let d = workdir("npy");
    let run = |extra: &[&str], name: &str| {
        run_ok(
            bin()
                .current_dir(&d)
                .args(["field", "--res", "24x17", "--npy", name])
                .args(extra),
        );
        npy_header(&d.join(name))
    };
    assert_eq!(
        run(&["--cpu"], "cpu.npy"),
        ("<f8".to_string(), vec![17, 24])
    );
    assert_eq!(
        run(&["--cpu", "--component", "A_x"], "vec.npy"),
        ("<f8".to_string(), vec![17, 24, 2])
    );
    assert_eq!(
        run(&["--backend", "gl"], "gl.npy"),
        ("<f4".to_string(), vec![17, 24])
    );
    assert_eq!(
        run(&["--backend", "vulkan", "--precision", "f64"], "f64.npy"),
        ("<f8".to_string(), vec![17, 24])
    );
}

#[test]
fn default_output_goes_to_out() {
    let d = workdir("default");
    run_ok(
        bin()
            .current_dir(&d)
            .args(["field", "--res", "16", "--cpu"]),
    );
    let mut f = files_in(&d);
    f.sort();
    assert_eq!(
        f,
        vec![
            "out/field_dA_x.json".to_string(),
            "out/field_dA_x.npy".to_string(),
            "out/field_dA_x.png".to_string(),
            "out/field_dA_x_mask.npy".to_string(),
        ]
    );
}

/// `--npy` stores the values even with `--arctan`, `--npy-scaled` the
/// display values; the mask says which points are valid (masked values are
/// 0, never NaN) and the sidecar rebuilds the axes.
#[test]
fn npy_stores_values_with_mask_and_sidecar() {
    let d = workdir("honest");
    run_ok(bin().current_dir(&d).args([
        "field",
        "--cpu",
        "--res",
        "21x11",
        "--range=-2:2,-1:1",
        "--arctan",
        "5",
        "--npy",
        "v.npy",
        "--npy-scaled",
        "s.npy",
    ]));
    let read = |n: &str| -> Vec<f64> {
        let bytes = std::fs::read(d.join(n)).unwrap();
        npyz::NpyFile::new(&bytes[..])
            .unwrap()
            .into_vec::<f64>()
            .unwrap()
    };
    let (v, s) = (read("v.npy"), read("s.npy"));
    let mask_bytes = std::fs::read(d.join("v_mask.npy")).unwrap();
    let mask_file = npyz::NpyFile::new(&mask_bytes[..]).unwrap();
    assert_eq!(mask_file.shape(), &[11, 21]);
    let mask: Vec<u8> = mask_file.into_vec::<u8>().unwrap();
    assert!(
        mask.contains(&0),
        "the singular line α1 = α2 crosses the grid"
    );
    assert!(mask.contains(&1));
    let mut larger = 0;
    for ((a, b), m) in v.iter().zip(&s).zip(&mask) {
        assert!(a.is_finite() && b.is_finite());
        if *m == 0 {
            assert_eq!(*a, 0.0);
        } else {
            assert!(((5.0 * a).atan() / 5.0 - b).abs() < 1e-12, "{a} {b}");
            larger += usize::from(a.abs() > b.abs() + 1e-9);
        }
    }
    assert!(larger > 0, "the values are not the scaled ones");
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("v.json")).unwrap()).unwrap();
    assert_eq!(side["x"]["n"], 21);
    assert_eq!(side["y"]["lo"], -1.0);
    assert_eq!(side["y"]["hi"], 1.0);
    assert_eq!(side["commanded"][1], "a2");
    assert_eq!(side["component"], "dA_x");
    assert_eq!(side["mask"], "v_mask.npy");
    assert!(side["scaling"].is_null());
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("s.json")).unwrap()).unwrap();
    assert_eq!(side["scaling"]["k"], 5.0);
}

#[test]
fn gpu_and_cpu_npy_agree_through_the_cli() {
    let d = workdir("agree");
    for (name, extra) in [
        ("c.npy", vec!["--cpu"]),
        ("g.npy", vec!["--backend", "vulkan", "--precision", "f64"]),
    ] {
        run_ok(
            bin()
                .current_dir(&d)
                .args([
                    "field", "--links", "5", "--set", "a3=0.3", "--set", "a4=-0.2", "--res", "20",
                ])
                .args(["--component", "dA_theta", "--npy", name])
                .args(extra),
        );
    }
    let read = |n: &str| -> Vec<f64> {
        let bytes = std::fs::read(d.join(n)).unwrap();
        npyz::NpyFile::new(&bytes[..])
            .unwrap()
            .into_vec::<f64>()
            .unwrap()
    };
    let (c, g) = (read("c.npy"), read("g.npy"));
    assert_eq!(c.len(), 400);
    let scale = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (a, b) in c.iter().zip(&g) {
        assert!((a - b).abs() <= 1e-9 * scale, "{a} vs {b}");
        assert!(a.is_finite() && b.is_finite());
    }
}
