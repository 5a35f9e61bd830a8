//! The embedding facade: each function takes a command's arguments as the
//! `snakephase` binary would (flags and values as strings, without the
//! program and command names), checks them with the command line's own
//! parser and configuration, runs the command's job and returns what its
//! files would hold — fields, trajectories, summaries, orbits, the best
//! gait, figures — in memory. Nothing is written and nothing is printed.
//!
//! Errors carry the message the command line prints (without its
//! `error: ` prefix) and say whether the input was at fault (the binary's
//! exit code 2) or the work failed (exit code 1).

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use crate::jobs::optimize::Problem;
use clap::Parser as _;
use serde_json::{json, Value};
use snakephase::engine::Engine;
use snakephase::export::OutputSet;
use snakephase::field::Values;
use snakephase::gpu::{Backend, Context};
use snakephase::plots::run_figure::{self, Drawing};
use snakephase::sim::dynamic::DynamicRun;
use snakephase::sim::kinematic::KinematicRun;
use snakephase::sim::Trajectory;

use crate::cli::{self, Command};
use crate::jobs;
use crate::jobs::simulate::{DynamicJob, KinematicJob, SimOutputs};

/// A call that did not succeed: bad input, or a failure while working.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    bad_input: bool,
    message: String,
}

impl Error {
    /// Whether the input was at fault (the command line's exit code 2)
    /// rather than the work (exit code 1).
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        self.bad_input
    }

    /// The message, as the command line prints it after `error: `.
    #[must_use]
    pub fn message(&self) -> &str {
        &self.message
    }

    fn bad_input(message: impl Into<String>) -> Self {
        Self {
            bad_input: true,
            message: message.into(),
        }
    }

    /// A job's error, classified as the binary classifies it.
    fn of(e: &anyhow::Error) -> Self {
        Self {
            bad_input: cli::is_usage(e),
            message: format!("{e:#}").replace('\n', " "),
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// `snakephase <words…> <args…>` parsed by the command line's parser.
fn parse(words: &[&str], args: &[String]) -> Result<Command, Error> {
    let argv = std::iter::once("snakephase")
        .chain(words.iter().copied())
        .chain(args.iter().map(String::as_str));
    cli::Cli::try_parse_from(argv)
        .map(|c| c.command)
        .map_err(|e| {
            let line = cli::one_line(&e.to_string());
            Error::bad_input(line.strip_prefix("error: ").unwrap_or(&line))
        })
}

/// The error for arguments that parsed into another command than asked
/// for (a `--help` or a subcommand name among the values).
fn not_the_command(words: &[&str]) -> Error {
    Error::bad_input(format!(
        "the arguments do not make a `snakephase {}` command",
        words.join(" ")
    ))
}

/// Refuses file outputs: results come back in memory here.
fn no_files(flags: &[(&str, bool)]) -> Result<(), Error> {
    let given: Vec<&str> = flags.iter().filter(|f| f.1).map(|f| f.0).collect();
    if given.is_empty() {
        return Ok(());
    }
    Err(Error::bad_input(format!(
        "{} write files; embedded, the results come back as values instead",
        given.join(", ")
    )))
}

/// GPU contexts made so far, one per backend, kept for later calls.
static CONTEXTS: Mutex<Vec<(Backend, Arc<Context>)>> = Mutex::new(Vec::new());

/// The process's GPU context on `backend`, made on first use.
///
/// # Errors
/// No adapter on the backend, or the device cannot be created.
fn context(backend: Backend) -> Result<Arc<Context>, Error> {
    let mut all = CONTEXTS.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((_, c)) = all.iter().find(|(b, _)| *b == backend) {
        return Ok(c.clone());
    }
    let c = Arc::new(Context::new(backend).map_err(|e| Error::of(&anyhow::Error::new(e)))?);
    all.push((backend, c.clone()));
    Ok(c)
}

/// One evaluated field component, as `field --npy` stores it.
#[derive(Debug, Clone)]
pub struct FieldArray {
    /// The component's name (`dA_x`).
    pub component: String,
    /// Points along α_i (columns).
    pub nx: usize,
    /// Points along α_j (rows).
    pub ny: usize,
    /// Values per point: 1, or 2 for the vector components.
    pub channels: usize,
    /// `ny × nx × channels` values, row-major, in f64 (f32 results
    /// widened exactly); NaN where masked.
    pub values: Vec<f64>,
    /// `ny × nx`: true where the value is valid.
    pub mask: Vec<bool>,
    /// The α_i coordinate of each column, rad.
    pub x: Vec<f64>,
    /// The α_j coordinate of each row, rad.
    pub y: Vec<f64>,
    /// The sidecar JSON `field --npy` writes beside the array (its
    /// `values` and `mask` file names null).
    pub meta: Value,
}

/// `snakephase field <args>`: every component asked for, raw (never
/// display-scaled). The figure options are checked and have no effect;
/// file outputs are refused.
///
/// # Errors
/// Bad arguments as the command line words them; GPU failures.
pub fn field(args: &[String]) -> Result<Vec<FieldArray>, Error> {
    let Command::Field(a) = parse(&["field"], args)? else {
        return Err(not_the_command(&["field"]));
    };
    no_files(&[
        ("--npy", a.npy.path.is_some()),
        ("--npy-scaled", a.npy_scaled.is_some()),
        ("--png", a.png.path.is_some()),
        ("--svg", a.svg.path.is_some()),
        ("--summary", a.summary.is_some()),
    ])?;
    let cfg = a.to_config().map_err(|e| Error::of(&e))?;
    let job = snakephase::engine::FieldJob {
        arctan: None,
        ..cfg.job.clone()
    };
    let (fields, adapter) = match job.engine {
        Engine::Cpu => (
            job.evaluate_cpu()
                .map_err(|e| Error::of(&jobs::InputError::of(e)))?,
            None,
        ),
        Engine::Gpu(precision) => {
            let ctx = context(cfg.backend)?;
            let f = job
                .evaluate_gpu(&ctx, precision)
                .map_err(|e| Error::of(&e))?;
            (f, Some(ctx.describe()))
        }
    };
    let none = [PathBuf::new(), PathBuf::new(), PathBuf::new()];
    Ok(fields
        .into_iter()
        .map(|f| {
            let meta = jobs::field::sidecar_json(&f, &none, job.engine, adapter.as_deref());
            let channels = f.channels();
            let valid = f.valid;
            let widen = |k: usize, v: f64| if valid[k / channels] { v } else { f64::NAN };
            let values: Vec<f64> = match &f.values {
                Values::F32(v) => v
                    .iter()
                    .enumerate()
                    .map(|(k, &x)| widen(k, f64::from(x)))
                    .collect(),
                Values::F64(v) => v.iter().enumerate().map(|(k, &x)| widen(k, x)).collect(),
            };
            let (gx, gy) = (&f.grid.x, &f.grid.y);
            FieldArray {
                component: f.component.name(),
                nx: gx.n,
                ny: gy.n,
                channels,
                values,
                x: (0..gx.n).map(|k| gx.at(k)).collect(),
                y: (0..gy.n).map(|k| gy.at(k)).collect(),
                mask: valid,
                meta,
            }
        })
        .collect())
}

/// A finished simulation: its samples as the trajectory CSV's columns,
/// its summary and its figure.
pub struct Run {
    model: RunModel,
    columns: Vec<String>,
    data: Vec<f64>,
    drawing: Drawing,
}

/// The job and run of either model.
enum RunModel {
    Kinematic(Box<KinematicJob>, Box<KinematicRun>),
    Dynamic(Box<DynamicJob>, Box<DynamicRun>),
}

impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Run")
            .field("columns", &self.columns)
            .field("rows", &self.rows())
            .finish_non_exhaustive()
    }
}

