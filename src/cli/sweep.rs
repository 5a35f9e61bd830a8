//! `snakephase sweep amplitude|frequency`: parameter sweeps of the dynamic
//! model (Table 1, Figs 20–22), each run to its steady state, in parallel,
//! to CSV. Arguments become a
//! checked [`snakephase::analysis::sweep::Sweep`] before any work.

use anyhow::Result;

use snakephase::analysis::sweep::{self, PointStatus, Sweep, SweepPoint};
use snakephase::sim::integrator::Options;

use crate::jobs::sweep::SweepDrawing;
use crate::jobs::sweep_figure::Swept;

use super::common_args::{CsvOut, FigureArgs, GifOut, TimingArgs};
use super::parse::with_default;
use super::robot_args::{DynamicRobotArgs, LinksArg};
use super::usage;

/// Default input frequency of an amplitude sweep, Hz.
const FREQUENCY_HZ: f64 = 0.3;
/// Default input amplitude of a frequency sweep, degrees.
const AMPLITUDE_DEG: f64 = 55.0;

/// Arguments of `snakephase sweep`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Which parameter to sweep.
    #[command(subcommand)]
    pub(crate) kind: Kind,
}

/// The sweeps.
#[derive(Debug, clap::Subcommand)]
#[command(defer = true)]
pub(crate) enum Kind {
    /// Sweep the input amplitude at a fixed frequency (Fig 20, Table 1 top).
    Amplitude {
        /// Amplitudes B1 in degrees (balance and orbit take rad): `a,b,c` or
        /// `FROM:TO:COUNT` (inclusive).
        #[arg(long, allow_hyphen_values = true)]
        amplitudes_deg: String,
        #[arg(long, help = with_default("Input frequency f, Hz (ω = 2πf rad/s, as balance and orbit take it)", FREQUENCY_HZ))]
        frequency_hz: Option<f64>,
        /// Common options.
        #[command(flatten)]
        common: Common,
    },
    /// Sweep the input frequency at a fixed amplitude (Fig 21, Table 1 bottom).
    Frequency {
        /// Frequencies f in Hz (ω = 2πf rad/s, as balance and orbit take it):
        /// `a,b,c` or `FROM:TO:COUNT` (inclusive).
        #[arg(long)]
        frequencies_hz: String,
        #[arg(long, allow_hyphen_values = true, help = with_default("Input amplitude B1, degrees", AMPLITUDE_DEG))]
        amplitude_deg: Option<f64>,
        /// Common options.
        #[command(flatten)]
        common: Common,
    },
}

/// Options shared by both sweeps.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("csv", |a| a.required(true)),
    mut_arg("png", |a| a.help("Figure (.png): each run's steady loop in the (a1, a2) plane and \
        its last 10 periods of link 1's path, the lag of a2 and the displacement per steady \
        cycle against the swept parameter")),
    mut_arg("gif", |a| a.help("Animation (.gif): run after run, the robot over its last period \
        beside the steady loops, 24 frames a run")),
)]
pub(crate) struct Common {
    /// Number of links.
    #[command(flatten)]
    pub(crate) links: LinksArg,
    /// Input offset, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) offset_deg: f64,
    /// Most input periods per run: a run stops earlier once steady; a run
    /// that hits the cap is reported as `not_settled`.
    #[arg(long, alias = "cycles", default_value_t = sweep::MAX_CYCLES)]
    pub(crate) max_cycles: usize,
    /// Steady when the passive joint angles and rates change by less than
    /// this over one period (rad, rad/s).
    #[arg(long, default_value_t = sweep::STEADY_TOL)]
    pub(crate) steady_tol: f64,
    /// Robot parameters.
    #[command(flatten)]
    pub(crate) robot: DynamicRobotArgs,
    /// Relative tolerance of the integrator.
    #[arg(long, default_value = "1e-8")]
    pub(crate) rtol: f64,
    /// CSV output (required).
    #[command(flatten)]
    pub(crate) csv: CsvOut,
    /// The figure.
    #[command(flatten)]
    pub(crate) figure: FigureArgs,
    /// The animation.
    #[command(flatten)]
    pub(crate) gif: GifOut,
    /// The sweep's time.
    #[command(flatten)]
    pub(crate) timing: TimingArgs,
}

/// The most points one sweep runs (each a simulation to steady state).
const MAX_SWEEP_POINTS: usize = 10_000;

/// Parses `a,b,c` or `FROM:TO:COUNT` (at most [`MAX_SWEEP_POINTS`]).
fn parse_list(name: &str, text: &str) -> Result<Vec<f64>> {
    let bad = || usage(format!("--{name} '{text}' must be a,b,c or FROM:TO:COUNT"));
    let too_many = |n: &dyn std::fmt::Display| {
        usage(format!(
            "--{name} '{text}' asks for {n} points: a sweep runs at most {MAX_SWEEP_POINTS}"
        ))
    };
    let vals: Vec<f64> = if text.contains(':') {
        let p: Vec<&str> = text.split(':').map(str::trim).collect();
        let [a, b, n] = p.as_slice() else {
            return Err(bad());
        };
        let (a, b): (f64, f64) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
        let n: usize = match n.parse() {
            Ok(n) => n,
            // All digits, yet not a usize: a count too large, not a typo.
            Err(_) if !n.is_empty() && n.bytes().all(|c| c.is_ascii_digit()) => {
                return Err(too_many(n));
            }
            Err(_) => return Err(bad()),
        };
        if n == 0 {
            return Err(usage(format!(
                "--{name} '{text}': COUNT must be at least 1"
            )));
        }
        if n > MAX_SWEEP_POINTS {
            return Err(too_many(&n));
        }
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
                .collect()
        }
    } else {
        text.split(',')
            .map(|v| v.trim().parse::<f64>().map_err(|_| bad()))
            .collect::<Result<_>>()?
    };
    if vals.len() > MAX_SWEEP_POINTS {
        return Err(too_many(&vals.len()));
    }
    if vals.is_empty() || vals.iter().any(|v| !v.is_finite()) {
        return Err(bad());
    }
    Ok(vals)
}

