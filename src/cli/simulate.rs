//! `snakephase simulate <model>`: run a simulation and write its samples as
//! CSV (and optionally `.npy` and a JSON summary). One subcommand per model;
//! `kinematic` (§3) lives here.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result};
use serde::Deserialize;

use super::usage;
use crate::analysis::steady;
use crate::gait::{parse_gait, JointInput};
use crate::model::{Commanded, Snake};
use crate::output;
use crate::sim::integrator::Options;
use crate::sim::kinematic::{self, CommandInput, KinematicRun, KinematicSetup};
use crate::sim::{Ending, SimError, Trajectory};

/// Arguments of `snakephase simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model to simulate.
    #[command(subcommand)]
    pub model: Model,
}

/// The simulation models.
#[derive(Debug, clap::Subcommand)]
pub enum Model {
    /// Kinematic model (§3): two commanded joints, the passive joints follow
    /// from the constraints.
    Kinematic(KinematicArgs),
    /// Dynamic model (§4): one commanded joint, springs and dampers.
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

/// Arguments of `snakephase simulate kinematic`. Every option can also come
/// from `--config FILE.toml` (same names, `-` as `_`); flags override it.
#[derive(Debug, clap::Args)]
pub struct KinematicArgs {
    /// TOML file with any of the options below; unknown keys are rejected.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Number of links m (3..=32) [default: 3].
    #[arg(long)]
    pub links: Option<usize>,
    /// The two commanded joints i,j (1-based) [default: 1,2].
    #[arg(long)]
    pub commanded: Option<String>,
    /// Gait of a commanded joint, `aK=EXPR` in t (seconds), e.g.
    /// `a1=0.3*cos(t)+0.4`; one per commanded joint.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub gait: Vec<String>,
    /// Initial angle of a passive joint, `aK=VALUE` (rad; `pi` allowed);
    /// passive joints not given start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub init: Vec<String>,
    /// End time, s (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Output sample spacing, s [default: 0.01].
    #[arg(long)]
    pub dt_out: Option<f64>,
    /// Relative tolerance of the integrator [default: 1e-8].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator [default: 1e-10].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Link length R [default: 1].
    #[arg(long)]
    pub link_length: Option<f64>,
    /// Gait period for the per-cycle summary, s [default: 2*pi].
    #[arg(long)]
    pub period: Option<f64>,
    /// Singular-configuration event: |det/det_0| threshold [default: 1e-3].
    #[arg(long)]
    pub det_tol: Option<f64>,
    /// Locking event: distance from ±pi, rad [default: 1e-3].
    #[arg(long)]
    pub lock_tol: Option<f64>,
    /// CSV output: `t,x,y,theta,a1..a{m-1}` (and `da1..da{m-1}` with
    /// `--rates`).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Add the joint rates (rad/s) to the CSV.
    #[arg(long)]
    pub rates: bool,
    /// JSON summary: ending, displacement per cycle, constraint residual.
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// `.npy` output, shape (samples, 4 + (m−1) + 3m): t, x, y, θ, every
    /// joint angle, then (x, y, θ) of every link centre in the world frame.
    #[arg(long, value_name = "FILE")]
    pub npy: Option<PathBuf>,
    /// Print stage times.
    #[arg(long)]
    pub timing: bool,
}

/// The TOML form of [`KinematicArgs`].
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConfig {
    links: Option<usize>,
    commanded: Option<[usize; 2]>,
    gait: Option<Vec<String>>,
    init: Option<Vec<String>>,
    t_end: Option<f64>,
    dt_out: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    link_length: Option<f64>,
    period: Option<f64>,
    det_tol: Option<f64>,
    lock_tol: Option<f64>,
    csv: Option<PathBuf>,
    rates: Option<bool>,
    summary: Option<PathBuf>,
    npy: Option<PathBuf>,
}

/// The checked configuration of one kinematic run.
#[derive(Debug, Clone)]
pub struct KinematicConfig {
    /// The run's setup.
    pub setup: KinematicSetup,
    /// End time, s.
    pub t_end_secs: f64,
    /// Integrator options.
    pub options: Options,
    /// Period for the per-cycle summary, s.
    pub period_secs: f64,
    /// Outputs.
    pub csv: Option<PathBuf>,
    /// Whether the CSV carries the joint rates.
    pub rates: bool,
    /// JSON summary path.
    pub summary: Option<PathBuf>,
    /// `.npy` path.
    pub npy: Option<PathBuf>,
}

fn positive(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(usage(format!(
            "--{name} must be a positive number, got {v}"
        )))
    }
}

