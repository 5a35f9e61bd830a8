//! `snakephase simulate dynamic`: the dynamic model of §4 (one commanded
//! joint, springs and dampers on every joint). Arguments become a checked
//! [`DynamicConfig`] before any work; the trajectory CSV has the kinematic
//! command's columns with the joint rates.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use crate::jobs::simulate::{self as sim_job, DynamicJob, SimOutputs};
use crate::jobs::Stages;
use anyhow::Result;
use serde::Deserialize;
use snakephase::gait::{parse_gaits, Smoothness};
use snakephase::sim::dynamic::DEFAULT_BAUMGARTE_PER_SEC;

use super::common_args::TimingArgs;
use super::config::{impl_merge, merged};
use super::parse::{parse_init, parse_joint_value, with_default};
use super::robot_args::{DynamicRobotArgs, LinksArg};
use super::sim_args::{print_stages, print_timing, progress_bar, RunArgs, PERIOD};
use super::usage;

/// Arguments of `snakephase simulate dynamic`. Every option can also come
/// from `--config FILE.toml` (same names, `-` as `_`); flags override it.
#[derive(Debug, Default, clap::Args, Deserialize)]
#[serde(default)]
pub(crate) struct DynamicArgs {
    /// TOML file with any of the options below; unknown keys are rejected.
    #[arg(long, value_name = "FILE")]
    #[serde(skip)]
    pub(crate) config: Option<PathBuf>,
    /// Number of links.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) links: LinksArg,
    /// Gait of THE commanded joint, `aK=EXPR` in t (s), e.g.
    /// `a1=0.3*cos(0.5*t)`; exactly one. Its angle and rate must be
    /// continuous (the dynamics take its acceleration): signum, floor,
    /// round, ceil, trunc, fract and the kinks of abs, min and max are
    /// refused.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub(crate) gait: Vec<String>,
    /// Initial angle of a passive joint `aK=VALUE` (rad); others start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub(crate) init: Vec<String>,
    /// Initial rate of a passive joint `aK=VALUE` (rad/s); others start at
    /// 0. Without it the run starts from rest (an impulsive start with the
    /// input's rate); with it the start's velocities are the consistent
    /// ones nearest to the rates given (kinetic-energy metric), as `orbit
    /// dynamic` lifts its states.
    #[arg(
        long = "init-rate",
        value_name = "aK=VALUE",
        allow_hyphen_values = true
    )]
    pub(crate) init_rate: Vec<String>,
    /// Start on the first stable orbit of an `orbit dynamic --json` file:
    /// the passive joints' angles and rates of its `state` at t = 0. The
    /// orbit must be of the same robot and gait (the file's command line
    /// says which); a gait other than the file's is refused. Not with
    /// --init or --init-rate.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["init", "init_rate"])]
    pub(crate) from_orbit: Option<PathBuf>,
    /// Robot parameters.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) robot: DynamicRobotArgs,
    #[arg(long, help = with_default(
        "Baumgarte rate β of the constraint stabilisation, 1/s", DEFAULT_BAUMGARTE_PER_SEC))]
    pub(crate) baumgarte: Option<f64>,
    /// Integration and outputs (the CSV carries the joint rates).
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) run: RunArgs,
    /// Joint rates (rad/s) in the CSV: always there for the dynamic model;
    /// accepted so that a kinematic command line runs unchanged.
    #[arg(long)]
    pub(crate) rates: bool,
    /// A frame besides link 1's for the summary's per-cycle displacement
    /// and body-velocity integral: `link:K` or `com`; the CSV stays link
    /// 1's pose.
    #[arg(long, value_name = "link:K|com")]
    pub(crate) frame: Option<String>,
    /// Stage times.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) timing: TimingArgs,
}

impl_merge!(DynamicArgs {
    opt: baumgarte, frame, from_orbit;
    list: gait, init, init_rate;
    switch: rates;
    nested: links, robot, run, timing;
    own: config;
});

/// The checked configuration of one dynamic run.
#[derive(Debug, Clone)]
pub(crate) struct DynamicConfig {
    /// The run.
    pub(crate) job: DynamicJob,
    /// Its files.
    pub(crate) outputs: SimOutputs,
}

