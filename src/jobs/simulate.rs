//! Simulation runs: the kinematic model (§3, two commanded joints) and the
//! dynamic model (§4, one commanded joint, springs and dampers), with what a
//! run reports: the per-cycle table (displacement per gait period, after
//! [`snakephase::analysis::steady`]), the JSON summary and the way it ended. The
//! files go through [`snakephase::export`]; trajectories in the one CSV schema.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context as _, Result};
use serde_json::{json, Value};

use super::{InputError, Stages};
use snakephase::analysis::orbit::OrbitProblem;
use snakephase::analysis::steady;
use snakephase::export::{self, OutputError, OutputKind, OutputSet};
use snakephase::gait::JointInput;
use snakephase::model::dynamics::DynamicModel;
use snakephase::model::Snake;
use snakephase::plots::run_figure::{self, Drawing, Drawn, RunView};
use snakephase::sim::dynamic::{DynamicRun, DynamicSim};
use snakephase::sim::frame::{in_frame, BodyFrame};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{self, KinematicRun, KinematicSetup};
use snakephase::sim::{Ending, RowSink, SimError, Trajectory};

/// Files a simulation writes; `None` writes nothing of that kind.
#[derive(Debug, Clone, Default)]
pub(crate) struct SimOutputs {
    /// Trajectory CSV (the schema of [`snakephase::export`]).
    pub(crate) csv: Option<PathBuf>,
    /// Whether the CSV carries the joint rates `da1..` (rad/s).
    pub(crate) rates: bool,
    /// JSON summary.
    pub(crate) summary: Option<PathBuf>,
    /// `.npy` array: see [`kinematic_npy`].
    pub(crate) npy: Option<PathBuf>,
    /// The run figure (PNG, SVG) and animation (GIF), and how they are drawn.
    pub(crate) drawing: Drawing,
}

impl SimOutputs {
    /// Checks every output path before any work (file names, folders,
    /// `.npy` extension, no two outputs on one file).
    ///
    /// # Errors
    /// [`export::OutputError`] (bad input).
    pub(crate) fn plan(&self) -> Result<OutputSet, OutputError> {
        let mut set = OutputSet::new();
        if let Some(p) = &self.csv {
            set.plan(p, OutputKind::any("--csv"))?;
        }
        if let Some(p) = &self.npy {
            set.plan(p, OutputKind::new("--npy", "npy"))?;
        }
        if let Some(p) = &self.summary {
            set.plan(p, OutputKind::any("--summary"))?;
        }
        if let Some(p) = &self.drawing.png {
            set.plan(p, OutputKind::new("--png", "png"))?;
        }
        if let Some(p) = &self.drawing.svg {
            set.plan(p, OutputKind::new("--svg", "svg"))?;
        }
        if let Some(p) = &self.drawing.gif {
            set.plan(p, OutputKind::new("--gif", "gif"))?;
        }
        Ok(set)
    }
}

/// What the per-cycle estimates of a summary approximate, as its
/// `estimates` entry says.
const ESTIMATES_NOTE: &str = "per cycle: displacement_body is simulated; bvi is the body-velocity integral (eq 10) of the kinematic connection of the commanded pair along the cycle's path; cbvi is the corrected estimate, the integral of the total Lie bracket D(-A) over the region the pair's loop encloses with the other joints held at their mean over the cycle";

/// Where the per-cycle numbers are read, as a summary's `frame_note` says.
const FRAME_NOTE: &str = "displacement_body, bvi and cbvi are in link 1's frame at the cycle's start; with a frame other than link:1, displacement_frame and bvi_frame are the displacement and the body-velocity integral (trapezoid rule over the samples) of that frame";

/// The note on a dynamic run's estimates.
const DYNAMIC_NOTE: &str = "dynamic run: both estimates take the kinematic connection of the pair a1-a2 as if both were commanded: the passive joints a3.. enter bvi only through their values along the path (their own rates are left out) and cbvi at their mean over the cycle; momentum is not modelled";