fn build(common: &Common, points: Vec<SweepPoint>) -> Result<Sweep> {
    let model = common.robot.model_a1(common.links.get())?;
    if !(2..=100_000).contains(&common.max_cycles) {
        return Err(usage(format!(
            "--max-cycles must be in 2..=100000, got {}",
            common.max_cycles
        )));
    }
    if !(common.steady_tol.is_finite() && common.steady_tol > 0.0) {
        return Err(usage(format!(
            "--steady-tol must be positive, got {}",
            common.steady_tol
        )));
    }
    super::parse::finite_in("offset-deg", common.offset_deg, -180.0, 180.0)?;
    let options = Options {
        rtol: common.rtol,
        ..Options::default()
    };
    options.validate().map_err(usage)?;
    Ok(Sweep {
        model,
        offset_rad: common.offset_deg.to_radians(),
        steady_tol: common.steady_tol,
        max_cycles: common.max_cycles,
        samples_per_cycle: 200,
        options,
        points,
        // The figure draws the runs' last periods.
        keep_trajectory: common.figure.files().any() || common.gif.path.is_some(),
    })
}

/// Runs `snakephase sweep`.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O failures.
pub(crate) fn run(args: Args) -> Result<()> {
    let (sweep, common, swept) = match &args.kind {
        Kind::Amplitude {
            amplitudes_deg,
            frequency_hz,
            common,
        } => {
            let f = frequency_hz.unwrap_or(FREQUENCY_HZ);
            if !(f.is_finite() && f > 0.0) {
                return Err(usage(format!("--frequency-hz must be positive, got {f}")));
            }
            let amps = parse_list("amplitudes-deg", amplitudes_deg)?;
            let pts = amps
                .iter()
                .map(|a| SweepPoint {
                    amplitude_rad: a.to_radians(),
                    frequency_hz: f,
                })
                .collect();
            (build(common, pts)?, common, Swept::Amplitude)
        }
        Kind::Frequency {
            frequencies_hz,
            amplitude_deg,
            common,
        } => {
            let a = amplitude_deg.unwrap_or(AMPLITUDE_DEG);
            if !a.is_finite() {
                return Err(usage("--amplitude-deg must be finite"));
            }
            let fs = parse_list("frequencies-hz", frequencies_hz)?;
            if let Some(bad) = fs.iter().find(|f| **f <= 0.0) {
                return Err(usage(format!("frequencies must be positive, got {bad}")));
            }
            let pts = fs
                .iter()
                .map(|&f| SweepPoint {
                    amplitude_rad: a.to_radians(),
                    frequency_hz: f,
                })
                .collect();
            (build(common, pts)?, common, Swept::Frequency)
        }
    };
    // Required by clap: never missing here.
    let csv = common
        .csv
        .path
        .as_deref()
        .ok_or_else(|| usage("--csv FILE is required"))?;
    let t0 = std::time::Instant::now();
    let drawing = SweepDrawing {
        figure: common.figure.files(),
        gif: common.gif.path.clone(),
        swept,
    };
    let (results, written) = crate::jobs::sweep::run(&sweep, csv, &drawing, true)?;
    let failed = results.iter().filter(|r| r.is_err()).count();
    let count = |s: fn(&PointStatus) -> bool| {
        results
            .iter()
            .filter(|r| r.as_ref().is_ok_and(|r| s(&r.status)))
            .count()
    };
    let folded = count(|s| matches!(s, PointStatus::Folded { .. }));
    let unsettled = count(|s| matches!(s, PointStatus::NotSettled));
    if folded > 0 {
        eprintln!(
            "note: {folded} of {} runs folded (a passive joint reached ±pi; status 'folded')",
            results.len()
        );
    }
    if unsettled > 0 {
        eprintln!(
            "warning: {unsettled} of {} runs hit --max-cycles {} before settling to {} (status 'not_settled')",
            results.len(),
            common.max_cycles,
            common.steady_tol
        );
    }
    if failed > 0 {
        eprintln!(
            "note: {failed} of {} runs failed (see the status column)",
            results.len()
        );
    }
    if common.timing.timing {
        eprintln!(
            "timing: {} runs in {:.3} s",
            results.len(),
            t0.elapsed().as_secs_f64()
        );
    }
    let settled = results.len() - failed - folded - unsettled;
    let line = format!(
        "{} runs: {settled} settled, {folded} folded, {unsettled} not settled, {failed} failed",
        results.len()
    );
    super::stdout::result(&[line], &written)?;
    Ok(())
}
