//! `snakephase simulate <model>`: run a simulation and write its samples as
//! CSV (and optionally `.npy` and a JSON summary). One subcommand per model;
//! `kinematic` (§3) lives here, `dynamic` (§4) in `simulate_dynamic`. Each
//! model's options are one struct, read from flags and from `--config`.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Result;
use serde::Deserialize;
use snakephase::field::Component;
use snakephase::gait::{parse_gaits, JointInput, Smoothness};
use snakephase::jobs::run_figure::{self, Drawing};
use snakephase::jobs::simulate::{self as sim_job, ending_note, KinematicJob, SimOutputs};
use snakephase::jobs::Stages;
use snakephase::model::{Commanded, Snake};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{
    self, CommandInput, KinematicSetup, DEFAULT_DET_TOL, DEFAULT_LOCK_TOL,
};
use snakephase::sim::Trajectory;

use super::config::{impl_merge, merged};
use super::parse::{passive_inits, positive, with_default, BackendArg, JointPair};
use super::robot_args::LINK_LENGTH;
use super::usage;

/// Arguments of `snakephase simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model to simulate.
    #[command(subcommand)]
    pub model: Model,
}

/// The simulation models.
#[derive(Debug, clap::Subcommand)]
#[command(defer = true)]
pub enum Model {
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
pub fn run(args: Args) -> Result<()> {
    match args.model {
        Model::Kinematic(a) => run_kinematic(a),
        Model::Dynamic(a) => super::simulate_dynamic::run(a),
    }
}

/// Default number of links of the kinematic model.
const LINKS: usize = 3;
/// Default commanded joints.
const COMMANDED: (usize, usize) = (1, 2);
/// Default gait period of the per-cycle summary, s (shown as 2*pi).
pub const PERIOD: f64 = std::f64::consts::TAU;

/// Integration and output options of both models.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[serde(default)]
pub struct RunArgs {
    /// End time, s (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    #[arg(long, help = with_default("Output sample spacing, s", Options::default().dt_out))]
    pub dt_out: Option<f64>,
    #[arg(long, help = with_default("Relative tolerance of the integrator", format!("{:e}", Options::default().rtol)))]
    pub rtol: Option<f64>,
    #[arg(long, help = with_default("Absolute tolerance of the integrator", format!("{:e}", Options::default().atol)))]
    pub atol: Option<f64>,
    #[arg(long, help = with_default(
        "Gait period for the per-cycle summary, s (dynamic: a single sinusoid's 2*pi/omega)", "2*pi"))]
    pub period: Option<f64>,
    /// JSON summary: ending, constraint residual and per cycle the simulated
    /// displacement beside the body-velocity integral `bvi` (eq 10) and the
    /// corrected estimate `cbvi` (total Lie bracket) of the commanded pair's
    /// loop (dynamic runs: the a1-a2 loop; see the `estimates` note).
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Trajectory CSV: `t,x,y,theta,a1..a{m-1}` (s, link lengths, rad), then
    /// `da1..da{m-1}` (rad/s) with the rates.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// The run figure and its animation.
    #[command(flatten)]
    #[serde(flatten)]
    pub draw: DrawArgs,
}

impl_merge!(RunArgs { opt: t_end, dt_out, rtol, atol, period, summary, csv; nested: draw; });

/// The run figure and animation of a simulation.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[serde(default)]
pub struct DrawArgs {
    /// Run figure as PNG: joint traces, the commanded pair's loop over its
    /// height function, the workspace path with snapshots, the numbers.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// The same figure as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Animation as GIF: the robot with its trail beside the loop.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    #[arg(long, value_name = "COMPONENT", help = with_default(
        "Height function under the loop: dA_x, dA_y or dA_theta", "dA_x"))]
    pub height: Option<String>,
    #[arg(long, value_name = "N", help = with_default(
        "Height-map resolution, points per axis (16..=2048)", run_figure::HEIGHT_RES))]
    pub height_res: Option<usize>,
    #[arg(long, value_name = "N", help = with_default(
        "Robot snapshots along the workspace path", run_figure::SNAPSHOTS))]
    pub snapshots: Option<usize>,
    #[arg(long, help = with_default("Animation frames per second (1..=100)", run_figure::FPS))]
    pub fps: Option<u32>,
    #[arg(long, help = with_default(
        "Animation frames, evenly in time (24..=2000)", run_figure::FRAMES))]
    pub frames: Option<usize>,
    #[arg(long, value_name = "WxH", help = with_default(
        "Animation size, px", format!("{}x{}", run_figure::GIF_SIZE.0, run_figure::GIF_SIZE.1)))]
    pub size: Option<String>,
    #[arg(long, value_name = "WxH", help = with_default(
        "Run-figure size, logical px", format!("{}x{}", run_figure::FIGURE_SIZE.0, run_figure::FIGURE_SIZE.1)))]
    pub figure_size: Option<String>,
    /// GPU backend of the figure and animation; WGPU_BACKEND when not given.
    #[arg(long, env = "WGPU_BACKEND", value_enum, ignore_case = true)]
    pub backend: Option<BackendArg>,
}

