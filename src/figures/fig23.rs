//! Fig 23: a 4-link dynamic robot whose input offset is ramped up
//! continuously; the passive α_2 tracks the offset and the workspace path
//! curves more and more.

use std::f64::consts::PI;
use std::sync::Arc;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, nums};
use super::{Env, FigureOutput, Options};
use snakephase::figure::{Figure, Rgba};
use snakephase::gait::stabilizing::BlendedSinusoid;

/// Builds Fig 23 and checks: α_2's per-cycle offset rises with α_1's, and
/// the path curvature |Δθ|/distance per cycle in the last cycle exceeds the
/// first's by more than 2×.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let omega = 1.0;
    let period = 2.0 * PI / omega;
    let cycles = 12usize;
    let t_end = cycles as f64 * period;
    let (amp, off_end) = (0.4, 0.4);
    // α_1 = a(t) + 0.4 cos t, a rising smoothly from 0 to 0.4 rad over the run.
    let input = Arc::new(BlendedSinusoid {
        omega,
        t0_secs: 0.0,
        span_secs: t_end,
        from: (0.0, amp),
        to: (off_end, amp),
    });
    let dt = period / if opts.quick { 50.0 } else { 150.0 };
    let run = simkit::dynamic(simkit::unit_model(4, None)?, input, &[0.0; 3], t_end, dt)
        .context("fig23 run")?;
    let tr = &run.trajectory;
    let at = |t: f64| {
        tr.t_secs
            .partition_point(|&s| s < t - 1e-9)
            .min(tr.len() - 1)
    };
    let mut off1 = Vec::new();
    let mut off2 = Vec::new();
    let mut curv = Vec::new();
    for c in 0..cycles {
        let (t0, t1) = (c as f64 * period, (c + 1) as f64 * period);
        off1.push(simkit::mean_amp(tr, 0, t0, t1).map_or(0.0, |s| s.0));
        off2.push(simkit::mean_amp(tr, 1, t0, t1).map_or(0.0, |s| s.0));
        let (g0, g1) = (tr.g_world[at(t0)], tr.g_world[at(t1)]);
        let dist = (g1[0] - g0[0]).hypot(g1[1] - g0[1]).max(1e-12);
        curv.push((g1[2] - g0[2]).abs() / dist);
    }
    let track_ok = off2[cycles - 1] > off2[1] + 0.1;
    let curv_ok = curv[cycles - 1] > 2.0 * curv[1];
    let loops = simkit::loops_panel(tr, 1, 2, cycles)
        .title("Shape space (orange early, blue late)")
        .at(0, 0);
    let path = simkit::workspace_panel(tr, Rgba::PALETTE[2])
        .title("Workspace: link 1")
        .at(1, 0);
    let (w, h) = opts.size((420, 512), (620, 1000));
    let figure = Figure::new(w, h)
        .grid(2, 1)
        .panel(loops)
        .panel(path)
        .scale(opts.scale);
    let claims = vec![
        claim(
            "passive-tracks-offset",
            "The passive joint tracks the input offset",
            format!(
                "per-cycle offsets α_1 = {} ; α_2 = {} rad (α_2's last > second + 0.1 required)",
                nums(&off1),
                nums(&off2)
            ),
            track_ok,
        ),
        claim(
            "curvature-grows",
            "With an increasing offset the workspace trajectory has an increasing curvature",
            format!(
                "per-cycle curvature |Δθ|/distance = {} 1/R (last > 2 × second required)",
                nums(&curv)
            ),
            curv_ok,
        ),
    ];
    let caption = format!(
        "Fig 23. Dynamic four-link robot (all parameters 1), α_1 = a(t) + {amp} cos t with the \
         offset a rising smoothly (quintic) from 0 to {off_end} rad over {cycles} cycles, from \
         rest. Top: α_1–α_2 loops moving right and up. Bottom: link 1's path. α_2 tracks the \
         offset ({}); curvature per cycle rises from {} to {} 1/R ({}). Chosen (the paper gives \
         none): ω = 1 rad/s, amplitude {amp} rad, ramp 0 → {off_end} rad.",
        simkit::verdict(track_ok),
        nums(&[curv[1]]),
        nums(&[curv[cycles - 1]]),
        simkit::verdict(curv_ok)
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4 (dynamic, all parameters 1)")
        .param(
            "α_1",
            format!("a(t) + {amp} cos t, a: 0 → {off_end} rad (chosen)"),
        )
        .param("cycles", cycles.to_string())
        .claims(claims)
        .data("fig23.csv", simkit::trajectory_csv(tr)))
}
