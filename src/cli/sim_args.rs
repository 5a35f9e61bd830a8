//! What both models of `snakephase simulate` share, used by `simulate`
//! (kinematic) and `simulate_dynamic`: the integration, output and drawing
//! options ([`RunArgs`], [`DrawArgs`]), the gaits of a commanded pair (also
//! `orbit kinematic`'s), and how a run reports its progress and times.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use crate::jobs::Stages;
use anyhow::Result;
use serde::Deserialize;
use snakephase::field::Component;
use snakephase::gait::{parse_gaits, JointInput, Smoothness};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::run_figure::{self, Drawing};
use snakephase::sim::integrator::Options;
use snakephase::sim::Trajectory;

use super::common_args::{CsvOut, GifOut, GpuArgs, NpyOut, PngOut, SvgOut};
use super::config::impl_merge;
use super::parse::{positive, with_default};
use super::usage;

/// Default gait period of the per-cycle summary, s (shown as 2*pi).
pub(crate) const PERIOD: f64 = std::f64::consts::TAU;

/// Integration and output options of both models.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[command(
    mut_arg("csv", |a| a.help("Trajectory CSV: `t,x,y,theta,a1..a{m-1}` (s, link lengths, rad), \
        then `da1..da{m-1}` (rad/s) with the rates")),
    mut_arg("npy", |a| a.help("`.npy` output, shape (samples, 4 + (m−1) + 3m): t, x, y, θ, every \
        joint angle, then (x, y, θ) of every link centre in the world frame")),
)]
#[serde(default)]
pub(crate) struct RunArgs {
    /// End time, s (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) t_end: Option<f64>,
    #[arg(long, help = with_default("Output sample spacing, s", Options::default().dt_out))]
    pub(crate) dt_out: Option<f64>,
    #[arg(long, help = with_default("Relative tolerance of the integrator", format!("{:e}", Options::default().rtol)))]
    pub(crate) rtol: Option<f64>,
    #[arg(long, help = with_default("Absolute tolerance of the integrator", format!("{:e}", Options::default().atol)))]
    pub(crate) atol: Option<f64>,
    #[arg(long, help = with_default(
        "Gait period for the per-cycle summary, s (dynamic: a single sinusoid's 2*pi/omega)", "2*pi"))]
    pub(crate) period: Option<f64>,
    /// JSON summary: ending, constraint residual and per cycle the simulated
    /// displacement beside the body-velocity integral `bvi` (eq 10) and the
    /// corrected estimate `cbvi` (total Lie bracket) of the commanded pair's
    /// loop (dynamic runs: the a1-a2 loop; see the `estimates` note).
    #[arg(long, value_name = "FILE")]
    pub(crate) summary: Option<PathBuf>,
    /// Trajectory CSV.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) csv: CsvOut,
    /// Samples and link poses as `.npy`.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) npy: NpyOut,
    /// The run figure and its animation.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) draw: DrawArgs,
}

impl_merge!(RunArgs { opt: t_end, dt_out, rtol, atol, period, summary; nested: csv, npy, draw; });

/// The run figure and animation of a simulation.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[command(
    mut_arg("png", |a| a.help("Run figure as PNG: joint traces, the commanded pair's loop over its \
        height function, the workspace path with snapshots, the numbers")),
    mut_arg("svg", |a| a.help("The same figure as SVG")),
    mut_arg("gif", |a| a.help("Animation as GIF: the robot with its trail beside the loop")),
)]
#[serde(default)]
pub(crate) struct DrawArgs {
    /// Run figure.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) png: PngOut,
    /// The same figure.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) svg: SvgOut,
    /// Animation.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) gif: GifOut,
    #[arg(long, value_name = "COMPONENT", help = with_default(
        "Height function under the loop: dA_x, dA_y or dA_theta", "dA_x"))]
    pub(crate) height: Option<String>,
    #[arg(long, value_name = "N", help = with_default(
        "Height-map resolution, points per axis (16..=2048)", run_figure::HEIGHT_RES))]
    pub(crate) height_res: Option<usize>,
    #[arg(long, value_name = "N", help = with_default(
        "Robot snapshots along the workspace path", run_figure::SNAPSHOTS))]
    pub(crate) snapshots: Option<usize>,
    #[arg(long, help = with_default("Animation frames per second (1..=100)", run_figure::FPS))]
    pub(crate) fps: Option<u32>,
    #[arg(long, help = with_default(
        "Animation frames, 24 a cycle over the last frames/24 cycles (24..=2000)", run_figure::FRAMES))]
    pub(crate) frames: Option<usize>,
    #[arg(long, value_name = "WxH", help = with_default(
        "Animation size, px", format!("{}x{}", run_figure::GIF_SIZE.0, run_figure::GIF_SIZE.1)))]
    pub(crate) size: Option<String>,
    #[arg(long, value_name = "WxH", help = with_default(
        "Run-figure size, logical px", format!("{}x{}", run_figure::FIGURE_SIZE.0, run_figure::FIGURE_SIZE.1)))]
    pub(crate) figure_size: Option<String>,
    /// GPU backend of the figure and animation.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) gpu: GpuArgs,
}

impl_merge!(DrawArgs { opt: height, height_res, snapshots, fps, frames, size, figure_size; nested: png, svg, gif, gpu; });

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
    pub(crate) fn drawing(&self) -> Result<Drawing> {
        let mut d = Drawing {
            png: self.png.path.clone(),
            svg: self.svg.path.clone(),
            gif: self.gif.path.clone(),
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
        d.backend = self.gpu.backend();
        Ok(d)
    }
}

impl RunArgs {
    /// The end time, s.
    ///
    /// # Errors
    /// A usage error when it is missing or not positive.
    pub(crate) fn t_end(&self) -> Result<f64> {
        let t = self
            .t_end
            .ok_or_else(|| usage("--t-end is required (seconds, > 0)"))?;
        positive("t-end", t)
    }

    /// Integrator options, checked against `t_end` (at most 1e8 samples).
    ///
    /// # Errors
    /// A usage error naming the bad option.
    pub(crate) fn options(&self, t_end: f64) -> Result<Options> {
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
    pub(crate) fn period(&self) -> Result<f64> {
        super::parse::cycles_bound(self.t_end.unwrap_or(PERIOD), self.period.unwrap_or(PERIOD))
    }
}

/// The two gaits of the commanded joints, in the order of `cmd`.
pub(crate) fn commanded_inputs(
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

/// Prints the `--timing` line of a simulation: the simulate stage includes
/// the CSV, written while the run goes on; write is the other files and the
/// commit.
pub(crate) fn print_timing(config: Duration, simulate: Duration, write: Duration, tr: &Trajectory) {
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
pub(crate) fn progress_bar() -> impl Fn(usize, usize) {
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
pub(crate) fn print_stages(stages: &Stages) {
    for (stage, d) in &stages.0 {
        eprintln!("{stage:>20}: {:9.3} ms", d.as_secs_f64() * 1e3);
    }
}
