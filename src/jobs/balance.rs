//! Harmonic balance of the passive joints (§4.2, eq 20) for
//! α1 = A1 + B1 cos ωt, and phase maps over (B1, ω) like Fig 14. Phase is a
//! LAG: α_p ≈ A_p + M cos(ωt − φ), φ > 0 means α_p peaks after α1.

use std::path::PathBuf;

use anyhow::Result;
use serde_json::{json, Value};

use super::InputError;
use crate::analysis::harmonic_balance::{
    self, BalanceInput, BalanceOptions, BalanceSolution, PhaseCell,
};
use crate::analysis::orbit::{shoot, start_from_balance, Orbit, ShootOptions};
use crate::export::{self, Table};
use crate::jobs::orbit as orbit_job;
use crate::model::dynamics::DynamicModel;
use crate::numerics::wrap_angle;

/// A phase map request: amplitudes B1 (rad) × frequencies ω (rad/s).
#[derive(Debug, Clone)]
pub struct PhaseMap {
    /// Amplitudes B1, rad.
    pub amplitudes_rad: Vec<f64>,
    /// Angular frequencies ω, rad/s (> 0).
    pub omegas: Vec<f64>,
    /// CSV target.
    pub csv: PathBuf,
}

/// One `balance` run, checked.
#[derive(Debug, Clone)]
pub struct BalanceJob {
    /// The dynamic model, α1 commanded.
    pub model: DynamicModel,
    /// The input α1 = A1 + B1 cos ωt.
    pub input: BalanceInput,
    /// Harmonics and solver settings.
    pub options: BalanceOptions,
    /// JSON target of the single solve, if any.
    pub json: Option<PathBuf>,
    /// Phase map, if any.
    pub map: Option<PhaseMap>,
}

/// The phase convention, in words, as the outputs state it.
pub const PHASE_CONVENTION: &str =
    "lag of the passive joint behind a1, rad in (-pi, pi]; positive = later";

/// What shooting from a balance solution found (the monodromy's verdict).
#[derive(Debug, Clone)]
pub enum Stability {
    /// Shooting converged to an orbit within [`SAME_ORBIT_RAD`] of the
    /// solution in lag and offset.
    Orbit(Orbit),
    /// Shooting did not converge, or converged to another orbit: the
    /// balance root is spurious (a truncation artefact).
    Spurious(String),
}

/// A balance solution and its stability.
#[derive(Debug, Clone)]
pub struct CheckedSolution {
    /// The harmonic-balance solution.
    pub solution: BalanceSolution,
    /// Its stability from the monodromy matrix of the orbit it seeds.
    pub stability: Stability,
}

/// A shot orbit is the balance solution's when α_2's lag and offset agree
/// to this (rad).
pub const SAME_ORBIT_RAD: f64 = 0.1;

impl CheckedSolution {
    /// A one-line verdict for a person.
    #[must_use]
    pub fn verdict(&self) -> String {
        match &self.stability {
            Stability::Orbit(o) => format!(
                "{} (leading Floquet multiplier |mu| = {:.4}; shot orbit lag {:.5} rad)",
                if o.stable { "stable" } else { "UNSTABLE" },
                o.floquet.first().map_or(f64::NAN, |m| m.modulus),
                o.lag_rad
            ),
            Stability::Spurious(why) => format!("SPURIOUS ({why})"),
        }
    }
}

impl BalanceJob {
    /// Every distinct balance solution for the input: from the solver's
    /// own (symmetric) guesses and from asymmetric warm starts (passive
    /// offsets ±[`crate::jobs::orbit::ASYMMETRIC_OFFSET_RAD`]), each with
    /// its stability from shooting (section t = 0).
    ///
    /// # Errors
    /// [`InputError`] when no solve converges.
    pub fn solutions(&self) -> Result<Vec<CheckedSolution>> {
        let mut md = self.model.clone();
        let first = harmonic_balance::solve(&mut md, self.input, &self.options, None)
            .map_err(InputError::of)?;
        let per = 2 * self.options.harmonics + 1;
        let mut sols = vec![first.clone()];
        for d in [
            orbit_job::ASYMMETRIC_OFFSET_RAD,
            -orbit_job::ASYMMETRIC_OFFSET_RAD,
        ] {
            let mut warm = first.unknowns.clone();
            for p in 0..first.joints.len() {
                if let Some(v) = warm.get_mut(p * per) {
                    *v += d;
                }
            }
            if let Ok(s) = harmonic_balance::solve(&mut md, self.input, &self.options, Some(&warm))
            {
                let same = |a: &BalanceSolution| {
                    (a.joints[0].offset_rad - s.joints[0].offset_rad).abs() < 1e-4
                        && wrap_angle(a.joints[0].phase_lag_rad - s.joints[0].phase_lag_rad).abs()
                            < 1e-4
                };
                if !sols.iter().any(same) {
                    sols.push(s);
                }
            }
        }
        let job = orbit_job::OrbitJob {
            model: self.model.clone(),
            input: self.input,
            simulated_starts: 1,
            json: None,
            csv: None,
        };
        let pb = job.problem();
        Ok(sols
            .into_iter()
            .map(|solution| {
                let start = start_from_balance(&solution, self.input.omega, 0.0);
                let stability = match shoot(&pb, &start, &ShootOptions::default()) {
                    Ok(o) => {
                        let j = &solution.joints[0];
                        let dl = wrap_angle(o.lag_rad - j.phase_lag_rad).abs();
                        let doff = (o.joints[0].offset_rad - j.offset_rad).abs();
                        if dl < SAME_ORBIT_RAD && doff < SAME_ORBIT_RAD {
                            Stability::Orbit(o)
                        } else {
                            Stability::Spurious(format!(
                                "shooting from it converged to another orbit, lag {:.4} rad, offset {:.4} rad",
                                o.lag_rad, o.joints[0].offset_rad
                            ))
                        }
                    }
                    Err(e) => Stability::Spurious(format!("shooting from it failed: {e}")),
                };
                CheckedSolution {
                    solution,
                    stability,
                }
            })
            .collect())
    }

