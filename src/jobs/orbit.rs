//! Periodic orbits (steady states) of the dynamic model (§4) for
//! α1 = A1 + B1 cos ωt, by shooting from many starts
//! ([`snakephase::analysis::orbit`]): harmonic-balance solutions of several
//! orders N from symmetric and asymmetric guesses, first-harmonic
//! guesses at spread lags, the end states of
//! simulations from spread initial passive angles, and (in the library)
//! the mirror image of every orbit found. Each distinct orbit is reported
//! with its harmonics and Floquet multipliers.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Result;
use serde_json::{json, Value};

use super::figure_files::FigureFiles;
use super::InputError;
use snakephase::analysis::harmonic_balance::{self, BalanceInput, BalanceOptions, BalanceSolution};
use snakephase::analysis::orbit::{
    find_orbits, start_from_balance, steady_state, Orbit, OrbitProblem, ShootOptions, SteadyOptions,
};
use snakephase::export::{self, OutputError, OutputKind, OutputSet, Table};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::model::dynamics::DynamicModel;
use snakephase::numerics::fourier::first_harmonic;
use snakephase::sim::frame::BodyFrame;

/// The lag convention, in words, as every output states it.
pub(crate) const LAG_CONVENTION: &str = "lag = wrap(phase_passive - phase_a1), rad in (-pi, pi]; \
     positive = the passive joint peaks lag/omega seconds after a1";

/// Harmonic-balance orders whose solutions seed the search.
pub(crate) const BALANCE_ORDERS: [usize; 3] = [1, 3, 7];

/// Offset (rad) added to a balance solution's passive offsets for the
/// asymmetric guesses (±), near the mirror pairs past the pitchfork.
pub(crate) const ASYMMETRIC_OFFSET_RAD: f64 = 0.25;

/// Periods each simulated start runs before its end state is shot from.
pub(crate) const SIMULATED_PERIODS: usize = 8;

/// Lags (rad) of the first-harmonic guesses α_p = B1 cos(ωt − lag) (zero
/// offset) that seed the search besides the balance solutions.
pub(crate) const GUESS_LAGS_RAD: [f64; 4] = [-2.5, -1.0, 1.0, 2.5];

/// Starts closer than this to an earlier start (∞-norm) are dropped.
pub(crate) const START_TOL: f64 = 2e-2;

/// One `orbit dynamic` run, checked.
#[derive(Debug, Clone)]
pub(crate) struct OrbitJob {
    /// The dynamic model, α1 commanded.
    pub(crate) model: DynamicModel,
    /// The commanded joint's input, periodic with `period_secs`.
    pub(crate) input: Arc<dyn JointInput>,
    /// Its period T (s).
    pub(crate) period_secs: f64,
    /// The input as α1 = A1 + B1 cos ωt when it is one, which seeds the
    /// search with harmonic-balance solutions.
    pub(crate) sinusoid: Option<BalanceInput>,
    /// The gait as given (`a1=EXPR`), for the outputs; `None` for a
    /// sinusoid given by its numbers.
    pub(crate) gait_text: Option<String>,
    /// Simulated starts K (≥ 1): initial passive angles 0, +0.4, −0.4,
    /// +0.8, … rad, every passive joint alike, at rest.
    pub(crate) simulated_starts: usize,
    /// Frame of the displacement per period.
    pub(crate) frame: BodyFrame,
    /// Its files.
    pub(crate) files: OrbitFiles,
}

/// The files of an orbit search, either model.
#[derive(Debug, Clone, Default)]
pub(crate) struct OrbitFiles {
    /// JSON target, if any.
    pub(crate) json: Option<PathBuf>,
    /// CSV target, if any.
    pub(crate) csv: Option<PathBuf>,
    /// The figure ([`super::orbit_figure`] for the dynamic model,
    /// [`snakephase::plots::orbit_figure`] for the kinematic one).
    pub(crate) figure: FigureFiles,
    /// The animation of the robot on the first stable orbit
    /// ([`super::orbit_animation`]), if any.
    pub(crate) gif: Option<PathBuf>,
}

