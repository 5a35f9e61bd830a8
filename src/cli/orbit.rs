//! `snakephase orbit <model>`: periodic orbits (steady states) and their
//! Floquet stability. `dynamic` (§4): one commanded joint under a periodic
//! input (α1 = A1 + B1 cos ωt or any periodic `--gait`), found by shooting
//! from harmonic-balance solutions, simulated end states and mirror
//! images. `kinematic` (§3) lives in `orbit_kinematic`.

use crate::jobs::orbit::{OrbitFiles, OrbitJob, LAG_CONVENTION};
use anyhow::Result;
use snakephase::analysis::harmonic_balance::BalanceInput;
use snakephase::analysis::orbit::FloquetMultiplier;
use snakephase::gait::sinusoid_period;
use snakephase::gait::{parse_gait, JointInput, Smoothness};

use super::common_args::{CsvOut, FigureArgs, GifOut, JsonOut};
use super::parse::{positive, with_default};
use super::robot_args::{DynamicRobotArgs, LinksArg};
use super::usage;

/// Arguments of `snakephase orbit`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The model.
    #[command(subcommand)]
    pub(crate) model: Model,
}

/// The models whose orbits are found.
#[derive(Debug, clap::Subcommand)]
#[command(defer = true)]
pub(crate) enum Model {
    /// Kinematic model (§3): fixed points of the passive joints' return map
    /// under a periodic gait of two commanded joints.
    Kinematic(super::orbit_kinematic::Args),
    /// Dynamic model (§4): periodic orbits of the passive joints with
    /// springs and dampers under a periodic input of a1.
    Dynamic(DynamicArgs),
}

/// Runs `snakephase orbit`.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O failures.
pub(crate) fn run(a: Args) -> Result<()> {
    match a.model {
        Model::Kinematic(k) => super::orbit_kinematic::run(k),
        Model::Dynamic(d) => run_dynamic(d),
    }
}

/// Arguments of `snakephase orbit dynamic`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "The input is a1 = A1 + B1 cos(omega t) (--amplitude, --omega, --offset) or \
    any periodic --gait 'a1=EXPR'. Lag convention: lag = wrap(phase of the passive joint's first \
    harmonic - phase of a1's), rad in (-pi, pi]; positive = the passive joint peaks lag/omega \
    seconds after a1. An orbit is stable when every Floquet multiplier has modulus below 1."
)]
pub(crate) struct DynamicArgs {
    /// Number of links.
    #[command(flatten)]
    pub(crate) links: LinksArg,
    /// Input offset A1, rad.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "gait")]
    pub(crate) offset: Option<f64>,
    /// Input amplitude B1 ≥ 0, rad.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "gait")]
    pub(crate) amplitude: Option<f64>,
    /// Input angular frequency ω > 0, rad/s.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "gait")]
    pub(crate) omega: Option<f64>,
    /// Any periodic input of a1, `a1=EXPR` in t (seconds), instead of
    /// --amplitude/--omega/--offset.
    #[arg(long, value_name = "a1=EXPR", allow_hyphen_values = true)]
    pub(crate) gait: Option<String>,
    #[arg(long, help = with_default(
        "Input period T, s, of a --gait", "2*pi/omega for one sinusoid, else 2*pi"))]
    pub(crate) period: Option<f64>,
    /// Simulated starts K ≥ 1 (initial passive angles 0, +0.4, −0.4, … rad).
    #[arg(long, default_value_t = 3)]
    pub(crate) starts: usize,
    #[arg(
        long,
        value_name = "link:K|com",
        default_value = "link:1",
        help = "Frame of the displacement: link K's, or the links' centre of mass"
    )]
    pub(crate) frame: String,
    /// Robot parameters.
    #[command(flatten)]
    pub(crate) robot: DynamicRobotArgs,
    /// Outputs.
    #[command(flatten)]
    pub(crate) files: FilesArgs,
}

/// The files of `orbit kinematic|dynamic`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("json", |a| a.help("JSON output: the problem, key `orbits` (and `starts` for the \
        kinematic model)")),
    mut_arg("csv", |a| a.help("CSV output, one row per orbit")),
    mut_arg("png", |a| a.help("Figure (.png): the loop and link 1's path on the first stable \
        orbit, the passive joints period by period from the starts (locks and folds marked), the \
        multipliers in the caption")),
    mut_arg("gif", |a| a.help("Animation (.gif): the robot on the first stable orbit over its last \
        3 periods, beside its loop, as simulate --gif draws a run")),
)]
pub(crate) struct FilesArgs {
    /// The problem and its orbits.
    #[command(flatten)]
    pub(crate) json: JsonOut,
    /// One row per orbit.
    #[command(flatten)]
    pub(crate) csv: CsvOut,
    /// The figure.
    #[command(flatten)]
    pub(crate) figure: FigureArgs,
    /// The animation.
    #[command(flatten)]
    pub(crate) gif: GifOut,
}

impl FilesArgs {
    /// The job's files.
    #[must_use]
    pub(crate) fn files(&self) -> OrbitFiles {
        OrbitFiles {
            json: self.json.path.clone(),
            csv: self.csv.path.clone(),
            figure: self.figure.files(),
            gif: self.gif.path.clone(),
        }
    }
}

