//! Optimised gaits beside the paper's: the kinematic-model optimum
//! ([`snakephase::optimize`], Fourier gaits within |α| ≤ B, margin D on |det|)
//! of the 3-link robot against the φ = 80° gait of Fig 15 and of the 4-link
//! robot against the leading gait of Fig 6 (Dear et al., IJRR 2020), with
//! the displacement per cycle of each by simulation, by the body-velocity
//! integral (eq 10) and by the corrected estimate ∬ D(−A).

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use anyhow::{Context as _, Result};

use super::simkit::{claim, verdict};
use super::{eval_fields, fmt_num, squashed, Claim, Env, FigureOutput, Options};
use snakephase::analysis::bvi::loop_integral;
use snakephase::field::area::corrected_displacement;
use snakephase::field::{Axis, BodyRow, Component, ShapeGrid, Slice};
use snakephase::figure::{Figure, Layer, Legend, Panel, PlotAxis, Polyline, Rgba};
use snakephase::model::{Commanded, Snake};
use snakephase::optimize::{
    optimize_kinematic, Evaluation, FourierGait, KinematicProblem, Objective, OptimizeResult,
    SearchSettings,
};
use snakephase::plots::colour::ColourScale;
use snakephase::plots::optimize::{convergence_panel, det_contours};
use snakephase::sim::{Ending, Trajectory};

/// One robot: its problem, the paper's gait and what was measured.
struct Case {
    /// Figure row label, e.g. "3 links".
    name: String,
    /// The paper's gait, in words.
    paper_name: &'static str,
    problem: KinematicProblem,
    result: OptimizeResult,
    paper: Evaluation,
    /// The optimum's run and the paper gait's run (plain singular event).
    runs: [Trajectory; 2],
    /// Per-cycle |Δ(x, y)|: [optimum, paper] × [BVI, corrected] of the
    /// last cycle; `None` where undefined.
    estimates: [[Option<f64>; 2]; 2],
    /// Whether det changes sign along the paper gait's samples (it
    /// crosses the singular set).
    paper_crosses: bool,
    /// Mean |Δ(x, y)| per measured cycle of the paper gait's plain run
    /// (singular event at the default |det / det_0|), margin or not; `None`
    /// when that run ended early.
    paper_plain: Option<f64>,
}

/// α = o + A cos(t + φ) as a Fourier gait of N harmonics.
fn shifted(o: f64, a: f64, phi: f64, n: usize) -> Result<FourierGait> {
    let mut c = vec![0.0; n];
    let mut s = vec![0.0; n];
    c[0] = a * phi.cos();
    s[0] = -a * phi.sin();
    Ok(FourierGait::new(o, c, s, 1.0)?)
}

/// The search settings: the default, or a small seeded budget in quick mode.
fn settings(quick: bool) -> SearchSettings {
    if quick {
        SearchSettings {
            budget: 72 + 8 + 3 * 8 + 4 * 6,
            particles: 8,
            scan_amplitudes: 1,
            swarm_share: 32.0 / 56.0,
            refine_seeds: 1,
            offspring: 6,
            ..SearchSettings::default()
        }
    } else {
        SearchSettings::default()
    }
}

/// |(x, y)| of a triple.
fn planar(v: [f64; 3]) -> f64 {
    v[0].hypot(v[1])
}

/// The last period of a trajectory's joint path and its (α₁, α₂) loop.
fn last_loop(tr: &Trajectory) -> (Vec<Vec<f64>>, Vec<[f64; 2]>) {
    let t_last = tr.t_secs.last().copied().unwrap_or(0.0);
    let from = tr.t_secs.partition_point(|&t| t < t_last - TAU);
    let path: Vec<Vec<f64>> = tr.b_rad[from..].to_vec();
    let plane = path.iter().map(|b| [b[0], b[1]]).collect();
    (path, plane)
}

/// Mean of the passive joints over the last period (0-based joint, rad).
fn slices(tr: &Trajectory, joints: usize) -> Vec<(usize, f64)> {
    let (path, _) = last_loop(tr);
    (2..joints)
        .map(|j| {
            let s: f64 = path.iter().map(|b| b[j]).sum();
            (j, s / path.len().max(1) as f64)
        })
        .collect()
}