/// The trajectory CSV's cells, row-major: t, x, y, θ, the joint angles,
/// then their rates when `rates`.
fn table(tr: &Trajectory, rates: bool) -> (Vec<String>, Vec<f64>) {
    let joints = tr.b_rad.first().map_or(0, Vec::len);
    let columns = snakephase::export::trajectory_header(joints, rates);
    let mut data = Vec::with_capacity(tr.len() * columns.len());
    for i in 0..tr.len() {
        data.push(tr.t_secs[i]);
        data.extend_from_slice(&tr.g_world[i]);
        data.extend_from_slice(&tr.b_rad[i]);
        if rates {
            data.extend_from_slice(&tr.b_rate[i]);
        }
    }
    (columns, data)
}

impl Run {
    /// The column names, as the CSV's header.
    #[must_use]
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Samples (rows).
    #[must_use]
    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len().max(1)
    }

    /// The samples, row-major (`rows × columns`).
    #[must_use]
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// How the run ended, as the summary's `ending`.
    #[must_use]
    pub fn ending(&self) -> Value {
        match &self.model {
            RunModel::Kinematic(_, run) => jobs::simulate::ending_json(&run.trajectory.ending),
            RunModel::Dynamic(_, run) => DynamicJob::ending(run),
        }
    }

    /// The JSON summary `--summary` writes.
    ///
    /// # Errors
    /// A gait period the trajectory cannot be cut into.
    pub fn summary(&self) -> Result<Value, Error> {
        match &self.model {
            RunModel::Kinematic(job, run) => job.summary(run),
            RunModel::Dynamic(job, run) => job.summary(run),
        }
        .map_err(|e| Error::of(&e))
    }

    /// The run figure `--png` writes, as PNG bytes.
    ///
    /// # Errors
    /// GPU, field and render failures.
    pub fn png(&self) -> Result<Vec<u8>, Error> {
        let commanded;
        let view = match &self.model {
            RunModel::Kinematic(job, run) => {
                commanded = job.commanded();
                job.view(run, &commanded)
            }
            RunModel::Dynamic(job, run) => {
                commanded = job.commanded();
                job.view(run, &commanded)
            }
        };
        let drawing = Drawing {
            png: Some(PathBuf::from("run.png")),
            ..self.drawing.clone()
        };
        let mut stages = jobs::Stages::default();
        let drawn = run_figure::draw(&view, &drawing, &|_, _| {}, &mut stages)
            .map_err(|e| Error::of(&e))?;
        drawn
            .files
            .into_iter()
            .next()
            .map(|(_, bytes)| bytes)
            .ok_or_else(|| Error::of(&anyhow::anyhow!("the run figure was not drawn")))
    }
}