/// Validates the arguments into a job.
pub(crate) fn job(a: &DynamicArgs) -> Result<OrbitJob> {
    if a.starts == 0 || a.starts > 64 {
        return Err(usage(format!("--starts must be 1..=64, got {}", a.starts)));
    }
    let model = a.robot.model_a1(a.links.get())?;
    let frame = super::parse::frame(&a.frame, model.snake())?;
    let mut job = if let Some(text) = &a.gait {
        let spec = parse_gait(text).map_err(usage)?;
        if spec.joint != 1 {
            return Err(usage(format!(
                "--gait '{text}': the dynamic model commands a1 (give a1=EXPR)"
            )));
        }
        let period = match a.period {
            Some(p) => positive("period", p)?,
            None => sinusoid_period(&spec.input).unwrap_or(std::f64::consts::TAU),
        };
        spec.input
            .check_run(0.0, 2.0 * period, 4097, Smoothness::ContinuousRate)
            .map_err(usage)?;
        let periodic = (0..64).all(|k| {
            let t = 2.0 * period * f64::from(k) / 64.0 + 0.0137;
            let (p, q) = (spec.input.at(t), spec.input.at(t + period));
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + x.abs().max(y.abs()));
            close(p.angle_rad, q.angle_rad) && close(p.rate, q.rate) && close(p.accel, q.accel)
        });
        if !periodic {
            return Err(usage(format!(
                "--gait '{text}' is not periodic with period {period} s (give --period)"
            )));
        }
        let mut job = OrbitJob::sinusoid(
            model,
            BalanceInput {
                offset_rad: 0.0,
                amplitude_rad: 0.0,
                omega: std::f64::consts::TAU / period,
            },
        );
        job.input = std::sync::Arc::new(spec.input) as std::sync::Arc<dyn JointInput>;
        job.period_secs = period;
        job.sinusoid = None;
        job.gait_text = Some(text.clone());
        job
    } else {
        let (Some(amplitude), Some(omega)) = (a.amplitude, a.omega) else {
            return Err(usage(
                "give the input as --amplitude B1 --omega W [--offset A1], or as --gait 'a1=EXPR'",
            ));
        };
        let offset = a.offset.unwrap_or(0.0);
        if !(omega.is_finite() && omega > 0.0) {
            return Err(usage(format!("--omega must be positive, got {omega}")));
        }
        if !(amplitude.is_finite() && amplitude >= 0.0) {
            return Err(usage(format!(
                "--amplitude must be finite and >= 0, got {amplitude}"
            )));
        }
        if !offset.is_finite() {
            return Err(usage("--offset must be finite"));
        }
        if a.period.is_some() {
            return Err(usage(
                "--period goes with --gait; a sinusoid's period is 2*pi/omega",
            ));
        }
        OrbitJob::sinusoid(
            model,
            BalanceInput {
                offset_rad: offset,
                amplitude_rad: amplitude,
                omega,
            },
        )
    };
    job.simulated_starts = a.starts;
    job.frame = frame;
    job.files = a.files.files();
    // Every output path is checked before any work.
    job.plan().map_err(usage)?;
    Ok(job)
}

/// Runs `snakephase orbit dynamic`: one block per distinct orbit on stdout.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O failures.
fn run_dynamic(a: DynamicArgs) -> Result<()> {
    let job = job(&a)?;
    let omega = job.omega();
    let r = job.run()?;
    outln!("# {LAG_CONVENTION}");
    outln!(
        "# {} distinct orbits from {} distinct starts (harmonic-balance solutions, \
         first-harmonic guesses and the end states of {} simulated starts); {} did not \
         converge, {} simulated starts folded",
        r.orbits.len(),
        r.starts,
        job.simulated_starts,
        r.failed,
        r.folded
    );
    for (k, o) in r.orbits.iter().enumerate() {
        let mu = multipliers_text(&o.floquet);
        outln!(
            "orbit {}: {}, lag {:.5} rad ({:.4} s), residual {:.1e}, multipliers [{}]",
            k + 1,
            if o.stable { "stable" } else { "UNSTABLE" },
            o.lag_rad,
            o.lag_rad / omega,
            o.residual,
            mu
        );
        let d = o.displacement_body;
        outln!(
            "  per period in frame {}: dx {:.6} R, dy {:.6} R, dtheta {:.6} rad",
            o.frame,
            d[0],
            d[1],
            d[2]
        );
        for j in &o.joints {
            outln!(
                "  {}: offset {:.5} rad, magnitude {:.5} rad, lag {:.5} rad",
                j.joint,
                j.offset_rad,
                j.magnitude_rad,
                j.lag_rad
            );
        }
    }
    if r.orbits.is_empty() {
        eprintln!("warning: no periodic orbit found from any start");
    }
    super::stdout::result(&[], &r.written)?;
    Ok(())
}

/// Multipliers as printed: real ones to 4 decimals, complex ones with
/// their modulus, joined by commas.
pub(super) fn multipliers_text(floquet: &[FloquetMultiplier]) -> String {
    floquet
        .iter()
        .map(|m| {
            if m.im.abs() > 1e-9 {
                format!("{:.4}{:+.4}i (|mu| {:.4})", m.re, m.im, m.modulus)
            } else {
                format!("{:.4}", m.re)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}
