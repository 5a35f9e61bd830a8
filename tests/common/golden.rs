//! Golden images of the tests: `tests/golden/<name>.png`, at most 512 px
//! per side, rendered on lavapipe (Vulkan); every check renders the figure
//! on lavapipe and on llvmpipe (GL) and compares both with the golden
//! ([`snakephase::render::golden`]: a missing golden fails,
//! `SNAKEPHASE_UPDATE_GOLDEN=1` rewrites, a mismatch writes
//! `out/<name>-<backend>-{actual,difference}.png`).

use std::path::PathBuf;

use snakephase::figure::Figure;
use snakephase::gpu::{Backend, Context};
use snakephase::render::golden::{self, GoldenDirs};
use snakephase::render::{compare, Image};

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

/// A context on `backend`, or a panic naming what is missing.
pub fn context(backend: Backend) -> Context {
    Context::new(backend).unwrap_or_else(|e| panic!("no {backend:?} adapter: {e}"))
}

/// Renders `figure` on lavapipe and llvmpipe and compares both with the
/// golden `name`; panics with every failure. Returns the (mean,
/// percentile) FLIP values per backend.
pub fn check(name: &str, figure: &Figure, limits: Thresholds) -> Vec<(Backend, f32, f32)> {
    let (w, h) = figure.pixel_size();
    assert!(
        w <= 512 && h <= 512,
        "goldens are at most 512 px per side, {name} is {w}x{h}"
    );
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dirs = GoldenDirs {
        golden: root.join("tests/golden"),
        out: root.join("out"),
    };
    let results = golden::check(&dirs, name, figure, &[Backend::Vulkan, Backend::Gl], limits)
        .unwrap_or_else(|e| panic!("{e}"));
    for r in &results {
        eprintln!(
            "{name} on {:?} ({}): FLIP mean {:.5}, p{} {:.5}",
            r.backend,
            r.adapter,
            r.mean,
            limits.percentile * 100.0,
            r.at_percentile
        );
    }
    results
        .into_iter()
        .map(|r| (r.backend, r.mean, r.at_percentile))
        .collect()
}
