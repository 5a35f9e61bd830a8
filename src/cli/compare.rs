//! `snakephase compare A.png B.png`: the FLIP comparison of the golden
//! tests, so users can golden-test their own figures. Exit 0 within the
//! thresholds, 1 outside, 2 for bad input.

use std::path::PathBuf;

use anyhow::Result;
use snakephase::export::{OutputKind, OutputSet};
use snakephase::render::compare::{self, Thresholds};

use super::usage;

/// Arguments of `snakephase compare`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The reference image (PNG).
    pub(crate) reference: PathBuf,
    /// The image to check against it (PNG, same size).
    pub(crate) actual: PathBuf,
    /// Largest allowed mean FLIP error (0..1) [default: 0.001, the golden tests' limit].
    #[arg(long, value_name = "T")]
    pub(crate) mean: Option<f32>,
    /// Largest allowed FLIP error at the 99.9th percentile (0..1) [default: 0.05].
    #[arg(long, value_name = "T")]
    pub(crate) p999: Option<f32>,
    /// Write the FLIP error map (magma colour map) to this PNG.
    #[arg(long, value_name = "FILE")]
    pub(crate) diff: Option<PathBuf>,
}

fn threshold(name: &str, v: Option<f32>, default: f32) -> Result<f32> {
    match v {
        None => Ok(default),
        Some(t) if t.is_finite() && (0.0..=1.0).contains(&t) => Ok(t),
        Some(t) => Err(usage(format!("--{name} must be in 0..1, got {t}"))),
    }
}

/// The inputs' names in messages.
const REFERENCE: &str = "reference image";
const ACTUAL: &str = "image";

/// The largest PNG file read, bytes.
const MAX_PNG_BYTES: u64 = 256 << 20;

fn read(path: &std::path::Path, what: &'static str) -> Result<snakephase::render::Image> {
    let bytes = snakephase::export::read_input(path, what, MAX_PNG_BYTES).map_err(usage)?;
    compare::decode_png(&bytes, &path.display().to_string()).map_err(usage)
}

/// What a comparison measured.
pub(crate) struct Measured {
    /// The FLIP statistics and error map.
    pub(crate) comparison: compare::Comparison,
    /// The reference image's size (px).
    pub(crate) size: (u32, u32),
}

/// The thresholds of `a`, checked.
///
/// # Errors
/// [`super::UsageError`] for a threshold outside 0..1.
pub(crate) fn limits(a: &Args) -> Result<Thresholds> {
    let defaults = Thresholds::default();
    Ok(Thresholds {
        mean: threshold("mean", a.mean, defaults.mean)?,
        percentile: 0.999,
        at_percentile: threshold("p999", a.p999, defaults.at_percentile)?,
    })
}

/// Reads both images and compares them under `limits`.
///
/// # Errors
/// [`super::UsageError`] for unreadable images or different sizes.
pub(crate) fn measure(a: &Args, limits: Thresholds) -> Result<Measured> {
    let reference = read(&a.reference, REFERENCE)?;
    let actual = read(&a.actual, ACTUAL)?;
    let comparison = compare::compare(&reference, &actual, limits).map_err(usage)?;
    Ok(Measured {
        comparison,
        size: (reference.width, reference.height),
    })
}

/// Runs `snakephase compare`.
///
/// # Errors
/// [`super::UsageError`] for unreadable images, different sizes or bad
/// thresholds; a plain error (exit 1) when the images differ beyond them.
pub(crate) fn run(a: Args) -> Result<()> {
    let limits = limits(&a)?;
    // The inputs are noted first, so a --diff at either is refused here.
    snakephase::export::note_input(&a.reference, REFERENCE);
    snakephase::export::note_input(&a.actual, ACTUAL);
    let mut outputs = OutputSet::new();
    if let Some(p) = &a.diff {
        outputs
            .plan(p, OutputKind::new("--diff", "png"))
            .map_err(usage)?;
    }
    let Measured {
        comparison: c,
        size: (width, height),
    } = measure(&a, limits)?;
    outln!(
        "FLIP mean {:.6} (limit {}), p99.9 {:.6} (limit {}): {}",
        c.mean,
        limits.mean,
        c.at_percentile,
        limits.at_percentile,
        if c.within { "within" } else { "outside" }
    );
    if let Some(p) = &a.diff {
        let png = snakephase::export::encode_png(width, height, &c.difference_rgba, &[])?;
        outputs.stage(p, &png)?;
        outputs.commit()?;
    }
    anyhow::ensure!(
        c.within,
        "{} and {} differ beyond the thresholds",
        a.reference.display(),
        a.actual.display()
    );
    Ok(())
}
