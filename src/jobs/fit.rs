//! Least-squares fit of the dynamic model's springs and dampers to
//! measured phase shifts: the steady-state lag of α_2 behind α_1 (s) of
//! every data point ([`snakephase::analysis::sweep::run_point`], each run to its
//! steady state) against the measured one, by Levenberg–Marquardt
//! (`snakephase::numerics::lm`, iterations capped).
//!
//! The unknowns are one spring k (N·m/rad) and one damper d (N·m·s/rad)
//! shared by every joint; masses, inertia and the link length stay as
//! given. They are searched as ln k and ln d in the box of their bounds by
//! projected Levenberg–Marquardt
//! (`numerics::lm::levenberg_marquardt_bounded`), which can leave a
//! bound it has reached; the forward-difference step is [`LOG_STEP`] in
//! ln p (0.1 %), well above the noise of a steady-state phase. With
//! `starts` > 1 the fit runs again from further starts spread over the box
//! (a Halton sequence in ln k, ln d) and keeps the lowest residual, since
//! the steady-state phase is not convex in (k, d) and has several local
//! minima.
//!
//! The residual of a point is wrap(φ_sim − φ_meas)/ω (s), φ = 2πf·shift, so
//! a lag near ±T/2 is compared across the wrap; a point whose run folds or
//! fails counts T/2 (the largest possible lag error).

use std::path::PathBuf;

use rayon::prelude::*;

use anyhow::Result;

use super::InputError;
use snakephase::analysis::sweep::{self, PointStatus, Sweep, SweepPoint};
use snakephase::export::{OutputKind, OutputSet};
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::numerics::lm::{levenberg_marquardt_bounded, Bound, BoundedOptions, LmStop};
use snakephase::numerics::wrap_angle;
use snakephase::sim::integrator::Options;

/// Forward-difference step of the unknowns ln k and ln d.
pub(crate) const LOG_STEP: f64 = 1e-3;

/// Longest step of ln k or ln d per trial (a factor e): the Gauss–Newton
/// step of a saturating phase is often far longer than its model holds,
/// and an unlimited one lands in a corner of the box.
pub(crate) const MAX_LOG_STEP: f64 = 1.0;

pub(crate) use snakephase::model::dynamics::SCALED_ROBOT;

/// The columns of a measured-data CSV, by name: input amplitude (deg),
/// input frequency (Hz), measured lag of α_2 behind α_1 (s).
pub(crate) const DATA_COLUMNS: [&str; 3] = ["amplitude_deg", "frequency_hz", "phase_shift_s"];

/// One measurement: the input α_1 = A cos 2πft and the measured lag of α_2
/// behind α_1 (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FitRow {
    /// Input amplitude A (rad).
    pub(crate) amplitude_rad: f64,
    /// Input frequency f (Hz).
    pub(crate) frequency_hz: f64,
    /// Measured phase shift (s, positive = α_2 later).
    pub(crate) phase_shift_secs: f64,
}

/// Table 1 of Dear et al., IJRR 2020: the phase shifts (s) of the 3-link
/// robot's amplitude sweep at 0.3 Hz (30°–70°; the 20° row, where the robot
/// did not move and the shift reads 0, is left out) and of its frequency
/// sweep at 55° (0.2 and 0.4 Hz).
#[must_use]
pub(crate) fn table1() -> Vec<FitRow> {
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
pub(crate) struct FitParam {
    /// Lower bound (> 0).
    pub(crate) lo: f64,
    /// Upper bound (≥ lo).
    pub(crate) hi: f64,
    /// Start (inside the bounds).
    pub(crate) start: f64,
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

    /// The unknown's box, ln lo ..= ln hi.
    fn log_bounds(&self) -> (f64, f64) {
        (self.lo.ln(), self.hi.ln())
    }
}

/// Why a fit stopped, and where: the solver's reason and the bounds the
/// fitted spring and damper sit on. Its text is the one the command prints
/// and the config file records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Stop {
    /// The solver's reason (of the start that gave the fit).
    pub(crate) reason: LmStop,
    /// The bound the spring ends on, if any.
    pub(crate) spring: Option<Bound>,
    /// The bound the damper ends on, if any.
    pub(crate) damping: Option<Bound>,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let why = match self.reason {
            LmStop::Converged => "the residual met its tolerance",
            LmStop::PinnedByBounds => {
                "the bounds: each parameter is fixed (LO = HI) or held on a bound that the residual's descent presses against"
            }
            LmStop::NoDescent => {
                "a local minimum: no step lowered the residual, down to the resolution of the steady-state phases"
            }
            LmStop::IterationCap => {
                "the iteration cap, while the residual still fell: the best point so far, not a minimum"
            }
        };
        write!(f, "stopped at {why}")?;
        let word = |b: Bound| match b {
            Bound::Lower => "lower",
            Bound::Upper => "upper",
        };
        for (name, b) in [("spring", self.spring), ("damper", self.damping)] {
            if let Some(b) = b {
                write!(f, "; the {name} is on its {} bound", word(b))?;
            }
        }
        Ok(())
    }
}

/// Element `index` (≥ 1) of the Halton sequence in `base`, in (0, 1).
fn halton(mut index: usize, base: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while index > 0 {
        f /= base as f64;
        r += f * (index % base) as f64;
        index /= base;
    }
    r
}

