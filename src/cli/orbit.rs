//! `snakephase orbit`: the periodic orbits (steady states) of the dynamic
//! model (§4) for α1 = A1 + B1 cos ωt, found by shooting from
//! harmonic-balance solutions, simulated end states and mirror images,
//! each with its Floquet multipliers and stability.

use std::path::PathBuf;

use anyhow::Result;
use snakephase::analysis::harmonic_balance::BalanceInput;
use snakephase::jobs::orbit::{OrbitJob, LAG_CONVENTION};

use super::robot_args::DynamicRobotArgs;
use super::usage;

/// Arguments of `snakephase orbit`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Lag convention: lag = wrap(phase of the passive joint's first harmonic \
    - phase of a1's), rad in (-pi, pi]; positive = the passive joint peaks lag/omega seconds \
    after a1. An orbit is stable when every Floquet multiplier has modulus below 1."
)]
pub struct Args {
    /// Number of links m (3..=32).
    #[arg(long, default_value_t = 3)]
    pub links: usize,
    /// Input offset A1, rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub offset: f64,
    /// Input amplitude B1 ≥ 0, rad.
    #[arg(long, allow_hyphen_values = true)]
    pub amplitude: f64,
    /// Input angular frequency ω > 0, rad/s.
    #[arg(long, allow_hyphen_values = true)]
    pub omega: f64,
    /// Simulated starts K ≥ 1 (initial passive angles 0, +0.4, −0.4, … rad).
    #[arg(long, default_value_t = 3)]
    pub starts: usize,
    /// Robot parameters.
    #[command(flatten)]
    pub robot: DynamicRobotArgs,
    /// JSON output (key `orbits`).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// CSV output, one row per orbit.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// Validates the arguments into a job.
fn job(a: &Args) -> Result<OrbitJob> {
    if !(a.omega.is_finite() && a.omega > 0.0) {
        return Err(usage(format!("--omega must be positive, got {}", a.omega)));
    }
    if !(a.amplitude.is_finite() && a.amplitude >= 0.0) {
        return Err(usage(format!(
            "--amplitude must be finite and >= 0, got {}",
            a.amplitude
        )));
    }
    if !a.offset.is_finite() {
        return Err(usage("--offset must be finite"));
    }
    if a.starts == 0 || a.starts > 64 {
        return Err(usage(format!("--starts must be 1..=64, got {}", a.starts)));
    }
    Ok(OrbitJob {
        model: a.robot.model_a1(a.links)?,
        input: BalanceInput {
            offset_rad: a.offset,
            amplitude_rad: a.amplitude,
            omega: a.omega,
        },
        simulated_starts: a.starts,
        json: a.json.clone(),
        csv: a.csv.clone(),
    })
}

/// Runs `snakephase orbit`: one block per distinct orbit on stdout.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O failures.
pub fn run(a: Args) -> Result<()> {
    let job = job(&a)?;
    let r = job.run()?;
    println!("# {LAG_CONVENTION}");
    println!(
        "# {} distinct orbits from {} starts ({} did not converge, {} simulated starts folded)",
        r.orbits.len(),
        r.starts,
        r.failed,
        r.folded
    );
    for (k, o) in r.orbits.iter().enumerate() {
        let mu: Vec<String> = o
            .floquet
            .iter()
            .map(|m| {
                if m.im.abs() > 1e-9 {
                    format!("{:.4}{:+.4}i (|mu| {:.4})", m.re, m.im, m.modulus)
                } else {
                    format!("{:.4}", m.re)
                }
            })
            .collect();
        println!(
            "orbit {}: {}, lag {:.5} rad ({:.4} s), residual {:.1e}, multipliers [{}]",
            k + 1,
            if o.stable { "stable" } else { "UNSTABLE" },
            o.lag_rad,
            o.lag_rad / a.omega,
            o.residual,
            mu.join(", ")
        );
        for j in &o.joints {
            println!(
                "  {}: offset {:.5} rad, magnitude {:.5} rad, lag {:.5} rad",
                j.joint, j.offset_rad, j.magnitude_rad, j.lag_rad
            );
        }
    }
    if r.orbits.is_empty() {
        eprintln!("warning: no periodic orbit found from any start");
    }
    Ok(())
}
