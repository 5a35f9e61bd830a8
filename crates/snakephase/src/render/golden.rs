//! Golden-image regression checks of figures, as this project's own tests
//! run them and as a downstream study can run them on its figures: a
//! figure is rendered on each given backend and compared with a stored
//! golden PNG by NVIDIA FLIP ([`super::compare`], the `nv-flip` crate, as
//! wgpu's own image tests do).
//!
//! - A missing golden is an error, never a pass.
//! - With `SNAKEPHASE_UPDATE_GOLDEN=1` in the environment the golden is
//!   (re)written from the first backend's render before the comparison.
//! - On a mismatch `<out>/<name>-<backend>-actual.png` and
//!   `<out>/<name>-<backend>-difference.png` (the FLIP error map, magma)
//!   are written for a reviewer to open.

use std::path::{Path, PathBuf};

use super::compare::{self, Thresholds};
use crate::export;
use crate::figure::Figure;
use crate::gpu::{Backend, Context};

/// Where goldens live and where a failed check writes what it saw.
#[derive(Clone, Debug)]
pub struct GoldenDirs {
    /// The folder of `<name>.png` goldens.
    pub golden: PathBuf,
    /// The folder for the actual and difference images of a mismatch.
    pub out: PathBuf,
}

/// What one backend's render measured against the golden.
#[derive(Clone, Debug, PartialEq)]
pub struct GoldenResult {
    /// The backend rendered on.
    pub backend: Backend,
    /// The adapter's name.
    pub adapter: String,
    /// Mean FLIP error.
    pub mean: f32,
    /// FLIP error at the thresholds' percentile.
    pub at_percentile: f32,
}

/// Renders `figure` on each of `backends` and compares it with the golden
/// `name`. Returns every backend's FLIP values when all are within
/// `limits`.
///
/// # Errors
/// A message naming every failure: a missing golden (the actual image is
/// written to `dirs.out`), a size that differs, FLIP values over `limits`
/// (actual and difference written), or a backend that cannot render.
pub fn check(
    dirs: &GoldenDirs,
    name: &str,
    figure: &Figure,
    backends: &[Backend],
    limits: Thresholds,
) -> Result<Vec<GoldenResult>, String> {
    let (w, h) = figure.pixel_size();
    let golden_path = dirs.golden.join(format!("{name}.png"));
    let update = std::env::var("SNAKEPHASE_UPDATE_GOLDEN").is_ok_and(|v| v == "1");
    let mut results = Vec::new();
    let mut failures = Vec::new();
    for (k, &backend) in backends.iter().enumerate() {
        let ctx = Context::new(backend).map_err(|e| format!("no {backend:?} adapter: {e}"))?;
        let img = super::render_rgba(&ctx, figure).map_err(|e| e.to_string())?;
        if k == 0 && update {
            let bytes = super::encode(figure, &img).map_err(|e| e.to_string())?;
            export::write_atomic(&golden_path, &bytes).map_err(|e| e.to_string())?;
        }
        let actual = dirs.out.join(format!("{name}-{backend:?}-actual.png"));
        let Ok(bytes) = std::fs::read(&golden_path) else {
            write_png(&actual, w, h, &img.rgba)?;
            return Err(format!(
                "missing golden {} (actual written to {}; SNAKEPHASE_UPDATE_GOLDEN=1 creates it)",
                golden_path.display(),
                actual.display()
            ));
        };
        let golden = compare::decode_png(&bytes, &golden_path.display().to_string())
            .map_err(|e| e.to_string())?;
        if (golden.width, golden.height) != (w, h) {
            failures.push(format!(
                "{backend:?}: size {w}x{h} differs from the golden's {}x{}",
                golden.width, golden.height
            ));
            continue;
        }
        let c = compare::compare(&golden, &img, limits).map_err(|e| e.to_string())?;
        results.push(GoldenResult {
            backend,
            adapter: ctx.info.name.clone(),
            mean: c.mean,
            at_percentile: c.at_percentile,
        });
        if c.mean > limits.mean || c.at_percentile > limits.at_percentile {
            write_png(&actual, w, h, &img.rgba)?;
            let diff = dirs.out.join(format!("{name}-{backend:?}-difference.png"));
            write_png(&diff, w, h, &c.difference_rgba)?;
            failures.push(format!(
                "{backend:?}: FLIP mean {:.5} (limit {}), p{} {:.5} (limit {}); see {}",
                c.mean,
                limits.mean,
                limits.percentile * 100.0,
                c.at_percentile,
                limits.at_percentile,
                actual.display()
            ));
        }
    }
    if failures.is_empty() {
        Ok(results)
    } else {
        Err(format!("golden {name}: {}", failures.join("; ")))
    }
}

fn write_png(path: &Path, w: u32, h: u32, rgba: &[u8]) -> Result<(), String> {
    let bytes = export::encode_png(w, h, rgba, &[]).map_err(|e| e.to_string())?;
    export::write_atomic(path, &bytes).map_err(|e| e.to_string())
}
