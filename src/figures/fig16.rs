//! Fig 16: the stabilising controller of §4.3 on the dynamic 4-link robot:
//! per-cycle integral adjustment of α_1's offset and magnitude moves α_2
//! from the first quadrant to a target offset and magnitude.

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, nums, reference_line};
use super::{fmt_num, Env, FigureOutput, Options};
use snakephase::figure::{Figure, Layer, Legend, Markers, Panel, PlotAxis, Polyline, Rgba};
use snakephase::gait::stabilizing::Stabilizing;
use snakephase::sim::closed_loop::{self, CycleRecord};
use snakephase::sim::integrator::Options as SimOptions;
use snakephase::sim::Trajectory;

/// Number of controller cycles (the claim needs all of them, quick mode too).
const CYCLES: usize = 80;

/// The controller of Fig 16: ω = 1 rad/s, α_2 driven to offset −0.2 rad
/// and magnitude 0.4 rad, gain 0.6, magnitude clamp 1 rad (all chosen; the
/// paper gives none).
pub(crate) const CONTROLLER: Stabilizing = Stabilizing {
    omega: 1.0,
    target_offset_rad: -0.2,
    target_magnitude_rad: 0.4,
    gain: 0.6,
    max_magnitude_rad: 1.0,
};

/// Heading θ (rad) of link 1 at the first sample at or after `t` (s).
fn theta_at(tr: &Trajectory, t: f64) -> f64 {
    let k = tr
        .t_secs
        .partition_point(|&s| s < t - 1e-9)
        .min(tr.len().saturating_sub(1));
    tr.g_world.get(k).map_or(f64::NAN, |g| g[2])
}

/// Builds Fig 16 and checks: after the run α_2's offset and magnitude are
/// within 0.01 rad of the targets, α_3 follows with a negative offset, and
/// the turning per cycle changes sign (the robot turns the other way).
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let ctrl = CONTROLLER;
    let model = simkit::unit_model(4, None)?;
    let run = closed_loop::run(&ctrl, &model, (0.2, 0.2), CYCLES, &SimOptions::default())
        .context("fig16 controller")?;
    let (records, tr) = (&run.cycles, &run.trajectory);
    let period = ctrl.period_secs();
    let (first, last) = match (records.first(), records.last()) {
        (Some(f), Some(l)) => (*f, *l),
        _ => anyhow::bail!("fig16: no controller cycles"),
    };
    // Turning per cycle: Δθ of link 1 over each cycle.
    let dtheta: Vec<f64> = (0..records.len())
        .map(|k| {
            let t0 = k as f64 * period;
            theta_at(tr, t0 + period) - theta_at(tr, t0)
        })
        .collect();
    let (dth_first, dth_last) = (dtheta[0], dtheta[dtheta.len() - 1]);
    let conv_ok = (last.offset_a2_rad - ctrl.target_offset_rad).abs() < 0.01
        && (last.magnitude_a2_rad - ctrl.target_magnitude_rad).abs() < 0.01;
    let start_ok = first.offset_a2_rad > 0.05;
    let follow_ok = last.offset_last_rad < -0.1;
    let turn_ok = dth_first * dth_last < 0.0 && dth_last.abs() > dth_first.abs();

    let figure = layout(tr, records, &dtheta, &ctrl, opts);
    let claims = vec![
        claim(
            "starts-first-quadrant",
            "The joint trajectories start centred around 0.2 rad (first quadrant of α_1–α_2)",
            format!(
                "first-cycle α_2 offset {} rad (> 0.05 required)",
                fmt_num(first.offset_a2_rad)
            ),
            start_ok,
        ),
        claim(
            "reaches-target",
            "The controller moves α_2 to the target offset −0.2 rad and magnitude 0.4 rad",
            format!(
                "after {CYCLES} cycles α_2 offset {} rad, magnitude {} rad (within 0.01 required)",
                fmt_num(last.offset_a2_rad),
                fmt_num(last.magnitude_a2_rad)
            ),
            conv_ok,
        ),
        claim(
            "chain-follows",
            "The rest of the chain follows (α_3 acquires a negative offset)",
            format!(
                "last-cycle α_3 offset {} rad (< −0.1 required)",
                fmt_num(last.offset_last_rad)
            ),
            follow_ok,
        ),
        claim(
            "turning-reverses",
            "The robot starts turning more sharply in the opposite direction",
            format!(
                "Δθ per cycle: first {} rad, last {} rad (opposite signs, last larger required)",
                fmt_num(dth_first),
                fmt_num(dth_last)
            ),
            turn_ok,
        ),
    ];
    let caption = format!(
        "Fig 16. Dynamic four-link robot (all parameters 1), α_1 = a + b cos t commanded with (a, b) \
         adjusted once per cycle by the integral law of §4.3 (gain 0.6, C² blends between \
         cycles), {CYCLES} cycles from rest at (a, b) = (0.2, 0.2). Top: the first (orange) and \
         last (blue) cycle of the joints and of the α_1–α_2 loop; bottom: per-cycle turning Δθ, \
         α_2's measured offset and magnitude against their targets (dashed), and the path of \
         link 1. Target for α_2: offset −0.2, magnitude 0.4 rad. Reached: {} ({}), α_3 offset {} \
         ({}). Turning per cycle {} → {} rad ({}). Final command (a, b) = ({}). Chosen (the paper \
         gives none): ω = 1 rad/s, gain 0.6, magnitude clamp 1 rad.",
        nums(&[last.offset_a2_rad, last.magnitude_a2_rad]),
        simkit::verdict(conv_ok),
        fmt_num(last.offset_last_rad),
        simkit::verdict(follow_ok),
        fmt_num(dth_first),
        fmt_num(dth_last),
        simkit::verdict(turn_ok),
        nums(&[last.command.0, last.command.1])
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4 (dynamic, all parameters 1)")
        .param("ω", "1 rad/s (chosen)")
        .param("start (a, b)", "(0.2, 0.2) rad")
        .param("target α_2", "offset −0.2, magnitude 0.4 rad (chosen)")
        .param("gain", "0.6 (chosen)")
        .param("cycles", CYCLES.to_string())
        .claims(claims)
        .data("fig16.csv", simkit::trajectory_csv(tr))
        .data("fig16_cycles.csv", cycles_csv(records, &dtheta)))
}

