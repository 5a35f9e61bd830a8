//! `snakephase balance`: harmonic balance of the passive joints (§4.2,
//! eq 20) for α1 = A1 + B1 cos ωt, and phase maps over (B1, ω) like Fig 14.
//! Phase is a LAG: α_p ≈ A_p + M cos(ωt − φ), φ > 0 means α_p peaks after α1.

use std::path::PathBuf;

use crate::jobs::balance::{solution_table, BalanceJob, PhaseMap, Stability};
use anyhow::Result;
use snakephase::analysis::harmonic_balance::{BalanceInput, BalanceOptions};

use super::common_args::{FigureArgs, GifOut, JsonOut};
use super::robot_args::{DynamicRobotArgs, LinksArg};
use super::usage;

/// Arguments of `snakephase balance`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("json", |a| a.help("JSON output of the single solve")),
    mut_arg("png", |a| a.help("Figure (.png): with a phase map, a2's lag and magnitude over it \
        (curves along one parameter, stable solid and unstable dashed; heat maps over both, \
        unstable and spurious cells marked), each solution's stability from shooting; without \
        one, every solution over one period and its loop in the joint plane")),
    mut_arg("gif", |a| a.help("Animation (.gif): the robot on the orbit of the first stable \
        solution over 3 periods, beside its loop, as simulate --gif draws a run")),
)]
pub(crate) struct Args {
    /// Number of links.
    #[command(flatten)]
    pub(crate) links: LinksArg,
    /// Input offset A1, rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) offset: f64,
    /// Input amplitude B1, rad.
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub(crate) amplitude: f64,
    /// Input angular frequency ω, rad/s.
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Harmonics N per passive joint.
    #[arg(long, default_value_t = 1)]
    pub(crate) harmonics: usize,
    /// Robot parameters.
    #[command(flatten)]
    pub(crate) robot: DynamicRobotArgs,
    /// The single solve.
    #[command(flatten)]
    pub(crate) json: JsonOut,
    /// Phase map: amplitudes B1 (rad), `FROM:TO:COUNT`.
    #[arg(long)]
    pub(crate) map_amplitudes: Option<String>,
    /// Phase map: frequencies ω (rad/s), `FROM:TO:COUNT`.
    #[arg(long)]
    pub(crate) map_omegas: Option<String>,
    /// Phase map CSV (needs both map ranges).
    #[arg(long, value_name = "FILE")]
    pub(crate) map_csv: Option<PathBuf>,
    /// The figure.
    #[command(flatten)]
    pub(crate) figure: FigureArgs,
    /// The animation.
    #[command(flatten)]
    pub(crate) gif: GifOut,
}

fn range(name: &str, text: &str) -> Result<Vec<f64>> {
    let bad = || usage(format!("--{name} '{text}' must be FROM:TO:COUNT"));
    let p: Vec<&str> = text.split(':').map(str::trim).collect();
    let [a, b, n] = p.as_slice() else {
        return Err(bad());
    };
    let (a, b): (f64, f64) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
    let n: usize = n.parse().map_err(|_| bad())?;
    if n == 0 || n > 10_000 || !a.is_finite() || !b.is_finite() {
        return Err(bad());
    }
    Ok(if n == 1 {
        vec![a]
    } else {
        (0..n)
            .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
            .collect()
    })
}

/// Validates the arguments into a job.
fn job(a: &Args) -> Result<BalanceJob> {
    let model = a.robot.model_a1(a.links.get())?;
    if a.harmonics == 0 || a.harmonics > 32 {
        return Err(usage(format!(
            "--harmonics must be 1..=32, got {}",
            a.harmonics
        )));
    }
    super::parse::finite_in(
        "offset",
        a.offset,
        -std::f64::consts::PI,
        std::f64::consts::PI,
    )?;
    super::parse::finite_in("amplitude", a.amplitude, 0.0, std::f64::consts::PI)?;
    if !(a.omega.is_finite() && a.omega > 0.0 && a.offset.is_finite() && a.amplitude.is_finite()) {
        return Err(usage(
            "--omega must be positive and --offset/--amplitude finite",
        ));
    }
    let map = match (&a.map_amplitudes, &a.map_omegas, &a.map_csv) {
        (Some(b), Some(w), Some(p)) => {
            let omegas = range("map-omegas", w)?;
            if omegas.iter().any(|w| *w <= 0.0) {
                return Err(usage("--map-omegas must be positive"));
            }
            Some(PhaseMap {
                amplitudes_rad: range("map-amplitudes", b)?,
                omegas,
                csv: p.clone(),
            })
        }
        (None, None, None) => None,
        _ => {
            return Err(usage(
                "a phase map needs --map-amplitudes, --map-omegas and --map-csv",
            ))
        }
    };
    Ok(BalanceJob {
        model,
        input: BalanceInput {
            offset_rad: a.offset,
            amplitude_rad: a.amplitude,
            omega: a.omega,
        },
        options: BalanceOptions {
            harmonics: a.harmonics,
            ..BalanceOptions::default()
        },
        json: a.json.path.clone(),
        map,
        figure: a.figure.files(),
        gif: a.gif.path.clone(),
    })
}

/// Runs `snakephase balance`: the solution table on stdout, the JSON and the
/// phase map as asked.
///
/// # Errors
/// [`super::UsageError`] for bad input or no convergence of the single
/// solve; I/O failures.
pub(crate) fn run(a: Args) -> Result<()> {
    let job = job(&a)?;
    let report = job.run()?;
    let checked = &report.solutions;
    outln!("# phase = lag of the passive joint behind a1 (rad, (-pi, pi]; > 0: later); seconds = phase/omega");
    for (k, c) in checked.iter().enumerate() {
        outln!("# solution {}: {}", k + 1, c.verdict());
        out!("{}", solution_table(&c.solution).into_string());
        match &c.stability {
            Stability::Orbit(o) if !o.stable => eprintln!(
                "warning: balance solution {} is an unstable orbit: not a steady state",
                k + 1
            ),
            Stability::Spurious(why) => eprintln!(
                "warning: balance solution {} is spurious (no periodic orbit of the model near it: {why}); try more --harmonics",
                k + 1
            ),
            Stability::Orbit(_) => {}
        }
    }
    if !report.written.is_empty() {
        let files: Vec<String> = report
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        outln!("# wrote: {}", files.join(", "));
    }
    Ok(())
}
