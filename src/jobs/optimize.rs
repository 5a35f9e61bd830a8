//! Gait optimisation on the kinematic (§3) and dynamic (§4) models of Dear
//! et al., IJRR 2020: runs [`snakephase::optimize`] and writes the best gait as
//! a `simulate kinematic|dynamic --config` TOML file and, optionally, the
//! per-iteration log as CSV and the optimum's figure as PNG (its loop over
//! the height functions d(−A) and D(−A), the convergence of the search and
//! the workspace path).

use std::f64::consts::TAU;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context as _, Result};

use super::InputError;
use snakephase::analysis::kinematic_orbit::KinematicOrbit;
use snakephase::analysis::orbit::{shoot, Orbit, OrbitProblem, ShootOptions};
use snakephase::engine::FieldJob;
use snakephase::export::{self, OutputKind, OutputSet, Table};
use snakephase::field::area::corrected_displacement;
use snakephase::field::{BodyRow, Component, Field, Precision};
use snakephase::figure::{Figure, Legend, Panel};
use snakephase::gpu::{Backend, Context};
use snakephase::model::{Commanded, Snake};
use snakephase::optimize::{
    optimize_dynamic, optimize_kinematic, DynamicProblem, Evaluation, FourierGait,
    KinematicProblem, Objective, OptimizeError, OptimizeResult, Progress, SearchSettings,
};
use snakephase::plots::optimize::{convergence_panel, det_contours};
use snakephase::plots::run::{caption_panel, fit_caption, loop_panel, workspace_panel, RunPlot};
use snakephase::plots::run_figure::{cycle_numbers, height_grid, height_of, CycleNumbers, RunView};
use snakephase::sim::Trajectory;

/// A problem of either model.
#[derive(Debug, Clone)]
pub(crate) enum Problem {
    /// The kinematic model, two commanded joints.
    Kinematic(KinematicProblem),
    /// The dynamic model, one commanded joint.
    Dynamic(Box<DynamicProblem>),
}

/// One optimisation and its files.
#[derive(Debug, Clone)]
pub(crate) struct OptimizeJob {
    /// The problem.
    pub(crate) problem: Problem,
    /// Search settings.
    pub(crate) settings: SearchSettings,
    /// The best gait as a `simulate kinematic --config` file (`.toml`).
    pub(crate) out: PathBuf,
    /// Per-iteration log (`.csv`).
    pub(crate) log: Option<PathBuf>,
    /// The optimum's figure (`.png`), see [`optimum_figure`].
    pub(crate) png: Option<PathBuf>,
    /// GPU backend of the figure.
    pub(crate) backend: Backend,
}

impl OptimizeJob {
    /// Checks every output path before any work.
    ///
    /// # Errors
    /// Bad or duplicate paths.
    pub(crate) fn plan(&self) -> Result<OutputSet, snakephase::export::OutputError> {
        let mut set = OutputSet::new();
        set.plan(&self.out, OutputKind::new("--out", "toml"))?;
        if let Some(p) = &self.log {
            set.plan(p, OutputKind::new("--log", "csv"))?;
        }
        if let Some(p) = &self.png {
            set.plan(p, OutputKind::new("--png", "png"))?;
        }
        Ok(set)
    }

    /// Runs the search.
    ///
    /// # Errors
    /// [`InputError`] for settings the optimiser rejects; a plain error
    /// when every simulated candidate was infeasible or the solver failed.
    pub(crate) fn run(&self, progress: &(dyn Fn(&Progress) + Sync)) -> Result<OptimizeResult> {
        let r = match &self.problem {
            Problem::Kinematic(p) => optimize_kinematic(p, &self.settings, progress),
            Problem::Dynamic(p) => optimize_dynamic(p, &self.settings, progress),
        };
        r.map_err(|e| match e {
            OptimizeError::AllInfeasible { .. } | OptimizeError::Solver(_) => anyhow::Error::new(e),
            e => InputError::of(e),
        })
    }

