//! Harmonic balance of the passive joints (§4.2, eq 20) for
//! α1 = A1 + B1 cos ωt, and phase maps over (B1, ω) like Fig 14. Phase is a
//! LAG: α_p ≈ A_p + M cos(ωt − φ), φ > 0 means α_p peaks after α1.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use serde_json::{json, Value};

use super::figure_files::FigureFiles;
use super::InputError;
use crate::jobs::orbit as orbit_job;
use snakephase::analysis::harmonic_balance::{
    self, BalanceInput, BalanceOptions, BalanceSolution, PhaseCell,
};
use snakephase::analysis::orbit::{shoot, start_from_balance, Orbit, OrbitProblem, ShootOptions};
use snakephase::export::{self, OutputError, OutputKind, OutputSet, Table};
use snakephase::model::dynamics::DynamicModel;
use snakephase::numerics::wrap_angle;

/// A phase map request: amplitudes B1 (rad) × frequencies ω (rad/s).
#[derive(Debug, Clone)]
pub(crate) struct PhaseMap {
    /// Amplitudes B1, rad.
    pub(crate) amplitudes_rad: Vec<f64>,
    /// Angular frequencies ω, rad/s (> 0).
    pub(crate) omegas: Vec<f64>,
    /// CSV target.
    pub(crate) csv: PathBuf,
}

/// One `balance` run, checked.
#[derive(Debug, Clone)]
pub(crate) struct BalanceJob {
    /// The dynamic model, α1 commanded.
    pub(crate) model: DynamicModel,
    /// The input α1 = A1 + B1 cos ωt.
    pub(crate) input: BalanceInput,
    /// Harmonics and solver settings.
    pub(crate) options: BalanceOptions,
    /// JSON target of the single solve, if any.
    pub(crate) json: Option<PathBuf>,
    /// Phase map, if any.
    pub(crate) map: Option<PhaseMap>,
    /// The figure ([`super::balance_figure`]), if any.
    pub(crate) figure: FigureFiles,
    /// The animation of the robot on the orbit of the first stable solution
    /// ([`super::orbit_animation`]), if any.
    pub(crate) gif: Option<PathBuf>,
}

/// The phase convention, in words, as the outputs state it.
pub(crate) const PHASE_CONVENTION: &str =
    "lag of the passive joint behind a1, rad in (-pi, pi]; positive = later";

/// What shooting from a balance solution found (the monodromy's verdict).
#[derive(Debug, Clone)]
pub(crate) enum Stability {
    /// Shooting converged to an orbit within [`SAME_ORBIT_RAD`] of the
    /// solution in lag and offset.
    Orbit(Orbit),
    /// Shooting did not converge, or converged to another orbit: the
    /// balance root is spurious (a truncation artefact).
    Spurious(String),
}

/// A balance solution and its stability.
#[derive(Debug, Clone)]
pub(crate) struct CheckedSolution {
    /// The harmonic-balance solution.
    pub(crate) solution: BalanceSolution,
    /// Its stability from the monodromy matrix of the orbit it seeds.
    pub(crate) stability: Stability,
}

/// A shot orbit is the balance solution's when α_2's lag and offset agree
/// to this (rad).
pub(crate) const SAME_ORBIT_RAD: f64 = 0.1;

impl CheckedSolution {
    /// A one-line verdict for a person.
    #[must_use]
    pub(crate) fn verdict(&self) -> String {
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

/// Most distinct balance solutions a run looks for.
pub(crate) const MAX_SOLUTIONS: usize = 8;

/// What a `balance` run found and wrote.
#[derive(Debug)]
pub(crate) struct BalanceReport {
    /// Every distinct balance solution with its stability, the solver's
    /// own (symmetric-guess) solution first.
    pub(crate) solutions: Vec<CheckedSolution>,
    /// The files written.
    pub(crate) written: Vec<PathBuf>,
}

/// Fails when any of `values` is NaN or infinite: a non-finite result is
/// never written (JSON would silently turn it into `null`).
fn ensure_finite(path: &Path, what: &str, values: &[f64]) -> Result<()> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        anyhow::bail!(
            "{}: `{what}` is {v}: a non-finite result is not written",
            path.display()
        );
    }
    Ok(())
}

/// The unknowns of the mirror image −α(t + T/2) of a balance solution
/// (per joint A, B_1..B_N, C_1..C_N): A ↦ −A, harmonic k ↦ (−1)^{k+1}·k-th.
/// A solution of the same balance when the input is half-wave
/// antisymmetric (A_1 = 0) and the springs rest at 0.
fn mirror_unknowns(unknowns: &[f64], harmonics: usize) -> Vec<f64> {
    let per = 2 * harmonics + 1;
    unknowns
        .iter()
        .enumerate()
        .map(|(i, v)| match i % per {
            0 => -v,
            r => {
                let k = if r <= harmonics { r } else { r - harmonics };
                if k % 2 == 1 {
                    *v
                } else {
                    -v
                }
            }
        })
        .collect()
}