fn parse_pair(text: &str) -> Result<[usize; 2]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse(), b.parse()) {
            (Ok(a), Ok(b)) => Ok([a, b]),
            _ => Err(usage(format!(
                "--commanded must be two joint numbers i,j, got '{text}'"
            ))),
        },
        _ => Err(usage(format!(
            "--commanded must be two joint numbers i,j, got '{text}'"
        ))),
    }
}

impl KinematicConfig {
    /// Validates the arguments (merged over the `--config` file) into a
    /// configuration; no work is done and nothing is written.
    ///
    /// # Errors
    /// [`super::UsageError`] describing the first problem.
    pub fn from_args(a: KinematicArgs) -> Result<Self> {
        let file: FileConfig = match &a.config {
            None => FileConfig::default(),
            Some(p) => super::read_toml(p)?,
        };
        let links = a.links.or(file.links).unwrap_or(3);
        let link_length = a.link_length.or(file.link_length).unwrap_or(1.0);
        let snake = Snake::new(links, link_length).map_err(usage)?;
        let pair = match &a.commanded {
            Some(t) => parse_pair(t)?,
            None => file.commanded.unwrap_or([1, 2]),
        };
        let cmd = Commanded::new(&snake, pair[0], pair[1]).map_err(usage)?;
        let t_end = a
            .t_end
            .or(file.t_end)
            .ok_or_else(|| usage("--t-end is required (seconds, > 0)"))?;
        let t_end = positive("t-end", t_end)?;
        let gaits = if a.gait.is_empty() {
            file.gait.unwrap_or_default()
        } else {
            a.gait
        };
        let mut inputs: [Option<Arc<dyn JointInput>>; 2] = [None, None];
        for g in &gaits {
            let spec = parse_gait(g).map_err(usage)?;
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
            spec.input.check_finite(0.0, t_end, 1025).map_err(usage)?;
            inputs[slot] = Some(Arc::new(spec.input));
        }
        let [Some(i0), Some(i1)] = inputs else {
            let missing = if inputs[0].is_none() {
                cmd.first
            } else {
                cmd.second
            };
            return Err(usage(format!(
                "commanded joint {missing} needs a gait (--gait {missing}=EXPR)"
            )));
        };
        let inits = if a.init.is_empty() {
            file.init.unwrap_or_default()
        } else {
            a.init
        };
        let mut setup = KinematicSetup::new(
            snake,
            cmd,
            [CommandInput::Open(i0), CommandInput::Open(i1)],
            Vec::new(),
        );
        let passive = setup.passive();
        let mut init_vals = vec![0.0; passive.len()];
        for t in &inits {
            let (k, v) = super::parse_init(t, "a3=2.8")?;
            let joint = snake.joint(k).map_err(usage)?;
            let Some(pos) = passive.iter().position(|&p| p == joint.index()) else {
                return Err(usage(format!(
                    "--init {joint}: the joint is commanded; its gait sets it"
                )));
            };
            init_vals[pos] = v;
        }
        setup.passive_init_rad = init_vals;
        if let Some(d) = a.det_tol.or(file.det_tol) {
            setup.det_tol = positive("det-tol", d)?;
        }
        if let Some(l) = a.lock_tol.or(file.lock_tol) {
            setup.lock_tol = positive("lock-tol", l)?;
        }
        let mut options = Options::default();
        if let Some(v) = a.dt_out.or(file.dt_out) {
            options.dt_out = positive("dt-out", v)?;
        }
        if let Some(v) = a.rtol.or(file.rtol) {
            options.rtol = positive("rtol", v)?;
        }
        if let Some(v) = a.atol.or(file.atol) {
            options.atol = positive("atol", v)?;
        }
        let samples = t_end / options.dt_out;
        if samples > 1e8 {
            return Err(usage(format!(
                "t_end/dt_out = {samples:.0} samples is too many (limit 1e8)"
            )));
        }
        options.validate().map_err(usage)?;
        let period_secs = positive(
            "period",
            a.period
                .or(file.period)
                .unwrap_or(2.0 * std::f64::consts::PI),
        )?;
        // Setup problems (a singular or locked start) are bad input too.
        kinematic::KinematicSystem::new(setup.clone()).map_err(usage)?;
        Ok(Self {
            setup,
            t_end_secs: t_end,
            options,
            period_secs,
            csv: a.csv.or(file.csv),
            rates: a.rates || file.rates.unwrap_or(false),
            summary: a.summary.or(file.summary),
            npy: a.npy.or(file.npy),
        })
    }
}

