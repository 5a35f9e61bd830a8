//! `snakephase balance`: harmonic balance of the passive joints (§4.2,
//! eq 20) for α1 = A1 + B1 cos ωt, and phase maps over (B1, ω) like Fig 14.
//! Phase is a LAG: α_p ≈ A_p + M cos(ωt − φ), φ > 0 means α_p peaks after α1.

use std::path::PathBuf;

use anyhow::{Context as _, Result};

use super::usage;
use crate::analysis::harmonic_balance::{self, BalanceInput, BalanceOptions};
use crate::output;

/// Arguments of `snakephase balance`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of links m [default: 3].
    #[arg(long, default_value_t = 3)]
    pub links: usize,
    /// Input offset A1, rad [default: 0].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub offset: f64,
    /// Input amplitude B1, rad [default: 0.3].
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub amplitude: f64,
    /// Input angular frequency ω, rad/s [default: 0.3].
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub omega: f64,
    /// Harmonics N per passive joint [default: 1].
    #[arg(long, default_value_t = 1)]
    pub harmonics: usize,
    /// Robot parameters.
    #[command(flatten)]
    pub robot: super::robot_args::UniformDynamicArgs,
    /// JSON output of the single solve.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Phase map: amplitudes B1 (rad), `FROM:TO:COUNT`.
    #[arg(long)]
    pub map_amplitudes: Option<String>,
    /// Phase map: frequencies ω (rad/s), `FROM:TO:COUNT`.
    #[arg(long)]
    pub map_omegas: Option<String>,
    /// Phase map CSV (needs both map ranges).
    #[arg(long, value_name = "FILE")]
    pub map_csv: Option<PathBuf>,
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

/// Runs `snakephase balance`.
///
/// # Errors
/// [`super::UsageError`] for bad input or no convergence of the single
/// solve; I/O failures.
pub fn run(a: Args) -> Result<()> {
    let mut model = a.robot.model(a.links)?;
    if a.harmonics == 0 || a.harmonics > 32 {
        return Err(usage(format!(
            "--harmonics must be 1..=32, got {}",
            a.harmonics
        )));
    }
    if !(a.omega.is_finite() && a.omega > 0.0 && a.offset.is_finite() && a.amplitude.is_finite()) {
        return Err(usage(
            "--omega must be positive and --offset/--amplitude finite",
        ));
    }
    let opts = BalanceOptions {
        harmonics: a.harmonics,
        ..BalanceOptions::default()
    };
    let map = match (&a.map_amplitudes, &a.map_omegas, &a.map_csv) {
        (Some(b), Some(w), Some(p)) => {
            let omegas = range("map-omegas", w)?;
            if omegas.iter().any(|w| *w <= 0.0) {
                return Err(usage("--map-omegas must be positive"));
            }
            Some((range("map-amplitudes", b)?, omegas, p.clone()))
        }
        (None, None, None) => None,
        _ => {
            return Err(usage(
                "a phase map needs --map-amplitudes, --map-omegas and --map-csv",
            ))
        }
    };
    let input = BalanceInput {
        offset_rad: a.offset,
        amplitude_rad: a.amplitude,
        omega: a.omega,
    };
    let sol = harmonic_balance::solve(&mut model, input, &opts, None).map_err(usage)?;
    println!("# phase = lag of the passive joint behind a1 (rad, (-pi, pi]; > 0: later); seconds = phase/omega");
    println!("joint,offset_rad,magnitude_rad,phase_lag_rad,phase_lag_s,cos_coeffs,sin_coeffs");
    for j in &sol.joints {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.6e}"))
                .collect::<Vec<_>>()
                .join(";")
        };
        println!(
            "{},{:.6},{:.6},{:.6},{:.6},{},{}",
            j.joint,
            j.offset_rad,
            j.magnitude_rad,
            j.phase_lag_rad,
            j.phase_lag_secs,
            list(&j.cos_rad),
            list(&j.sin_rad)
        );
    }
    if let Some(p) = &a.json {
        let joints: Vec<_> = sol
            .joints
            .iter()
            .map(|j| {
                serde_json::json!({
                    "joint": j.joint.to_string(), "A": j.offset_rad, "B": j.cos_rad, "C": j.sin_rad,
                    "magnitude": j.magnitude_rad, "phase_lag_rad": j.phase_lag_rad, "phase_lag_s": j.phase_lag_secs,
                })
            })
            .collect();
        let v = serde_json::json!({
            "phase_convention": "lag of the passive joint behind a1, rad in (-pi, pi]; positive = later",
            "input": {"A1": a.offset, "B1": a.amplitude, "omega": a.omega},
            "harmonics": a.harmonics, "residual": sol.residual, "iterations": sol.iterations,
            "joints": joints, "command_line": output::command_line(),
        });
        let text = serde_json::to_string_pretty(&v).context("encoding the balance")?;
        output::write_atomic(p, text.as_bytes())?;
    }
    if let Some((amps, omegas, path)) = map {
        use std::fmt::Write as _;
        let cells = harmonic_balance::phase_map(&model, a.offset, &amps, &omegas, &opts);
        let mut s = String::from("amplitude_rad,omega,offset_a2,magnitude_a2,phase_lag_a2_rad,phase_lag_a2_s,residual,status\n");
        for c in &cells {
            match &c.solution {
                Ok(sol) => {
                    let j = &sol.joints[0];
                    let _ = writeln!(
                        s,
                        "{},{},{},{},{},{},{},ok",
                        c.amplitude_rad,
                        c.omega,
                        j.offset_rad,
                        j.magnitude_rad,
                        j.phase_lag_rad,
                        j.phase_lag_secs,
                        sol.residual
                    );
                }
                Err(e) => {
                    let _ = writeln!(
                        s,
                        "{},{},,,,,,{}",
                        c.amplitude_rad,
                        c.omega,
                        e.to_string().replace([',', '\n'], ";")
                    );
                }
            }
        }
        output::write_atomic(&path, s.as_bytes())?;
    }
    Ok(())
}
