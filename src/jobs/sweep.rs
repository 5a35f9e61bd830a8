//! Amplitude and frequency sweeps of the dynamic model (Table 1, Figs
//! 20–22): every point in parallel, the table written as CSV, and its
//! figure.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};

use anyhow::Result;

use super::figure_files::FigureFiles;
use super::sweep_figure::Swept;
use super::InputError;
use snakephase::analysis::sweep::{self, Sweep, SweepResult};
use snakephase::export::{OutputKind, OutputSet};
use snakephase::sim::SimError;

/// What a sweep draws: its figure, its animation, along which parameter.
#[derive(Debug, Clone)]
pub(crate) struct SweepDrawing {
    /// The figure's PNG and SVG ([`super::sweep_figure::sweep_figure`]).
    pub(crate) figure: FigureFiles,
    /// The animation ([`super::sweep_figure::sweep_animation`]), if any.
    pub(crate) gif: Option<PathBuf>,
    /// The swept parameter.
    pub(crate) swept: Swept,
}

/// Each point's result, in order.
type SweepResults = Vec<Result<SweepResult, SimError>>;

/// Runs every point of `sweep` (with a progress bar on a terminal when
/// `progress`) and writes the table to `csv` (a failed point keeps its
/// row) and what `drawing` asks ([`super::sweep_figure`]; it needs the
/// sweep to keep its trajectories).
/// The path is checked before any work and the file written all or
/// nothing through one [`OutputSet`]; a non-finite cell writes nothing.
///
/// # Errors
/// [`InputError`] for a bad output path; a non-finite cell; I/O failures.
pub(crate) fn run(
    sweep: &Sweep,
    csv: &Path,
    drawing: &SweepDrawing,
    progress: bool,
) -> Result<(SweepResults, Vec<PathBuf>)> {
    let mut set = OutputSet::new();
    set.plan(csv, OutputKind::any("--csv"))
        .map_err(InputError::of)?;
    drawing.figure.plan(&mut set).map_err(InputError::of)?;
    if let Some(p) = &drawing.gif {
        set.plan(p, OutputKind::new("--gif", "gif"))
            .map_err(InputError::of)?;
    }
    let bar = if progress && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(sweep.points.len() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} ({eta} left)")
        {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let results = sweep::run(sweep, &|| bar.inc(1));
    bar.finish_and_clear();
    set.stage(csv, sweep::csv_text(&sweep.points, &results).as_bytes())?;
    drawing.figure.stage(&mut set, || {
        super::sweep_figure::sweep_figure(sweep, &results, drawing.swept, 1200, 900)
    })?;
    if let Some(p) = &drawing.gif {
        let ctx = snakephase::gpu::Context::new(drawing.figure.backend)?;
        let bytes = super::sweep_figure::sweep_animation(
            sweep,
            &results,
            drawing.swept,
            &ctx,
            snakephase::plots::run_figure::GIF_SIZE,
        )?;
        set.stage(p, &bytes)?;
    }
    let written = set.commit()?;
    Ok((results, written))
}