    /// Stages and commits the files of a result; the figure is simulated,
    /// evaluated and rendered first, so a failure there writes nothing.
    ///
    /// # Errors
    /// Simulation, GPU and render failures of the figure; I/O failures
    /// (nothing is left behind).
    pub(crate) fn write(&self, res: &OptimizeResult) -> Result<Vec<PathBuf>> {
        let mut set = self.plan()?;
        if let Some(p) = &self.png {
            let run = replay(&self.problem, &res.gaits)?;
            let ctx = Context::new(self.backend)?;
            let fig = optimum_figure(&run, res, &FigureSettings::default(), &ctx)?
                .meta("Comment", export::command_line());
            let img = snakephase::render::render_rgba(&ctx, &fig)?;
            set.stage(
                p,
                &snakephase::render::encode_with(&fig, &img, &export::Provenance::build())?,
            )?;
        }
        let text = match &self.problem {
            Problem::Kinematic(p) => best_toml(p, res, &steady_check(p, res)?),
            Problem::Dynamic(p) => best_dynamic_toml(p, res, &dynamic_orbit(p, res)?),
        };
        set.stage(&self.out, text.as_bytes())?;
        if let Some(p) = &self.log {
            set.stage(p, &log_table(res).into_bytes())?;
        }
        set.commit()
    }
}

/// The per-iteration log: `iteration,evaluations,best,mean,feasible,stage`
/// (stage `scan`, `swarm` or `refine`).
#[must_use]
pub(crate) fn log_table(res: &OptimizeResult) -> Table {
    let mut t = Table::new(&[
        "iteration",
        "evaluations",
        "best",
        "mean",
        "feasible",
        "stage",
    ]);
    for l in &res.log {
        t.row([
            l.iteration.to_string(),
            l.evaluations.to_string(),
            l.best.to_string(),
            l.mean.to_string(),
            l.feasible.to_string(),
            l.stage.name().to_string(),
        ]);
    }
    t
}

/// Periods a returned kinematic gait is simulated from its orbit before it
/// is written: it must complete them with the passive joints periodic.
pub(crate) const VERIFY_PERIODS: usize = 100;

/// The optimum's steady orbit, checked by simulation.
#[derive(Debug, Clone)]
pub(crate) struct SteadyCheck {
    /// The orbit (multipliers from the variational equation).
    pub(crate) orbit: KinematicOrbit,
    /// Largest change of a passive joint over the last verified period
    /// (rad): zero to the integrator's accuracy on a stable orbit.
    pub(crate) drift_rad: f64,
}

/// Finds the optimum's stable orbit again (multipliers from the
/// variational equation) and simulates [`VERIFY_PERIODS`] periods from it
/// with the plain simulator's events, as `simulate --config` will.
///
/// # Errors
/// When the optimum has no stable orbit, or the verifying run stops or
/// drifts off the orbit (more than 1e-6 rad per period): nothing is
/// written.
pub(crate) fn steady_check(p: &KinematicProblem, res: &OptimizeResult) -> Result<SteadyCheck> {
    let [a, b] = res.gaits.as_slice() else {
        anyhow::bail!("{} gaits for the kinematic problem", res.gaits.len());
    };
    let gaits = [a.clone(), b.clone()];
    let (orbit, _) = p.steady(&gaits, true).map_err(|_| {
        anyhow::anyhow!("the optimum's periodic orbit could not be found again; nothing written")
    })?;
    if !orbit.stable {
        anyhow::bail!(
            "the optimum's orbit is unstable (leading multiplier {:.4}); nothing written",
            orbit.leading_modulus()
        );
    }
    let mut pb = p.orbit_problem(&gaits);
    pb.det_floor = None;
    let run = pb
        .run(&orbit.state, VERIFY_PERIODS, 1)
        .map_err(|f| anyhow::anyhow!("the optimum, simulated {VERIFY_PERIODS} periods from its orbit, stopped: {f}; nothing written"))?;
    let passive = pb.passive();
    let tr = &run.trajectory;
    let n = tr.len();
    let drift_rad = if n >= 2 {
        passive
            .iter()
            .map(|&k| (tr.b_rad[n - 1][k] - tr.b_rad[n - 2][k]).abs())
            .fold(0.0, f64::max)
    } else {
        0.0
    };
    if drift_rad > 1e-6 {
        anyhow::bail!(
            "the optimum drifts {drift_rad:.2e} rad per period off its orbit after \
             {VERIFY_PERIODS} periods; nothing written"
        );
    }
    Ok(SteadyCheck { orbit, drift_rad })
}