/// The six panels: first and last cycle of the joints, the α_1–α_2 loops
/// of those cycles, Δθ per cycle, α_2's offset and magnitude per cycle
/// against the targets, and the path of link 1.
fn layout(
    tr: &Trajectory,
    records: &[CycleRecord],
    dtheta: &[f64],
    ctrl: &Stabilizing,
    opts: &Options,
) -> Figure {
    let period = ctrl.period_secs();
    let t_end = records.len() as f64 * period;
    let early = simkit::window(tr, 0.0, period);
    let late = simkit::window(tr, t_end - period, t_end);
    let first = simkit::joint_series(&early, &[1, 2, 3], &[1])
        .title("first cycle")
        .at(0, 0);
    let last = simkit::joint_series(&late, &[1, 2, 3], &[1])
        .title(format!("last cycle ({})", records.len()))
        .at(0, 1);
    let loop_of = |w: &Trajectory, c: Rgba, label: &str| {
        let pts = w.b_rad.iter().map(|b| [b[0], b[1]]).collect();
        Layer::Polyline(
            Polyline::new(pts)
                .color(c)
                .width(1.8)
                .start_marker()
                .label(label),
        )
    };
    let loops = Panel::new(PlotAxis::new("α_1 (rad)"), PlotAxis::new("α_2 (rad)"))
        .equal_aspect()
        .layer(loop_of(&early, Rgba::PALETTE[1], "first cycle"))
        .layer(loop_of(&late, Rgba::PALETTE[0], "last cycle"))
        .legend(Legend::UpperLeft)
        .title("α_1–α_2 loop")
        .at(0, 2);
    let n = records.len() as f64;
    let per_cycle = |f: &dyn Fn(usize) -> f64| -> Vec<[f64; 2]> {
        (0..records.len()).map(|k| [k as f64 + 1.0, f(k)]).collect()
    };
    let mut dots = Markers::new(per_cycle(&|k| dtheta[k]));
    dots.size = 4.0;
    dots.color = Rgba::PALETTE[3];
    let turning = Panel::new(
        PlotAxis::new("cycle").integer_ticks(),
        PlotAxis::new("Δθ per cycle (rad)").grid(),
    )
    .layer(Layer::Polyline(reference_line(
        0.0,
        n + 1.0,
        0.0,
        Rgba::rgb(90, 90, 90),
    )))
    .layer(Layer::Markers(dots))
    .title("turning per cycle")
    .at(1, 0);
    let series = |f: &dyn Fn(usize) -> f64, c: Rgba, label: &str| {
        Layer::Polyline(Polyline::new(per_cycle(f)).color(c).width(1.8).label(label))
    };
    let harmonic = Panel::new(
        PlotAxis::new("cycle").integer_ticks(),
        PlotAxis::new("α_2 (rad)").grid(),
    )
    .layer(Layer::Polyline(reference_line(
        0.0,
        n + 1.0,
        ctrl.target_offset_rad,
        Rgba::PALETTE[1],
    )))
    .layer(Layer::Polyline(reference_line(
        0.0,
        n + 1.0,
        ctrl.target_magnitude_rad,
        Rgba::PALETTE[0],
    )))
    .layer(series(
        &|k| records[k].offset_a2_rad,
        Rgba::PALETTE[1],
        "offset",
    ))
    .layer(series(
        &|k| records[k].magnitude_a2_rad,
        Rgba::PALETTE[0],
        "magnitude",
    ))
    .legend(Legend::UpperRight)
    .title("α_2 against the targets (dashed)")
    .at(1, 1);
    let path = path_panel(tr, &early, &late);
    let (w, h) = opts.size((900, 600), (1350, 860));
    Figure::new(w, h)
        .title("Fig 16: the stabilising controller")
        .grid(2, 3)
        .panel(first)
        .panel(last)
        .panel(loops)
        .panel(turning)
        .panel(harmonic)
        .panel(path)
        .scale(opts.scale)
}

