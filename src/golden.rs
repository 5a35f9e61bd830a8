//! The golden images of the application's unit tests (the figure
//! catalogue's, the commands' own figures): `tests/golden/<name>.png`,
//! rendered on lavapipe and llvmpipe and compared by FLIP
//! ([`snakephase::render::golden`]).

use std::path::PathBuf;

use snakephase::figure::Figure;
use snakephase::gpu::Backend;
use snakephase::render::compare::Thresholds;
use snakephase::render::golden::{self, GoldenDirs};

/// Renders `figure` on lavapipe and llvmpipe and compares both with the
/// golden `tests/golden/<name>.png`; panics with every failure.
pub(crate) fn check(name: &str, figure: &Figure, limits: Thresholds) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dirs = GoldenDirs {
        golden: root.join("tests/golden"),
        out: root.join("out"),
    };
    if let Err(e) = golden::check(&dirs, name, figure, &[Backend::Vulkan, Backend::Gl], limits) {
        panic!("{e}");
    }
}

/// The render goldens' limits (`tests/render_golden.rs`: lavapipe
/// reproduces its goldens exactly, llvmpipe differs by mean ≤ 1e-5 and
/// p99.9 ≤ 2.2e-3 in heat-map arithmetic; ≥ 10× headroom, well below the
/// mean 0.0156 / p99.9 0.98 of a missing gait loop).
pub(crate) const LIMITS: Thresholds = Thresholds {
    mean: 0.001,
    percentile: 0.999,
    at_percentile: 0.05,
};