/// The best gait as a `simulate kinematic --config` TOML file: links,
/// link length, commanded joints, gait expressions, the passive joints'
/// initial angles on the steady orbit, event thresholds and the integrator
/// options of the objective; its comments record the orbit's multipliers
/// and displacement per period.
#[must_use]
pub(crate) fn best_toml(
    p: &KinematicProblem,
    res: &OptimizeResult,
    steady: &SteadyCheck,
) -> String {
    let e = &res.evaluation;
    let o = &steady.orbit;
    let mut s = String::new();
    s.push_str(&format!(
        "# Optimised gait: {} per period on its steady orbit, {} (frame {}); best \
         single-harmonic start {}; min |det| {:.4e} on the orbit\n",
        objective_name(p.objective),
        e.value,
        p.frame,
        res.start.value,
        o.min_det,
    ));
    let mu: Vec<String> = o
        .floquet
        .iter()
        .map(|m| format!("{:.6}", m.modulus))
        .collect();
    s.push_str(&format!(
        "# Steady orbit: the passive joints start on it (init); multipliers |mu| [{}] \
         (stable below 1); displacement per period dx {:.6}, dy {:.6} (R), dtheta {:.6} rad; \
         simulated {VERIFY_PERIODS} periods from it: passive joints periodic to {:.1e} rad\n",
        mu.join(", "),
        o.displacement_body[0],
        o.displacement_body[1],
        o.displacement_body[2],
        steady.drift_rad,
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
    let init: Vec<String> = o
        .joints
        .iter()
        .zip(&o.state)
        .map(|(j, v)| format!("\"{j}={v:?}\""))
        .collect();
    s.push_str(&format!("init = [{}]\n", init.join(", ")));
    s.push_str(&format!("lock_tol = {:?}\n", p.lock_tol));
    s.push_str(&format!("dt_out = {:?}\n", p.options.dt_out));
    s.push_str(&format!("rtol = {:?}\n", p.options.rtol));
    s.push_str(&format!("atol = {:?}\n", p.options.atol));
    s
}

/// The dynamic optimum's periodic orbit by shooting from where its run
/// settled, with its Floquet multipliers at the shooting's tolerances.
///
/// # Errors
/// When the optimum does not settle again, shooting fails or the orbit is
/// unstable: nothing is written.
pub(crate) fn dynamic_orbit(p: &DynamicProblem, res: &OptimizeResult) -> Result<Orbit> {
    let [g] = res.gaits.as_slice() else {
        anyhow::bail!("{} gaits for the dynamic problem", res.gaits.len());
    };
    let (settled, _) = p
        .steady(g)
        .map_err(|_| anyhow::anyhow!("the optimum did not settle again; nothing written"))?;
    let mut pb = OrbitProblem::new(p.model.clone(), Arc::new(g.clone()), p.period_secs());
    pb.frame = p.frame;
    let orbit = shoot(&pb, &settled.state, &ShootOptions::default())
        .map_err(|e| anyhow::anyhow!("the optimum's periodic orbit: {e}; nothing written"))?;
    if !orbit.stable {
        anyhow::bail!(
            "the optimum's orbit is unstable (|mu| {:.4}); nothing written",
            orbit.floquet.first().map_or(f64::NAN, |m| m.modulus)
        );
    }
    Ok(orbit)
}

/// The objective's name with its unit per period, as outputs state it.
#[must_use]
pub(crate) fn objective_name(o: Objective) -> &'static str {
    match o {
        Objective::Displacement => "displacement |(dx, dy)| (link lengths)",
        Objective::X => "dx (link lengths)",
        Objective::Y => "dy (link lengths)",
        Objective::Rotation => "net turn dtheta (rad)",
        Objective::Speed => "speed |(dx, dy)|/T (link lengths per second)",
    }
}

/// The best gait as a `simulate dynamic --config` TOML file: links, robot
/// parameters, the commanded joint's gait expression, initial angles and
/// the integrator options of the objective.
#[must_use]
pub(crate) fn best_dynamic_toml(p: &DynamicProblem, res: &OptimizeResult, orbit: &Orbit) -> String {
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
        "# Optimised gait: {} per period once settled, {} (frame {}); best single-harmonic \
         start {}\n",
        objective_name(p.objective),
        e.value,
        p.frame,
        res.start.value,
    );
    let np = orbit.state.len() / 2;
    let mu: Vec<String> = orbit
        .floquet
        .iter()
        .map(|m| format!("{:.6}", m.modulus))
        .collect();
    s.push_str(&format!(
        "# Steady orbit (shooting): passive angles at t = 0 {:?} rad (init), rates {:?} rad/s; \
         Floquet |mu| [{}] (stable below 1); the run starts at rest on these angles and \
         settles onto it\n",
        &orbit.state[..np],
        &orbit.state[np..],
        mu.join(", "),
    ));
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
        .zip(&orbit.state)
        .map(|(i, v)| format!("\"a{}={v:?}\"", i + 1))
        .collect();
    s.push_str(&format!("init = [{}]\n", init.join(", ")));
    s.push_str(&format!("period = {period:?}\n"));
    s.push_str(&format!("dt_out = {:?}\n", p.options.dt_out));
    s.push_str(&format!("rtol = {:?}\n", p.options.rtol));
    s.push_str(&format!("atol = {:?}\n", p.options.atol));
    s
}