impl_merge!(DrawArgs { opt: png, svg, gif, height, height_res, snapshots, fps, frames, size, figure_size, backend; });

/// A `WxH` size with both sides in `lo..=hi`.
fn parse_size(s: &str, what: &str, lo: u32, hi: u32) -> Result<(u32, u32)> {
    let bad = || {
        usage(format!(
            "--{what} '{s}' must be WxH with whole numbers in {lo}..={hi}"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |t: &str| -> Result<u32> {
        t.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (lo..=hi).contains(v))
            .ok_or_else(bad)
    };
    Ok((side(w)?, side(h)?))
}

impl DrawArgs {
    /// The checked drawing.
    ///
    /// # Errors
    /// A usage error naming the bad option.
    pub fn drawing(&self) -> Result<Drawing> {
        let mut d = Drawing {
            png: self.png.clone(),
            svg: self.svg.clone(),
            gif: self.gif.clone(),
            ..Drawing::default()
        };
        if let Some(h) = &self.height {
            d.height = match Component::parse(h.trim()) {
                Ok(c @ Component::DA(_)) => c,
                _ => {
                    return Err(usage(format!(
                        "--height '{h}' must be dA_x, dA_y or dA_theta"
                    )))
                }
            };
        }
        if let Some(n) = self.height_res {
            if !(16..=2048).contains(&n) {
                return Err(usage(format!("--height-res {n} must be in 16..=2048")));
            }
            d.res = n;
        }
        if let Some(n) = self.snapshots {
            if n > 50 {
                return Err(usage(format!("--snapshots {n} must be at most 50")));
            }
            d.snapshots = n;
        }
        if let Some(f) = self.fps {
            if !(1..=100).contains(&f) {
                return Err(usage(format!("--fps {f} must be in 1..=100")));
            }
            d.fps = f;
        }
        if let Some(n) = self.frames {
            if !(run_figure::MIN_FRAMES..=2000).contains(&n) {
                return Err(usage(format!(
                    "--frames {n} must be in {}..=2000",
                    run_figure::MIN_FRAMES
                )));
            }
            d.frames = n;
        }
        if let Some(s) = &self.size {
            d.gif_size = parse_size(s, "size", 64, 4096)?;
        }
        if let Some(s) = &self.figure_size {
            d.figure_size = parse_size(s, "figure-size", 200, 8192)?;
        }
        d.backend = self.backend.unwrap_or(BackendArg::Auto).into();
        Ok(d)
    }
}

impl RunArgs {
    /// The end time, s.
    ///
    /// # Errors
    /// A usage error when it is missing or not positive.
    pub fn t_end(&self) -> Result<f64> {
        let t = self
            .t_end
            .ok_or_else(|| usage("--t-end is required (seconds, > 0)"))?;
        positive("t-end", t)
    }

    /// Integrator options, checked against `t_end` (at most 1e8 samples).
    ///
    /// # Errors
    /// A usage error naming the bad option.
    pub fn options(&self, t_end: f64) -> Result<Options> {
        let mut options = Options::default();
        if let Some(v) = self.dt_out {
            options.dt_out = positive("dt-out", v)?;
        }
        if let Some(v) = self.rtol {
            options.rtol = positive("rtol", v)?;
        }
        if let Some(v) = self.atol {
            options.atol = positive("atol", v)?;
        }
        let samples = t_end / options.dt_out;
        if samples > 1e8 {
            return Err(usage(format!(
                "t_end/dt_out = {samples:.0} samples is too many (limit 1e8)"
            )));
        }
        // A sample holds the time, pose, angles and rates of up to 31
        // joints, with vector headers: at most ~600 bytes.
        super::parse::fits_in_memory("the trajectory", samples as u64 * 600)?;
        options.validate().map_err(usage)?;
        Ok(options)
    }

    /// The per-cycle period, s.
    ///
    /// # Errors
    /// A usage error when it is not positive.
    pub fn period(&self) -> Result<f64> {
        super::parse::cycles_bound(self.t_end.unwrap_or(PERIOD), self.period.unwrap_or(PERIOD))
    }
}

/// Arguments of `snakephase simulate kinematic`. Every option can also come
/// from `--config FILE.toml` (same names, `-` as `_`); flags override it.
#[derive(Debug, Default, clap::Args, Deserialize)]
#[serde(default)]
pub struct KinematicArgs {
    /// TOML file with any of the options below; unknown keys are rejected.
    #[arg(long, value_name = "FILE")]
    #[serde(skip)]
    pub config: Option<PathBuf>,
    #[arg(long, help = with_default("Number of links m (3..=32)", LINKS))]
    pub links: Option<usize>,
    #[arg(long, value_name = "I,J", help = with_default(
        "The two commanded joints i,j (1-based, 1,2 or a1,a2)", format!("{},{}", COMMANDED.0, COMMANDED.1)))]
    pub commanded: Option<JointPair>,
    /// Gait of a commanded joint, `aK=EXPR` in t (seconds), e.g.
    /// `a1=0.3*cos(t)+0.4`; one per commanded joint, repeated or joined by
    /// `;` (`'a1=E1;a2=E2'`). A joint cannot jump: signum, floor, round,
    /// ceil, trunc and fract are refused.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub gait: Vec<String>,
    /// Initial angle of a passive joint, `aK=VALUE` (rad; `pi` allowed);
    /// passive joints not given start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub init: Vec<String>,
    #[arg(long, help = with_default("Link length R, m (the unit of the positions x, y)", LINK_LENGTH))]
    pub link_length: Option<f64>,
    #[arg(long, help = with_default("Singular-configuration event: |det/det_0| threshold", DEFAULT_DET_TOL))]
    pub det_tol: Option<f64>,
    #[arg(long, help = with_default("Locking event: distance from ±pi, rad", DEFAULT_LOCK_TOL))]
    pub lock_tol: Option<f64>,
    /// Integration and outputs.
    #[command(flatten)]
    #[serde(flatten)]
    pub run: RunArgs,
    /// Add the joint rates (rad/s) to the CSV.
    #[arg(long)]
    pub rates: bool,
    /// A frame besides link 1's for the summary's per-cycle displacement
    /// and body-velocity integral: `link:K` or `com` (the links' centre of
    /// mass, oriented at the mean link angle); the CSV stays link 1's pose.
    #[arg(long, value_name = "link:K|com")]
    pub frame: Option<String>,
    /// `.npy` output, shape (samples, 4 + (m−1) + 3m): t, x, y, θ, every
    /// joint angle, then (x, y, θ) of every link centre in the world frame.
    #[arg(long, value_name = "FILE")]
    pub npy: Option<PathBuf>,
    /// Print stage times.
    #[arg(long)]
    #[serde(skip)]
    pub timing: bool,
}