/// Cells per axis of a cycle's corrected estimate.
const CBVI_CELLS: usize = 128;
/// Sub-cells per axis of the cells the loop passes through.
const CBVI_SUB: usize = 8;

/// A cycle's BVI and corrected estimate (x, y, θ; R, R, rad), `None` where
/// not defined.
type Estimates = (Option<[f64; 3]>, Option<[f64; 3]>);

/// The BVI and the corrected estimate of every cycle for the loop of the
/// joints `pair` (0-based): the BVI from ζ where the run carries it,
/// otherwise along the cycle's samples; `None` where the loop meets a
/// singular configuration.
fn cycle_estimates(
    snake: &Snake,
    pair: (usize, usize),
    tr: &Trajectory,
    cycles: &[steady::Cycle],
    period_secs: f64,
) -> Vec<Estimates> {
    let Ok(cmd) = snakephase::model::Commanded::new(snake, pair.0 + 1, pair.1 + 1) else {
        return vec![(None, None); cycles.len()];
    };
    cycles
        .iter()
        .map(|c| {
            let from = tr.t_secs.partition_point(|&t| t < c.t_start_secs - 1e-9);
            let to = tr
                .t_secs
                .partition_point(|&t| t <= c.t_start_secs + period_secs + 1e-9);
            let (path, plane) = run_figure::cycle_path(tr, from..to.max(from), pair);
            let slices: Vec<(usize, f64)> = (0..snake.joints())
                .filter(|&j| j != pair.0 && j != pair.1)
                .map(|j| {
                    (
                        j,
                        path.iter().map(|b| b[j]).sum::<f64>() / path.len().max(1) as f64,
                    )
                })
                .collect();
            let bvi = c
                .bvi
                .or_else(|| snakephase::analysis::bvi::loop_integral(snake, cmd, &path).ok());
            let cbvi = snakephase::field::area::area_integral_refined(
                snake,
                cmd,
                &plane,
                &slices,
                CBVI_CELLS,
                snakephase::field::area::Height::Total,
                CBVI_SUB,
            )
            .ok();
            (bvi, cbvi)
        })
        .collect()
}

/// The estimate of `est` closer to `d` (Euclidean over x, y, θ), if both exist.
fn closer(d: [f64; 3], bvi: Option<[f64; 3]>, cbvi: Option<[f64; 3]>) -> Value {
    let dist = |e: [f64; 3]| (0..3).map(|k| (e[k] - d[k]).powi(2)).sum::<f64>().sqrt();
    match (bvi, cbvi) {
        (Some(b), Some(c)) => json!(if dist(c) < dist(b) { "cbvi" } else { "bvi" }),
        _ => Value::Null,
    }
}

/// The per-cycle table of a summary: start time (s), net displacement in
/// the body frame at the cycle's start (R, R, rad), mean speed, the
/// joints' mismatch after one period (rad), and the estimates of
/// [`cycle_estimates`] (`bvi`, `cbvi`, and which is `closer`).
fn cycles_json(cycles: &[steady::Cycle], estimates: &[Estimates]) -> Vec<Value> {
    cycles
        .iter()
        .zip(estimates)
        .map(|(c, &(bvi, cbvi))| {
            json!({
                "t_start": c.t_start_secs,
                "displacement_body": c.displacement_body,
                "mean_speed": c.mean_speed,
                "joint_mismatch_rad": c.joint_mismatch_rad,
                "bvi": bvi,
                "cbvi": cbvi,
                "closer": closer(c.displacement_body, bvi, cbvi),
            })
        })
        .collect()
}

/// Adds each cycle's `displacement_frame` and `bvi_frame` in `frame` to the
/// per-cycle table, from link 1's body velocity `xi_head` per sample.
///
/// # Errors
/// [`InputError`] for a period the trajectory cannot be cut into.
fn add_frame_cycles(
    per_cycle: &mut [Value],
    frame: BodyFrame,
    snake: &Snake,
    tr: &Trajectory,
    xi_head: &[[f64; 3]],
    period_secs: f64,
) -> Result<()> {
    let (tr_f, zeta_f) = in_frame(frame, snake, tr, xi_head);
    let in_f = steady::cycles(&tr_f, Some(&zeta_f), period_secs).map_err(InputError::of)?;
    for (row, c) in per_cycle.iter_mut().zip(&in_f) {
        if let Some(m) = row.as_object_mut() {
            m.insert("displacement_frame".into(), json!(c.displacement_body));
            m.insert("bvi_frame".into(), json!(c.bvi));
        }
    }
    Ok(())
}