/// The file options of a simulation, refused.
fn no_run_files(out: &SimOutputs) -> Result<(), Error> {
    no_files(&[
        ("--csv", out.csv.is_some()),
        ("--summary", out.summary.is_some()),
        ("--npy", out.npy.is_some()),
        ("--png", out.drawing.png.is_some()),
        ("--svg", out.drawing.svg.is_some()),
        ("--gif", out.drawing.gif.is_some()),
    ])
}

/// `snakephase simulate kinematic|dynamic <args>` (`model` names the
/// model): the run, with the columns the CSV would have.
///
/// # Errors
/// Bad arguments or a bad start as the command line words them;
/// integrator failures.
pub fn simulate(model: &str, args: &[String]) -> Result<Run, Error> {
    let words = ["simulate", model];
    let Command::Simulate(a) = parse(&words, args)? else {
        return Err(not_the_command(&words));
    };
    let mut set = OutputSet::new();
    match a.model {
        cli::simulate::Model::Kinematic(k) => {
            let cfg = cli::simulate::KinematicConfig::from_args(k).map_err(|e| Error::of(&e))?;
            no_run_files(&cfg.outputs)?;
            let run = cfg
                .job
                .run_staged(&cfg.outputs, &mut set)
                .map_err(|e| Error::of(&e))?;
            let (columns, data) = table(&run.trajectory, cfg.outputs.rates);
            Ok(Run {
                model: RunModel::Kinematic(Box::new(cfg.job), Box::new(run)),
                columns,
                data,
                drawing: cfg.outputs.drawing,
            })
        }
        cli::simulate::Model::Dynamic(d) => {
            let cfg =
                cli::simulate_dynamic::DynamicConfig::from_args(d).map_err(|e| Error::of(&e))?;
            no_run_files(&cfg.outputs)?;
            let run = cfg
                .job
                .run_staged(&cfg.outputs, &mut set)
                .map_err(|e| Error::of(&e))?;
            let (columns, data) = table(&run.trajectory, cfg.outputs.rates);
            Ok(Run {
                model: RunModel::Dynamic(Box::new(cfg.job), Box::new(run)),
                columns,
                data,
                drawing: cfg.outputs.drawing,
            })
        }
    }
}

