//! Fig 10: a 4-link robot with the non-adjacent joints α_1, α_3 commanded;
//! the relative phase decides whether the passive α_2 oscillates stably or
//! runs into the singular configuration α_2 = ½(α_1 + α_3) (eq 13).

use std::f64::consts::PI;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, kinematic, nums, open, sinusoid};
use super::{fmt_num, Env, FigureOutput, Options};
use snakephase::sim::Ending;

/// α_2(0) (rad), chosen: the offset the stable case settles to.
const A2_INIT: f64 = -0.4;

/// Builds Fig 10 and checks: φ = −π/3 → completes, α_2 oscillates with its
/// offset opposite α_1's and α_3's; φ = π/3 → a singular event near 2.9 s
/// (within 0.2 s), where α_2 ≈ ½(α_1 + α_3).
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let t_end = if opts.quick { 20.0 } else { 40.0 };
    let dt = if opts.quick { 0.05 } else { 0.01 };
    let run = |phi: f64| {
        kinematic(
            4,
            (1, 3),
            open(sinusoid(0.4, 0.3, 1.0, 0.0), sinusoid(0.5, 0.3, 1.0, phi)),
            vec![A2_INIT],
            t_end,
            dt,
        )
    };
    let stable = run(-PI / 3.0).context("fig10 stable run")?;
    let singular = run(PI / 3.0).context("fig10 singular run")?;
    let ts = &stable.trajectory;
    let w = |j| simkit::mean_amp(ts, j, t_end - 2.0 * PI, t_end).unwrap_or((0.0, 0.0));
    let (m1, m2, m3) = (w(0).0, w(1).0, w(2).0);
    let amp2 = w(1).1;
    let stable_ok =
        ts.ending == Ending::Completed && m1 > 0.0 && m3 > 0.0 && m2 < -0.1 && amp2 > 0.1;
    let tg = &singular.trajectory;
    let (sing_ok, sing_measured) = match tg.ending {
        Ending::Singular { t_secs, det } => {
            let b = tg.b_rad.last().map_or(vec![0.0; 3], Clone::clone);
            let gap = b[1] - 0.5 * (b[0] + b[2]);
            (
                (t_secs - 2.9).abs() < 0.2 && gap.abs() < 0.02,
                format!(
                    "singular event at t = {} s (|det/det_0| = {}), α_2 − ½(α_1 + α_3) = {} rad",
                    fmt_num(t_secs),
                    fmt_num(det),
                    fmt_num(gap)
                ),
            )
        }
        e => (false, format!("run {} (no singular event)", e.kind())),
    };
    let figure = simkit::stacked_series(
        [
            (ts, "φ = −π/3: α_2 oscillates stably"),
            (tg, "φ = π/3: α_2 runs into the singularity"),
        ],
        &[1, 2, 3],
        &[1, 3],
        opts,
    );
    let claims = vec![
        claim(
            "stable-oscillates",
            "φ = −π/3: α_2 oscillates stably, its offset opposite to those of α_1 and α_3",
            format!(
                "run {}; last-cycle offsets α_1, α_2, α_3 = {} rad; α_2 half peak-to-peak {} rad",
                ts.ending.kind(),
                nums(&[m1, m2, m3]),
                fmt_num(amp2)
            ),
            stable_ok,
        ),
        claim(
            "singular-stops",
            "φ = π/3: α_2 converges toward a singularity near t = 2.9 s, stopping the simulation",
            sing_measured,
            sing_ok,
        ),
    ];
    let caption = format!(
        "Fig 10. Four links (R = 1), α_1 = 0.3 cos t + 0.4 and α_3 = 0.3 cos(t + φ) + 0.5 \
         commanded (dashed), passive α_2 (solid), kinematic model. Top: φ = −π/3, α_2 oscillates \
         about {} rad, opposite α_1 ({}) and α_3 ({}) ({}). Bottom: φ = π/3, the run stops at the \
         singular event ({}, {}). Chosen (the paper is silent): α_2(0) = {A2_INIT} rad, event \
         threshold |det/det_0| = 1e-3.",
        fmt_num(m2),
        fmt_num(m1),
        fmt_num(m3),
        simkit::verdict(stable_ok),
        tg.ending
            .time_secs()
            .map_or("none".into(), |t| format!("t = {} s", fmt_num(t))),
        simkit::verdict(sing_ok)
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4")
        .param("α_1", "0.3 cos t + 0.4")
        .param("α_3", "0.3 cos(t + φ) + 0.5, φ = −π/3 and π/3")
        .param("α_2(0)", format!("{A2_INIT} rad (chosen)"))
        .param("t_end", format!("{t_end} s"))
        .claims(claims)
        .data("fig10_stable.csv", simkit::trajectory_csv(ts))
        .data("fig10_singular.csv", simkit::trajectory_csv(tg)))
}
