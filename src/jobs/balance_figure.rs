//! The figure of `snakephase balance`: without a phase map, one period of
//! every balance solution (the passive joints against t/T beside their
//! loop in the joint plane), each styled by the stability of the orbit it
//! seeds; with a map along one parameter, the lag and magnitude of α_2
//! against it as Fig 14 draws them (stable solid, unstable dashed, from
//! [`snakephase::plots::balance::branch_layers`]); with a map over both,
//! the lag and magnitude as heat maps with the unstable and spurious cells
//! marked.

use std::f64::consts::TAU;
use std::sync::Arc;

use rayon::prelude::*;

use snakephase::analysis::harmonic_balance::{BalanceInput, BalanceSolution, PhaseCell};
use snakephase::figure::{
    Colorbar, Figure, Layer, Legend, MarkerShape, Markers, Panel, PlotAxis, Polyline, Rgba,
    ScalarGrid,
};
use snakephase::numerics::fourier::series_at;
use snakephase::plots::balance::{branch_layers, BranchPoint};
use snakephase::plots::colour::ColourScale;
use snakephase::plots::labels::joint_label;
use snakephase::plots::run::{caption_panel, fit_caption};

use super::balance::{stability_of, BalanceJob, CheckedSolution, PhaseMap, Stability};
use super::orbit::OrbitJob;
use super::signed4;

/// Samples per period of a drawn solution.
const SAMPLES: usize = 200;

/// Red of unstable orbits.
const UNSTABLE: Rgba = Rgba::rgb(200, 30, 30);

/// The stability of a checked solution: `Some(stable)` for an orbit,
/// `None` for a spurious root.
fn stable_of(s: &Stability) -> Option<bool> {
    match s {
        Stability::Orbit(o) => Some(o.stable),
        Stability::Spurious(_) => None,
    }
}

/// One balance cell of a map, judged: the solution (if any) and the
/// stability of the orbit it seeds.
struct JudgedCell<'a> {
    cell: &'a PhaseCell,
    stable: Option<bool>,
}

/// Shoots from every cell's solution (in parallel) for its stability.
fn judge<'a>(job: &BalanceJob, cells: &'a [PhaseCell]) -> Vec<JudgedCell<'a>> {
    cells
        .par_iter()
        .map(|cell| {
            let stable = cell.solution.as_ref().ok().and_then(|sol| {
                let input = BalanceInput {
                    offset_rad: job.input.offset_rad,
                    amplitude_rad: cell.amplitude_rad,
                    omega: cell.omega,
                };
                let pb = OrbitJob::sinusoid(job.model.clone(), input).problem();
                stable_of(&stability_of(&pb, sol, cell.omega))
            });
            JudgedCell { cell, stable }
        })
        .collect()
}

/// The line style of a solution by its stability: solid when stable,
/// dashed when unstable, dotted when spurious.
fn styled(line: Polyline, stable: Option<bool>) -> Polyline {
    match stable {
        Some(true) => line.width(2.0),
        Some(false) => line.width(1.8).dash(7.0, 4.0),
        None => line.width(1.6).dash(2.0, 3.0),
    }
}

/// "A + " of an input offset A (rad) at four decimals, or nothing for an
/// offset that rounds to 0 there.
fn offset_plus(a: f64) -> String {
    if (a * 1e4).round() == 0.0 {
        String::new()
    } else {
        format!("{a:.4} + ")
    }
}

/// "N harmonic(s)".
fn harmonics(n: usize) -> String {
    if n == 1 {
        "1 harmonic".into()
    } else {
        format!("{n} harmonics")
    }
}

/// The verdict of a stability in a word.
fn word(stable: Option<bool>) -> &'static str {
    match stable {
        Some(true) => "stable",
        Some(false) => "unstable",
        None => "spurious",
    }
}

