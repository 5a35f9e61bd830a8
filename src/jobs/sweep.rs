//! Amplitude and frequency sweeps of the dynamic model (Table 1, Figs
//! 20–22): every point in parallel, the table written as CSV.

use std::path::Path;

use anyhow::Result;

use super::InputError;
use crate::analysis::sweep::{self, Sweep, SweepResult};
use crate::export::{OutputKind, OutputSet};
use crate::sim::SimError;

/// Runs every point of `sweep` (with a progress bar on a terminal when
/// `progress`) and writes the table to `csv`; a failed point keeps its row.
/// The path is checked before any work and the file written all or
/// nothing through one [`OutputSet`]; a non-finite cell writes nothing.
///
/// # Errors
/// [`InputError`] for a bad output path; a non-finite cell; I/O failures.
pub fn run(
    sweep: &Sweep,
    csv: &Path,
    progress: bool,
) -> Result<Vec<Result<SweepResult, SimError>>> {
    let mut set = OutputSet::new();
    set.plan(csv, OutputKind::any("--csv"))
        .map_err(InputError::of)?;
    let results = sweep::run(sweep, progress);
    set.stage(csv, sweep::csv_text(&sweep.points, &results).as_bytes())?;
    set.commit()?;
    Ok(results)
}
