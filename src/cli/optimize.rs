//! `snakephase optimize kinematic|dynamic`: gait optimisation on the
//! kinematic (§3) or dynamic (§4) model of Dear et al., IJRR 2020. Writes
//! the best gait as a `simulate kinematic|dynamic --config` file and prints
//! its objective, that of the best single-harmonic start, and their ratio.

use std::path::PathBuf;

use crate::jobs::optimize::{objective_name, OptimizeJob, Problem};
use anyhow::Result;
use snakephase::model::Commanded;
use snakephase::optimize::objective::DEFAULT_MULTIPLIER_MARGIN;
use snakephase::optimize::{
    DynamicProblem, KinematicProblem, Objective, OptimizeError, SearchSettings, MAX_HARMONICS,
};

use super::common_args::{GpuArgs, PngOut};
use super::parse::{frame, parse_init, passive_inits, with_default};
use super::robot_args::{DynamicRobotArgs, KinematicRobotArgs, LinksArg};
use super::usage;

/// Arguments of `snakephase optimize`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The model whose gait is optimised.
    #[command(subcommand)]
    pub(crate) model: Model,
}

/// The models.
#[derive(Debug, clap::Subcommand)]
#[command(defer = true)]
pub(crate) enum Model {
    /// Kinematic model (§3): two commanded joints, each a Fourier series.
    Kinematic(KinematicArgs),
    /// Dynamic model (§4): α1 commanded, a Fourier series of frequency ω;
    /// maximises the mean speed unless --objective says otherwise.
    Dynamic(DynamicArgs),
}

/// Arguments of `snakephase optimize dynamic`.
#[derive(Debug, clap::Args)]
pub(crate) struct DynamicArgs {
    /// Number of links.
    #[command(flatten)]
    pub(crate) links: LinksArg,
    /// Robot parameters.
    #[command(flatten)]
    pub(crate) robot: DynamicRobotArgs,
    /// Fundamental frequency ω of the gait (rad/s).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Bound B on |α1(t)| (rad).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) amplitude_max: f64,
    /// Harmonics N (1..=8).
    #[arg(long, default_value_t = 1)]
    pub(crate) harmonics: usize,
    /// Periods W always simulated before the settling check.
    #[arg(long, default_value_t = 4)]
    pub(crate) warmup: usize,
    /// Periods of the optimum's figure after the warm-up.
    #[arg(long, default_value_t = 6)]
    pub(crate) cycles: usize,
    /// What to maximise, on the settled motion.
    #[arg(long, value_enum, default_value = "speed")]
    pub(crate) objective: ObjectiveArg,
    #[arg(
        long,
        value_name = "link:K|com",
        default_value = "link:1",
        help = "Frame of the objective's displacement: link K's, or the links' centre of mass"
    )]
    pub(crate) frame: String,
    #[arg(long, help = with_default(
        "A feasible gait's passive state contracts per period by at most 1 - this", DEFAULT_MULTIPLIER_MARGIN))]
    pub(crate) multiplier_margin: Option<f64>,
    /// Initial angle of a passive joint, `aK=VALUE` (rad); others start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub(crate) init: Vec<String>,
    /// Budget, seed and outputs.
    #[command(flatten)]
    pub(crate) search: SearchArgs,
}

/// What the optimisation maximises, per measured cycle.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum ObjectiveArg {
    /// |Δ(x, y)| per unit time (link lengths per second; dynamic model only:
    /// the kinematic gait's period is fixed at 2π s).
    Speed,
    /// |Δ(x, y)| in link 1's frame (link lengths).
    Displacement,
    /// Signed Δx, body frame (link lengths).
    X,
    /// Signed Δy, body frame (link lengths).
    Y,
    /// Signed net turn (rad).
    Rotation,
}

/// What the kinematic optimisation maximises, per period on the orbit.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum KinematicObjectiveArg {
    /// |Δ(x, y)| in the frame (link lengths).
    Displacement,
    /// Signed Δx in the frame (link lengths).
    X,
    /// Signed Δy in the frame (link lengths).
    Y,
    /// Signed net turn (rad).
    Rotation,
}