/// The panels of a single solve: every solution over one period against
/// t/T, and its loop of (α_1, α_p).
fn solutions_panels(job: &BalanceJob, sols: &[CheckedSolution]) -> (Panel, Panel) {
    let i = job.input;
    let a1 = |wt: f64| i.offset_rad + i.amplitude_rad * wt.cos();
    let phases: Vec<f64> = (0..=SAMPLES)
        .map(|k| TAU * k as f64 / SAMPLES as f64)
        .collect();
    let mut time = Panel::new(PlotAxis::new("t / T"), PlotAxis::new("joint angle (rad)"))
        .title("One period of the steady state")
        .legend(Legend::OutsideRight);
    time = time.layer(Layer::Polyline(
        Polyline::new(phases.iter().map(|&p| [p / TAU, a1(p)]).collect())
            .color(Rgba::BLACK)
            .width(1.6)
            .label(format!("{} (input)", joint_label(1))),
    ));
    let mut plane = Panel::new(
        PlotAxis::new(format!("{} (rad)", joint_label(1))),
        PlotAxis::new("passive joint (rad)"),
    )
    .title("Loops in the joint plane");
    for (s, c) in sols.iter().enumerate() {
        let stable = stable_of(&c.stability);
        for (j, jh) in c.solution.joints.iter().enumerate() {
            let colour = Rgba::PALETTE[(s * c.solution.joints.len() + j) % Rgba::PALETTE.len()];
            // (A, B_1 … B_N, C_1 … C_N), evaluated at ωt.
            let c: Vec<f64> = std::iter::once(jh.offset_rad)
                .chain(jh.cos_rad.iter().copied())
                .chain(jh.sin_rad.iter().copied())
                .collect();
            let at = |p: f64| series_at(&c, 1.0, p).0;
            let name = format!(
                "{}, solution {} ({})",
                joint_label(jh.joint.number()),
                s + 1,
                word(stable)
            );
            time = time.layer(Layer::Polyline(
                styled(
                    Polyline::new(phases.iter().map(|&p| [p / TAU, at(p)]).collect()),
                    stable,
                )
                .color(colour)
                .label(name),
            ));
            plane = plane.layer(Layer::Polyline(
                styled(
                    Polyline::new(phases.iter().map(|&p| [a1(p), at(p)]).collect()),
                    stable,
                )
                .color(colour)
                .arrows(1),
            ));
        }
    }
    (time.at(0, 0).span(4, 2), plane.at(0, 2).span(4, 1))
}

/// The caption lines of a single solve: the input and convention, then
/// per solution its verdict and each passive joint's offset, magnitude
/// and lag.
fn solutions_caption(job: &BalanceJob, sols: &[CheckedSolution]) -> Vec<String> {
    let i = job.input;
    let mut lines = vec![format!(
        "Input α_1 = {}{:.4} cos({:.4} t) rad, T = {:.4} s; {} per passive joint. \
         Phase = lag of the passive joint behind α_1 (rad, positive = later). Solid: the orbit the \
         solution seeds is stable; dashed: unstable; dotted: spurious (no periodic orbit near it).",
        offset_plus(i.offset_rad),
        i.amplitude_rad,
        i.omega,
        TAU / i.omega,
        harmonics(job.options.harmonics)
    )];
    for (s, c) in sols.iter().enumerate() {
        let joints: Vec<String> = c
            .solution
            .joints
            .iter()
            .map(|j| {
                format!(
                    "{} offset {}, magnitude {:.4}, lag {:+.4} rad ({:+.3} s)",
                    joint_label(j.joint.number()),
                    signed4(j.offset_rad),
                    j.magnitude_rad,
                    j.phase_lag_rad,
                    j.phase_lag_secs
                )
            })
            .collect();
        lines.push(format!(
            "Solution {}: {}; {}",
            s + 1,
            c.verdict().replace("|mu|", "|μ|"),
            joints.join("; ")
        ));
    }
    lines
}