/// Link 1's body velocity ξ = (R(−θ)(ẋ, ẏ), θ̇) per sample of a dynamic
/// run, from its world velocities.
fn body_velocities(tr: &Trajectory, qd_world: &[Vec<f64>]) -> Vec<[f64; 3]> {
    tr.g_world
        .iter()
        .zip(qd_world)
        .map(|(g, qd)| {
            let (s, c) = g[2].sin_cos();
            [c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2]]
        })
        .collect()
}

/// JSON text of a summary.
fn json_bytes(v: &Value) -> Result<Vec<u8>> {
    serde_json::to_vec_pretty(v).context("encoding the summary")
}

/// One kinematic run, checked.
#[derive(Debug, Clone)]
pub(crate) struct KinematicJob {
    /// The robot, commanded joints, their inputs and the passive start.
    pub(crate) setup: KinematicSetup,
    /// End time, s.
    pub(crate) t_end_secs: f64,
    /// Integrator options.
    pub(crate) options: Options,
    /// Gait period of the per-cycle table, s.
    pub(crate) period_secs: f64,
    /// A frame besides link 1's in which the per-cycle displacement and
    /// body-velocity integral are also reported (`None`: link 1's only).
    pub(crate) frame: Option<BodyFrame>,
}

/// Maps a simulation failure: a bad start is bad input ([`InputError`]).
fn sim_error(e: SimError, what: &str) -> anyhow::Error {
    match e {
        e @ SimError::Setup(_) => InputError::of(e),
        e => anyhow::Error::new(e).context(format!("{what} simulation failed")),
    }
}

impl KinematicJob {
    /// Integrates the run with the CSV of `out` staged in `set` (planned
    /// from `out`) and written row by row while the run goes on;
    /// [`Self::finish`] stages the other files and commits.
    ///
    /// # Errors
    /// [`InputError`] for a singular or locked start; integrator failures;
    /// I/O failures of the CSV.
    pub(crate) fn run_staged(&self, out: &SimOutputs, set: &mut OutputSet) -> Result<KinematicRun> {
        let columns = (self.setup.snake.joints(), out.rates);
        streamed_csv(out, set, columns, "kinematic", |rows| {
            kinematic::simulate_with(self.setup.clone(), self.t_end_secs, &self.options, rows)
        })
    }

    /// The JSON summary of `run`: ending, final pose, constraint residual,
    /// the per-cycle table and the cycle from which the joints repeat.
    ///
    /// # Errors
    /// [`InputError`] for a period the trajectory cannot be cut into.
    pub(crate) fn summary(&self, run: &KinematicRun) -> Result<Value> {
        let tr = &run.trajectory;
        let cycles =
            steady::cycles(tr, Some(&run.zeta), self.period_secs).map_err(InputError::of)?;
        let steady_from = steady::steady_from(&cycles, 1e-3);
        let cmd = self.setup.commanded;
        let pair = (cmd.first.index(), cmd.second.index());
        let est = cycle_estimates(&self.setup.snake, pair, tr, &cycles, self.period_secs);
        let mut per_cycle = cycles_json(&cycles, &est);
        let frame = self.frame.filter(|f| !f.is_head());
        if let Some(f) = frame {
            add_frame_cycles(
                &mut per_cycle,
                f,
                &self.setup.snake,
                tr,
                &run.xi_body,
                self.period_secs,
            )?;
        }
        Ok(json!({
            "model": "kinematic",
            "frame": frame.map_or_else(|| "link:1".to_string(), |f| f.to_string()),
            "frame_note": FRAME_NOTE,
            "links": self.setup.snake.links(),
            "commanded": [cmd.first.to_string(), cmd.second.to_string()],
            "ending": ending_json(&tr.ending),
            "t_last": tr.t_secs.last().copied().unwrap_or(0.0),
            "samples": tr.len(),
            "g_final": tr.g_world.last().copied().unwrap_or([0.0; 3]),
            "constraint_residual": tr.constraint_residual,
            "period": self.period_secs,
            "steady_from_cycle": steady_from,
            "estimates": ESTIMATES_NOTE,
            "cycles": per_cycle,
            "stats": stats_json(tr),
            "command_line": export::command_line(),
            "provenance": export::Provenance::build().to_json(),
        }))
    }