/// The optimum simulated again for drawing: the run its evaluation scored.
#[derive(Debug, Clone)]
pub(crate) struct OptimumRun {
    /// The robot.
    pub(crate) snake: Snake,
    /// The samples.
    pub(crate) trajectory: Trajectory,
    /// Body-velocity integral ζ(t) per sample (kinematic runs).
    pub(crate) zeta: Option<Vec<[f64; 3]>>,
    /// Commanded joints, 0-based.
    pub(crate) commanded: Vec<usize>,
    /// Joints of the shape-space loop, 0-based (x, y).
    pub(crate) pair: (usize, usize),
    /// Gait period (s).
    pub(crate) period_secs: f64,
    /// What the problem maximises.
    pub(crate) objective: Objective,
    /// The margin D on |det| (kinematic problems).
    pub(crate) det_min: Option<f64>,
}

impl OptimumRun {
    /// The run as the run-figure helpers take it.
    #[must_use]
    pub(crate) fn view(&self) -> RunView<'_> {
        RunView {
            snake: self.snake,
            trajectory: &self.trajectory,
            zeta: self.zeta.as_deref(),
            commanded: &self.commanded,
            pair: self.pair,
            period_secs: self.period_secs,
        }
    }
}

/// Simulates `gaits` (one per commanded joint) on `problem` as its
/// objective does: (W + C) periods, a kinematic run with the margin event.
///
/// # Errors
/// Simulation failures; a gait count that does not match the problem.
pub(crate) fn replay(problem: &Problem, gaits: &[FourierGait]) -> Result<OptimumRun> {
    match (problem, gaits) {
        (Problem::Kinematic(p), [a, b]) => {
            let gs = [a.clone(), b.clone()];
            // Drawn on its steady orbit when it has one.
            let mut p = p.clone();
            if let Ok((o, _)) = p.steady(&gs, false) {
                p.passive_init_rad = o.state;
            }
            let run = p
                .run(&gs, p.margin_det_tol(p.start_det(&gs)))
                .context("simulating the optimum")?;
            let c = p.commanded;
            Ok(OptimumRun {
                snake: p.snake,
                trajectory: run.trajectory,
                zeta: Some(run.zeta),
                commanded: vec![c.first.index(), c.second.index()],
                pair: (c.first.index(), c.second.index()),
                period_secs: TAU,
                objective: p.objective,
                det_min: Some(p.det_min),
            })
        }
        (Problem::Dynamic(p), [g]) => {
            let run = p.run(g).context("simulating the optimum")?;
            let c = p.model.commanded().index();
            // The loop of the commanded joint against its first neighbour.
            let pair = if c == 0 { (0, 1) } else { (c - 1, c) };
            Ok(OptimumRun {
                snake: *p.model.snake(),
                trajectory: run.trajectory,
                zeta: None,
                commanded: vec![c],
                pair,
                period_secs: p.period_secs(),
                objective: p.objective,
                det_min: None,
            })
        }
        _ => anyhow::bail!("{} gaits for the problem", gaits.len()),
    }
}