/// The varying axis of a one-parameter map: (label, x of a cell).
type MapAxis = (&'static str, fn(&PhaseCell) -> f64);

/// The axis a map varies along, when it varies along one only.
fn one_axis(map: &PhaseMap) -> Option<MapAxis> {
    match (map.amplitudes_rad.len(), map.omegas.len()) {
        (1, n) if n > 1 => Some(("ω (rad/s)", |c| c.omega)),
        (n, 1) if n > 1 => Some(("B_1 (rad)", |c| c.amplitude_rad)),
        _ => None,
    }
}

/// α_2's lag in each of `cells` (in order along one parameter), continued
/// from cell to cell so that a lag passing ±π is not drawn as a jump; NaN
/// where a cell has no solution, the next one starting afresh.
fn continued_lags(cells: &[JudgedCell<'_>]) -> Vec<f64> {
    let mut last: Option<f64> = None;
    cells
        .iter()
        .map(|j| {
            last = j.cell.solution.as_ref().ok().map(|sol| {
                let raw = sol.joints[0].phase_lag_rad;
                last.map_or(raw, |p| p + snakephase::numerics::wrap_angle(raw - p))
            });
            last.unwrap_or(f64::NAN)
        })
        .collect()
}

/// α_2's lag (continued along the curve) and first-harmonic magnitude
/// along a one-parameter map.
fn curve_panels(judged: &[JudgedCell<'_>], axis: MapAxis) -> (Panel, Panel) {
    let (label, x_of) = axis;
    let mut lag: Vec<Vec<BranchPoint>> = vec![Vec::new()];
    let mut mag: Vec<Vec<BranchPoint>> = vec![Vec::new()];
    for (j, l) in judged.iter().zip(continued_lags(judged)) {
        let Ok(sol) = &j.cell.solution else {
            // No solution: the curve breaks here.
            lag.push(Vec::new());
            mag.push(Vec::new());
            continue;
        };
        let a2 = &sol.joints[0];
        let x = x_of(j.cell);
        if let (Some(lv), Some(mv)) = (lag.last_mut(), mag.last_mut()) {
            lv.push((x, l, j.stable));
            mv.push((x, a2.magnitude_rad, j.stable));
        }
    }
    let panel = |pieces: &[Vec<BranchPoint>], y: &str, title: &str| {
        let mut p = Panel::new(PlotAxis::new(label), PlotAxis::new(y))
            .title(title)
            .legend(Legend::UpperLeft);
        let mut first = true;
        for piece in pieces.iter().filter(|v| !v.is_empty()) {
            let mut layers = branch_layers(piece);
            if !first {
                // Each style is named once in the legend.
                for l in &mut layers {
                    if let Layer::Polyline(p) = l {
                        p.label = None;
                    }
                }
            }
            first = false;
            p = p.layers(layers);
        }
        p
    };
    (
        panel(
            &lag,
            "lag of α_2 behind α_1 (rad)",
            "Lag of α_2 (continued along the curve)",
        ),
        panel(
            &mag,
            "magnitude of α_2 (rad)",
            "First-harmonic magnitude of α_2",
        ),
    )
}

/// The heat maps of α_2's lag and magnitude over (ω, B_1), with the cells
/// whose orbit is unstable or spurious marked; cells without a solution
/// masked.
fn map_panels(map: &PhaseMap, judged: &[JudgedCell<'_>]) -> (Panel, Panel) {
    let (amps, omegas) = (&map.amplitudes_rad, &map.omegas);
    let (nx, ny) = (omegas.len(), amps.len());
    let x = (omegas[0], omegas[nx - 1]);
    let y = (amps[0], amps[ny - 1]);
    // The map is solved row by row (B_1), each row over ω: cell k is
    // (amplitude k / nx, ω k % nx).
    let grid = |f: &dyn Fn(usize, &BalanceSolution) -> f64| {
        let mut values = vec![0f32; nx * ny];
        let mut valid = vec![false; nx * ny];
        for (k, j) in judged.iter().enumerate() {
            if let Ok(sol) = &j.cell.solution {
                let v = f(k, sol) as f32;
                if v.is_finite() {
                    values[k] = v;
                    valid[k] = true;
                }
            }
        }
        Arc::new(ScalarGrid::new(x, y, nx, ny, values, valid))
    };
    // The lag continued along ω in each row (as along a curve), so that a
    // lag passing ±π is not drawn as a jump through 0.
    let lag: Vec<f64> = judged.chunks(nx).flat_map(continued_lags).collect();
    let marks = |want: Option<bool>, shape, colour, label: &str| {
        let points: Vec<[f64; 2]> = judged
            .iter()
            .filter(|j| j.cell.solution.is_ok() && j.stable == want)
            .map(|j| [j.cell.omega, j.cell.amplitude_rad])
            .collect();
        (!points.is_empty()).then(|| {
            Layer::Markers(Markers {
                points,
                shape,
                size: 7.0,
                color: colour,
                label: Some(label.into()),
            })
        })
    };
    let panel = |g: Arc<ScalarGrid>, title: &str, bar: &str| {
        let tol = 1e-9;
        let mut p = Panel::new(PlotAxis::new("ω (rad/s)"), PlotAxis::new("B_1 (rad)"))
            .title(title)
            .layer(Layer::Heatmap(ColourScale::heatmap_of(g, tol)))
            .colorbar(Colorbar::new(bar));
        for m in [
            marks(
                Some(false),
                MarkerShape::Triangle,
                UNSTABLE,
                "orbit unstable",
            ),
            marks(
                None,
                MarkerShape::Square,
                Rgba::DARK,
                "spurious (no orbit near it)",
            ),
        ]
        .into_iter()
        .flatten()
        {
            p = p.layer(m);
        }
        p
    };
    (
        panel(
            grid(&|k, _| lag[k]),
            "Lag of α_2 behind α_1 (continued along ω)",
            "lag (rad)",
        ),
        panel(
            grid(&|_, s| s.joints[0].magnitude_rad),
            "First-harmonic magnitude of α_2",
            "magnitude (rad)",
        ),
    )
}

/// The caption of a map: the input, how each cell was judged, the counts.
fn map_caption(job: &BalanceJob, map: &PhaseMap, judged: &[JudgedCell<'_>]) -> Vec<String> {
    let count = |f: &dyn Fn(&JudgedCell<'_>) -> bool| judged.iter().filter(|j| f(j)).count();
    let none = count(&|j| j.cell.solution.is_err());
    let stable = count(&|j| j.cell.solution.is_ok() && j.stable == Some(true));
    let unstable = count(&|j| j.cell.solution.is_ok() && j.stable == Some(false));
    let spurious = count(&|j| j.cell.solution.is_ok() && j.stable.is_none());
    vec![
        format!(
            "Harmonic balance of α_1 = {}B_1 cos(ωt) rad, {} per passive joint, each cell \
             warm-started from its neighbour in ω. Lag of α_2 behind α_1 in rad (positive = \
             later), continued along ω.",
            offset_plus(job.input.offset_rad),
            harmonics(job.options.harmonics)
        ),
        format!(
            "Each solution's stability from the Floquet multipliers of the periodic orbit found by \
             shooting from it: {stable} stable, {unstable} unstable, {spurious} spurious (shooting \
             found no orbit near it), {none} without a balance solution of {} cells{}.",
            judged.len(),
            if one_axis(map).is_some() {
                ""
            } else {
                " (red triangles: unstable; dark squares: spurious; grey cells: no solution)"
            }
        ),
    ]
}

/// The figure of a balance run, `width × height` logical px: the map when
/// one was asked (`cells`), else the single solve's solutions.
#[must_use]
pub(crate) fn balance_figure(
    job: &BalanceJob,
    solutions: &[CheckedSolution],
    cells: Option<&[PhaseCell]>,
    width: u32,
    height: u32,
) -> Figure {
    let links = job.model.snake().links();
    let font = 11.0;
    let (title, cols, panels, caption) = match (cells, &job.map) {
        (Some(cells), Some(map)) if !cells.is_empty() => {
            let judged = judge(job, cells);
            let (a, b) = match one_axis(map) {
                Some(axis) => curve_panels(&judged, axis),
                None => map_panels(map, &judged),
            };
            (
                format!("Harmonic balance of the {links}-link dynamic robot: phase map"),
                2,
                vec![a.at(0, 0).span(4, 1), b.at(0, 1).span(4, 1)],
                map_caption(job, map, &judged),
            )
        }
        _ => {
            let (a, b) = solutions_panels(job, solutions);
            (
                format!("Harmonic balance of the {links}-link dynamic robot: steady states"),
                3,
                vec![a, b],
                solutions_caption(job, solutions),
            )
        }
    };
    let lines = fit_caption(&caption, font + 1.0, width as f32);
    let mut fig = Figure::new(width, height).grid(5, cols).title(title);
    fig.font_size = font;
    for p in panels {
        fig = fig.panel(p);
    }
    fig.panel(caption_panel(&lines, font + 1.0).at(4, 0).span(1, cols))
}

#[cfg(test)]
mod tests {
    use snakephase::analysis::harmonic_balance::{self, BalanceInput, BalanceOptions};
    use snakephase::model::dynamics::{DynamicModel, DynamicParams};
    use snakephase::model::{Joint, Snake};

    use super::super::balance::{BalanceJob, PhaseMap};

    /// `balance --png` along ω at Fig 14's B1 = 0.3 (3-link robot, all
    /// parameters 1, N = 1): the lag rising with ω, solid up to the
    /// pitchfork near ω = 1.6 and dashed beyond, and the magnitude.
    #[test]
    fn balance_figure_along_omega() {
        let snake = Snake::new(3, 1.0).unwrap();
        let model =
            DynamicModel::new(snake, DynamicParams::unit(2), Joint::new(1).unwrap()).unwrap();
        let omegas: Vec<f64> = (0..10).map(|k| 0.2 + 0.2 * f64::from(k)).collect();
        let job = BalanceJob {
            model,
            input: BalanceInput {
                offset_rad: 0.0,
                amplitude_rad: 0.3,
                omega: 0.3,
            },
            options: BalanceOptions::default(),
            json: None,
            map: Some(PhaseMap {
                amplitudes_rad: vec![0.3],
                omegas: omegas.clone(),
                csv: "unused.csv".into(),
            }),
            figure: super::super::figure_files::FigureFiles::default(),
            gif: None,
        };
        let cells = harmonic_balance::phase_map(&job.model, 0.0, &[0.3], &omegas, &job.options);
        let judged = super::judge(&job, &cells);
        let stable: Vec<Option<bool>> = judged.iter().map(|j| j.stable).collect();
        // Stable up to ω = 1.4, unstable from 1.6 on: the symmetric orbit's
        // pitchfork, near ω = 1.6 (Fig 14 locates it with N = 3 or 7).
        assert!(stable[..7].iter().all(|s| *s == Some(true)), "{stable:?}");
        assert!(stable[7..].iter().all(|s| *s == Some(false)), "{stable:?}");
        let fig = super::balance_figure(&job, &[], Some(&cells), 1000, 460).scale(0.5);
        crate::golden::check("balance_figure_omega", &fig, crate::golden::LIMITS);
    }
}
