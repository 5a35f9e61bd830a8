//! Gait optimisation on the kinematic (§3) and dynamic (§4) models of Dear
//! et al., IJRR 2020: runs [`crate::optimize`] and writes the best gait as
//! a `simulate kinematic|dynamic --config` TOML file and, optionally, the
//! per-iteration log as CSV.

use std::f64::consts::TAU;
use std::path::PathBuf;

use anyhow::Result;

use super::InputError;
use crate::export::{OutputKind, OutputSet, Table};
use crate::optimize::{
    optimize_dynamic, optimize_kinematic, DynamicProblem, KinematicProblem, OptimizeError,
    OptimizeResult, Progress, SearchSettings,
};

/// A problem of either model.
#[derive(Debug, Clone)]
pub enum Problem {
    /// The kinematic model, two commanded joints.
    Kinematic(KinematicProblem),
    /// The dynamic model, one commanded joint.
    Dynamic(Box<DynamicProblem>),
}

/// One optimisation and its files.
#[derive(Debug, Clone)]
pub struct OptimizeJob {
    /// The problem.
    pub problem: Problem,
    /// Search settings.
    pub settings: SearchSettings,
    /// The best gait as a `simulate kinematic --config` file (`.toml`).
    pub out: PathBuf,
    /// Per-iteration log (`.csv`).
    pub log: Option<PathBuf>,
}

impl OptimizeJob {
    /// Checks every output path before any work.
    ///
    /// # Errors
    /// Bad or duplicate paths.
    pub fn plan(&self) -> Result<OutputSet, crate::export::OutputError> {
        let mut set = OutputSet::new();
        set.plan(&self.out, OutputKind::new("--out", "toml"))?;
        if let Some(p) = &self.log {
            set.plan(p, OutputKind::new("--log", "csv"))?;
        }
        Ok(set)
    }

    /// Runs the search.
    ///
    /// # Errors
    /// [`InputError`] for settings the optimiser rejects; a plain error
    /// when every simulated candidate was infeasible or the solver failed.
    pub fn run(&self, progress: &(dyn Fn(&Progress) + Sync)) -> Result<OptimizeResult> {
        let r = match &self.problem {
            Problem::Kinematic(p) => optimize_kinematic(p, &self.settings, progress),
            Problem::Dynamic(p) => optimize_dynamic(p, &self.settings, progress),
        };
        r.map_err(|e| match e {
            OptimizeError::AllInfeasible { .. } | OptimizeError::Solver(_) => anyhow::Error::new(e),
            e => InputError::of(e),
        })
    }

    /// Stages and commits the files of a result.
    ///
    /// # Errors
    /// I/O failures (nothing is left behind).
    pub fn write(&self, res: &OptimizeResult) -> Result<Vec<PathBuf>> {
        let mut set = self.plan()?;
        let text = match &self.problem {
            Problem::Kinematic(p) => best_toml(p, res),
            Problem::Dynamic(p) => best_dynamic_toml(p, res),
        };
        set.stage(&self.out, text.as_bytes())?;
        if let Some(p) = &self.log {
            set.stage(p, &log_table(res).into_bytes())?;
        }
        set.commit()
    }
}

/// The per-iteration log: `iteration,evaluations,best,mean,feasible`.
#[must_use]
pub fn log_table(res: &OptimizeResult) -> Table {
    let mut t = Table::new(&["iteration", "evaluations", "best", "mean", "feasible"]);
    for l in &res.log {
        t.row([
            l.iteration.to_string(),
            l.evaluations.to_string(),
            l.best.to_string(),
            l.mean.to_string(),
            l.feasible.to_string(),
        ]);
    }
    t
}

