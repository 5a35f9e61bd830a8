//! Least-squares fit of the dynamic model's springs and dampers to
//! measured phase shifts: the steady-state lag of α_2 behind α_1 (s) of
//! every data point ([`crate::analysis::sweep::run_point`], each run to its
//! steady state) against the measured one, by Levenberg–Marquardt
//! (`crate::numerics::lm`, iterations capped).
//!
//! The unknowns are one spring k (N·m/rad) and one damper d (N·m·s/rad)
//! shared by every joint; masses, inertia and the link length stay as
//! given. Each is searched on a logistic map of its bounds in ln p
//! (ln p = ln lo + (ln hi − ln lo)·σ(u)), so no step leaves them. The
//! solver's forward-difference step is 1e-7·(1 + |x|); the unknowns are
//! x = [`LOG_SHIFT`] + u, so that the step is ≈ 1e-3 in u, well above the
//! noise of a steady-state phase.
//!
//! The residual of a point is wrap(φ_sim − φ_meas)/ω (s), φ = 2πf·shift, so
//! a lag near ±T/2 is compared across the wrap; a point whose run folds or
//! fails counts T/2 (the largest possible lag error).

use std::path::PathBuf;

use anyhow::Result;

use super::InputError;
use crate::analysis::sweep::{self, PointStatus, Sweep, SweepPoint};
use crate::export::{OutputKind, OutputSet};
use crate::model::dynamics::{DynamicModel, DynamicParams};
use crate::numerics::lm::{levenberg_marquardt, LmError};
use crate::numerics::wrap_angle;
use crate::sim::integrator::Options;

/// Offset of the unknowns x = LOG_SHIFT + u (see the module docs).
pub const LOG_SHIFT: f64 = 1e4;

/// One measurement: the input α_1 = A cos 2πft and the measured lag of α_2
/// behind α_1 (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitRow {
    /// Input amplitude A (rad).
    pub amplitude_rad: f64,
    /// Input frequency f (Hz).
    pub frequency_hz: f64,
    /// Measured phase shift (s, positive = α_2 later).
    pub phase_shift_secs: f64,
}

/// Table 1 of Dear et al., IJRR 2020: the phase shifts (s) of the 3-link
/// robot's amplitude sweep at 0.3 Hz (30°–70°; the 20° row, where the robot
/// did not move and the shift reads 0, is left out) and of its frequency
/// sweep at 55° (0.2 and 0.4 Hz).
#[must_use]
pub fn table1() -> Vec<FitRow> {
    let amp = |deg: f64, s: f64| FitRow {
        amplitude_rad: deg.to_radians(),
        frequency_hz: 0.3,
        phase_shift_secs: s,
    };
    let freq = |hz: f64, s: f64| FitRow {
        amplitude_rad: 55f64.to_radians(),
        frequency_hz: hz,
        phase_shift_secs: s,
    };
    vec![
        amp(30.0, 1.43),
        amp(40.0, 0.976),
        amp(50.0, 0.857),
        amp(60.0, 0.762),
        amp(70.0, 0.740),
        freq(0.2, 1.10),
        freq(0.4, 0.666),
    ]
}

/// Bounds and start of one fitted parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitParam {
    /// Lower bound (> 0).
    pub lo: f64,
    /// Upper bound (≥ lo).
    pub hi: f64,
    /// Start (inside the bounds).
    pub start: f64,
}

impl FitParam {
    fn check(&self, name: &str) -> Result<(), String> {
        if !(self.lo.is_finite() && self.hi.is_finite() && self.lo > 0.0 && self.hi >= self.lo) {
            return Err(format!(
                "{name} bounds must satisfy 0 < lo <= hi, got {}:{}",
                self.lo, self.hi
            ));
        }
        if !(self.start >= self.lo && self.start <= self.hi) {
            return Err(format!(
                "{name} start {} is outside its bounds {}:{}",
                self.start, self.lo, self.hi
            ));
        }
        Ok(())
    }

    /// The parameter of unknown x: ln p = ln lo + (ln hi − ln lo)·σ(x − LOG_SHIFT),
    /// σ the logistic function, so every x lies inside the bounds and the
    /// gradient never vanishes at a bound.
    fn project(&self, x: f64) -> f64 {
        let (a, b) = (self.lo.ln(), self.hi.ln());
        let sig = 1.0 / (1.0 + (LOG_SHIFT - x).exp());
        (a + (b - a) * sig).exp().clamp(self.lo, self.hi)
    }