impl BalanceJob {
    /// Checks every output path before any work (file names, folders, the
    /// `.json` extension, no two outputs on one file).
    ///
    /// # Errors
    /// [`OutputError`] (bad input).
    pub(crate) fn plan(&self) -> Result<OutputSet, OutputError> {
        let mut set = OutputSet::new();
        if let Some(p) = &self.json {
            set.plan(p, OutputKind::new("--json", "json"))?;
        }
        if let Some(m) = &self.map {
            set.plan(&m.csv, OutputKind::any("--map-csv"))?;
        }
        self.figure.plan(&mut set)?;
        if let Some(p) = &self.gif {
            set.plan(p, OutputKind::new("--gif", "gif"))?;
        }
        Ok(set)
    }

    /// The warm starts tried after the solver's own guesses: passive
    /// offsets moved by ±[`crate::jobs::orbit::ASYMMETRIC_OFFSET_RAD`]
    /// (A_2 ≠ A_1), and the mirror image of `first` when the input has no
    /// offset.
    fn warm_starts(&self, first: &BalanceSolution) -> Vec<Vec<f64>> {
        let per = 2 * self.options.harmonics + 1;
        let mut starts: Vec<Vec<f64>> = [
            orbit_job::ASYMMETRIC_OFFSET_RAD,
            -orbit_job::ASYMMETRIC_OFFSET_RAD,
        ]
        .iter()
        .map(|d| {
            let mut warm = first.unknowns.clone();
            for p in 0..first.joints.len() {
                if let Some(v) = warm.get_mut(p * per) {
                    *v += d;
                }
            }
            warm
        })
        .collect();
        if self.input.offset_rad == 0.0 {
            starts.push(mirror_unknowns(&first.unknowns, self.options.harmonics));
        }
        starts
    }

    /// Every distinct balance solution for the input: from the solver's
    /// own (symmetric) guesses and from asymmetric and mirror warm starts
    /// (see `Self::warm_starts`), each with its stability from the
    /// monodromy matrix of shooting from it (section t = 0), as `orbit`.
    ///
    /// # Errors
    /// [`InputError`] when no solve converges.
    pub(crate) fn solutions(&self) -> Result<Vec<CheckedSolution>> {
        let mut md = self.model.clone();
        let first = harmonic_balance::solve(&mut md, self.input, &self.options, None)
            .map_err(InputError::of)?;
        let mut sols = vec![first.clone()];
        let mut pending = self.warm_starts(&first);
        while let Some(warm) = pending.pop().filter(|_| sols.len() < MAX_SOLUTIONS) {
            let Ok(s) = harmonic_balance::solve(&mut md, self.input, &self.options, Some(&warm))
            else {
                continue;
            };
            let same = |a: &BalanceSolution| {
                (a.joints[0].offset_rad - s.joints[0].offset_rad).abs() < 1e-4
                    && wrap_angle(a.joints[0].phase_lag_rad - s.joints[0].phase_lag_rad).abs()
                        < 1e-4
            };
            if !sols.iter().any(same) {
                if self.input.offset_rad == 0.0 {
                    pending.push(mirror_unknowns(&s.unknowns, self.options.harmonics));
                }
                sols.push(s);
            }
        }
        let job = orbit_job::OrbitJob::sinusoid(self.model.clone(), self.input);
        let pb = job.problem();
        Ok(sols
            .into_iter()
            .map(|solution| {
                let stability = stability_of(&pb, &solution, self.input.omega);
                CheckedSolution {
                    solution,
                    stability,
                }
            })
            .collect())
    }

    /// Solves the input (every solution, with its stability) and writes the
    /// JSON and the phase map asked for, all or nothing: every path is
    /// checked before any work, and a non-finite number writes nothing.
    ///
    /// # Errors
    /// [`InputError`] for a bad output path or when the solve does not
    /// converge; a non-finite result; I/O failures.
    pub(crate) fn run(&self) -> Result<BalanceReport> {
        let mut set = self.plan().map_err(InputError::of)?;
        let solutions = self.solutions()?;
        if let Some(p) = &self.json {
            let v = self.solutions_json(p, &solutions)?;
            let text = serde_json::to_vec_pretty(&v).context("encoding JSON")?;
            set.stage(p, &text)?;
        }
        let cells = self.map.as_ref().map(|map| {
            harmonic_balance::phase_map(
                &self.model,
                self.input.offset_rad,
                &map.amplitudes_rad,
                &map.omegas,
                &self.options,
            )
        });
        if let (Some(map), Some(cells)) = (&self.map, &cells) {
            set.stage(&map.csv, &phase_map_csv(cells))?;
        }
        self.figure.stage(&mut set, || {
            super::balance_figure::balance_figure(self, &solutions, cells.as_deref(), 1400, 620)
        })?;
        if let Some(gif) = &self.gif {
            let orbits: Vec<&Orbit> = solutions
                .iter()
                .filter_map(|c| match &c.stability {
                    Stability::Orbit(o) => Some(o),
                    Stability::Spurious(_) => None,
                })
                .collect();
            let o = super::orbit::OrbitFiles::animated(&orbits, |o| o.stable)?;
            let pb = orbit_job::OrbitJob::sinusoid(self.model.clone(), self.input).problem();
            super::orbit_animation::stage_dynamic(
                &mut set,
                gif,
                self.figure.backend,
                &pb,
                &o.state,
            )?;
        }
        let written = set.commit()?;
        Ok(BalanceReport { solutions, written })
    }

