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
use snakephase::render::{self, Image};

/// FLIP limits: the mean error over the image and the error at a
/// percentile (unweighted, 0..1).
#[derive(Clone, Copy, Debug)]
pub struct Thresholds {
    /// Largest allowed mean FLIP error.
    pub mean: f32,
    /// Percentile checked, e.g. 0.99.
    pub percentile: f32,
    /// Largest allowed FLIP error at that percentile.
    pub at_percentile: f32,
}

/// The FLIP statistics of `actual` against `reference`: (mean, value at
/// percentile) and the error map as RGB8 (magma).
pub fn flip_stats(reference: &Image, actual: &Image, percentile: f32) -> (f32, f32, Vec<u8>) {
    let rgb = |i: &Image| -> Vec<u8> {
        i.rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    };
    let r = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &rgb(reference));
    let a = nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &rgb(actual));
    let err = nv_flip::flip(r, a, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&err);
    let mean = pool.mean();
    let pct = pool.get_percentile(percentile, false);
    let map = err.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    (mean, pct, map)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn decode(bytes: &[u8]) -> Image {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().expect("golden is a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("golden decodes");
    assert_eq!(
        info.color_type,
        png::ColorType::Rgba,
        "golden must be RGBA8"
    );
    buf.truncate(info.buffer_size());
    Image {
        width: info.width,
        height: info.height,
        rgba: buf,
    }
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
            let rgba: Vec<u8> = map
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect();
            write_png(
                &dir.join(format!("{name}-{backend:?}-difference.png")),
                w,
                h,
                &rgba,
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