/// Arguments of `snakephase optimize kinematic`.
#[derive(Debug, clap::Args)]
pub(crate) struct KinematicArgs {
    /// The robot and its commanded pair.
    #[command(flatten)]
    pub(crate) robot: KinematicRobotArgs,
    /// Initial angle of a passive joint, `aK=VALUE` (rad); others start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub(crate) init: Vec<String>,
    /// Harmonics N per commanded joint (1..=8).
    #[arg(long)]
    pub(crate) harmonics: usize,
    /// Bound B on |α(t)| of each commanded joint (rad).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) amplitude_max: f64,
    /// What to maximise, per period on the gait's stable periodic orbit.
    #[arg(long, value_enum, default_value = "displacement")]
    pub(crate) objective: KinematicObjectiveArg,
    #[arg(
        long,
        value_name = "link:K|com",
        default_value = "link:1",
        help = "Frame of the objective's displacement: link K's, or the links' centre of mass"
    )]
    pub(crate) frame: String,
    /// Periods W simulated from --init before Newton finds the orbit.
    #[arg(long, default_value_t = 4)]
    pub(crate) warmup: usize,
    /// Periods of the optimum's figure after the warm-up.
    #[arg(long, default_value_t = 6)]
    pub(crate) cycles: usize,
    #[arg(long, help = with_default(
        "A feasible orbit's multipliers have modulus at most 1 - this", DEFAULT_MULTIPLIER_MARGIN))]
    pub(crate) multiplier_margin: Option<f64>,
    /// Margin D on |det| of the row-normalised constraint matrix along the
    /// run. Default: 5e-3, lowered for a robot or start whose median |det|
    /// over the commanded square is below that of the 4-link robot
    /// (commanded 1,2, amplitude 0.7, a3 = 0): |det| falls about tenfold
    /// per link.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) det_min: Option<f64>,
    /// Budget, seed and outputs.
    #[command(flatten)]
    pub(crate) search: SearchArgs,
}

/// Runs `snakephase optimize`.
///
/// # Errors
/// [`super::UsageError`] for bad input; an error when every candidate was
/// infeasible; I/O failures.
pub(crate) fn run(args: Args) -> Result<()> {
    match args.model {
        Model::Kinematic(a) => run_job(kinematic_job(a)?),
        Model::Dynamic(a) => run_job(dynamic_job(a)?),
    }
}

/// Checks the arguments into a job; nothing is run or written.
///
/// # Errors
/// A usage error naming the first problem.
pub(crate) fn kinematic_job(a: KinematicArgs) -> Result<OptimizeJob> {
    let snake = a.robot.snake()?;
    let (i, j) = a.robot.commanded_numbers();
    if i == j {
        return Err(usage(OptimizeError::RepeatedJoint(i)));
    }
    let cmd = Commanded::new(&snake, i, j).map_err(usage)?;
    if a.harmonics == 0 || a.harmonics > MAX_HARMONICS {
        return Err(usage(OptimizeError::Harmonics(a.harmonics)));
    }
    let mut p = KinematicProblem::new(snake, cmd, a.harmonics, a.amplitude_max);
    let passive: Vec<usize> = (0..snake.joints())
        .filter(|&k| k != cmd.first.index() && k != cmd.second.index())
        .collect();
    p.passive_init_rad = passive_inits(&snake, &passive, &a.init, "a3=0.2")?;
    p.objective = match a.objective {
        KinematicObjectiveArg::Displacement => Objective::Displacement,
        KinematicObjectiveArg::X => Objective::X,
        KinematicObjectiveArg::Y => Objective::Y,
        KinematicObjectiveArg::Rotation => Objective::Rotation,
    };
    p.frame = frame(&a.frame, &snake)?;
    if let Some(m) = a.multiplier_margin {
        if !(m.is_finite() && (0.0..1.0).contains(&m)) {
            return Err(usage(format!("--multiplier-margin {m} must be in [0, 1)")));
        }
        p.multiplier_margin = m;
    }
    p.warmup_cycles = a.warmup;
    p.measured_cycles = a.cycles;
    p.validate().map_err(usage)?;
    p.det_min = a.det_min.unwrap_or_else(|| p.scaled_det_min());
    p.validate().map_err(usage)?;
    finish(Problem::Kinematic(p), a.search)
}