impl_merge!(KinematicArgs {
    opt: links, commanded, link_length, det_tol, lock_tol, npy, frame;
    list: gait, init;
    switch: rates;
    nested: run;
    own: config, timing;
});

/// The checked configuration of one kinematic run.
#[derive(Debug, Clone)]
pub struct KinematicConfig {
    /// The run.
    pub job: KinematicJob,
    /// Its files.
    pub outputs: SimOutputs,
}

/// The two gaits of the commanded joints, in the order of `cmd`.
pub(super) fn commanded_inputs(
    snake: &Snake,
    cmd: Commanded,
    gaits: &[String],
    t_end: f64,
) -> Result<[Arc<dyn JointInput>; 2]> {
    let mut inputs: [Option<Arc<dyn JointInput>>; 2] = [None, None];
    for spec in parse_gaits(gaits).map_err(usage)? {
        let g = &spec.text;
        let joint = snake.joint(spec.joint).map_err(usage)?;
        let slot = if joint == cmd.first {
            0
        } else if joint == cmd.second {
            1
        } else {
            return Err(usage(format!(
                "gait '{g}' is for {joint}, which is passive (commanded: {}, {})",
                cmd.first, cmd.second
            )));
        };
        if inputs[slot].is_some() {
            return Err(usage(format!("two gaits for {joint}")));
        }
        spec.input
            .check_run(0.0, t_end, 1025, Smoothness::Continuous)
            .map_err(usage)?;
        inputs[slot] = Some(Arc::new(spec.input));
    }
    match inputs {
        [Some(i0), Some(i1)] => Ok([i0, i1]),
        [None, _] => Err(missing(cmd.first)),
        [_, None] => Err(missing(cmd.second)),
    }
}

