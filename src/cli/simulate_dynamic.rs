//! `snakephase simulate dynamic`: the dynamic model of §4 (one commanded
//! joint, springs and dampers on every joint). Arguments become a checked
//! [`DynamicConfig`] before any work; the CSV writer is the kinematic
//! command's ([`super::simulate::csv_text`]), so both write the same columns.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result};
use serde::Deserialize;

use super::usage;
use crate::analysis::steady;
use crate::gait::{parse_gait, JointInput};
use crate::model::dynamics::{DynamicModel, DynamicParams};
use crate::model::Snake;
use crate::output;
use crate::sim::dynamic::{DynamicRun, DynamicSim, DEFAULT_BAUMGARTE_PER_SEC};
use crate::sim::integrator::Options;
use crate::sim::SimError;

/// Arguments of `snakephase simulate dynamic`. Every option can also come
/// from `--config FILE.toml` (same names, `-` as `_`); flags override it.
#[derive(Debug, clap::Args)]
pub struct DynamicArgs {
    /// TOML file with any of the options below; unknown keys are rejected.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Number of links m (3..=32) [default: 4].
    #[arg(long)]
    pub links: Option<usize>,
    /// Gait of THE commanded joint, `aK=EXPR` in t (s), e.g.
    /// `a1=0.3*cos(0.5*t)`; exactly one.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub gait: Vec<String>,
    /// Initial angle of a passive joint `aK=VALUE` (rad); others start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub init: Vec<String>,
    /// Torsional springs k_i, N·m/rad: one value for every joint, or m−1
    /// comma-separated values [default: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub spring: Option<String>,
    /// Viscous dampers d_i, N·m·s/rad: one value or m−1 values [default: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub damping: Option<String>,
    /// Link mass M^l, kg [default: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub mass_link: Option<f64>,
    /// Joint point mass M^j, kg [default: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub mass_joint: Option<f64>,
    /// Link moment of inertia J, kg·m² [default: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub inertia: Option<f64>,
    /// Link length R, m [default: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub link_length: Option<f64>,
    /// End time, s (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Output sample spacing, s [default: 0.01].
    #[arg(long)]
    pub dt_out: Option<f64>,
    /// Relative tolerance [default: 1e-8].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance [default: 1e-10].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Baumgarte rate β of the constraint stabilisation, 1/s [default: 10].
    #[arg(long)]
    pub baumgarte: Option<f64>,
    /// Gait period for the per-cycle summary, s [default: 2*pi].
    #[arg(long)]
    pub period: Option<f64>,
    /// CSV output: `t,x,y,theta,a1..a{m-1},da1..da{m-1}`.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// JSON summary: ending, displacement per cycle, constraint residual.
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Print stage times.
    #[arg(long)]
    pub timing: bool,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConfig {
    links: Option<usize>,
    gait: Option<Vec<String>>,
    init: Option<Vec<String>>,
    spring: Option<Vec<f64>>,
    damping: Option<Vec<f64>>,
    mass_link: Option<f64>,
    mass_joint: Option<f64>,
    inertia: Option<f64>,
    link_length: Option<f64>,
    t_end: Option<f64>,
    dt_out: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    baumgarte: Option<f64>,
    period: Option<f64>,
    csv: Option<PathBuf>,
    summary: Option<PathBuf>,
}

/// The checked configuration of one dynamic run.
#[derive(Debug, Clone)]
pub struct DynamicConfig {
    /// The model (robot, parameters, commanded joint).
    pub model: DynamicModel,
    /// The commanded joint's input.
    pub input: Arc<dyn JointInput>,
    /// Initial joint angles (m − 1; the commanded one is overwritten).
    pub b0_rad: Vec<f64>,
    /// End time, s.
    pub t_end_secs: f64,
    /// Integrator options.
    pub options: Options,
    /// Baumgarte rate, 1/s.
    pub baumgarte_per_sec: f64,
    /// Period for the per-cycle summary, s.
    pub period_secs: f64,
    /// CSV path.
    pub csv: Option<PathBuf>,
    /// JSON summary path.
    pub summary: Option<PathBuf>,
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

/// A per-joint list: one value (broadcast) or m − 1 values.
fn per_joint(
    name: &str,
    text: Option<&str>,
    file: Option<Vec<f64>>,
    joints: usize,
) -> Result<Vec<f64>> {
    let vals: Vec<f64> = match (text, file) {
        (Some(t), _) => t
            .split(',')
            .map(|p| {
                p.trim().parse::<f64>().map_err(|_| {
                    usage(format!(
                        "--{name} '{t}' is not a comma-separated list of numbers"
                    ))
                })
            })
            .collect::<Result<_>>()?,
        (None, Some(v)) => v,
        (None, None) => vec![1.0],
    };
    match vals.len() {
        1 => Ok(vec![vals[0]; joints]),
        n if n == joints => Ok(vals),
        n => Err(usage(format!(
            "--{name} needs 1 or {joints} values (one per joint), got {n}"
        ))),
    }
}

impl DynamicConfig {
    /// Validates the arguments (merged over `--config`) into a configuration;
    /// no work is done and nothing is written.
    ///
    /// # Errors
    /// [`super::UsageError`] describing the first problem.
    pub fn from_args(a: DynamicArgs) -> Result<Self> {
        let file: FileConfig = match &a.config {
            None => FileConfig::default(),
            Some(p) => super::read_toml(p)?,
        };
        let links = a.links.or(file.links).unwrap_or(4);
        let link_length = a.link_length.or(file.link_length).unwrap_or(1.0);
        let snake = Snake::new(links, link_length).map_err(usage)?;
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
        let (spec, joint) = match gaits.as_slice() {
            [] => {
                return Err(usage(
                    "the dynamic model needs one gait for its commanded joint (--gait a1=EXPR)",
                ))
            }
            [g] => {
                let spec = parse_gait(g).map_err(usage)?;
                let joint = snake.joint(spec.joint).map_err(usage)?;
                (spec, joint)
            }
            many => {
                return Err(usage(format!(
                    "the dynamic model takes exactly one commanded joint, got {} gaits ({})",
                    many.len(),
                    many.join(", ")
                )))
            }
        };
        spec.input.check_finite(0.0, t_end, 4097).map_err(usage)?;
        let joints = snake.joints();
        let params = DynamicParams {
            mass_link_kg: a.mass_link.or(file.mass_link).unwrap_or(1.0),
            mass_joint_kg: a.mass_joint.or(file.mass_joint).unwrap_or(1.0),
            inertia_kg_m2: a.inertia.or(file.inertia).unwrap_or(1.0),
            spring_nm_per_rad: per_joint("spring", a.spring.as_deref(), file.spring, joints)?,
            damping_nms_per_rad: per_joint("damping", a.damping.as_deref(), file.damping, joints)?,
        };
        let model = DynamicModel::new(snake, params, joint).map_err(usage)?;
        let inits = if a.init.is_empty() {
            file.init.unwrap_or_default()
        } else {
            a.init
        };
        let mut b0 = vec![0.0; joints];
        for t in &inits {
            let (k, v) = super::parse_init(t, "a2=0.1")?;
            let j = snake.joint(k).map_err(usage)?;
            if j == joint {
                return Err(usage(format!(
                    "--init {j}: the joint is commanded; its gait sets it"
                )));
            }
            b0[j.index()] = v;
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
        if t_end / options.dt_out > 1e8 {
            return Err(usage("t_end/dt_out is too many samples (limit 1e8)"));
        }
        options.validate().map_err(usage)?;
        let baumgarte = a
            .baumgarte
            .or(file.baumgarte)
            .unwrap_or(DEFAULT_BAUMGARTE_PER_SEC);
        if !(baumgarte.is_finite() && baumgarte >= 0.0) {
            return Err(usage(format!(
                "--baumgarte must be a non-negative number, got {baumgarte}"
            )));
        }
        let period_secs = positive(
            "period",
            a.period
                .or(file.period)
                .unwrap_or(2.0 * std::f64::consts::PI),
        )?;
        Ok(Self {
            model,
            input: Arc::new(spec.input),
            b0_rad: b0,
            t_end_secs: t_end,
            options,
            baumgarte_per_sec: baumgarte,
            period_secs,
            csv: a.csv.or(file.csv),
            summary: a.summary.or(file.summary),
        })
    }

    /// Runs the simulation.
    ///
    /// # Errors
    /// Simulation failures.
    pub fn simulate(&self) -> Result<DynamicRun, SimError> {
        let mut sim = DynamicSim::new(self.model.clone(), self.input.clone());
        sim.baumgarte_per_sec = self.baumgarte_per_sec;
        let y0 = sim.initial_state(0.0, [0.0; 3], &self.b0_rad)?;
        sim.run(0.0, &y0, self.t_end_secs, &self.options)
    }
}

/// Runs `snakephase simulate dynamic`.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O and simulation failures.
pub fn run(a: DynamicArgs) -> Result<()> {
    let timing = a.timing;
    let t0 = Instant::now();
    let cfg = DynamicConfig::from_args(a)?;
    let t_cfg = t0.elapsed();
    let run = match cfg.simulate() {
        Ok(r) => r,
        Err(e @ SimError::Setup(_)) => return Err(usage(e)),
        Err(e) => return Err(anyhow::Error::new(e).context("dynamic simulation failed")),
    };
    let t_sim = t0.elapsed();
    if let Some(p) = &cfg.csv {
        let csv = super::simulate::csv_text(&run.trajectory, true);
        output::write_atomic(p, csv.as_bytes())?;
    }
    if let Some(p) = &cfg.summary {
        let s = summary(&cfg, &run)?;
        let text = serde_json::to_string_pretty(&s).context("encoding the summary")?;
        output::write_atomic(p, text.as_bytes())?;
    }
    if timing {
        let tr = &run.trajectory;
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

fn summary(cfg: &DynamicConfig, run: &DynamicRun) -> Result<serde_json::Value> {
    use serde_json::json;
    let tr = &run.trajectory;
    let cycles = steady::cycles(tr, None, cfg.period_secs).map_err(usage)?;
    let per_cycle: Vec<_> = cycles
        .iter()
        .map(|c| {
            json!({
                "t_start": c.t_start_secs,
                "displacement_body": c.displacement_body,
                "mean_speed": c.mean_speed,
                "joint_mismatch_rad": c.joint_mismatch_rad,
            })
        })
        .collect();
    let p = cfg.model.params();
    Ok(json!({
        "model": "dynamic",
        "links": cfg.model.snake().links(),
        "commanded": cfg.model.commanded().to_string(),
        "parameters": {
            "mass_link": p.mass_link_kg, "mass_joint": p.mass_joint_kg, "inertia": p.inertia_kg_m2,
            "link_length": cfg.model.snake().link_length(),
            "spring": p.spring_nm_per_rad, "damping": p.damping_nms_per_rad,
            "baumgarte": cfg.baumgarte_per_sec,
        },
        "ending": {"kind": tr.ending.kind()},
        "t_last": tr.t_secs.last().copied().unwrap_or(0.0),
        "samples": tr.len(),
        "g_final": tr.g_world.last().copied().unwrap_or([0.0; 3]),
        "constraint_residual": tr.constraint_residual,
        "rank_deficient_evals": run.rank_deficient_evals,
        "period": cfg.period_secs,
        "cycles": per_cycle,
        "stats": {"steps": tr.stats.steps, "rejected": tr.stats.rejected, "rhs_evals": tr.stats.rhs_evals},
        "command_line": output::command_line(),
    }))
}