/// The body row the objective is about: x, y or θ; for the displacement
/// and speed objectives the larger of the optimum's mean |Δx|, |Δy|.
#[must_use]
pub(crate) fn objective_row(objective: Objective, e: &Evaluation) -> BodyRow {
    match objective {
        Objective::X => BodyRow::X,
        Objective::Y => BodyRow::Y,
        Objective::Rotation => BodyRow::Theta,
        Objective::Displacement | Objective::Speed => {
            if e.y.abs() > e.x.abs() {
                BodyRow::Y
            } else {
                BodyRow::X
            }
        }
    }
}

/// Size of the optimum's figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FigureSettings {
    /// Height-map points per axis.
    pub(crate) res: usize,
    /// Figure size, logical px.
    pub(crate) size: (u32, u32),
}

impl Default for FigureSettings {
    /// 256² height maps, 1500 × 900 px.
    fn default() -> Self {
        Self {
            res: 256,
            size: (1500, 900),
        }
    }
}

/// The height maps of an optimum's loop, on the loop's box at the other
/// joints' last-cycle means: a height function d(−A), D(−A) of the
/// objective's row and det.
pub(crate) struct LoopFields {
    /// d(−A) of [`curl_row`] (the Stokes height, eq 11).
    pub(crate) curl: Field,
    /// D(−A) = d(−A) + [X₁, X₂] of [`objective_row`] (the corrected
    /// estimate's height).
    pub(crate) total: Field,
    /// The row-normalised determinant over the same grid.
    pub(crate) det: Field,
}

/// The row of the height function d(−A) under the loop: y and θ for those
/// objectives, x (forward) otherwise.
#[must_use]
pub(crate) fn curl_row(objective: Objective) -> BodyRow {
    match objective {
        Objective::Y => BodyRow::Y,
        Objective::Rotation => BodyRow::Theta,
        _ => BodyRow::X,
    }
}

/// Evaluates the [`LoopFields`] of `run` (f32 field pass on `ctx`): d(−A)
/// of `curl` and D(−A) of `total`.
///
/// # Errors
/// GPU failures; [`InputError`] for a grid the fields cannot be given on.
pub(crate) fn loop_fields(
    run: &OptimumRun,
    numbers: &CycleNumbers,
    (curl, total): (BodyRow, BodyRow),
    res: usize,
    ctx: &Context,
) -> Result<LoopFields> {
    let grid = height_grid(&run.view(), &numbers.slices, Component::DA(curl), res)?;
    let comps = vec![
        Component::DA(curl),
        Component::TotalDA(total),
        Component::Det,
    ];
    let mut f = FieldJob::gpu(grid, comps, Precision::F32, 16 << 20)
        .evaluate_gpu(ctx, Precision::F32)?
        .into_iter();
    match (f.next(), f.next(), f.next()) {
        (Some(curl), Some(total), Some(det)) => Ok(LoopFields { curl, total, det }),
        _ => anyhow::bail!("the field pass returned fewer fields than asked for"),
    }
}

