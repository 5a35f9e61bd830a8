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

/// Each point's result, in order.
type SweepResults = Vec<Result<SweepResult, SimError>>;

/// Runs every point of `sweep` (with a progress bar on a terminal when
/// `progress`) and writes the table to `csv` (a failed point keeps its
/// row) and the figure, drawn along the `Swept` parameter, when asked
/// ([`super::sweep_figure`]; it needs the sweep to keep its trajectories).
/// The path is checked before any work and the file written all or
/// nothing through one [`OutputSet`]; a non-finite cell writes nothing.
///
/// # Errors
/// [`InputError`] for a bad output path; a non-finite cell; I/O failures.
pub(crate) fn run(
    sweep: &Sweep,
    csv: &Path,
    figure: (&FigureFiles, Swept),
    progress: bool,
) -> Result<(SweepResults, Vec<PathBuf>)> {
    let mut set = OutputSet::new();
    set.plan(csv, OutputKind::any("--csv"))
        .map_err(InputError::of)?;
    figure.0.plan(&mut set).map_err(InputError::of)?;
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
    figure.0.stage(&mut set, || {
        super::sweep_figure::sweep_figure(sweep, &results, figure.1, 1200, 900)
    })?;
    let written = set.commit()?;
    Ok((results, written))
}
