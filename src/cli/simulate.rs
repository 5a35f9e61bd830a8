//! `snakephase simulate <model>`: run a simulation and write its samples as
//! CSV (and optionally `.npy` and a JSON summary). One subcommand per model;
//! `kinematic` (§3) lives here, `dynamic` (§4) in `simulate_dynamic`, and
//! what both share in `sim_args` (neither model's file imports the other's).
//! Each model's options are one struct, read from flags and from `--config`.

use std::path::PathBuf;
use std::time::Instant;

use crate::jobs::simulate::{self as sim_job, ending_note, KinematicJob, SimOutputs};
use crate::jobs::Stages;
use anyhow::Result;
use serde::Deserialize;
use snakephase::sim::kinematic::{self, CommandInput, KinematicSetup};

use super::common_args::TimingArgs;
use super::config::{impl_merge, merged};
use super::parse::passive_inits;
use super::robot_args::{EventArgs, KinematicRobotArgs};
use super::sim_args::{commanded_inputs, print_stages, print_timing, progress_bar, RunArgs};
use super::usage;

/// Arguments of `snakephase simulate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The model to simulate.
    #[command(subcommand)]
    pub(crate) model: Model,
}

/// The simulation models.
#[derive(Debug, clap::Subcommand)]
#[command(defer = true)]
pub(crate) enum Model {
    /// Kinematic model (§3): two commanded joints, the passive joints follow
    /// from the constraints.
    #[command(
        override_usage = "snakephase simulate kinematic --gait <aK=EXPR> --gait <aK=EXPR> --t-end <T_END> [OPTIONS]\n       \
        snakephase simulate kinematic --config <FILE> [OPTIONS]"
    )]
    Kinematic(KinematicArgs),
    /// Dynamic model (§4): one commanded joint, springs and dampers.
    #[command(
        override_usage = "snakephase simulate dynamic --gait <aK=EXPR> --t-end <T_END> [OPTIONS]\n       \
        snakephase simulate dynamic --config <FILE> [OPTIONS]"
    )]
    Dynamic(super::simulate_dynamic::DynamicArgs),
}

/// Runs `snakephase simulate`.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O and simulation failures.
pub(crate) fn run(args: Args) -> Result<()> {
    match args.model {
        Model::Kinematic(a) => run_kinematic(a),
        Model::Dynamic(a) => super::simulate_dynamic::run(a),
    }
}

/// Arguments of `snakephase simulate kinematic`. Every option can also come
/// from `--config FILE.toml` (same names, `-` as `_`); flags override it.
#[derive(Debug, Default, clap::Args, Deserialize)]
#[serde(default)]
pub(crate) struct KinematicArgs {
    /// TOML file with any of the options below; unknown keys are rejected.
    #[arg(long, value_name = "FILE")]
    #[serde(skip)]
    pub(crate) config: Option<PathBuf>,
    /// The robot and its commanded pair.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) robot: KinematicRobotArgs,
    /// Gait of a commanded joint, `aK=EXPR` in t (seconds), e.g.
    /// `a1=0.3*cos(t)+0.4`; one per commanded joint, repeated or joined by
    /// `;` (`'a1=E1;a2=E2'`). A joint cannot jump: signum, floor, round,
    /// ceil, trunc and fract are refused.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub(crate) gait: Vec<String>,
    /// Initial angle of a passive joint, `aK=VALUE` (rad; `pi` allowed);
    /// passive joints not given start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub(crate) init: Vec<String>,
    /// The events that stop the run.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) events: EventArgs,
    /// Integration and outputs.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) run: RunArgs,
    /// Add the joint rates (rad/s) to the CSV.
    #[arg(long)]
    pub(crate) rates: bool,
    /// A frame besides link 1's for the summary's per-cycle displacement
    /// and body-velocity integral: `link:K` or `com` (the links' centre of
    /// mass, oriented at the mean link angle); the CSV stays link 1's pose.
    #[arg(long, value_name = "link:K|com")]
    pub(crate) frame: Option<String>,
    /// Stage times.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) timing: TimingArgs,
}

impl_merge!(KinematicArgs {
    opt: frame;
    list: gait, init;
    switch: rates;
    nested: robot, events, run, timing;
    own: config;
});

/// The checked configuration of one kinematic run.
#[derive(Debug, Clone)]
pub(crate) struct KinematicConfig {
    /// The run.
    pub(crate) job: KinematicJob,
    /// Its files.
    pub(crate) outputs: SimOutputs,
}

impl KinematicConfig {
    /// Validates the arguments (merged over the `--config` file) into a
    /// configuration; no work is done and nothing is written.
    ///
    /// # Errors
    /// [`super::UsageError`] describing the first problem.
    pub(crate) fn from_args(flags: KinematicArgs) -> Result<Self> {
        let config = flags.config.clone();
        let a = merged(flags, config.as_deref(), &["config", "timing"])?;
        let snake = a.robot.snake()?;
        let cmd = a.robot.commanded(&snake)?;
        let t_end = a.run.t_end()?;
        let [i0, i1] = commanded_inputs(&snake, cmd, &a.gait, t_end)?;
        let mut setup = KinematicSetup::new(
            snake,
            cmd,
            [CommandInput::Open(i0), CommandInput::Open(i1)],
            Vec::new(),
        );
        let passive = setup.passive();
        setup.passive_init_rad = passive_inits(&snake, &passive, &a.init, "a3=2.8")?;
        if let Some(d) = a.events.det_tol()? {
            setup.det_tol = d;
        }
        if let Some(l) = a.events.lock_tol()? {
            setup.lock_tol = l;
        }
        let options = a.run.options(t_end)?;
        let period_secs = a.run.period()?;
        let frame = a
            .frame
            .as_deref()
            .map(|f| super::parse::frame(f, &snake))
            .transpose()?;
        // Setup problems (a singular or locked start) are bad input too.
        kinematic::KinematicSystem::new(setup.clone()).map_err(usage)?;
        let outputs = SimOutputs {
            csv: a.run.csv.path,
            rates: a.rates,
            summary: a.run.summary,
            npy: a.run.npy.path,
            drawing: a.run.draw.drawing()?,
        };
        // Every output path is checked before any work.
        outputs.plan().map_err(usage)?;
        Ok(Self {
            job: KinematicJob {
                setup,
                t_end_secs: t_end,
                options,
                period_secs,
                frame,
            },
            outputs,
        })
    }
}

fn run_kinematic(a: KinematicArgs) -> Result<()> {
    let timing = a.timing.timing;
    let t0 = Instant::now();
    let cfg = KinematicConfig::from_args(a)?;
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
    if let Some(note) = ending_note(&run.trajectory.ending) {
        eprintln!("note: {note}");
    }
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