/// Checks the arguments of `optimize dynamic` into a job.
///
/// # Errors
/// A usage error naming the first problem.
pub(crate) fn dynamic_job(a: DynamicArgs) -> Result<OptimizeJob> {
    let model = a.robot.model_a1(a.links.get())?;
    if !(a.omega.is_finite() && a.omega > 0.0) {
        return Err(usage(format!("--omega must be positive, got {}", a.omega)));
    }
    let mut p = DynamicProblem::new(model, a.omega, a.harmonics, a.amplitude_max);
    let c = p.model.commanded();
    for t in &a.init {
        let (k, v) = parse_init(t, "a2=0.2")?;
        let joint = p.model.snake().joint(k).map_err(usage)?;
        if joint == c {
            return Err(usage(format!(
                "--init {joint}: the joint is commanded; its gait sets it"
            )));
        }
        p.joints_init_rad[joint.index()] = v;
    }
    p.objective = objective(a.objective);
    p.frame = frame(&a.frame, p.model.snake())?;
    if let Some(m) = a.multiplier_margin {
        if !(m.is_finite() && (0.0..1.0).contains(&m)) {
            return Err(usage(format!("--multiplier-margin {m} must be in [0, 1)")));
        }
        p.multiplier_margin = m;
    }
    p.warmup_cycles = a.warmup;
    p.measured_cycles = a.cycles;
    p.validate().map_err(usage)?;
    finish(Problem::Dynamic(Box::new(p)), a.search)
}

/// The objective of an [`ObjectiveArg`].
fn objective(o: ObjectiveArg) -> Objective {
    match o {
        ObjectiveArg::Speed => Objective::Speed,
        ObjectiveArg::Displacement => Objective::Displacement,
        ObjectiveArg::X => Objective::X,
        ObjectiveArg::Y => Objective::Y,
        ObjectiveArg::Rotation => Objective::Rotation,
    }
}

/// The search's budget, seed and outputs, shared by both models.
#[derive(Debug, clap::Args)]
#[command(mut_arg("png", |a| a.help("The optimum's figure (.png): its loop over the height \
    function d(−A) and over D(−A) of the objective's row, the convergence of the search and the \
    workspace path")))]
pub(crate) struct SearchArgs {
    /// Most simulations.
    #[arg(long, default_value_t = SearchSettings::default().budget)]
    pub(crate) budget: usize,
    /// Seed of the search's random numbers.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// The best gait, a `simulate kinematic|dynamic --config` file (.toml)
    /// for the model optimised.
    #[arg(long, value_name = "FILE")]
    pub(crate) out: PathBuf,
    /// Objective per iteration (.csv).
    #[arg(long, value_name = "FILE")]
    pub(crate) log: Option<PathBuf>,
    /// The optimum's figure.
    #[command(flatten)]
    pub(crate) png: PngOut,
    /// GPU backend of the figure.
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
}

/// The job of a checked problem, its outputs planned.
fn finish(problem: Problem, search: SearchArgs) -> Result<OptimizeJob> {
    let SearchArgs {
        budget,
        seed,
        out,
        log,
        png,
        gpu,
    } = search;
    if budget == 0 {
        return Err(usage("--budget must be at least 1"));
    }
    let settings = SearchSettings {
        budget,
        seed,
        ..SearchSettings::default()
    };
    let job = OptimizeJob {
        problem,
        settings,
        out,
        log,
        png: png.path,
        backend: gpu.backend(),
    };
    job.plan().map_err(usage)?;
    Ok(job)
}

fn run_job(job: OptimizeJob) -> Result<()> {
    let bar = indicatif::ProgressBar::new(job.settings.budget as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} simulations, best {msg} [{elapsed}]",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let res = job.run(&|p| {
        bar.set_position(p.evaluations as u64);
        bar.set_message(format!("{:.6}", p.best));
    });
    bar.finish_and_clear();
    let res = res?;
    let written = job.write(&res)?;
    let (objective, per) = match &job.problem {
        Problem::Kinematic(p) => (
            p.objective,
            format!("per period on the steady orbit, frame {}", p.frame),
        ),
        Problem::Dynamic(p) => (
            p.objective,
            format!("per period once settled, frame {}", p.frame),
        ),
    };
    let mu = res
        .evaluation
        .leading_multiplier
        .map_or(String::new(), |m| format!(", leading multiplier {m:.4}"));
    outln!(
        "optimum: {:.9} - {} {per}{mu}",
        res.evaluation.value,
        objective_name(objective),
    );
    outln!("single-harmonic start: {:.9}", res.start.value);
    match res.ratio {
        Some(r) => outln!("ratio: {r}"),
        None => outln!("ratio: none (the start is not a positive feasible value)"),
    }
    let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    outln!("wrote: {}", files.join(", "));
    Ok(())
}
