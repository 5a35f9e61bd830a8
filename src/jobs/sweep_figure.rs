//! The figure of `snakephase sweep`: each run's steady loop in the
//! (α_1, α_2) plane and its last periods of link 1's path (the panels of
//! Figs 20–22, [`snakephase::plots::sweep`]), and the lag of α_2 and the
//! displacement per steady cycle against the swept parameter.

use std::f64::consts::TAU;

use snakephase::analysis::sweep::{PointStatus, Sweep, SweepPoint, SweepResult};
use snakephase::figure::{
    Figure, Layer, Legend, MarkerShape, Markers, Panel, PlotAxis, Polyline, Rgba,
};
use snakephase::plots::run::{caption_panel, fit_caption};
use snakephase::plots::sweep::{sweep_panels, SweptRunPlot, PATH_PERIODS};
use snakephase::sim::SimError;

/// Red of the runs that did not settle.
const UNSETTLED: Rgba = Rgba::rgb(200, 30, 30);

/// Which parameter a sweep varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Swept {
    /// The input amplitude (degrees on the figure).
    Amplitude,
    /// The input frequency (Hz).
    Frequency,
}

impl Swept {
    /// The swept value of a point, in the figure's unit.
    fn of(self, p: &SweepPoint) -> f64 {
        match self {
            Self::Amplitude => p.amplitude_rad.to_degrees(),
            Self::Frequency => p.frequency_hz,
        }
    }

    /// The axis label.
    fn axis(self) -> &'static str {
        match self {
            Self::Amplitude => "input amplitude A (°)",
            Self::Frequency => "input frequency f (Hz)",
        }
    }

    /// A point's legend entry.
    fn label(self, p: &SweepPoint) -> String {
        match self {
            Self::Amplitude => {
                let deg = format!("{:.4}", p.amplitude_rad.to_degrees());
                format!("{}°", deg.trim_end_matches('0').trim_end_matches('.'))
            }
            Self::Frequency => format!("{} Hz", p.frequency_hz),
        }
    }
}

/// Lag of α_2 behind α_1 (s), taken in [0, 2π) rad and divided by ω, so
/// that it is positive as in Table 1.
fn lag_secs(r: &SweepResult) -> f64 {
    r.phase_shift_rad.rem_euclid(TAU) / (TAU * r.point.frequency_hz)
}

/// A metric against the swept parameter: a line through the runs that did
/// not fold, settled runs as circles, unsettled ones as red triangles.
fn metric_panel(
    runs: &[&SweepResult],
    swept: Swept,
    y: &str,
    title: &str,
    value: impl Fn(&SweepResult) -> f64,
) -> Panel {
    let pts: Vec<[f64; 2]> = runs
        .iter()
        .map(|r| [swept.of(&r.point), value(r)])
        .collect();
    let pick = |steady: bool| -> Vec<[f64; 2]> {
        runs.iter()
            .zip(&pts)
            .filter(|(r, _)| (r.status == PointStatus::Steady) == steady)
            .map(|(_, p)| *p)
            .collect()
    };
    let mut p = Panel::new(PlotAxis::new(swept.axis()), PlotAxis::new(y))
        .title(title)
        .layer(Layer::Polyline(
            Polyline::new(pts.clone())
                .color(Rgba::PALETTE[0])
                .width(1.6),
        ));
    let mut steady = Markers::new(pick(true));
    steady.color = Rgba::PALETTE[0];
    steady.size = 7.0;
    steady.label = Some("steady".into());
    p = p.layer(Layer::Markers(steady));
    let unsettled = pick(false);
    if !unsettled.is_empty() {
        let mut m = Markers::new(unsettled);
        m.shape = MarkerShape::Triangle;
        m.color = UNSETTLED;
        m.size = 8.0;
        m.label = Some("not settled (--max-cycles)".into());
        // The legend only where two kinds of run are drawn.
        p = p.layer(Layer::Markers(m)).legend(Legend::UpperRight);
    }
    p
}