impl DynamicConfig {
    /// Validates the arguments (merged over `--config`) into a configuration;
    /// no work is done and nothing is written.
    ///
    /// # Errors
    /// [`super::UsageError`] describing the first problem.
    pub(crate) fn from_args(flags: DynamicArgs) -> Result<Self> {
        let config = flags.config.clone();
        let a = merged(flags, config.as_deref(), &["config", "timing"])?;
        let snake = a.robot.snake(a.links.get())?;
        let t_end = a.run.t_end()?;
        let mut specs = parse_gaits(&a.gait).map_err(usage)?;
        let spec = match specs.len() {
            0 => {
                return Err(usage(
                    "the dynamic model needs one gait for its commanded joint (--gait a1=EXPR)",
                ))
            }
            1 => specs.remove(0),
            n => {
                let texts: Vec<&str> = specs.iter().map(|s| s.text.as_str()).collect();
                return Err(usage(format!(
                    "the dynamic model takes exactly one commanded joint, got {n} gaits ({})",
                    texts.join(", ")
                )));
            }
        };
        let joint = snake.joint(spec.joint).map_err(usage)?;
        spec.input
            .check_run(0.0, t_end, 4097, Smoothness::ContinuousRate)
            .map_err(usage)?;
        let model = a.robot.model(snake.links(), joint)?;
        let mut b0 = vec![0.0; snake.joints()];
        for t in &a.init {
            let (k, v) = parse_init(t, "a2=0.1")?;
            let j = snake.joint(k).map_err(usage)?;
            if j == joint {
                return Err(usage(format!(
                    "--init {j}: the joint is commanded; its gait sets it"
                )));
            }
            b0[j.index()] = v;
        }
        let passive: Vec<usize> = (0..snake.joints())
            .filter(|&j| j != joint.index())
            .collect();
        let mut passive_rates = None;
        if !a.init_rate.is_empty() {
            let mut rates = vec![0.0; passive.len()];
            for t in &a.init_rate {
                let (k, v) = parse_joint_value("--init-rate", t, "a2=0.5")?;
                let j = snake.joint(k).map_err(usage)?;
                let Some(pos) = passive.iter().position(|&p| p == j.index()) else {
                    return Err(usage(format!(
                        "--init-rate {j}: the joint is commanded; its gait sets its rate"
                    )));
                };
                rates[pos] = v;
            }
            passive_rates = Some(rates);
        }
        if let Some(path) = &a.from_orbit {
            let (angles, rates) =
                super::orbit_start::orbit_state(path, &snake, &passive, &spec.text, &spec.input)?;
            for (&j, v) in passive.iter().zip(angles) {
                b0[j] = v;
            }
            passive_rates = Some(rates);
        }
        let options = a.run.options(t_end)?;
        let baumgarte = a.baumgarte.unwrap_or(DEFAULT_BAUMGARTE_PER_SEC);
        if !(baumgarte.is_finite() && baumgarte >= 0.0) {
            return Err(usage(format!(
                "--baumgarte must be a non-negative number, got {baumgarte}"
            )));
        }
        let frame = a
            .frame
            .as_deref()
            .map(|f| super::parse::frame(f, model.snake()))
            .transpose()?;
        // A single sinusoid's own period unless one is given.
        let period_secs = match a.run.period {
            None => snakephase::gait::sinusoid_period(&spec.input).unwrap_or(PERIOD),
            Some(_) => a.run.period()?,
        };
        let outputs = SimOutputs {
            csv: a.run.csv.path,
            rates: true,
            summary: a.run.summary,
            npy: a.run.npy.path,
            drawing: a.run.draw.drawing()?,
        };
        // Every output path is checked before any work.
        outputs.plan().map_err(usage)?;
        Ok(Self {
            job: DynamicJob {
                model,
                input: Arc::new(spec.input),
                b0_rad: b0,
                passive_rates,
                t_end_secs: t_end,
                options,
                baumgarte_per_sec: baumgarte,
                period_secs,
                frame,
            },
            outputs,
        })
    }
}

/// Runs `snakephase simulate dynamic`.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O and simulation failures.
pub(crate) fn run(a: DynamicArgs) -> Result<()> {
    let timing = a.timing.timing;
    let t0 = Instant::now();
    let cfg = DynamicConfig::from_args(a)?;
    let t_cfg = t0.elapsed();
    // The CSV is written while the run goes on; the other files after it.
    let mut set = cfg.outputs.plan().map_err(usage)?;
    let run = cfg.job.run_staged(&cfg.outputs, &mut set)?;
    let t_sim = t0.elapsed();
    let commanded = cfg.job.commanded();
    let view = cfg.job.view(&run, &commanded);
    let mut stages = Stages::default();
    let drawn = sim_job::draw(&view, &cfg.outputs, &progress_bar(), &mut stages)?;
    let t_draw = t0.elapsed();
    let written = cfg.job.finish(&run, &cfg.outputs, set, drawn)?;
    super::stdout::result(&[sim_job::one_line(&view)?], &written)?;
    if timing {
        print_timing(t_cfg, t_sim - t_cfg, t0.elapsed() - t_draw, &run.trajectory);
        print_stages(&stages);
    }
    // The process ends with this command: the run's tens of thousands of
    // sample buffers go with it rather than back to the allocator one by one.
    std::mem::forget(run);
    Ok(())
}