/// The optimum's figure: its loop over d(−A) and over D(−A) of the
/// objective's row with the singular set det = 0 and the margin |det| = D
/// (at the other joints' last-cycle means), the workspace path, the
/// convergence curve and the per-cycle numbers (simulation, body-velocity
/// integral of eq 10, Stokes estimate of eq 11, corrected estimate).
///
/// # Errors
/// GPU failures; [`InputError`] for a run the figure cannot be drawn of.
pub(crate) fn optimum_figure(
    run: &OptimumRun,
    res: &OptimizeResult,
    fs: &FigureSettings,
    ctx: &Context,
) -> Result<Figure> {
    let view = run.view();
    let numbers = cycle_numbers(&view)?;
    let row = objective_row(run.objective, &res.evaluation);
    let crow = curl_row(run.objective);
    let fields = loop_fields(run, &numbers, (crow, row), fs.res, ctx)?;
    let corrected = loop_corrected(run, &numbers);
    let plot = |field: &Field| RunPlot {
        snake: run.snake,
        trajectory: &run.trajectory,
        commanded: run.commanded.clone(),
        pair: run.pair,
        height: Some(height_of(field)),
        period_secs: run.period_secs,
        snapshots: 5,
        caption: Vec::new(),
    };
    let contours = det_contours(&fields.det, run.det_min);
    let curl = loop_panel(&plot(&fields.curl), None)
        .layers(contours.clone())
        .legend(Legend::LowerLeft)
        .title(format!("Optimum over d(−A)_{}", row_name(crow)));
    let total = loop_panel(&plot(&fields.total), None)
        .layers(contours)
        .legend(Legend::LowerLeft)
        .title(format!("Optimum over D(−A)_{}", row_name(row)));
    let work = workspace_panel(&plot(&fields.total), None);
    let conv = convergence_panel(res, &objective_label(run.objective));
    let lines = caption_lines(run, res, &numbers, corrected);
    Ok(arrange([curl, total, work], conv, &lines, fs.size))
}

/// The optimum figure's grid: the two loop panels and the workspace on
/// top, under them the convergence curve and the caption, wrapped to its
/// box (a third of the width) and given the rows its lines need.
fn arrange(top: [Panel; 3], conv: Panel, caption: &[String], (w, h): (u32, u32)) -> Figure {
    let font = 12.0;
    let lines = fit_caption(caption, font, w as f32 / 3.0);
    let rows: u32 = 20;
    let need = f64::from(font) * 1.6 * lines.len() as f64 + 20.0;
    let bottom = ((need * f64::from(rows) / f64::from(h)).ceil() as usize).clamp(8, 12);
    let first = rows as usize - bottom;
    let mut fig = Figure::new(w, h).grid(rows as usize, 3);
    fig.font_size = font;
    for (k, p) in top.into_iter().enumerate() {
        fig = fig.panel(p.at(0, k).span(first, 1));
    }
    fig.panel(conv.at(first, 0).span(bottom, 2))
        .panel(caption_panel(&lines, font).at(first, 2).span(bottom, 1))
}

/// The corrected estimate ∬ D(−A) of the last cycle's loop at the other
/// joints' means; `None` where the loop meets a singular configuration.
#[must_use]
pub(crate) fn loop_corrected(run: &OptimumRun, numbers: &CycleNumbers) -> Option<[f64; 3]> {
    let tr = &run.trajectory;
    let t_last = tr.t_secs.last().copied().unwrap_or(0.0);
    let from = tr.t_secs.partition_point(|&t| t < t_last - run.period_secs);
    let plane: Vec<[f64; 2]> = tr.b_rad[from..]
        .iter()
        .map(|b| [b[run.pair.0], b[run.pair.1]])
        .collect();
    let cmd = Commanded::new(&run.snake, run.pair.0 + 1, run.pair.1 + 1).ok()?;
    corrected_displacement(&run.snake, cmd, &plane, &numbers.slices, 256).ok()
}

/// A body row's subscript: x, y, θ.
fn row_name(r: BodyRow) -> &'static str {
    match r {
        BodyRow::X => "x",
        BodyRow::Y => "y",
        BodyRow::Theta => "θ",
    }
}