/// Optimises one robot and measures it and the paper's gait.
fn case(
    links: usize,
    bound: f64,
    paper: [FourierGait; 2],
    paper_name: &'static str,
    opts: &Options,
) -> Result<Case> {
    let snake = Snake::new(links, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let n = if opts.quick { 2 } else { 3 };
    let mut p = KinematicProblem::new(snake, cmd, n, bound);
    if opts.quick {
        p.warmup_cycles = 2;
        p.measured_cycles = 2;
    }
    let result = optimize_kinematic(&p, &settings(opts.quick), &|_| {})
        .with_context(|| format!("optimising the {links}-link gait"))?;
    let paper_eval = p.evaluate(&paper);
    let opt_gaits = [result.gaits[0].clone(), result.gaits[1].clone()];
    let opt_run = p.run(&opt_gaits, p.margin_det_tol(p.start_det(&opt_gaits)))?;
    let paper_run = p.run(&paper, p.det_tol)?;
    let mut estimates = [[None; 2]; 2];
    for (k, tr) in [&opt_run.trajectory, &paper_run.trajectory]
        .into_iter()
        .enumerate()
    {
        let (path, plane) = last_loop(tr);
        estimates[k][0] = loop_integral(&snake, cmd, &path).ok().map(planar);
        estimates[k][1] =
            corrected_displacement(&snake, cmd, &plane, &slices(tr, snake.joints()), 256)
                .ok()
                .map(planar);
    }
    let signs: Vec<f64> = paper_run
        .trajectory
        .b_rad
        .iter()
        .filter_map(|b| snake.connection(cmd, b).ok().map(|c| c.det_normalized))
        .collect();
    let paper_crosses = signs.windows(2).any(|w| w[0] * w[1] <= 0.0);
    let plain = Evaluation::from_trajectory(
        &paper_run.trajectory,
        TAU,
        p.measured_cycles,
        Objective::Displacement,
    );
    let paper_plain = (paper_run.trajectory.ending == Ending::Completed && plain.feasible)
        .then_some(plain.displacement);
    Ok(Case {
        name: format!("{links} links"),
        paper_name,
        problem: p,
        result,
        paper: paper_eval,
        runs: [opt_run.trajectory, paper_run.trajectory],
        estimates,
        paper_crosses,
        paper_plain,
    })
}

/// |values| of the heat map below this count as 0 (the rounding of an f32
/// field pass, in R/rad²).
const ROUNDING: f64 = 1e-5;

/// D(−A)_x over the box of both loops (padded 0.3 rad), the passive
/// joints at the optimum's last-cycle means, with both loops, det = 0 and
/// the margin |det| = D.
fn loops_panel(env: &Env, opts: &Options, c: &Case) -> Result<Panel> {
    let p = &c.problem;
    let (_, opt_loop) = last_loop(&c.runs[0]);
    let (_, paper_loop) = last_loop(&c.runs[1]);
    let span = |k: usize| {
        let it = opt_loop.iter().chain(&paper_loop).map(|q| q[k]);
        let lo = it.clone().fold(f64::INFINITY, f64::min) - 0.3;
        let hi = it.fold(f64::NEG_INFINITY, f64::max) + 0.3;
        Axis::new(lo.max(-PI), hi.min(PI), opts.res)
    };
    let mut grid = ShapeGrid::new(p.snake, p.commanded, span(0)?, span(1)?);
    for (j, a) in slices(&c.runs[0], p.snake.joints()) {
        grid = grid.with_slice(p.snake.joint(j + 1)?, Slice::constant(a))?;
    }
    let comps = [Component::TotalDA(BodyRow::X), Component::Det];
    let fields = eval_fields(env, &grid, &comps)?;
    let (Some(total), Some(det)) = (fields.first(), fields.get(1)) else {
        anyhow::bail!("the field pass returned fewer fields than asked for");
    };
    // atan(k·v)/k keeps the sign structure visible beside the singular band.
    let shown = squashed(total);
    let heat_grid = Arc::new(snakephase::plots::fields::channel_grid(&shown, 0));
    // The library's colour rule: signed values on RdBu about 0, values of
    // one sign on viridis from 0.
    let heat = ColourScale::heatmap_of(heat_grid, ROUNDING);
    let label = shown.arctan.map_or_else(
        || "DA_x (R/rad²)".to_string(),
        |k| format!("DA_x (R/rad², arctan-scaled, k = {})", fmt_num(k.0)),
    );
    let mut panel = Panel::new(PlotAxis::new("α_{1} (rad)"), PlotAxis::new("α_{2} (rad)"))
        .equal_aspect()
        .title(format!("{}: loops over D(−A)_x", c.name))
        .legend(Legend::UpperLeft)
        .layer(Layer::Heatmap(heat))
        .colorbar(snakephase::figure::Colorbar::new(label))
        .layers(det_contours(det, Some(p.det_min)));
    for (pts, color, name) in [
        (opt_loop, Rgba::BLACK, "optimum"),
        (paper_loop, Rgba::PALETTE[2], c.paper_name),
    ] {
        panel = panel.layer(Layer::Polyline(
            Polyline::new(pts)
                .color(color)
                .width(2.4)
                .arrows(3)
                .start_marker()
                .label(name),
        ));
    }
    Ok(panel)
}

/// Link 1's paths of both gaits over (W + C) cycles.
fn paths_panel(c: &Case) -> Panel {
    let mut panel = Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .title(format!(
            "{}: link 1 over {} cycles",
            c.name,
            c.problem.warmup_cycles + c.problem.measured_cycles
        ))
        .legend(Legend::UpperLeft);
    for (tr, color, name) in [
        (&c.runs[0], Rgba::BLACK, "optimum"),
        (&c.runs[1], Rgba::PALETTE[2], c.paper_name),
    ] {
        let pts: Vec<[f64; 2]> = tr.g_world.iter().map(|g| [g[0], g[1]]).collect();
        panel = panel.layer(Layer::Polyline(
            Polyline::new(pts).color(color).width(1.6).label(name),
        ));
    }
    panel
}

/// "1.2345" or "not defined".
fn opt_num(v: Option<f64>) -> String {
    v.map_or_else(|| "not defined".into(), fmt_num)
}

/// The numbers of one case for the claims and the caption.
fn numbers(c: &Case) -> String {
    let [o, q] = c.estimates;
    format!(
        "{}: optimum {} R/cycle (simulation; BVI {}, corrected {}), min |det| {}; {} {} R/cycle \
         (simulation, {}; BVI {}, corrected {}){}",
        c.name,
        fmt_num(c.result.evaluation.displacement),
        opt_num(o[0]),
        opt_num(o[1]),
        opt_num(c.result.evaluation.min_det),
        c.paper_name,
        opt_num(c.paper_plain),
        if c.paper.feasible {
            "keeps the margin"
        } else {
            "does not keep the margin"
        },
        opt_num(q[0]),
        opt_num(q[1]),
        if c.paper_crosses {
            ", det changes sign along it"
        } else {
            ""
        }
    )
}

/// Builds the figure and checks: the 4-link optimum beats the Fig 6 gait
/// in simulated displacement per cycle, both keeping the margin; the
/// 3-link optimum keeps the margin and the Fig 15 gait of the same
/// magnitude does not (it crosses the singular set α₁ = α₂).
///
/// # Errors
/// Optimisation, simulation and GPU failures.
pub(crate) fn build(env: &Env, opts: &Options) -> Result<FigureOutput> {
    let n = if opts.quick { 2 } else { 3 };
    // Fig 15: α1 = 0.6 sin t, α2 = 0.6 sin(t − 80°); sin(t + ψ) = cos(t + ψ − π/2).
    let lag = 80f64.to_radians();
    let fig15 = [
        shifted(0.0, 0.6, -PI / 2.0, n)?,
        shifted(0.0, 0.6, -lag - PI / 2.0, n)?,
    ];
    // Fig 6 (α2 leading): α1 = 0.4 + 0.3 cos t, α2 = −0.4 + 0.3 cos(t + π/6).
    let fig6 = [shifted(0.4, 0.3, 0.0, n)?, shifted(-0.4, 0.3, PI / 6.0, n)?];
    let three = case(3, 0.6, fig15, "Fig 15, φ = 80°", opts)?;
    let four = case(4, 0.7, fig6, "Fig 6, α_{2} leading", opts)?;
    let mut fig = Figure::new(1500, 1000)
        .grid(2, 3)
        .title("Optimised gaits (kinematic model) beside the paper's");
    fig.font_size = 15.0;
    for (r, c) in [&three, &four].into_iter().enumerate() {
        fig = fig
            .panel(loops_panel(env, opts, c)?.at(r, 0))
            .panel(paths_panel(c).at(r, 1))
            .panel(
                convergence_panel(&c.result, "|Δ(x, y)| per cycle (R)")
                    .title(format!("{}: convergence", c.name))
                    .at(r, 2),
            );
    }
    let claims = claims(&three, &four);
    let caption = format!(
        "Kinematic model (§3), α_1, α_2 commanded, unit links, passive joints starting at 0. \
         Optimum: Fourier gaits of N = {n} harmonics per joint, |α| ≤ B (B = 0.6 rad for 3 links, \
         the magnitude of Fig 15; B = 0.7 rad for 4 links, the reach of the Fig 6 gait), \
         maximising the mean |Δ(x, y)| per cycle over C = {} cycles after W = {} warm-up cycles, \
         keeping |det| ≥ D = {} (a simulation event), by a scan of single-harmonic ellipses, a \
         particle swarm and a (1 + λ) evolution strategy ({} simulations, seed 0). Left: the last \
         cycle's loops over D(−A)_x (passive joints at the optimum's means), det = 0 orange, \
         |det| = D purple. Middle: link 1's paths. Right: best value against simulations, the \
         best single-harmonic start dashed. {}. {}. Claims: 4-link optimum beats Fig 6 ({}), \
         3-link optimum keeps the margin where Fig 15's gait does not ({}).",
        four.problem.measured_cycles,
        four.problem.warmup_cycles,
        four.problem.det_min,
        four.result.evaluations,
        numbers(&three),
        numbers(&four),
        verdict(claims[0].passed),
        verdict(claims[1].passed),
    );
    Ok(FigureOutput::new(fig, caption)
        .param("links", "3 and 4, R = 1")
        .param("harmonics", n.to_string())
        .param("bound B", "0.6 rad (3 links), 0.7 rad (4 links)")
        .param("margin D", fmt_num(four.problem.det_min))
        .param(
            "budget",
            format!("{} simulations, seed 0", four.result.evaluations),
        )
        .claims(claims)
        .data("opt_fig_gaits.csv", gaits_csv(&[&three, &four])))
}

/// The claims of the figure.
fn claims(three: &Case, four: &Case) -> Vec<Claim> {
    let o4 = &four.result.evaluation;
    let beats = o4.feasible && four.paper.feasible && o4.displacement > four.paper.displacement;
    let o3 = &three.result.evaluation;
    let apart = o3.feasible && !three.paper.feasible;
    vec![
        claim(
            "optimum-beats-fig6",
            "the 4-link optimum beats the paper's Fig 6 gait (α_2 leading) in simulated \
             displacement per cycle, both keeping the margin",
            format!(
                "{} vs {} R/cycle, ratio {}",
                fmt_num(o4.displacement),
                fmt_num(four.paper.displacement),
                fmt_num(o4.displacement / four.paper.displacement)
            ),
            beats,
        ),
        claim(
            "fig15-gait-crosses-margin",
            "the 3-link optimum keeps |det| ≥ D; the Fig 15 gait of the same magnitude \
             (φ = 80°) does not: it passes the singular set α_1 = α_2 of the kinematic model",
            numbers(three),
            apart,
        ),
    ]
}

/// `links,gait,joint,expression,displacement,feasible` per gait; the
/// displacement cell is empty where it is not defined (the paper's gait
/// stops at the singular set or breaks the margin).
fn gaits_csv(cases: &[&Case]) -> Vec<u8> {
    let mut t = snakephase::export::Table::new(&[
        "links",
        "gait",
        "joint",
        "expression",
        "displacement",
        "feasible",
    ]);
    for c in cases {
        let links = c.problem.snake.joints() + 1;
        for (j, g) in c.result.gaits.iter().enumerate() {
            t.row([
                links.to_string(),
                "optimum".into(),
                format!("a{}", j + 1),
                g.to_expression(),
                c.result.evaluation.displacement.to_string(),
                c.result.evaluation.feasible.to_string(),
            ]);
        }
        t.row([
            links.to_string(),
            c.paper_name.to_string(),
            "a1,a2".into(),
            String::new(),
            c.paper_plain.map_or_else(String::new, |d| d.to_string()),
            c.paper.feasible.to_string(),
        ]);
    }
    t.into_bytes()
}
