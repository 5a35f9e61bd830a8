//! The figure catalogue (issue 6): one function per simulated figure of the
//! paper (Dear et al., IJRR 2020, Figs 4–24) and the serpentine supplement.
//! Each [`Entry::build`] computes its data, lays out a [`crate::figure::Figure`],
//! writes a caption (what is shown, the parameters, and the paper's claim) and
//! checks the claim numerically into a [`Claim`]. A claim that fails is
//! reported with `passed = false`, never hidden and never an `Err`; `Err` is for
//! real failures (GPU errors, a solver that could not run).
//!
//! This module owns the framework ([`Options`], [`Env`], [`FigureOutput`],
//! [`catalogue`]); `cli::figures` owns writing PNGs, data and the gallery.

use crate::figure::Figure;

pub mod fig06;
pub mod simkit;

/// Size and quality knobs shared by every figure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Field grid points per axis for shape-space height maps (default 256).
    pub res: usize,
    /// Output pixel scale: the PNG is `width × scale` by `height × scale` (default 1).
    pub scale: f32,
    /// Reduced sizes and durations, for golden tests.
    pub quick: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            res: 256,
            scale: 1.0,
            quick: false,
        }
    }
}

/// What a figure builds with: one GPU context for both compute (field
/// passes) and rendering.
pub struct Env<'a> {
    /// The headless device/queue.
    pub ctx: &'a crate::gpu::Context,
}

/// One claim of the paper and what the figure measured for it.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// The paper's claim, in words.
    pub statement: String,
    /// What was measured (numbers, with tolerances).
    pub measured: String,
    /// Whether the measurement supports the claim.
    pub passed: bool,
}

/// A data file written beside the figure's PNG (CSV or .npy bytes).
#[derive(Clone, Debug, PartialEq)]
pub struct DataFile {
    /// File name, e.g. `"fig06_lag.csv"` (no directory).
    pub name: String,
    /// File contents.
    pub bytes: Vec<u8>,
}

/// Everything one figure produces.
pub struct FigureOutput {
    /// The figure to render.
    pub figure: Figure,
    /// Caption: what is shown, parameters (which were chosen), the claim.
    pub caption: String,
    /// Parameters as (name, value) for the gallery.
    pub params: Vec<(String, String)>,
    /// The paper's claims, checked.
    pub claims: Vec<Claim>,
    /// Data files to write beside the PNG.
    pub data: Vec<DataFile>,
}

/// A figure builder.
pub type BuildFn = fn(&Env, &Options) -> anyhow::Result<FigureOutput>;

/// One catalogue entry.
#[derive(Clone, Copy)]
pub struct Entry {
    /// Id as the CLI takes it (`fig04`, `supp-fig1`).
    pub id: &'static str,
    /// Short title for the gallery and summary table.
    pub title: &'static str,
    /// The builder.
    pub build: BuildFn,
}

/// Every figure, in paper order (supplement last); one line per figure.
#[must_use]
pub fn catalogue() -> Vec<Entry> {
    let mut v: Vec<Entry> = Vec::new();
    v.push(Entry { id: "fig06", title: "Lag locks, lead oscillates", build: fig06::build });
    v.sort_by_key(|e| order_key(e.id));
    v
}

/// Sort key for paper order: `figNN` by number, `supp-figN` after them.
fn order_key(id: &str) -> (u32, u32) {
    let num = |s: &str| s.parse::<u32>().unwrap_or(u32::MAX);
    if let Some(n) = id.strip_prefix("supp-fig") {
        (1, num(n))
    } else if let Some(n) = id.strip_prefix("fig") {
        (0, num(n))
    } else {
        (2, 0)
    }
}

/// Looks an id up in the catalogue.
#[must_use]
pub fn find(id: &str) -> Option<Entry> {
    catalogue().into_iter().find(|e| e.id == id)
}

/// Formats a claim check `value` against a bound for the `measured` text.
#[must_use]
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}