/// The best gait as a `simulate kinematic --config` TOML file: links,
/// link length, commanded joints, gait expressions, passive initial angles,
/// event thresholds and the integrator options of the objective, so that
/// `--t-end (W + C)·2π --summary` reproduces the per-cycle displacements.
#[must_use]
pub fn best_toml(p: &KinematicProblem, res: &OptimizeResult) -> String {
    let e = &res.evaluation;
    let mut s = String::new();
    s.push_str(&format!(
        "# Optimised gait: {:?} objective {} per cycle over {} measured cycles after {} \
         warm-up cycles (t_end = {} s); best single-harmonic start {}; min |det| {}\n",
        p.objective,
        e.value,
        p.measured_cycles,
        p.warmup_cycles,
        (p.warmup_cycles + p.measured_cycles) as f64 * TAU,
        res.start.value,
        e.min_det.unwrap_or(f64::NAN),
    ));
    s.push_str(&format!("links = {}\n", p.snake.joints() + 1));
    s.push_str(&format!("link_length = {:?}\n", p.snake.link_length()));
    s.push_str(&format!(
        "commanded = \"{},{}\"\n",
        p.commanded.first.number(),
        p.commanded.second.number()
    ));
    let gaits: Vec<String> = [p.commanded.first, p.commanded.second]
        .iter()
        .zip(&res.gaits)
        .map(|(j, g)| format!("\"a{}={}\"", j.number(), g.to_expression()))
        .collect();
    s.push_str(&format!("gait = [{}]\n", gaits.join(", ")));
    let passive: Vec<usize> = (0..p.snake.joints())
        .filter(|&i| i != p.commanded.first.index() && i != p.commanded.second.index())
        .collect();
    let init: Vec<String> = passive
        .iter()
        .zip(&p.passive_init_rad)
        .map(|(i, v)| format!("\"a{}={v:?}\"", i + 1))
        .collect();
    s.push_str(&format!("init = [{}]\n", init.join(", ")));
    s.push_str(&format!("lock_tol = {:?}\n", p.lock_tol));
    s.push_str(&format!("dt_out = {:?}\n", p.options.dt_out));
    s.push_str(&format!("rtol = {:?}\n", p.options.rtol));
    s.push_str(&format!("atol = {:?}\n", p.options.atol));
    s
}

/// The best gait as a `simulate dynamic --config` TOML file: links, robot
/// parameters, the commanded joint's gait expression, initial angles and
/// the integrator options of the objective.
#[must_use]
pub fn best_dynamic_toml(p: &DynamicProblem, res: &OptimizeResult) -> String {
    let e = &res.evaluation;
    let period = TAU / p.omega;
    let snake = p.model.snake();
    let par = p.model.params();
    let c = p.model.commanded();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut s = format!(
        "# Optimised gait: {:?} objective {} over {} measured cycles after {} warm-up \
         cycles (t_end = {} s); best single-harmonic start {}\n",
        p.objective,
        e.value,
        p.measured_cycles,
        p.warmup_cycles,
        (p.warmup_cycles + p.measured_cycles) as f64 * period,
        res.start.value,
    );
    s.push_str(&format!("links = {}\n", snake.joints() + 1));
    s.push_str(&format!("link_length = {:?}\n", snake.link_length()));
    s.push_str(&format!("mass_link = {:?}\n", par.mass_link_kg));
    s.push_str(&format!("mass_joint = {:?}\n", par.mass_joint_kg));
    s.push_str(&format!("inertia = {:?}\n", par.inertia_kg_m2));
    s.push_str(&format!("spring = [{}]\n", list(&par.spring_nm_per_rad)));
    s.push_str(&format!("damping = [{}]\n", list(&par.damping_nms_per_rad)));
    let expr = res
        .gaits
        .first()
        .map(|g| g.to_expression())
        .unwrap_or_default();
    s.push_str(&format!("gait = [\"a{}={expr}\"]\n", c.number()));
    let init: Vec<String> = (0..snake.joints())
        .filter(|&i| i != c.index())
        .map(|i| format!("\"a{}={:?}\"", i + 1, p.joints_init_rad[i]))
        .collect();
    s.push_str(&format!("init = [{}]\n", init.join(", ")));
    s.push_str(&format!("period = {period:?}\n"));
    s.push_str(&format!("dt_out = {:?}\n", p.options.dt_out));
    s.push_str(&format!("rtol = {:?}\n", p.options.rtol));
    s.push_str(&format!("atol = {:?}\n", p.options.atol));
    s
}