fn run_kinematic(a: KinematicArgs) -> Result<()> {
    let timing = a.timing;
    let t0 = Instant::now();
    let cfg = KinematicConfig::from_args(a)?;
    let t_cfg = t0.elapsed();
    let snake = cfg.setup.snake;
    let run = match kinematic::simulate(cfg.setup.clone(), cfg.t_end_secs, &cfg.options) {
        Ok(r) => r,
        Err(e @ SimError::Setup(_)) => return Err(usage(e)),
        Err(e) => return Err(anyhow::Error::new(e).context("kinematic simulation failed")),
    };
    let t_sim = t0.elapsed();
    if let Some(p) = &cfg.csv {
        output::write_atomic(p, csv_text(&run.trajectory, cfg.rates).as_bytes())?;
    }
    if let Some(p) = &cfg.npy {
        write_npy(p, &snake, &run)?;
    }
    if let Some(p) = &cfg.summary {
        let s = summary(&cfg, &run)?;
        let text = serde_json::to_string_pretty(&s).context("encoding the summary")?;
        output::write_atomic(p, text.as_bytes())?;
    }
    let tr = &run.trajectory;
    match tr.ending {
        Ending::Completed => {}
        Ending::Singular { t_secs, det } => {
            eprintln!("note: stopped at t = {t_secs:.4} s: singular configuration (det {det:.3e})")
        }
        Ending::Locked { t_secs, joint } => {
            eprintln!("note: stopped at t = {t_secs:.4} s: passive joint {joint} locked at ±pi");
        }
        Ending::Folded { t_secs, joint } => {
            eprintln!("note: stopped at t = {t_secs:.4} s: passive joint {joint} folded at ±pi");
        }
    }
    if timing {
        eprintln!(
            "timing: config {:.3} ms, simulate {:.3} ms ({} steps, {} rejected, {} rhs), write {:.3} ms",
            t_cfg.as_secs_f64() * 1e3,
            (t_sim - t_cfg).as_secs_f64() * 1e3,
            tr.stats.steps,
            tr.stats.rejected,
            tr.stats.rhs_evals,
            (t0.elapsed() - t_sim).as_secs_f64() * 1e3
        );
    }
    Ok(())
}

/// The CSV text: header `t,x,y,theta,a1..` (then `da1..` if `rates`), one
/// row per sample.
#[must_use]
pub fn csv_text(tr: &Trajectory, rates: bool) -> String {
    use std::fmt::Write as _;
    let nj = tr.b_rad.first().map_or(0, Vec::len);
    let mut s = String::with_capacity(tr.len() * (4 + 2 * nj) * 20);
    s.push_str("t,x,y,theta");
    for k in 1..=nj {
        let _ = write!(s, ",a{k}");
    }
    if rates {
        for k in 1..=nj {
            let _ = write!(s, ",da{k}");
        }
    }
    s.push('\n');
    for i in 0..tr.len() {
        let g = tr.g_world[i];
        let _ = write!(s, "{},{},{},{}", tr.t_secs[i], g[0], g[1], g[2]);
        let rate_cols: &[f64] = if rates { &tr.b_rate[i] } else { &[] };
        for v in tr.b_rad[i].iter().chain(rate_cols) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    s
}

fn write_npy(path: &Path, snake: &Snake, run: &KinematicRun) -> Result<()> {
    let tr = &run.trajectory;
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
    let bytes = output::encode_npy(&[tr.len() as u64, cols as u64], &data)?;
    output::write_atomic(path, &bytes)
}

fn summary(cfg: &KinematicConfig, run: &KinematicRun) -> Result<serde_json::Value> {
    use serde_json::json;
    let tr = &run.trajectory;
    let ending = match tr.ending {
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
    };
    let cycles = steady::cycles(tr, Some(&run.zeta), cfg.period_secs).map_err(usage)?;
    let steady_from = steady::steady_from(&cycles, 1e-3);
    let per_cycle: Vec<_> = cycles
        .iter()
        .map(|c| {
            json!({
                "t_start": c.t_start_secs,
                "displacement_body": c.displacement_body,
                "bvi": c.bvi,
                "mean_speed": c.mean_speed,
                "joint_mismatch_rad": c.joint_mismatch_rad,
            })
        })
        .collect();
    let last_g = tr.g_world.last().copied().unwrap_or([0.0; 3]);
    Ok(json!({
        "model": "kinematic",
        "links": cfg.setup.snake.links(),
        "commanded": [cfg.setup.commanded.first.to_string(), cfg.setup.commanded.second.to_string()],
        "ending": ending,
        "t_last": tr.t_secs.last().copied().unwrap_or(0.0),
        "samples": tr.len(),
        "g_final": last_g,
        "constraint_residual": tr.constraint_residual,
        "period": cfg.period_secs,
        "steady_from_cycle": steady_from,
        "cycles": per_cycle,
        "stats": {"steps": tr.stats.steps, "rejected": tr.stats.rejected, "rhs_evals": tr.stats.rhs_evals},
        "command_line": output::command_line(),
    }))
}