    /// The unknown of the start (the inverse of [`Self::project`], kept
    /// off the bounds).
    fn unknown_of_start(&self) -> f64 {
        let (a, b) = (self.lo.ln(), self.hi.ln());
        let f = if b > a {
            ((self.start.ln() - a) / (b - a)).clamp(1e-3, 1.0 - 1e-3)
        } else {
            0.5
        };
        LOG_SHIFT + (f / (1.0 - f)).ln()
    }
}

/// One `fit` run, checked by [`FitJob::check`].
#[derive(Clone, Debug)]
pub struct FitJob {
    /// The model whose springs and dampers are fitted (a1 commanded).
    pub model: DynamicModel,
    /// The measurements.
    pub rows: Vec<FitRow>,
    /// The spring k, N·m/rad (every joint).
    pub spring: FitParam,
    /// The damper d, N·m·s/rad (every joint).
    pub damping: FitParam,
    /// Most Levenberg–Marquardt iterations.
    pub max_iter: usize,
    /// Most input periods per steady-state run.
    pub max_cycles: usize,
    /// Steady-state tolerance per period (rad, rad/s).
    pub steady_tol: f64,
    /// The config file written with the fitted parameters, if any.
    pub config: Option<PathBuf>,
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    /// The fitted spring, N·m/rad.
    pub spring: f64,
    /// The fitted damper, N·m·s/rad.
    pub damping: f64,
    /// RMS residual at the fit (s).
    pub rms_secs: f64,
    /// Per row: the simulated steady-state phase shift (s; NaN where the
    /// run folded or failed) and whether the run settled.
    pub simulated: Vec<(f64, bool)>,
    /// Levenberg–Marquardt iterations done.
    pub iterations: usize,
    /// Whether the solver met its tolerance (otherwise the best point
    /// reached within the cap is reported).
    pub converged: bool,
}

impl FitJob {
    /// Checks the data and the bounds.
    ///
    /// # Errors
    /// [`InputError`]: no data rows, a non-finite or non-positive frequency,
    /// bad bounds or starts.
    pub fn check(&self) -> Result<()> {
        if self.rows.is_empty() {
            return Err(InputError::of("the fit needs at least one data row"));
        }
        for (k, r) in self.rows.iter().enumerate() {
            let ok = r.amplitude_rad.is_finite()
                && r.frequency_hz.is_finite()
                && r.frequency_hz > 0.0
                && r.phase_shift_secs.is_finite();
            if !ok {
                return Err(InputError::of(format!(
                    "data row {}: amplitude, positive frequency and phase shift must be finite numbers",
                    k + 1
                )));
            }
        }
        self.spring.check("spring").map_err(InputError::of)?;
        self.damping.check("damping").map_err(InputError::of)?;
        Ok(())
    }

    /// The model with spring `k` and damper `d` on every joint.
    fn model_with(&self, k: f64, d: f64) -> Result<DynamicModel> {
        let j = self.model.snake().joints();
        let p = self.model.params();
        let params = DynamicParams {
            spring_nm_per_rad: vec![k; j],
            damping_nms_per_rad: vec![d; j],
            ..p.clone()
        };
        Ok(DynamicModel::new(
            *self.model.snake(),
            params,
            self.model.commanded(),
        )?)
    }

    /// Simulated steady-state phase shift (s) and settled flag per row.
    fn simulate(&self, k: f64, d: f64) -> Result<Vec<(f64, bool)>> {
        let sw = Sweep {
            model: self.model_with(k, d)?,
            offset_rad: 0.0,
            steady_tol: self.steady_tol,
            max_cycles: self.max_cycles,
            samples_per_cycle: 64,
            options: Options::default(),
            points: self
                .rows
                .iter()
                .map(|r| SweepPoint {
                    amplitude_rad: r.amplitude_rad,
                    frequency_hz: r.frequency_hz,
                })
                .collect(),
            keep_trajectory: false,
        };
        Ok(sweep::run(&sw, false)
            .into_iter()
            .map(|r| match r {
                Ok(r) if !matches!(r.status, PointStatus::Folded { .. }) => {
                    (r.phase_shift_secs, r.status == PointStatus::Steady)
                }
                _ => (f64::NAN, false),
            })
            .collect())
    }