/// The objective's axis label with its unit.
fn objective_label(o: Objective) -> String {
    match o {
        Objective::Displacement => "|Δ(x, y)| per cycle (R)".into(),
        Objective::X => "Δx per cycle (R)".into(),
        Objective::Y => "Δy per cycle (R)".into(),
        Objective::Rotation => "Δθ per cycle (rad)".into(),
        Objective::Speed => "mean speed (R/s)".into(),
    }
}

/// |(x, y)| of a per-cycle triple, or "not defined".
fn planar(v: Option<[f64; 3]>) -> String {
    v.map_or_else(
        || "not defined".into(),
        |d| format!("{:.4}", d[0].hypot(d[1])),
    )
}

/// The caption lines of the optimum's figure.
fn caption_lines(
    run: &OptimumRun,
    res: &OptimizeResult,
    n: &CycleNumbers,
    corrected: Option<[f64; 3]>,
) -> Vec<String> {
    let e = &res.evaluation;
    let ratio = res
        .ratio
        .map_or_else(|| "none".into(), |r| format!("{r:.3}"));
    let mut lines = vec![
        format!(
            "Optimum {:.4}, start {:.4}, ratio {ratio}",
            e.value, res.start.value
        ),
        format!("{} simulations", res.evaluations),
        format!("|Δ(x, y)| per cycle (R), mean of C:  {:.4}", e.displacement),
        format!("last cycle: simulation {}", planar(n.displacement)),
        format!("  BVI (eq 10) {}", planar(n.bvi)),
        format!("  Stokes (eq 11) {}", planar(n.stokes)),
        format!("  corrected (area integral of D(−A)) {}", planar(corrected)),
        format!("Δθ per cycle {:.4} rad", e.rotation),
    ];
    if let Some(d) = e.min_det {
        lines.push(format!(
            "min |det| {d:.2e} (margin {:.1e})",
            run.det_min.unwrap_or(0.0)
        ));
    }
    if !n.slices.is_empty() {
        let s: Vec<String> = n
            .slices
            .iter()
            .map(|&(j, a)| format!("α_{{{}}} = {a:.3}", j + 1))
            .collect();
        lines.push(format!("maps at {} rad (means)", s.join(", ")));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use snakephase::figure::layout::{layout, Item, Metrics};
    use snakephase::figure::text::layout_line;
    use snakephase::figure::PlotAxis;

    /// The caption of the optimum's figure is wrapped to its box (the
    /// lower right third) and every line lies inside it as laid out.
    #[test]
    fn the_caption_fits_its_box() {
        let empty = || Panel::new(PlotAxis::new("x"), PlotAxis::new("y"));
        let caption: Vec<String> = vec![
            "Optimum 0.1234, start 0.0567, ratio 2.176".into(),
            "|Δ(x, y)| per cycle (R), mean of C:  0.1234".into(),
            "  corrected (area integral of D(−A)) 0.1201".into(),
            "maps at α_{3} = 0.123, α_{4} = -0.456, α_{5} = 0.789, α_{6} = -0.012 rad (means)"
                .into(),
        ];
        for dims in [FigureSettings::default().size, (900, 600)] {
            let fig = arrange([empty(), empty(), empty()], empty(), &caption, dims);
            let Some(cap) = fig.panels.last() else {
                panic!("no caption panel");
            };
            let lines: Vec<String> = cap
                .layers
                .iter()
                .filter_map(|l| match l {
                    snakephase::figure::Layer::Text(t) => Some(t.text.clone()),
                    _ => None,
                })
                .collect();
            assert!(lines.len() >= caption.len());
            let m = Metrics::new(fig.font_size, fig.scale);
            let right = fig.width as f32 * fig.scale - m.pad - m.right_pad;
            let left = fig.width as f32 * fig.scale * 2.0 / 3.0;
            let mut seen = 0;
            for it in &layout(&fig).items {
                if let Item::Text {
                    pos, text, size, ..
                } = it
                {
                    if lines.contains(text) && pos[0] >= left {
                        let end = pos[0] + layout_line(text, *size).width;
                        assert!(end <= right, "{dims:?}: {text:?} ends at {end} > {right}");
                        seen += 1;
                    }
                }
            }
            assert_eq!(seen, lines.len());
        }
    }
}