/// The caption: the robot and the sweep, how each run is measured, and
/// which runs folded, did not settle or failed.
fn caption(sweep: &Sweep, results: &[Result<SweepResult, SimError>], swept: Swept) -> Vec<String> {
    let md = &sweep.model;
    let p = md.params();
    let fixed = match (swept, sweep.points.first()) {
        (Swept::Amplitude, Some(q)) => format!("at f = {} Hz", q.frequency_hz),
        (Swept::Frequency, Some(q)) => format!("at A = {:.4}°", q.amplitude_rad.to_degrees()),
        (_, None) => String::new(),
    };
    let list = |f: &dyn Fn(&Result<SweepResult, SimError>) -> bool| -> Vec<String> {
        sweep
            .points
            .iter()
            .zip(results)
            .filter(|(_, r)| f(r))
            .map(|(q, _)| swept.label(q))
            .collect()
    };
    let folded = list(&|r| matches!(r, Ok(r) if matches!(r.status, PointStatus::Folded { .. })));
    let unsettled = list(&|r| matches!(r, Ok(r) if r.status == PointStatus::NotSettled));
    let failed = list(&|r| r.is_err());
    let mut lines = vec![
        format!(
            "{}-link dynamic robot, link length {} m, masses {} kg (link), {} kg (joint), inertia \
             {} kg·m², springs {:?} N·m/rad, dampers {:?} N·m·s/rad; α_1 = {}A cos(2πft) from \
             rest {fixed}.",
            md.snake().links(),
            md.snake().link_length(),
            p.mass_link_kg,
            p.mass_joint_kg,
            p.inertia_kg_m2,
            p.spring_nm_per_rad,
            p.damping_nms_per_rad,
            if sweep.offset_rad == 0.0 {
                String::new()
            } else {
                format!("{:.4}° + ", sweep.offset_rad.to_degrees())
            }
        ),
        format!(
            "Each run to its steady state (the passive joints' period-to-period change below {:e}, \
             at most {} periods). Loops: each run's last period; paths: link 1 over its last {} \
             periods, turned so that its net displacement points along +x, runs offset in y. Lag: \
             α_2 behind α_1 in [0, T) over the last period; displacement: link 1's over the last \
             period.",
            sweep.steady_tol, sweep.max_cycles, PATH_PERIODS
        ),
    ];
    for (what, names) in [
        ("Folded (a passive joint reached ±π; not drawn)", folded),
        ("Not settled within the periods allowed", unsettled),
        ("Failed", failed),
    ] {
        if !names.is_empty() {
            lines.push(format!("{what}: {}.", names.join(", ")));
        }
    }
    lines
}

/// The figure of a sweep, `width × height` logical px.
#[must_use]
pub(crate) fn sweep_figure(
    sweep: &Sweep,
    results: &[Result<SweepResult, SimError>],
    swept: Swept,
    width: u32,
    height: u32,
) -> Figure {
    let plotted: Vec<SweptRunPlot<'_>> = sweep
        .points
        .iter()
        .zip(results)
        .map(|(p, r)| SweptRunPlot {
            point: *p,
            trajectory: r.as_ref().ok().and_then(|r| r.trajectory.as_ref()),
            label: swept.label(p),
        })
        .collect();
    let gap = 1.5 * sweep.model.snake().link_length();
    let panels = sweep_panels(&plotted, gap);
    let drawn: Vec<&SweepResult> = results
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter(|r| !matches!(r.status, PointStatus::Folded { .. }))
        .collect();
    let lag = metric_panel(
        &drawn,
        swept,
        "lag of α_2 behind α_1 (s)",
        "Lag at steady state",
        lag_secs,
    );
    let displacement = metric_panel(
        &drawn,
        swept,
        "displacement per cycle (m)",
        "Displacement per steady cycle",
        |r| r.mean_forward_speed / r.point.frequency_hz,
    );
    let title = match swept {
        Swept::Amplitude => "Amplitude sweep of the dynamic robot",
        Swept::Frequency => "Frequency sweep of the dynamic robot",
    };
    let font = 11.0;
    let lines = fit_caption(&caption(sweep, results, swept), font + 1.0, width as f32);
    let mut fig = Figure::new(width, height).grid(9, 2).title(title);
    fig.font_size = font;
    fig.panel(
        panels
            .loops
            .title("Steady loops (last period)")
            .at(0, 0)
            .span(4, 1),
    )
    .panel(
        panels
            .paths
            .title("Link 1, last periods")
            .at(0, 1)
            .span(4, 1),
    )
    .panel(lag.at(4, 0).span(3, 1))
    .panel(displacement.at(4, 1).span(3, 1))
    .panel(caption_panel(&lines, font + 1.0).at(7, 0).span(2, 2))
}

/// Frames a run gets in the sweep's animation: its last period at the
/// rate of `simulate --gif`.
pub(crate) const FRAMES_PER_RUN: usize = snakephase::plots::run_figure::FRAMES_PER_CYCLE;

/// Grey of the other runs' loops in an animation frame.
const OTHERS: Rgba = Rgba::rgb(200, 200, 200);