/// `snakephase orbit kinematic|dynamic <args>`: the document `--json`
/// writes (the problem, `orbits`, and `starts` for the kinematic model).
///
/// # Errors
/// Bad arguments as the command line words them; search failures.
pub fn orbit(model: &str, args: &[String]) -> Result<Value, Error> {
    let words = ["orbit", model];
    let Command::Orbit(a) = parse(&words, args)? else {
        return Err(not_the_command(&words));
    };
    let files = |f: &cli::orbit::FilesArgs| {
        no_files(&[
            ("--json", f.json.path.is_some()),
            ("--csv", f.csv.path.is_some()),
            ("--png", f.figure.png.path.is_some()),
            ("--svg", f.figure.svg.path.is_some()),
            ("--gif", f.gif.path.is_some()),
        ])
    };
    match a.model {
        cli::orbit::Model::Kinematic(k) => {
            files(&k.files)?;
            let job = cli::orbit_kinematic::job(&k).map_err(|e| Error::of(&e))?;
            let (s, _) = job.run().map_err(|e| Error::of(&e))?;
            Ok(job.json_value(&s))
        }
        cli::orbit::Model::Dynamic(d) => {
            files(&d.files)?;
            let job = cli::orbit::job(&d).map_err(|e| Error::of(&e))?;
            let r = job.run().map_err(|e| Error::of(&e))?;
            Ok(job.json_value(&r))
        }
    }
}

/// One line of an optimisation's log (`--log`).
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Iteration (batch) number.
    pub iteration: usize,
    /// Simulations run so far.
    pub evaluations: usize,
    /// Best objective so far.
    pub best: f64,
    /// Mean objective of the batch's feasible candidates.
    pub mean: f64,
    /// Feasible candidates of the batch.
    pub feasible: usize,
    /// `scan`, `swarm` or `refine`.
    pub stage: &'static str,
}

/// An optimisation's result: the best gait and the search's log.
#[derive(Debug, Clone)]
pub struct Optimum {
    /// The best-gait file `--out` writes (a `simulate --config` TOML), as
    /// JSON: its keys and values.
    pub best: Value,
    /// The log `--log` writes, one entry per iteration.
    pub log: Vec<LogLine>,
}

/// The `--out` file name given to the command line's checks when the
/// caller names none (nothing is written to it).
const UNWRITTEN_OUT: &str = "best.toml";