/// The distinct orbits of a job and how many starts led nowhere.
#[derive(Debug, Clone)]
pub(crate) struct OrbitReport {
    /// Distinct orbits, stable ones first, then by lag.
    pub(crate) orbits: Vec<Orbit>,
    /// Starts tried (mirror images not counted).
    pub(crate) starts: usize,
    /// Starts whose shooting failed.
    pub(crate) failed: usize,
    /// Simulated starts that folded (α_p reached ±π) before their end.
    pub(crate) folded: usize,
    /// The files written.
    pub(crate) written: Vec<PathBuf>,
}

/// Initial passive angle of simulated start `k` (rad): 0, +0.4, −0.4, +0.8, …
#[must_use]
pub(crate) fn simulated_start_angle(k: usize) -> f64 {
    let step = 0.4 * k.div_ceil(2) as f64;
    if k % 2 == 1 {
        step
    } else {
        -step
    }
}

/// The harmonic-balance solution's unknowns with every passive offset
/// shifted by `d` (rad): an asymmetric warm start.
fn shifted(sol: &BalanceSolution, n_harm: usize, d: f64) -> Vec<f64> {
    let per = 2 * n_harm + 1;
    let mut x = sol.unknowns.clone();
    for p in 0..sol.joints.len() {
        if let Some(v) = x.get_mut(p * per) {
            *v += d;
        }
    }
    x
}

impl OrbitJob {
    /// The job for α1 = A1 + B1 cos ωt, one simulated start, no files.
    #[must_use]
    pub(crate) fn sinusoid(model: DynamicModel, i: BalanceInput) -> Self {
        let input = Arc::new(Sinusoid {
            offset: i.offset_rad,
            amplitude: i.amplitude_rad,
            omega: i.omega,
            phase: 0.0,
        });
        Self {
            model,
            input,
            period_secs: std::f64::consts::TAU / i.omega,
            sinusoid: Some(i),
            gait_text: None,
            simulated_starts: 1,
            frame: BodyFrame::Head,
            files: OrbitFiles::default(),
        }
    }

    /// The input's angular frequency 2π/T (rad/s).
    #[must_use]
    pub(crate) fn omega(&self) -> f64 {
        std::f64::consts::TAU / self.period_secs
    }

    /// The shooting problem of the job (section t_0 = 0).
    #[must_use]
    pub(crate) fn problem(&self) -> OrbitProblem {
        let mut pb = OrbitProblem::new(self.model.clone(), self.input.clone(), self.period_secs);
        pb.frame = self.frame;
        pb
    }

    /// Declares the outputs before any work.
    ///
    /// # Errors
    /// [`OutputError`] for a bad or repeated path.
    pub(crate) fn plan(&self) -> Result<OutputSet, OutputError> {
        self.files.plan()
    }