/// The animation of a sweep, `size` px at `fps`: run after run (those
/// that did not fold), the robot over its last period, the camera
/// following it, beside every loop in grey with the run's own in its
/// colour and a marker at the frame's shape; the title names the run and
/// its lag and displacement per steady cycle.
///
/// # Errors
/// Render and encoding failures; a sweep with no run to draw.
pub(crate) fn sweep_animation(
    sweep: &Sweep,
    results: &[Result<SweepResult, SimError>],
    swept: Swept,
    ctx: &snakephase::gpu::Context,
    (w, h): (u32, u32),
) -> anyhow::Result<Vec<u8>> {
    use snakephase::plots::robot::snapshot;
    use snakephase::plots::run_figure::FPS;
    let snake = *sweep.model.snake();
    // Half the window's side: the robot's length.
    let span = snake.link_length() * snake.links() as f64;
    let runs: Vec<(&SweepResult, &snakephase::sim::Trajectory)> = results
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter_map(|r| r.trajectory.as_ref().map(|t| (r, t)))
        .filter(|(_, t)| t.len() > 1)
        .collect();
    if runs.is_empty() {
        anyhow::bail!("--gif: every run of the sweep folded or failed: nothing to animate");
    }
    let last_period = |r: &SweepResult, t: &snakephase::sim::Trajectory| {
        let t_end = t.t_secs.last().copied().unwrap_or(0.0);
        t.t_secs
            .partition_point(|&s| s < t_end - 1.0 / r.point.frequency_hz - 1e-9)
    };
    let loops: Vec<Vec<[f64; 2]>> = runs
        .iter()
        .map(|(r, t)| {
            t.b_rad[last_period(r, t)..]
                .iter()
                .map(|b| [b[0], b[1]])
                .collect()
        })
        .collect();
    let mut gif = snakephase::render::gif::GifWriter::new(w, h, FPS)?;
    for (k, (r, t)) in runs.iter().enumerate() {
        let from = last_period(r, t);
        let n = t.len() - from;
        let colour = Rgba::PALETTE[0];
        for f in 0..FRAMES_PER_RUN {
            let i = (from + f * (n - 1) / FRAMES_PER_RUN.max(1)).min(t.len() - 1);
            let g = t.g_world[i];
            let mut work = Panel::new(PlotAxis::new("x (m)"), PlotAxis::new("y (m)"))
                .title("The robot (following it)")
                .equal_aspect();
            work.x = work.x.range(g[0] - span, g[0] + span);
            work.y = work.y.range(g[1] - span, g[1] + span);
            let path: Vec<[f64; 2]> = t.g_world[from..=i].iter().map(|p| [p[0], p[1]]).collect();
            if path.len() > 1 {
                work = work.layer(Layer::Polyline(
                    Polyline::new(path).color(Rgba::MASKED).width(1.2),
                ));
            }
            work = work.layer(Layer::Robot(snapshot(snake, &t.b_rad[i], g)));
            let mut shape = Panel::new(PlotAxis::new("α_1 (rad)"), PlotAxis::new("α_2 (rad)"))
                .title("Steady loops");
            for (j, l) in loops.iter().enumerate() {
                if j != k {
                    shape = shape.layer(Layer::Polyline(
                        Polyline::new(l.clone()).color(OTHERS).width(1.2),
                    ));
                }
            }
            let mut here = Markers::new(vec![[t.b_rad[i][0], t.b_rad[i][1]]]);
            here.color = UNSETTLED;
            here.size = 8.0;
            shape = shape
                .layer(Layer::Polyline(
                    Polyline::new(loops[k].clone()).color(colour).width(2.2),
                ))
                .layer(Layer::Markers(here));
            let title = format!(
                "{}: lag {:.3} s, {:.3} m per steady cycle",
                swept.label(&r.point),
                lag_secs(r),
                r.mean_forward_speed / r.point.frequency_hz
            );
            let fig = Figure::new(w, h)
                .grid(1, 2)
                .title(title)
                .panel(work.at(0, 0))
                .panel(shape.at(0, 1));
            gif.push(&snakephase::render::render_rgba(ctx, &fig)?)?;
        }
    }
    Ok(gif.finish()?)
}

#[cfg(test)]
mod tests {
    use snakephase::analysis::sweep::{self, Sweep, SweepPoint};
    use snakephase::model::dynamics::{DynamicModel, DynamicParams};
    use snakephase::model::{Joint, Snake};
    use snakephase::sim::integrator::Options;

    /// `sweep amplitude --png` of the unit 3-link robot at 0.3 Hz, 20° to
    /// 60°: the loops widen with the amplitude, the paths, the lag and the
    /// displacement per steady cycle.
    #[test]
    fn sweep_figure_over_amplitude() {
        let snake = Snake::new(3, 1.0).unwrap();
        let model =
            DynamicModel::new(snake, DynamicParams::unit(2), Joint::new(1).unwrap()).unwrap();
        let sw = Sweep {
            model,
            offset_rad: 0.0,
            steady_tol: sweep::STEADY_TOL,
            max_cycles: 60,
            samples_per_cycle: 100,
            options: Options::default(),
            points: [20.0f64, 40.0, 60.0]
                .iter()
                .map(|a| SweepPoint {
                    amplitude_rad: a.to_radians(),
                    frequency_hz: 0.3,
                })
                .collect(),
            keep_trajectory: true,
        };
        let results = sweep::run(&sw, &|| {});
        let fig = super::sweep_figure(&sw, &results, super::Swept::Amplitude, 1000, 800).scale(0.5);
        crate::golden::check("sweep_figure_amplitude", &fig, crate::golden::LIMITS);
    }
}
