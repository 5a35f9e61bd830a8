//! Amplitude and frequency sweeps of the dynamic model (Table 1, Figs
//! 20–22): every point in parallel, the table written as CSV.

use std::path::Path;

use anyhow::Result;

use crate::analysis::sweep::{self, Sweep, SweepResult};
use crate::export;
use crate::sim::SimError;

/// Runs every point of `sweep` (with a progress bar on a terminal when
/// `progress`) and writes the table to `csv`; a failed point keeps its row.
///
/// # Errors
/// I/O failures.
pub fn run(
    sweep: &Sweep,
    csv: &Path,
    progress: bool,
) -> Result<Vec<Result<SweepResult, SimError>>> {
    let results = sweep::run(sweep, progress);
    export::write_atomic(csv, sweep::csv_text(&sweep.points, &results).as_bytes())?;
    Ok(results)
}
