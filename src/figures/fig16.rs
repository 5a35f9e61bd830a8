//! Fig 16: the stabilising controller of §4.3 on the dynamic 4-link robot:
//! per-cycle integral adjustment of α_1's offset and magnitude moves α_2
//! from the first quadrant to a target offset and magnitude.

use std::f64::consts::PI;
use std::sync::Arc;

use anyhow::Context as _;

use super::simkit::{self, claim, nums};
use super::{fmt_num, DataFile, Env, FigureOutput, Options};
use crate::figure::{Figure, Rgba};
use crate::gait::stabilizing::{BlendedSinusoid, Stabilizing};
use crate::sim::closed_loop;
use crate::sim::dynamic::DynamicSim;
use crate::sim::integrator::Options as SimOptions;

/// Builds Fig 16 and checks: after the run α_2's offset and magnitude are
/// within 0.01 rad of the targets, α_3 follows with a negative offset, and
/// the turning per cycle changes sign (the robot turns the other way).
///
/// # Errors
/// Simulation failures.
pub fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    // Quick mode keeps all 80 cycles (the claim needs them) and samples coarser.
    let cycles = 80;
    let ctrl = Stabilizing {
        omega: 1.0,
        target_offset_rad: -0.2,
        target_magnitude_rad: 0.4,
        gain: 0.6,
        max_magnitude_rad: 1.0,
    };
    let start = (0.2, 0.2);
    let model = simkit::unit_model(4, None)?;
    let sim_opts = SimOptions::default();
    let records = closed_loop::run(&ctrl, &model, start, cycles, &sim_opts)
        .context("fig16 controller")?
        .cycles;
    // Replay the recorded commands cycle by cycle to get the trajectory
    // (the controller returns per-cycle summaries only; the replay is the
    // same deterministic computation).
    let period = 2.0 * PI / ctrl.omega;
    let opts_out = SimOptions {
        dt_out: period / if opts.quick { 50.0 } else { 100.0 },
        ..sim_opts
    };
    let mut traj: Option<crate::sim::Trajectory> = None;
    let mut y: Option<Vec<f64>> = None;
    let mut from = start;
    for rec in &records {
        let t0 = rec.t_start_secs;
        let input = Arc::new(BlendedSinusoid {
            omega: ctrl.omega,
            t0_secs: t0,
            span_secs: period,
            from,
            to: rec.command,
        });
        let mut sim = DynamicSim::new(model.clone(), input);
        let y0 = match y.take() {
            Some(v) => v,
            None => sim.initial_state(t0, [0.0; 3], &[0.0; 3])?,
        };
        let run = sim.run(t0, &y0, t0 + period, &opts_out)?;
        y = Some(run.final_state);
        match traj.as_mut() {
            Some(acc) => simkit::append(acc, run.trajectory),
            None => traj = Some(run.trajectory),
        }
        from = rec.command;
    }
    let tr = traj.context("fig16: no cycles")?;
    let first = records[0];
    let last = records[records.len() - 1];
    let conv_ok = (last.offset_a2_rad - ctrl.target_offset_rad).abs() < 0.01
        && (last.magnitude_a2_rad - ctrl.target_magnitude_rad).abs() < 0.01;
    let start_ok = first.offset_a2_rad > 0.05;
    let follow_ok = last.offset_last_rad < -0.1;
    let theta_at = |t: f64| {
        let k = tr
            .t_secs
            .partition_point(|&s| s < t - 1e-9)
            .min(tr.len() - 1);
        tr.g_world[k][2]
    };
    let dth_first = theta_at(period) - theta_at(0.0);
    let t_end = cycles as f64 * period;
    let dth_last = theta_at(t_end) - theta_at(t_end - period);
    let turn_ok = dth_first * dth_last < 0.0 && dth_last.abs() > dth_first.abs();

    let series = simkit::joint_series(&tr, &[1, 2, 3], &[1])
        .title("α_1 under the stabilising controller; passive α_2, α_3")
        .at(0, 0)
        .span(1, 2);
    let loops = simkit::loops_panel(&tr, 1, 2, 8)
        .title("α_1–α_2 (orange early, blue late)")
        .at(1, 0);
    let fiber = simkit::workspace_panel(&tr, Rgba::PALETTE[2])
        .title("Fiber trajectory of link 1")
        .at(1, 1);
    let (w, h) = if opts.quick { (640, 512) } else { (1100, 860) };
    let figure = Figure::new(w, h)
        .grid(2, 2)
        .panel(series)
        .panel(loops)
        .panel(fiber)
        .scale(opts.scale);
    let claims = vec![
        claim(
            "The joint trajectories start centred around 0.2 rad (first quadrant of α_1–α_2)",
            format!(
                "first-cycle α_2 offset {} rad (> 0.05 required)",
                fmt_num(first.offset_a2_rad)
            ),
            start_ok,
        ),
        claim(
            "The controller moves α_2 to the target offset −0.2 rad and magnitude 0.4 rad",
            format!(
                "after {cycles} cycles α_2 offset {} rad, magnitude {} rad (within 0.01 required)",
                fmt_num(last.offset_a2_rad),
                fmt_num(last.magnitude_a2_rad)
            ),
            conv_ok,
        ),
        claim(
            "The rest of the chain follows (α_3 acquires a negative offset)",
            format!(
                "last-cycle α_3 offset {} rad (< −0.1 required)",
                fmt_num(last.offset_last_rad)
            ),
            follow_ok,
        ),
        claim(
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
         cycles), {cycles} cycles from rest at (a, b) = (0.2, 0.2). Target for α_2: offset −0.2, \
         magnitude 0.4 rad. Reached: {} ({}), α_3 offset {} ({}). Turning per cycle {} → {} rad \
         ({}). Final command (a, b) = ({}). Chosen (the paper gives none): ω = 1 rad/s, gain 0.6, \
         magnitude clamp 1 rad.",
        nums(&[last.offset_a2_rad, last.magnitude_a2_rad]),
        simkit::verdict(conv_ok),
        fmt_num(last.offset_last_rad),
        simkit::verdict(follow_ok),
        fmt_num(dth_first),
        fmt_num(dth_last),
        simkit::verdict(turn_ok),
        nums(&[last.command.0, last.command.1])
    );
    let mut cyc_csv = crate::export::Table::new(&[
        "cycle",
        "t_start_s",
        "cmd_offset_rad",
        "cmd_magnitude_rad",
        "a2_offset_rad",
        "a2_magnitude_rad",
        "last_offset_rad",
    ]);
    for (k, r) in records.iter().enumerate() {
        let angles = [
            r.command.0,
            r.command.1,
            r.offset_a2_rad,
            r.magnitude_a2_rad,
            r.offset_last_rad,
        ];
        cyc_csv.row(
            [k.to_string(), format!("{:.6}", r.t_start_secs)]
                .into_iter()
                .chain(angles.map(|v| format!("{v:.9}"))),
        );
    }
    Ok(FigureOutput {
        figure,
        caption,
        params: vec![
            ("links".into(), "4 (dynamic, all parameters 1)".into()),
            ("ω".into(), "1 rad/s (chosen)".into()),
            ("start (a, b)".into(), "(0.2, 0.2) rad".into()),
            (
                "target α_2".into(),
                "offset −0.2, magnitude 0.4 rad (chosen)".into(),
            ),
            ("gain".into(), "0.6 (chosen)".into()),
            ("cycles".into(), cycles.to_string()),
        ],
        claims,
        data: vec![
            DataFile {
                name: "fig16.csv".into(),
                bytes: simkit::trajectory_csv(&tr),
            },
            DataFile {
                name: "fig16_cycles.csv".into(),
                bytes: cyc_csv.into_bytes(),
            },
        ],
    })
}