    /// The run as [`run_figure`] draws it: the commanded pair's loop.
    #[must_use]
    pub(crate) fn view<'a>(&self, run: &'a KinematicRun, commanded: &'a [usize]) -> RunView<'a> {
        let cmd = self.setup.commanded;
        RunView {
            snake: self.setup.snake,
            trajectory: &run.trajectory,
            zeta: Some(&run.zeta),
            commanded,
            pair: (cmd.first.index(), cmd.second.index()),
            period_secs: self.period_secs,
        }
    }

    /// The commanded joints, 0-based.
    #[must_use]
    pub(crate) fn commanded(&self) -> Vec<usize> {
        let cmd = self.setup.commanded;
        vec![cmd.first.index(), cmd.second.index()]
    }

    /// Writes the files of `run` asked for in `out` into `set` (planned
    /// from `out`, the CSV staged in it already by [`Self::run_staged`] or
    /// not), the drawn ones (see [`run_figure::draw`]) among them, and
    /// commits them: all or nothing.
    ///
    /// # Errors
    /// Encoding and I/O failures; see [`Self::summary`].
    pub(crate) fn finish(
        &self,
        run: &KinematicRun,
        out: &SimOutputs,
        set: OutputSet,
        drawn: Option<Drawn>,
    ) -> Result<Vec<PathBuf>> {
        let files = RunFiles {
            snake: &self.setup.snake,
            trajectory: &run.trajectory,
            rates: out.rates,
        };
        files.commit(set, out, drawn, || self.summary(run))
    }
}

/// The `.npy` array of a kinematic trajectory, shape (samples, 4 + (m−1) + 3m):
/// t (s), x, y, θ, every joint angle (rad), then (x, y, θ) of every link
/// centre in the world frame.
///
/// # Errors
/// Encoder failures.
pub(crate) fn kinematic_npy(snake: &Snake, tr: &Trajectory) -> Result<Vec<u8>> {
    let m = snake.links();
    let cols = 4 + (m - 1) + 3 * m;
    let mut data = Vec::with_capacity(tr.len() * cols);
    for i in 0..tr.len() {
        data.push(tr.t_secs[i]);
        data.extend_from_slice(&tr.g_world[i]);
        data.extend_from_slice(&tr.b_rad[i]);
        for p in tr.link_poses_world(snake, i) {
            data.extend_from_slice(&p);
        }
    }
    export::encode_npy(&[tr.len() as u64, cols as u64], &data)
}

/// The ending as JSON: `{"kind": "completed"}`, or with the time and cause.
#[must_use]
pub(crate) fn ending_json(e: &Ending) -> Value {
    match *e {
        Ending::Completed => json!({"kind": "completed"}),
        Ending::Singular { t_secs, det } => {
            json!({"kind": "singular", "t": t_secs, "det_normalized": det})
        }
        Ending::Locked { t_secs, joint } => {
            json!({"kind": "locked", "t": t_secs, "joint": joint.to_string()})
        }
        Ending::Folded { t_secs, joint } => {
            json!({"kind": "folded", "t": t_secs, "joint": joint.to_string()})
        }
    }
}