    /// Residuals (s) of simulated against measured shifts.
    fn residuals(&self, sim: &[(f64, bool)]) -> Vec<f64> {
        self.rows
            .iter()
            .zip(sim)
            .map(|(r, (s, _))| {
                let w = std::f64::consts::TAU * r.frequency_hz;
                if s.is_finite() {
                    wrap_angle(w * (s - r.phase_shift_secs)) / w
                } else {
                    0.5 / r.frequency_hz
                }
            })
            .collect()
    }

    /// Runs the fit and writes the config file asked for (planned before
    /// any work, written all or nothing).
    ///
    /// # Errors
    /// [`InputError`] for bad input or a bad output path; a model failure;
    /// I/O failures.
    pub fn run(&self) -> Result<FitResult> {
        self.check()?;
        let mut set = OutputSet::new();
        if let Some(p) = &self.config {
            set.plan(p, OutputKind::new("--config-out", "toml"))
                .map_err(InputError::of)?;
        }
        let (sp, dp) = (self.spring, self.damping);
        let x0 = vec![sp.unknown_of_start(), dp.unknown_of_start()];
        let res = |x: &[f64]| -> Result<Vec<f64>, String> {
            let sim = self
                .simulate(sp.project(x[0]), dp.project(x[1]))
                .map_err(|e| e.to_string())?;
            Ok(self.residuals(&sim))
        };
        let (best, converged) = match levenberg_marquardt(res, x0, self.max_iter, 1e-9) {
            Ok(s) => (s, true),
            Err(LmError::NoConvergence(s)) => (s, false),
            Err(LmError::Residual(e)) => anyhow::bail!("a fit evaluation failed: {e}"),
        };
        let (k, d) = (sp.project(best.x[0]), dp.project(best.x[1]));
        let simulated = self.simulate(k, d)?;
        let r = self.residuals(&simulated);
        let rms = (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
        let out = FitResult {
            spring: k,
            damping: d,
            rms_secs: rms,
            simulated,
            iterations: best.iterations,
            converged,
        };
        anyhow::ensure!(
            k.is_finite() && d.is_finite() && rms.is_finite(),
            "the fit gave a non-finite result: nothing is written"
        );
        if let Some(p) = &self.config {
            set.stage(p, self.config_text(&out).as_bytes())?;
        }
        set.commit()?;
        Ok(out)
    }

    /// The fitted robot as a `simulate dynamic --config` file (its gait the
    /// first data row's input, 40 periods).
    #[must_use]
    pub fn config_text(&self, f: &FitResult) -> String {
        let md = &self.model;
        let p = md.params();
        let j = md.snake().joints();
        let list = |v: f64| {
            std::iter::repeat_n(format!("{v:?}"), j)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let r0 = self.rows.first().copied().unwrap_or(FitRow {
            amplitude_rad: 0.5,
            frequency_hz: 0.3,
            phase_shift_secs: 0.0,
        });
        let w = std::f64::consts::TAU * r0.frequency_hz;
        format!(
            "# Springs and dampers fitted by `snakephase fit` to {} measured phase shifts\n\
             # (RMS residual {:.4} s, {} iterations{}).\n\
             #   snakephase simulate dynamic --config THIS_FILE\n\
             # The same robot in a sweep: --links {} --link-length {} --mass-link {} \
             --mass-joint {} --inertia {} --spring {} --damping {}\n\
             links = {}\n\
             gait = [\"a1={:?}*cos({:?}*t)\"]\n\
             spring = [{}]\n\
             damping = [{}]\n\
             mass_link = {:?}\n\
             mass_joint = {:?}\n\
             inertia = {:?}\n\
             link_length = {:?}\n\
             t_end = {:?}\n\
             period = {:?}\n",
            self.rows.len(),
            f.rms_secs,
            f.iterations,
            if f.converged {
                ""
            } else {
                ", iteration cap reached"
            },
            md.snake().links(),
            md.snake().link_length(),
            p.mass_link_kg,
            p.mass_joint_kg,
            p.inertia_kg_m2,
            f.spring,
            f.damping,
            md.snake().links(),
            r0.amplitude_rad,
            w,
            list(f.spring),
            list(f.damping),
            p.mass_link_kg,
            p.mass_joint_kg,
            p.inertia_kg_m2,
            md.snake().link_length(),
            40.0 / r0.frequency_hz,
            1.0 / r0.frequency_hz,
        )
    }
}
