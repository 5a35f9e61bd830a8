//! Golden-image comparison with NVIDIA FLIP (the `nv-flip` crate, as wgpu's
//! own image tests do). A golden is `tests/golden/<name>.png`, at most 512
//! px per side, rendered on lavapipe (Vulkan); every test renders the same
//! figure on lavapipe and on llvmpipe (GL) and compares both with it.
//!
//! - A missing golden fails (`SNAKEPHASE_UPDATE_GOLDEN=1` writes it).
//! - `SNAKEPHASE_UPDATE_GOLDEN=1` rewrites goldens from the Vulkan render.
//! - On failure `out/<name>-<backend>-actual.png` and
//!   `out/<name>-<backend>-difference.png` (FLIP error, magma) are written.

#![allow(dead_code)]

use std::path::PathBuf;

use snakephase::figure::Figure;
use snakephase::gpu::{Backend, Context};
use snakephase::render::{self, compare, Image};

pub use snakephase::render::compare::Thresholds;

/// The FLIP statistics of `actual` against `reference`: (mean, value at
/// percentile) and the error map as RGBA8 (magma).
pub fn flip_stats(reference: &Image, actual: &Image, percentile: f32) -> (f32, f32, Vec<u8>) {
    let limits = Thresholds {
        percentile,
        ..Thresholds::default()
    };
    let c = compare::compare(reference, actual, limits).expect("same size");
    (c.mean, c.at_percentile, c.difference_rgba)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn decode(bytes: &[u8]) -> Image {
    compare::decode_png(bytes, "golden").expect("golden is a PNG")
}

fn write_png(path: &std::path::Path, w: u32, h: u32, rgba: &[u8]) {
    let bytes = snakephase::export::encode_png(w, h, rgba, &[]).expect("encode");
    snakephase::export::write_atomic(path, &bytes).expect("write");
}

/// A context on `backend`, or a panic naming what is missing.
pub fn context(backend: Backend) -> Context {
    Context::new(backend).unwrap_or_else(|e| panic!("no {backend:?} adapter: {e}"))
}

/// Renders `figure` on lavapipe and llvmpipe and compares both with the
/// golden `name`. Returns the (mean, percentile) FLIP values per backend.
pub fn check(name: &str, figure: &Figure, limits: Thresholds) -> Vec<(Backend, f32, f32)> {
    let (w, h) = figure.pixel_size();
    assert!(
        w <= 512 && h <= 512,
        "goldens are at most 512 px per side, {name} is {w}x{h}"
    );
    let golden_path = root().join("tests/golden").join(format!("{name}.png"));
    let update = std::env::var("SNAKEPHASE_UPDATE_GOLDEN").is_ok_and(|v| v == "1");
    let mut results = Vec::new();
    let mut failures = Vec::new();
    for backend in [Backend::Vulkan, Backend::Gl] {
        let ctx = context(backend);
        let img = render::render_rgba(&ctx, figure).expect("render");
        assert_eq!((img.width, img.height), (w, h));
        if backend == Backend::Vulkan && update {
            let bytes = render::encode(figure, &img).expect("encode");
            snakephase::export::write_atomic(&golden_path, &bytes).expect("write golden");
        }
        let Ok(bytes) = std::fs::read(&golden_path) else {
            let out = root()
                .join("out")
                .join(format!("{name}-{backend:?}-actual.png"));
            write_png(&out, w, h, &img.rgba);
            panic!(
                "missing golden {} (actual written to {}; run with SNAKEPHASE_UPDATE_GOLDEN=1 to create it)",
                golden_path.display(),
                out.display()
            );
        };
        let golden = decode(&bytes);
        if (golden.width, golden.height) != (w, h) {
            failures.push(format!(
                "{backend:?}: size {w}x{h} differs from golden {}x{}",
                golden.width, golden.height
            ));
            continue;
        }
        let (mean, pct, map) = flip_stats(&golden, &img, limits.percentile);
        eprintln!(
            "{name} on {backend:?} ({}): FLIP mean {mean:.5}, p{} {pct:.5}",
            ctx.info.name,
            limits.percentile * 100.0
        );
        results.push((backend, mean, pct));
        if mean > limits.mean || pct > limits.at_percentile {
            let dir = root().join("out");
            write_png(
                &dir.join(format!("{name}-{backend:?}-actual.png")),
                w,
                h,
                &img.rgba,
            );
            write_png(
                &dir.join(format!("{name}-{backend:?}-difference.png")),
                w,
                h,
                &map,
            );
            failures.push(format!(
                "{backend:?}: FLIP mean {mean:.5} (limit {}), p{} {pct:.5} (limit {}); see out/{name}-{backend:?}-*.png",
                limits.mean,
                limits.percentile * 100.0,
                limits.at_percentile
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "golden {name}: {}",
        failures.join("; ")
    );
    results
}