/// A one-line note for a run that stopped early, `None` for a completed one.
#[must_use]
pub(crate) fn ending_note(e: &Ending) -> Option<String> {
    match *e {
        Ending::Completed => None,
        Ending::Singular { t_secs, det } => Some(format!(
            "stopped at t = {t_secs:.4} s: singular configuration (det {det:.3e})"
        )),
        Ending::Locked { t_secs, joint } => Some(format!(
            "stopped at t = {t_secs:.4} s: passive joint {joint} locked at ±pi"
        )),
        Ending::Folded { t_secs, joint } => Some(format!(
            "stopped at t = {t_secs:.4} s: passive joint {joint} folded (link on link, ±pi)"
        )),
    }
}

/// Runs `simulate` with the CSV of `out`, if any, staged in `set` and
/// written row by row as the samples are made (`joints` joints and, with
/// `rates`, their rates).
fn streamed_csv<R>(
    out: &SimOutputs,
    set: &mut OutputSet,
    (joints, rates): (usize, bool),
    what: &str,
    simulate: impl FnOnce(Option<&mut RowSink<'_>>) -> Result<R, SimError>,
) -> Result<R> {
    let Some(p) = &out.csv else {
        return simulate(None).map_err(|e| sim_error(e, what));
    };
    let file = set.stage_file(p)?;
    let mut table = export::TrajectoryCsv::new(file, joints, rates, export::CSV_PIECE);
    let mut rows = |tr: &Trajectory, i: usize| {
        export::check_finite_row(p, tr, i, rates).map_err(|e| SimError::Output(e.to_string()))?;
        table
            .row(tr, i)
            .map_err(|e| SimError::Output(format!("cannot write {}: {e}", p.display())))
    };
    let run = simulate(Some(&mut rows)).map_err(|e| sim_error(e, what))?;
    table
        .finish()
        .with_context(|| format!("cannot write {}", p.display()))?;
    Ok(run)
}

/// Integrator statistics as JSON.
fn stats_json(tr: &Trajectory) -> Value {
    json!({"steps": tr.stats.steps, "rejected": tr.stats.rejected, "rhs_evals": tr.stats.rhs_evals})
}

/// One dynamic run, checked.
#[derive(Debug, Clone)]
pub(crate) struct DynamicJob {
    /// The model (robot, parameters, commanded joint).
    pub(crate) model: DynamicModel,
    /// The commanded joint's input.
    pub(crate) input: Arc<dyn JointInput>,
    /// Initial joint angles, rad (m − 1; the commanded one is overwritten).
    pub(crate) b0_rad: Vec<f64>,
    /// Initial rates of the passive joints, rad/s, in joint order; `None`
    /// starts from rest (an impulsive start with the input's rate). Given,
    /// the start's velocities are the consistent ones nearest to them in
    /// the kinetic-energy metric, as the orbit search lifts its states
    /// ([`OrbitProblem::lift`]).
    pub(crate) passive_rates: Option<Vec<f64>>,
    /// End time, s.
    pub(crate) t_end_secs: f64,
    /// Integrator options.
    pub(crate) options: Options,
    /// Baumgarte rate of the constraint stabilisation, 1/s.
    pub(crate) baumgarte_per_sec: f64,
    /// Gait period of the per-cycle table, s.
    pub(crate) period_secs: f64,
    /// A frame besides link 1's for the per-cycle displacement and BVI.
    pub(crate) frame: Option<BodyFrame>,
}

impl DynamicJob {
    /// Integrates the run from rest at the origin with the CSV of `out` staged in `set` (planned from
    /// `out`) and written row by row while the run goes on;
    /// [`Self::finish`] stages the other files and commits.
    ///
    /// # Errors
    /// [`InputError`] for a bad start; integrator failures; I/O failures
    /// of the CSV.
    pub(crate) fn run_staged(&self, out: &SimOutputs, set: &mut OutputSet) -> Result<DynamicRun> {
        // The dynamic CSV always carries the joint rates.
        let columns = (self.model.snake().joints(), true);
        streamed_csv(out, set, columns, "dynamic", |rows| self.simulate(rows))
    }

    /// The run, its samples handed to `rows` as they are made.
    fn simulate(&self, rows: Option<&mut RowSink<'_>>) -> Result<DynamicRun, SimError> {
        let mut sim = DynamicSim::new(self.model.clone(), self.input.clone());
        sim.baumgarte_per_sec = self.baumgarte_per_sec;
        let y0 = match &self.passive_rates {
            None => sim.initial_state(0.0, [0.0; 3], &self.b0_rad)?,
            Some(rates) => {
                let pb =
                    OrbitProblem::new(self.model.clone(), self.input.clone(), self.period_secs);
                let c = self.model.commanded().index();
                let mut s: Vec<f64> = (0..self.b0_rad.len())
                    .filter(|&j| j != c)
                    .map(|j| self.b0_rad[j])
                    .collect();
                s.extend(rates);
                pb.lift(0.0, &s)
                    .map_err(|e| SimError::Setup(format!("the start with joint rates: {e}")))?
            }
        };
        sim.run_with(0.0, &y0, self.t_end_secs, &self.options, rows)
    }

    /// The JSON summary of `run`: parameters, ending, final pose, constraint
    /// residual and the per-cycle table.
    ///
    /// # Errors
    /// [`InputError`] for a period the trajectory cannot be cut into.
    pub(crate) fn summary(&self, run: &DynamicRun) -> Result<Value> {
        let tr = &run.trajectory;
        let cycles = steady::cycles(tr, None, self.period_secs).map_err(InputError::of)?;
        let est = cycle_estimates(self.model.snake(), (0, 1), tr, &cycles, self.period_secs);
        let mut per_cycle = cycles_json(&cycles, &est);
        let frame = self.frame.filter(|f| !f.is_head());
        if let Some(f) = frame.filter(|_| run.qd_world.len() == tr.len()) {
            let xi = body_velocities(tr, &run.qd_world);
            add_frame_cycles(
                &mut per_cycle,
                f,
                self.model.snake(),
                tr,
                &xi,
                self.period_secs,
            )?;
        }
        let p = self.model.params();
        Ok(json!({
            "model": "dynamic",
            "frame": frame.map_or_else(|| "link:1".to_string(), |f| f.to_string()),
            "frame_note": FRAME_NOTE,
            "links": self.model.snake().links(),
            "commanded": self.model.commanded().to_string(),
            "parameters": {
                "mass_link": p.mass_link_kg, "mass_joint": p.mass_joint_kg, "inertia": p.inertia_kg_m2,
                "link_length": self.model.snake().link_length(),
                "spring": p.spring_nm_per_rad, "damping": p.damping_nms_per_rad,
                "baumgarte": self.baumgarte_per_sec,
            },
            "ending": Self::ending(run),
            "t_last": tr.t_secs.last().copied().unwrap_or(0.0),
            "samples": tr.len(),
            "g_final": tr.g_world.last().copied().unwrap_or([0.0; 3]),
            "constraint_residual": tr.constraint_residual,
            "rank_deficient_evals": run.rank_deficient_evals,
            "start": self.start_json(tr),
            "period": self.period_secs,
            "estimates": format!("{ESTIMATES_NOTE}; {DYNAMIC_NOTE}"),
            "cycles": per_cycle,
            "stats": stats_json(tr),
            "command_line": export::command_line(),
            "provenance": export::Provenance::build().to_json(),
        }))
    }

    /// How the run started: from rest, or with the passive joints' rates
    /// asked for, and the joints' angles and rates of its first sample.
    fn start_json(&self, tr: &Trajectory) -> Value {
        json!({
            "from": if self.passive_rates.is_some() { "rates" } else { "rest" },
            "joint_angles": tr.b_rad.first(),
            "joint_rates": tr.b_rate.first(),
        })
    }

    /// How `run` ended, as its summary says: `{"kind": …}`.
    #[must_use]
    pub(crate) fn ending(run: &DynamicRun) -> Value {
        json!({"kind": run.trajectory.ending.kind()})
    }

    /// The run as [`run_figure`] draws it: the α1–α2 loop.
    #[must_use]
    pub(crate) fn view<'a>(&self, run: &'a DynamicRun, commanded: &'a [usize]) -> RunView<'a> {
        RunView {
            snake: *self.model.snake(),
            trajectory: &run.trajectory,
            zeta: None,
            commanded,
            pair: (0, 1),
            period_secs: self.period_secs,
        }
    }

    /// The commanded joint, 0-based.
    #[must_use]
    pub(crate) fn commanded(&self) -> Vec<usize> {
        vec![self.model.commanded().index()]
    }

    /// Writes the files of `run` asked for in `out` into `set` (planned
    /// from `out`, the CSV staged in it already by [`Self::run_staged`] or
    /// not), the drawn ones among them, and commits them: all or nothing.
    /// The CSV always carries the joint rates.
    ///
    /// # Errors
    /// Encoding and I/O failures; see [`Self::summary`].
    pub(crate) fn finish(
        &self,
        run: &DynamicRun,
        out: &SimOutputs,
        set: OutputSet,
        drawn: Option<Drawn>,
    ) -> Result<Vec<PathBuf>> {
        let files = RunFiles {
            snake: self.model.snake(),
            trajectory: &run.trajectory,
            rates: true,
        };
        files.commit(set, out, drawn, || self.summary(run))
    }
}

/// What the files of a run are made from.
struct RunFiles<'a> {
    snake: &'a Snake,
    trajectory: &'a Trajectory,
    /// Whether the CSV carries the joint rates.
    rates: bool,
}