/// `snakephase optimize kinematic|dynamic <args>` (`--out` may be left
/// out: nothing is written).
///
/// # Errors
/// Bad arguments as the command line words them; an error when every
/// candidate was infeasible; failures of the optimum's checks.
pub fn optimize(model: &str, args: &[String]) -> Result<Optimum, Error> {
    let words = ["optimize", model];
    let mut args = args.to_vec();
    if !args.iter().any(|a| a == "--out" || a.starts_with("--out=")) {
        args.extend(["--out".to_string(), UNWRITTEN_OUT.to_string()]);
    }
    let Command::Optimize(a) = parse(&words, &args)? else {
        return Err(not_the_command(&words));
    };
    let search = match &a.model {
        cli::optimize::Model::Kinematic(k) => &k.search,
        cli::optimize::Model::Dynamic(d) => &d.search,
    };
    no_files(&[
        ("--log", search.log.is_some()),
        ("--png", search.png.path.is_some()),
    ])?;
    let job = match a.model {
        cli::optimize::Model::Kinematic(k) => cli::optimize::kinematic_job(k),
        cli::optimize::Model::Dynamic(d) => cli::optimize::dynamic_job(d),
    }
    .map_err(|e| Error::of(&e))?;
    let res = job.run(&|_| {}).map_err(|e| Error::of(&e))?;
    let text = match &job.problem {
        Problem::Kinematic(p) => jobs::optimize::steady_check(p, &res)
            .map(|check| jobs::optimize::best_toml(p, &res, &check)),
        Problem::Dynamic(p) => jobs::optimize::dynamic_orbit(p, &res)
            .map(|orbit| jobs::optimize::best_dynamic_toml(p, &res, &orbit)),
    }
    .map_err(|e| Error::of(&e))?;
    let best: toml::Value = toml::from_str(&text)
        .map_err(|e| Error::of(&anyhow::anyhow!("reading the best gait back: {e}")))?;
    let best = serde_json::to_value(best)
        .map_err(|e| Error::of(&anyhow::anyhow!("converting the best gait: {e}")))?;
    let log = res
        .log
        .iter()
        .map(|l| LogLine {
            iteration: l.iteration,
            evaluations: l.evaluations,
            best: l.best,
            mean: l.mean,
            feasible: l.feasible,
            stage: l.stage.name(),
        })
        .collect();
    Ok(Optimum { best, log })
}

/// The ids of the figure catalogue (`fig04`, …, `supp-fig1`), in paper
/// order.
#[must_use]
pub fn figure_ids() -> Vec<&'static str> {
    crate::figures::catalogue().iter().map(|e| e.id).collect()
}

/// `snakephase figures <id> <args>`: figure `id` of the catalogue as the
/// PNG the command writes.
///
/// # Errors
/// An unknown id or bad options as the command line words them; GPU,
/// build and render failures.
pub fn figure_png(id: &str, args: &[String]) -> Result<Vec<u8>, Error> {
    let mut all = vec![id.to_string()];
    all.extend_from_slice(args);
    let Command::Figures(a) = parse(&["figures"], &all)? else {
        return Err(not_the_command(&["figures"]));
    };
    if a.all || a.list || a.ids.len() != 1 {
        return Err(Error::bad_input(
            "one figure at a time: give its id alone (no --all, --list or further ids)",
        ));
    }
    let cfg = a.to_config().map_err(|e| Error::of(&e))?;
    let ctx = context(cfg.backend)?;
    let e = cfg
        .entries
        .first()
        .ok_or_else(|| Error::bad_input("no figure asked for"))?;
    cli::figures::render_one(&ctx, &cfg, e)
        .map(|(_, png)| png)
        .map_err(|e| Error::of(&e))
}

/// `snakephase compare <reference> <actual> <args>`: the FLIP statistics
/// against the thresholds, `{"mean", "p999", "within", "limits": {"mean",
/// "p999"}, "width", "height"}`; images that differ beyond the thresholds
/// are a result (`within` false), not an error.
///
/// # Errors
/// Unreadable images, different sizes, bad thresholds.
pub fn compare(args: &[String]) -> Result<Value, Error> {
    let Command::Compare(a) = parse(&["compare"], args)? else {
        return Err(not_the_command(&["compare"]));
    };
    no_files(&[("--diff", a.diff.is_some())])?;
    let limits = cli::compare::limits(&a).map_err(|e| Error::of(&e))?;
    let m = cli::compare::measure(&a, limits).map_err(|e| Error::of(&e))?;
    let c = &m.comparison;
    Ok(json!({
        "mean": c.mean,
        "p999": c.at_percentile,
        "within": c.within,
        "limits": {"mean": limits.mean, "p999": limits.at_percentile},
        "width": m.size.0,
        "height": m.size.1,
    }))
}
