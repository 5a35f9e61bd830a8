//! The figure of the `orbit dynamic` command, from the orbit figure's
//! panels in [`snakephase::plots::orbit_figure`].

use std::f64::consts::PI;

use snakephase::figure::{Figure, Layer, MarkerShape, Markers, Polyline, Rgba};
use snakephase::plots::labels::joint_label;
use snakephase::plots::orbit_figure::{
    assemble, periods_panel, Layout, DRAWN_STARTS, FIGURE_PERIODS, LOCK,
};
use snakephase::plots::run::RunPlot;

/// The figure of a dynamic orbit search: the a1–a2 loop and link 1's path
/// over three periods on the first stable orbit, the passive joints period
/// by period from the simulated starts (folds marked), the orbits' lags,
/// multipliers and displacement per period in the caption;
/// `width × height` logical px.
#[must_use]
pub(crate) fn dynamic_orbit_figure(
    job: &super::orbit::OrbitJob,
    report: &super::orbit::OrbitReport,
    width: u32,
    height: u32,
) -> Figure {
    let pb = job.problem();
    let t = pb.period_secs;
    let run = |s: &[f64], periods: usize, samples: usize| {
        super::orbit_animation::orbit_run(&pb, s, periods, samples).ok()
    };
    let drawn = report
        .orbits
        .iter()
        .position(|o| o.stable)
        .or((!report.orbits.is_empty()).then_some(0));
    let shown = drawn.and_then(|k| run(&report.orbits[k].state, 3, 128));
    let c = pb.model.commanded().index();
    let names: Vec<String> = pb
        .passive_joints()
        .iter()
        .map(ToString::to_string)
        .collect();
    let np = names.len();
    // The passive joints period by period from the simulated starts.
    let states: Vec<(&[f64], bool)> = report
        .orbits
        .iter()
        .map(|o| (&o.state[..np], o.stable))
        .collect();
    let mut panel = periods_panel("fold at ±π", &states);
    let mut folds = Vec::new();
    for k in 0..job.simulated_starts.min(DRAWN_STARTS) {
        let a = super::orbit::simulated_start_angle(k);
        let mut s = vec![a; np];
        s.extend(vec![0.0; np]);
        let Some(r) = run(&s, FIGURE_PERIODS, 1) else {
            continue;
        };
        let tr = &r;
        for (j, p) in pb.passive_joints().iter().enumerate() {
            let pts: Vec<[f64; 2]> = tr
                .t_secs
                .iter()
                .zip(&tr.b_rad)
                .map(|(&ti, b)| [(ti - pb.t0_secs) / t, b[p.index()]])
                .collect();
            let mut line = Polyline::new(pts)
                .color(Rgba::PALETTE[j % Rgba::PALETTE.len()])
                .width(1.2);
            if k == 0 {
                line = line.label(joint_label(p.number()));
            }
            panel = panel.layer(Layer::Polyline(line));
        }
        if let snakephase::sim::Ending::Folded { t_secs, joint } = tr.ending {
            let last = tr.b_rad.last().map_or(0.0, |b| b[joint.index()]);
            folds.push([(t_secs - pb.t0_secs) / t, PI.copysign(last)]);
        }
    }
    if !folds.is_empty() {
        panel = panel.layer(Layer::Markers(Markers {
            points: folds,
            shape: MarkerShape::Circle,
            size: 7.0,
            color: LOCK,
            label: Some("start folded".into()),
        }));
    }
    let mut lines: Vec<String> = report
        .orbits
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let mu: Vec<String> = o
                .floquet
                .iter()
                .map(|m| format!("{:.4}", m.modulus))
                .collect();
            let d = o.displacement_body;
            format!(
                "Orbit {}{}: {}, lag of {} {:+.4} rad; multipliers |μ| [{}]; per period (frame {}) \
                 Δx {:+.4}, Δy {:+.4} R, Δθ {:+.4} rad",
                k + 1,
                if drawn == Some(k) { " (drawn)" } else { "" },
                if o.stable { "stable" } else { "UNSTABLE" },
                names.first().map_or("-", String::as_str),
                o.lag_rad,
                mu.join(", "),
                o.frame,
                d[0],
                d[1],
                d[2]
            )
        })
        .collect();
    if report.orbits.is_empty() {
        lines.push("No periodic orbit found.".into());
    }
    lines.push(format!(
        "{} distinct starts, {} did not converge; {} simulated starts folded; period T = {t:.4} s",
        report.starts, report.failed, report.folded
    ));
    let plot = shown.as_ref().map(|r| RunPlot {
        snake: *pb.model.snake(),
        trajectory: r,
        commanded: vec![c],
        pair: if c == 0 { (0, 1) } else { (c - 1, c) },
        height: None,
        period_secs: t,
        snapshots: 4,
        caption: Vec::new(),
    });
    let title = format!(
        "Periodic orbits of the {}-link dynamic model, {} commanded",
        pb.model.snake().links(),
        joint_label(c + 1)
    );
    assemble(
        Layout {
            title,
            width,
            height,
            loop_title: "Joint loop on the orbit",
        },
        plot.as_ref(),
        panel,
        &lines,
    )
}

#[cfg(test)]
mod tests {
    use snakephase::model::Snake;

    /// The orbit figure of `orbit dynamic --png`: the 3-link robot under Fig
    /// 14's input (B1 = 0.123077, ω = 0.3), its one slow stable orbit.
    #[test]
    fn orbit_figure_dynamic() {
        use snakephase::analysis::harmonic_balance::BalanceInput;
        use snakephase::model::dynamics::{DynamicModel, DynamicParams};
        use snakephase::model::Joint;
        let snake = Snake::new(3, 1.0).unwrap();
        let model =
            DynamicModel::new(snake, DynamicParams::unit(2), Joint::new(1).unwrap()).unwrap();
        let input = BalanceInput {
            offset_rad: 0.0,
            amplitude_rad: 0.123077,
            omega: 0.3,
        };
        let job = crate::jobs::orbit::OrbitJob::sinusoid(model, input);
        let report = job.run().unwrap();
        assert!(report.orbits[0].stable);
        let fig = super::dynamic_orbit_figure(&job, &report, 1000, 480).scale(0.5);
        crate::golden::check("orbit_figure_dynamic", &fig, crate::golden::LIMITS);
    }
}