impl RunFiles<'_> {
    /// Stages into `set` the drawn files, the CSV of `out` (unless it was
    /// staged while the run went on), the `.npy` and the summary, and
    /// commits them.
    fn commit(
        &self,
        mut set: OutputSet,
        out: &SimOutputs,
        drawn: Option<Drawn>,
        summary: impl FnOnce() -> Result<Value>,
    ) -> Result<Vec<PathBuf>> {
        for (p, bytes) in drawn.map(|d| d.files).unwrap_or_default() {
            set.stage(&p, &bytes)?;
        }
        // Everything is encoded first: a failure leaves no file behind.
        let tr = self.trajectory;
        match &out.csv {
            Some(p) if !set.is_staged(p) => {
                export::check_finite_trajectory(p, tr, self.rates)?;
                set.stage_streamed(p, &mut |w| export::write_trajectory_csv(w, tr, self.rates))?;
            }
            _ => {}
        }
        if let Some(p) = &out.npy {
            set.stage(p, &kinematic_npy(self.snake, tr)?)?;
        }
        if let Some(p) = &out.summary {
            set.stage(p, &json_bytes(&summary()?)?)?;
        }
        set.commit()
    }
}

/// Draws a run when `out` asks for a figure or an animation.
///
/// # Errors
/// See [`run_figure::draw`].
pub(crate) fn draw(
    view: &RunView<'_>,
    out: &SimOutputs,
    progress: &dyn Fn(usize, usize),
    stages: &mut Stages,
) -> Result<Option<Drawn>> {
    if !out.drawing.any() {
        return Ok(None);
    }
    run_figure::draw(view, &out.drawing, progress, stages).map(Some)
}

/// The one-line summary of a run that writes nothing: distance per cycle
/// over the last full cycle and how it ended.
///
/// # Errors
/// [`InputError`] for a period the trajectory cannot be cut into.
pub(crate) fn one_line(view: &RunView<'_>) -> Result<String> {
    let cycles =
        steady::cycles(view.trajectory, view.zeta, view.period_secs).map_err(InputError::of)?;
    let ending = snakephase::plots::run::ending_text(&view.trajectory.ending);
    Ok(match cycles.last() {
        Some(c) => {
            let [x, y, th] = c.displacement_body;
            format!(
                "distance per cycle {:.4} R (dx {}, dy {} R, dθ {} rad, T = {:.4} s, {} cycles); run {}",
                x.hypot(y),
                super::signed4(x),
                super::signed4(y),
                super::signed4(th),
                view.period_secs,
                cycles.len(),
                ending.replace("α_{", "a").replace('}', "")
            )
        }
        None => format!(
            "shorter than one cycle (T = {:.4} s); run {}",
            view.period_secs,
            ending.replace("α_{", "a").replace('}', "")
        ),
    })
}