    /// Harmonic-balance starts: for each order of [`BALANCE_ORDERS`] the
    /// solution from the solver's own guesses and from asymmetric warm
    /// starts (offsets ±[`ASYMMETRIC_OFFSET_RAD`]); solves that fail are
    /// skipped.
    #[must_use]
    pub(crate) fn balance_starts(&self) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        let Some(input) = self.sinusoid else {
            return out;
        };
        let mut md = self.model.clone();
        for n in BALANCE_ORDERS {
            let opts = BalanceOptions {
                harmonics: n,
                ..BalanceOptions::default()
            };
            let Ok(sol) = harmonic_balance::solve(&mut md, input, &opts, None) else {
                continue;
            };
            out.push(start_from_balance(&sol, input.omega, 0.0));
            for d in [ASYMMETRIC_OFFSET_RAD, -ASYMMETRIC_OFFSET_RAD] {
                let warm = shifted(&sol, n, d);
                if let Ok(s) = harmonic_balance::solve(&mut md, input, &opts, Some(&warm)) {
                    out.push(start_from_balance(&s, input.omega, 0.0));
                }
            }
        }
        out
    }

    /// First-harmonic guesses α_p = A1 + B1 cos(ωt − lag) at t = 0, every
    /// passive joint alike, for the lags of [`GUESS_LAGS_RAD`] (A1, B1 the
    /// offset and first-harmonic magnitude of the input).
    #[must_use]
    pub(crate) fn harmonic_guesses(&self, pb: &OrbitProblem) -> Vec<Vec<f64>> {
        let np = pb.passive_joints().len();
        let w = self.omega();
        let n = 256;
        let ts: Vec<f64> = (0..n)
            .map(|k| self.period_secs * k as f64 / n as f64)
            .collect();
        let vs: Vec<f64> = ts.iter().map(|&t| self.input.at(t).angle_rad).collect();
        let h = first_harmonic(&ts, &vs, w);
        let (a1, b1) = (h.offset, h.magnitude);
        GUESS_LAGS_RAD
            .iter()
            .map(|lag| {
                let mut s = vec![a1 + b1 * lag.cos(); np];
                s.extend(vec![b1 * w * lag.sin(); np]);
                s
            })
            .collect()
    }

    /// End states of the simulated starts after [`SIMULATED_PERIODS`]
    /// periods (or earlier when settled to 1e-6); the second value counts
    /// the runs that folded or failed.
    #[must_use]
    pub(crate) fn simulated_starts(&self, pb: &OrbitProblem) -> (Vec<Vec<f64>>, usize) {
        let np = pb.passive_joints().len();
        let opts = SteadyOptions {
            max_periods: SIMULATED_PERIODS,
            ..SteadyOptions::default()
        };
        let mut out = Vec::new();
        let mut folded = 0;
        for k in 0..self.simulated_starts {
            let mut s = vec![simulated_start_angle(k); np];
            s.extend(vec![0.0; np]);
            match pb
                .lift(pb.t0_secs, &s)
                .and_then(|y| steady_state(pb, &y, &opts))
            {
                Ok(r) => out.push(r.state),
                Err(_) => folded += 1,
            }
        }
        (out, folded)
    }

    /// Finds the orbits and writes the JSON and CSV asked for.
    ///
    /// # Errors
    /// [`InputError`] when the problem is rejected; I/O failures.
    pub(crate) fn run(&self) -> Result<OrbitReport> {
        let mut set = self.plan().map_err(InputError::of)?;
        let pb = self.problem();
        let mut starts = self.balance_starts();
        starts.extend(self.harmonic_guesses(&pb));
        let (sim, folded) = self.simulated_starts(&pb);
        starts.extend(sim);
        // Starts this close to an earlier one (rad, rad/s) lead to the same
        // orbit: shoot once.
        let mut distinct: Vec<Vec<f64>> = Vec::new();
        for s in starts {
            if !distinct
                .iter()
                .any(|d| d.iter().zip(&s).all(|(a, b)| (a - b).abs() < START_TOL))
            {
                distinct.push(s);
            }
        }
        let starts = distinct;
        let found = find_orbits(&pb, &starts, &ShootOptions::default()).map_err(InputError::of)?;
        let mut orbits = found.orbits;
        orbits.sort_by(|a, b| {
            b.stable
                .cmp(&a.stable)
                .then(a.lag_rad.total_cmp(&b.lag_rad))
                .then(a.joints[0].offset_rad.total_cmp(&b.joints[0].offset_rad))
        });
        let mut report = OrbitReport {
            orbits,
            starts: starts.len(),
            failed: found.failed.len(),
            folded,
            written: Vec::new(),
        };
        if let Some(p) = &self.files.json {
            let text = serde_json::to_string_pretty(&self.json_value(&report))?;
            set.stage(p, format!("{text}\n").as_bytes())?;
        }
        if let Some(p) = &self.files.csv {
            set.stage(p, &orbit_table(&report.orbits, self.omega()).into_bytes())?;
        }
        self.files.figure.stage(&mut set, || {
            super::orbit_figure::dynamic_orbit_figure(self, &report, 1500, 620)
        })?;
        if let Some(gif) = &self.files.gif {
            let o = OrbitFiles::animated(&report.orbits, |o| o.stable)?;
            let backend = self.files.figure.backend;
            super::orbit_animation::stage_dynamic(&mut set, gif, backend, &pb, &o.state)?;
        }
        report.written = set.commit()?;
        Ok(report)
    }

    /// The JSON of a report: the convention, the input, and key `orbits`.
    #[must_use]
    pub(crate) fn json_value(&self, r: &OrbitReport) -> Value {
        let w = self.omega();
        let orbits: Vec<Value> = r
            .orbits
            .iter()
            .map(|o| {
                let mut v = serde_json::to_value(o).unwrap_or(Value::Null);
                if let Some(m) = v.as_object_mut() {
                    m.insert("lag_s".into(), json!(o.lag_rad / w));
                    // What each entry of `state` is: the passive angles
                    // (rad), then their rates (rad/s).
                    let names: Vec<String> = o
                        .joints
                        .iter()
                        .map(|j| j.joint.clone())
                        .chain(o.joints.iter().map(|j| format!("d{}", j.joint)))
                        .collect();
                    m.insert("state_names".into(), json!(names));
                }
                v
            })
            .collect();
        let input = match (self.sinusoid, &self.gait_text) {
            (_, Some(g)) => json!({"gait": g, "period": self.period_secs, "omega": w}),
            (Some(i), None) => json!({"A1": i.offset_rad, "B1": i.amplitude_rad, "omega": w}),
            (None, None) => json!({"period": self.period_secs, "omega": w}),
        };
        json!({
            "model": "dynamic",
            "lag_convention": LAG_CONVENTION,
            "input": input,
            "frame": self.frame.to_string(),
            "starts": r.starts, "failed_starts": r.failed, "folded_simulated_starts": r.folded,
            "orbits": orbits, "command_line": export::command_line(),
            "provenance": export::Provenance::build().to_json(),
        })
    }
}