/// The path of link 1: the whole run thin and light, the first (orange)
/// and last (blue) cycle on top with arrows along their net direction, so
/// the change of turning shows without 80 overdrawn cycles.
fn path_panel(tr: &Trajectory, early: &Trajectory, late: &Trajectory) -> Panel {
    let xy = |w: &Trajectory| -> Vec<[f64; 2]> { w.g_world.iter().map(|g| [g[0], g[1]]).collect() };
    let cycle = |w: &Trajectory, c: Rgba, label: &str| {
        Layer::Polyline(
            Polyline::new(xy(w))
                .color(c)
                .width(2.2)
                .net_arrows(1)
                .start_marker()
                .label(label),
        )
    };
    Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R)"))
        .equal_aspect()
        .layer(Layer::Polyline(
            Polyline::new(xy(tr))
                .color(Rgba::rgb(200, 200, 200))
                .width(1.0),
        ))
        .layer(cycle(early, Rgba::PALETTE[1], "first cycle"))
        .layer(cycle(late, Rgba::PALETTE[0], "last cycle"))
        .legend(Legend::UpperRight)
        .title("path of link 1")
        .at(1, 2)
}

/// One row per cycle: start time, command, α_2's harmonic, α_3's offset
/// and the turning Δθ (s, rad).
fn cycles_csv(records: &[CycleRecord], dtheta: &[f64]) -> Vec<u8> {
    let mut t = snakephase::export::Table::new(&[
        "cycle",
        "t_start_s",
        "cmd_offset_rad",
        "cmd_magnitude_rad",
        "a2_offset_rad",
        "a2_magnitude_rad",
        "last_offset_rad",
        "dtheta_rad",
    ]);
    for (k, r) in records.iter().enumerate() {
        let angles = [
            r.command.0,
            r.command.1,
            r.offset_a2_rad,
            r.magnitude_a2_rad,
            r.offset_last_rad,
            dtheta[k],
        ];
        t.row(
            [k.to_string(), format!("{:.6}", r.t_start_secs)]
                .into_iter()
                .chain(angles.map(|v| format!("{v:.9}"))),
        );
    }
    t.into_bytes()
}

#[cfg(test)]
mod tests {
    use snakephase::model::dynamics::{DynamicModel, DynamicParams};
    use snakephase::model::{Joint, Snake};
    use snakephase::sim::closed_loop;
    use snakephase::sim::integrator::Options;

    /// Fig 16: a four-link robot starts with α1 centred near 0.2 rad with about
    /// that magnitude; the controller moves α2 to the third quadrant with a
    /// larger magnitude (target offset −0.2, magnitude 0.4). After 80 cycles α2
    /// is within 0.01 rad of both targets, and α3 follows with a negative
    /// offset.
    #[test]
    fn controller_converges_to_target_offset_and_magnitude() {
        let snake = Snake::new(4, 1.0).unwrap();
        let model =
            DynamicModel::new(snake, DynamicParams::unit(3), Joint::new(1).unwrap()).unwrap();
        // The controller of Fig 16.
        let ctrl = super::CONTROLLER;
        let run = closed_loop::run(&ctrl, &model, (0.2, 0.2), 80, &Options::default()).unwrap();
        let rec = &run.cycles;
        let first = rec[0];
        assert!(
            first.offset_a2_rad > 0.05,
            "starts in the first quadrant: {first:?}"
        );
        let last = rec.last().unwrap();
        // The stitched trajectory covers every cycle, 200 samples a period.
        let period = 2.0 * std::f64::consts::PI;
        assert_eq!(run.trajectory.len(), 80 * 200 + 1);
        assert!((run.trajectory.t_secs.last().unwrap() - 80.0 * period).abs() < 1e-9);
        assert!((last.offset_a2_rad + 0.2).abs() < 0.01, "{last:?}");
        assert!((last.magnitude_a2_rad - 0.4).abs() < 0.01, "{last:?}");
        assert!(last.offset_last_rad < -0.1, "α3 follows: {last:?}");
        // The command itself moved: larger magnitude, lower offset (Fig 16 top).
        assert!(last.command.0 < 0.0 && last.command.1 > 0.3, "{last:?}");
    }
}
