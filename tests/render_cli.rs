//! `snakephase field` as a user runs it: multi-panel figures with contours,
//! loops, quivers, SVG and timing; bad figure options are one-line errors
//! with exit code 2 and no file written.

use crate::common::cli::{bin_lavapipe as bin, run_ok};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-render-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let r = dec.read_info().unwrap();
    (r.info().width, r.info().height)
}

#[test]
fn two_components_make_one_two_panel_figure_with_svg_and_timing() {
    let png = tmp("fig4.png");
    let svg = tmp("fig4.svg");
    let out = run_ok(
        bin()
            .args([
                "field",
                "--links",
                "3",
                "--commanded",
                "1,2",
                "--component",
                "dA_x,dA_theta",
                "--range=-2.5:2.5",
                "--res",
                "64",
                "--arctan",
                "10",
                "--contours",
                "7",
                "--loop",
                "0.3,1,-0.3,1,pi/2",
                "--timing",
                "--backend",
                "vulkan",
                "--png",
            ])
            .arg(&png)
            .arg("--svg")
            .arg(&svg),
    );
    assert_eq!(png_size(&png), (1100, 470));
    let text = String::from_utf8_lossy(&out.stderr);
    for stage in ["adapter init", "compute", "render", "readback", "encode"] {
        assert!(text.contains(stage), "--timing lacks {stage}: {text}");
    }
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(
        s.contains(">dA</tspan>") && s.contains(">θ</tspan>"),
        "titles dA_x and dA_θ"
    );
    assert!(s.matches("<image").count() >= 2);
    // The SVG names the adapter that computed and drew the figure.
    let meta = &s[s.find("<metadata>").unwrap()..s.find("</metadata>").unwrap()];
    assert!(
        meta.contains("adapter") && meta.contains("(Vulkan)"),
        "{meta}"
    );
}

#[test]
fn scale_two_on_gl_and_quiver() {
    let png = tmp("quiver.png");
    run_ok(
        bin()
            .args([
                "field",
                "--component",
                "A_x",
                "--res",
                "48",
                "--quiver",
                "--scale",
                "2",
                "--backend",
                "gl",
                "--png",
            ])
            .arg(&png),
    );
    assert_eq!(png_size(&png), (1100, 940));
}

#[test]
fn cpu_engine_still_renders_the_figure() {
    let png = tmp("cpu.png");
    run_ok(
        bin()
            .args([
                "field",
                "--cpu",
                "--res",
                "32",
                "--backend",
                "vulkan",
                "--colormap",
                "magma",
                "--png",
            ])
            .arg(&png),
    );
    assert_eq!(png_size(&png), (550, 470));
}

#[test]
fn bad_figure_options_are_usage_errors() {
    for (args, needle) in [
        (vec!["--loop", "1,2,3"], "--loop"),
        (vec!["--loop", "0,1,0,1,foo"], "--loop"),
        (vec!["--colormap", "rainbowz"], "unknown colormap"),
        (vec!["--quiver"], "--quiver"),
        (vec!["--scale", "0"], "--scale"),
        (vec!["--scale", "100"], "--scale"),
    ] {
        let png = tmp("never.png");
        let out = bin()
            .args(["field", "--res", "16", "--png"])
            .arg(&png)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error:") && err.contains(needle),
            "{args:?}: {err}"
        );
        assert!(!png.exists(), "{args:?} wrote a file");
    }
}