impl OrbitFiles {
    /// The output set of the files, checked before any work.
    ///
    /// # Errors
    /// [`OutputError`] for a bad or repeated path.
    pub(crate) fn plan(&self) -> Result<OutputSet, OutputError> {
        let mut set = OutputSet::new();
        for (p, kind) in [
            (&self.json, OutputKind::new("--json", "json")),
            (&self.csv, OutputKind::new("--csv", "csv")),
        ] {
            if let Some(p) = p {
                set.plan(p, kind)?;
            }
        }
        self.figure.plan(&mut set)?;
        if let Some(p) = &self.gif {
            set.plan(p, OutputKind::new("--gif", "gif"))?;
        }
        Ok(set)
    }

    /// The orbit an animation shows: the first stable one, else the first.
    ///
    /// # Errors
    /// When there is none, with `--gif` named.
    pub(crate) fn animated<T>(orbits: &[T], stable: impl Fn(&T) -> bool) -> Result<&T> {
        orbits
            .iter()
            .find(|o| stable(o))
            .or(orbits.first())
            .ok_or_else(|| anyhow::anyhow!("--gif: no periodic orbit was found to animate"))
    }
}

/// One row per orbit: stability, leading multiplier modulus, residual, the
/// displacement per period (x, y in R, θ in rad, in the job's frame),
/// then per passive joint its offset, magnitude and lag (rad, and s =
/// lag/ω), and every multiplier modulus joined by `;`. The lag columns
/// are named after the convention: `lag_<joint>_rad_passive_minus_a1`.
#[must_use]
pub(crate) fn orbit_table(orbits: &[Orbit], omega: f64) -> Table {
    let joints: Vec<String> = orbits
        .first()
        .map(|o| o.joints.iter().map(|j| j.joint.clone()).collect())
        .unwrap_or_default();
    let mut header = vec![
        "orbit".to_string(),
        "stable".into(),
        "leading_multiplier".into(),
        "residual".into(),
        "dx_per_period".into(),
        "dy_per_period".into(),
        "dtheta_per_period_rad".into(),
    ];
    for j in &joints {
        header.push(format!("offset_{j}_rad"));
        header.push(format!("magnitude_{j}_rad"));
        header.push(format!("lag_{j}_rad_passive_minus_a1"));
        header.push(format!("lag_{j}_s"));
    }
    header.push("multiplier_moduli".into());
    let mut t = Table::new(&header);
    for (k, o) in orbits.iter().enumerate() {
        let mut row = vec![
            (k + 1).to_string(),
            o.stable.to_string(),
            format!("{:.6}", o.floquet.first().map_or(f64::NAN, |m| m.modulus)),
            format!("{:.3e}", o.residual),
            format!("{:.9}", o.displacement_body[0]),
            format!("{:.9}", o.displacement_body[1]),
            format!("{:.9}", o.displacement_body[2]),
        ];
        for j in &o.joints {
            row.push(format!("{:.6}", j.offset_rad));
            row.push(format!("{:.6}", j.magnitude_rad));
            row.push(format!("{:.6}", j.lag_rad));
            row.push(format!("{:.6}", j.lag_rad / omega));
        }
        row.push(
            o.floquet
                .iter()
                .map(|m| format!("{:.6}", m.modulus))
                .collect::<Vec<_>>()
                .join(";"),
        );
        t.row(row);
    }
    t
}