    /// Solves the single input and writes the JSON and the phase map asked for.
    ///
    /// # Errors
    /// [`InputError`] when the single solve does not converge; I/O failures.
    pub fn run(&self) -> Result<BalanceSolution> {
        let mut model = self.model.clone();
        let sol = harmonic_balance::solve(&mut model, self.input, &self.options, None)
            .map_err(InputError::of)?;
        if let Some(p) = &self.json {
            export::write_json(p, &self.solution_json(&sol))?;
        }
        if let Some(map) = &self.map {
            let cells = harmonic_balance::phase_map(
                &model,
                self.input.offset_rad,
                &map.amplitudes_rad,
                &map.omegas,
                &self.options,
            );
            export::write_atomic(&map.csv, &phase_map_csv(&cells))?;
        }
        Ok(sol)
    }

    /// The JSON of a single solve.
    #[must_use]
    pub fn solution_json(&self, sol: &BalanceSolution) -> Value {
        let joints: Vec<_> = sol
            .joints
            .iter()
            .map(|j| {
                json!({
                    "joint": j.joint.to_string(), "A": j.offset_rad, "B": j.cos_rad, "C": j.sin_rad,
                    "magnitude": j.magnitude_rad, "phase_lag_rad": j.phase_lag_rad, "phase_lag_s": j.phase_lag_secs,
                })
            })
            .collect();
        let i = self.input;
        json!({
            "phase_convention": PHASE_CONVENTION,
            "input": {"A1": i.offset_rad, "B1": i.amplitude_rad, "omega": i.omega},
            "harmonics": self.options.harmonics, "residual": sol.residual, "iterations": sol.iterations,
            "joints": joints, "command_line": export::command_line(),
            "provenance": export::Provenance::build().to_json(),
        })
    }
}

/// The table of a single solve, one row per passive joint: offset,
/// magnitude and phase lag (rad, and s = lag/ω), and the cos/sin
/// coefficients (rad) joined by `;`.
#[must_use]
pub fn solution_table(sol: &BalanceSolution) -> Table {
    let mut t = Table::new(&[
        "joint",
        "offset_rad",
        "magnitude_rad",
        "phase_lag_rad",
        "phase_lag_s",
        "cos_coeffs",
        "sin_coeffs",
    ]);
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6e}"))
            .collect::<Vec<_>>()
            .join(";")
    };
    for j in &sol.joints {
        t.row([
            j.joint.to_string(),
            format!("{:.6}", j.offset_rad),
            format!("{:.6}", j.magnitude_rad),
            format!("{:.6}", j.phase_lag_rad),
            format!("{:.6}", j.phase_lag_secs),
            list(&j.cos_rad),
            list(&j.sin_rad),
        ]);
    }
    t
}

/// The phase map CSV: one row per (B1, ω) cell with a2's offset, magnitude
/// and lag; a cell without a solution keeps its row, the reason in `status`.
#[must_use]
pub fn phase_map_csv(cells: &[PhaseCell]) -> Vec<u8> {
    let mut t = Table::new(&[
        "amplitude_rad",
        "omega",
        "offset_a2",
        "magnitude_a2",
        "phase_lag_a2_rad",
        "phase_lag_a2_s",
        "residual",
        "status",
    ]);
    for c in cells {
        let mut row = vec![c.amplitude_rad.to_string(), c.omega.to_string()];
        match &c.solution {
            Ok(sol) => {
                let j = &sol.joints[0];
                row.extend(
                    [
                        j.offset_rad,
                        j.magnitude_rad,
                        j.phase_lag_rad,
                        j.phase_lag_secs,
                        sol.residual,
                    ]
                    .map(|v| v.to_string()),
                );
                row.push("ok".into());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 5));
                row.push(e.to_string().replace([',', '\n'], ";"));
            }
        }
        t.row(row);
    }
    t.into_bytes()
}