fn missing(joint: snakephase::model::Joint) -> anyhow::Error {
    usage(format!(
        "commanded joint {joint} needs a gait (--gait {joint}=EXPR)"
    ))
}

impl KinematicConfig {
    /// Validates the arguments (merged over the `--config` file) into a
    /// configuration; no work is done and nothing is written.
    ///
    /// # Errors
    /// [`super::UsageError`] describing the first problem.
    pub fn from_args(flags: KinematicArgs) -> Result<Self> {
        let config = flags.config.clone();
        let a = merged(flags, config.as_deref(), &["config", "timing"])?;
        let snake = Snake::new(
            a.links.unwrap_or(LINKS),
            a.link_length.unwrap_or(LINK_LENGTH),
        )
        .map_err(usage)?;
        let (i, j) = a.commanded.map_or(COMMANDED, JointPair::numbers);
        let cmd = Commanded::new(&snake, i, j).map_err(usage)?;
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
        if let Some(d) = a.det_tol {
            setup.det_tol = positive("det-tol", d)?;
        }
        if let Some(l) = a.lock_tol {
            setup.lock_tol = positive("lock-tol", l)?;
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
            csv: a.run.csv,
            rates: a.rates,
            summary: a.run.summary,
            npy: a.npy,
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

/// Prints the `--timing` line of a simulation: the simulate stage includes
/// the CSV, written while the run goes on; write is the other files and the
/// commit.
pub fn print_timing(config: Duration, simulate: Duration, write: Duration, tr: &Trajectory) {
    eprintln!(
        "timing: config {:.3} ms, simulate {:.3} ms ({} steps, {} rejected, {} rhs), write {:.3} ms",
        config.as_secs_f64() * 1e3,
        simulate.as_secs_f64() * 1e3,
        tr.stats.steps,
        tr.stats.rejected,
        tr.stats.rhs_evals,
        write.as_secs_f64() * 1e3
    );
}

/// A progress bar on standard error for renders of more than a few frames.
pub fn progress_bar() -> impl Fn(usize, usize) {
    let bar = indicatif::ProgressBar::hidden();
    move |done: usize, total: usize| {
        if done == 1 && total >= 24 {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_length(total as u64);
            bar.set_message("frames");
        }
        bar.set_position(done as u64);
        if done == total {
            bar.finish_and_clear();
        }
    }
}

/// Prints the stage times of a drawing.
pub fn print_stages(stages: &Stages) {
    for (stage, d) in &stages.0 {
        eprintln!("{stage:>20}: {:9.3} ms", d.as_secs_f64() * 1e3);
    }
}

fn run_kinematic(a: KinematicArgs) -> Result<()> {
    let timing = a.timing;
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
    cfg.job.finish(&run, &cfg.outputs, set, drawn)?;
    if let Some(note) = ending_note(&run.trajectory.ending) {
        eprintln!("note: {note}");
    }
    if !cfg.outputs.any() {
        outln!("{}", sim_job::one_line(&view)?);
    }
    if timing {
        print_timing(t_cfg, t_sim - t_cfg, t0.elapsed() - t_draw, &run.trajectory);
        print_stages(&stages);
    }
    // The process ends with this command: the run's tens of thousands of
    // sample buffers go with it rather than back to the allocator one by one.
    std::mem::forget(run);
    Ok(())
}