/// One `fit` run, checked by [`FitJob::check`].
#[derive(Clone, Debug)]
pub(crate) struct FitJob {
    /// The model whose springs and dampers are fitted (a1 commanded).
    pub(crate) model: DynamicModel,
    /// The measurements.
    pub(crate) rows: Vec<FitRow>,
    /// The spring k, N·m/rad (every joint).
    pub(crate) spring: FitParam,
    /// The damper d, N·m·s/rad (every joint).
    pub(crate) damping: FitParam,
    /// Most Levenberg–Marquardt iterations per start.
    pub(crate) max_iter: usize,
    /// Starts: the given one, then `starts − 1` spread over the box.
    pub(crate) starts: usize,
    /// Most input periods per steady-state run.
    pub(crate) max_cycles: usize,
    /// Steady-state tolerance per period (rad, rad/s).
    pub(crate) steady_tol: f64,
    /// The config file written with the fitted parameters, if any.
    pub(crate) config: Option<PathBuf>,
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FitResult {
    /// The fitted spring, N·m/rad.
    pub(crate) spring: f64,
    /// The fitted damper, N·m·s/rad.
    pub(crate) damping: f64,
    /// RMS residual at the fit (s).
    pub(crate) rms_secs: f64,
    /// Per row: the simulated steady-state phase shift (s; NaN where the
    /// run folded or failed) and whether the run settled.
    pub(crate) simulated: Vec<(f64, bool)>,
    /// Levenberg–Marquardt iterations done, over every start.
    pub(crate) iterations: usize,
    /// Why the start that gave the fit stopped, and where.
    pub(crate) stop: Stop,
    /// Per start: (start spring, start damper, fitted spring, fitted damper,
    /// RMS residual in s), in the order run; the fit is the lowest.
    pub(crate) runs: Vec<[f64; 5]>,
}

impl FitJob {
    /// Checks the data and the bounds.
    ///
    /// # Errors
    /// [`InputError`]: no data rows, a non-finite or non-positive frequency,
    /// bad bounds or starts.
    pub(crate) fn check(&self) -> Result<()> {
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
        if self.starts == 0 {
            return Err(InputError::of("the fit needs at least one start"));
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
        Ok(sweep::run(&sw, &|| {})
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
    pub(crate) fn run(&self) -> Result<FitResult> {
        self.check()?;
        let mut set = OutputSet::new();
        if let Some(p) = &self.config {
            set.plan(p, OutputKind::new("--config-out", "toml"))
                .map_err(InputError::of)?;
        }
        let (sp, dp) = (self.spring, self.damping);
        let ((k_lo, k_hi), (d_lo, d_hi)) = (sp.log_bounds(), dp.log_bounds());
        let opts = BoundedOptions {
            lower: vec![k_lo, d_lo],
            upper: vec![k_hi, d_hi],
            step: vec![LOG_STEP; 2],
            max_step: MAX_LOG_STEP,
            max_iter: self.max_iter,
            tol: 1e-9,
        };
        let res = |x: &[f64]| -> Result<Vec<f64>, String> {
            let sim = self
                .simulate(x[0].exp(), x[1].exp())
                .map_err(|e| e.to_string())?;
            Ok(self.residuals(&sim))
        };
        let rows = self.rows.len() as f64;
        let x0s: Vec<[f64; 2]> = (0..self.starts.max(1))
            .map(|s| {
                if s == 0 {
                    [sp.start.ln(), dp.start.ln()]
                } else {
                    let (u, v) = (halton(s, 2), halton(s, 3));
                    [k_lo + (k_hi - k_lo) * u, d_lo + (d_hi - d_lo) * v]
                }
            })
            .collect();
        // The starts run side by side (each evaluation's runs are parallel
        // too, but there are only as many as data rows).
        let sols = x0s
            .par_iter()
            .map(|x0| levenberg_marquardt_bounded(res, x0, &opts))
            .collect::<Result<Vec<_>, String>>()
            .map_err(|e| anyhow::anyhow!("a fit evaluation failed: {e}"))?;
        let iterations = sols.iter().map(|s| s.iterations).sum();
        let runs = x0s
            .iter()
            .zip(&sols)
            .map(|(x0, sol)| {
                [
                    x0[0].exp(),
                    x0[1].exp(),
                    sol.x[0].exp(),
                    sol.x[1].exp(),
                    sol.residual_norm / rows.sqrt(),
                ]
            })
            .collect();
        // The first of the lowest, so a tie keeps the given start.
        let best = sols.into_iter().reduce(|b, s| {
            if s.residual_norm < b.residual_norm {
                s
            } else {
                b
            }
        });
        let Some(best) = best else {
            anyhow::bail!("the fit ran no start");
        };
        let (k, d) = (
            best.x[0].exp().clamp(sp.lo, sp.hi),
            best.x[1].exp().clamp(dp.lo, dp.hi),
        );
        let simulated = self.simulate(k, d)?;
        let r = self.residuals(&simulated);
        let rms = (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
        let out = FitResult {
            spring: k,
            damping: d,
            rms_secs: rms,
            simulated,
            iterations,
            stop: Stop {
                reason: best.stop,
                // A fixed parameter (LO = HI) is on no bound worth naming.
                spring: best.at_bound[0].filter(|_| sp.hi > sp.lo),
                damping: best.at_bound[1].filter(|_| dp.hi > dp.lo),
            },
            runs,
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
    pub(crate) fn config_text(&self, f: &FitResult) -> String {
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
             # (RMS residual {:.4} s, {} iterations from {} start(s); {}).\n\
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
            f.runs.len(),
            f.stop,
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