    /// The JSON of a run: the input, the first solution's fields at the top
    /// level (as a single solve), and every solution with its stability.
    ///
    /// # Errors
    /// A non-finite number (named with `path`).
    pub(crate) fn solutions_json(&self, path: &Path, sols: &[CheckedSolution]) -> Result<Value> {
        let first = sols
            .first()
            .ok_or_else(|| anyhow::anyhow!("no balance solution"))?;
        let mut v = self.solution_json(path, &first.solution)?;
        let all: Vec<Value> = sols
            .iter()
            .map(|c| {
                let mut s = self.solution_json(path, &c.solution)?;
                s["stability"] = stability_json(path, &c.stability)?;
                for k in ["phase_convention", "input", "harmonics", "command_line"] {
                    if let Some(o) = s.as_object_mut() {
                        o.remove(k);
                    }
                }
                Ok(s)
            })
            .collect::<Result<_>>()?;
        v["solutions"] = Value::Array(all);
        Ok(v)
    }

    /// The JSON of a single solve.
    ///
    /// # Errors
    /// A non-finite number (named with `path`).
    pub(crate) fn solution_json(&self, path: &Path, sol: &BalanceSolution) -> Result<Value> {
        ensure_finite(path, "residual", &[sol.residual])?;
        let joints: Vec<_> = sol
            .joints
            .iter()
            .map(|j| {
                let scalars = [j.offset_rad, j.magnitude_rad, j.phase_lag_rad, j.phase_lag_secs];
                ensure_finite(path, &j.joint.to_string(), &scalars)?;
                ensure_finite(path, &j.joint.to_string(), &j.cos_rad)?;
                ensure_finite(path, &j.joint.to_string(), &j.sin_rad)?;
                Ok(json!({
                    "joint": j.joint.to_string(), "A": j.offset_rad, "B": j.cos_rad, "C": j.sin_rad,
                    "magnitude": j.magnitude_rad, "phase_lag_rad": j.phase_lag_rad, "phase_lag_s": j.phase_lag_secs,
                }))
            })
            .collect::<Result<_>>()?;
        let i = self.input;
        Ok(json!({
            "phase_convention": PHASE_CONVENTION,
            "input": {"A1": i.offset_rad, "B1": i.amplitude_rad, "omega": i.omega},
            "harmonics": self.options.harmonics, "residual": sol.residual, "iterations": sol.iterations,
            "joints": joints, "command_line": export::command_line(),
            "provenance": export::Provenance::build().to_json(),
        }))
    }
}

/// Shoots from a balance solution (section t = 0) and judges it: the
/// orbit's Floquet multipliers when shooting lands within
/// [`SAME_ORBIT_RAD`] of the solution, spurious otherwise.
pub(crate) fn stability_of(pb: &OrbitProblem, solution: &BalanceSolution, omega: f64) -> Stability {
    let start = start_from_balance(solution, omega, 0.0);
    match shoot(pb, &start, &ShootOptions::default()) {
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
    }
}

/// The stability of one solution as JSON: `stable`, the Floquet
/// multipliers (re, im, modulus) and the shot orbit's lag and residual, or
/// `spurious` with the reason.
fn stability_json(path: &Path, s: &Stability) -> Result<Value> {
    Ok(match s {
        Stability::Orbit(o) => {
            let mut nums: Vec<f64> = o
                .floquet
                .iter()
                .flat_map(|m| [m.re, m.im, m.modulus])
                .collect();
            nums.extend([o.lag_rad, o.residual]);
            ensure_finite(path, "floquet", &nums)?;
            json!({
                "verdict": if o.stable { "stable" } else { "unstable" },
                "stable": o.stable, "floquet": o.floquet,
                "orbit_lag_rad": o.lag_rad, "orbit_residual": o.residual,
            })
        }
        Stability::Spurious(why) => json!({"verdict": "spurious", "stable": false, "reason": why}),
    })
}

/// The table of a single solve, one row per passive joint: offset,
/// magnitude and phase lag (rad, and s = lag/ω), and the cos/sin
/// coefficients (rad) joined by `;`.
#[must_use]
pub(crate) fn solution_table(sol: &BalanceSolution) -> Table {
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
pub(crate) fn phase_map_csv(cells: &[PhaseCell]) -> Vec<u8> {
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
