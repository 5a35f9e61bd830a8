//! Fig 11: the shaping controller of eq 14 on a 4-link robot (α_1 open
//! loop, α_3 shaping the passive α_2): time series, α_1–α_2 loops and the
//! fiber (workspace) trajectory.

use std::f64::consts::PI;
use std::sync::Arc;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, kinematic, nums, sinusoid};
use super::{Env, FigureOutput, Options};
use snakephase::figure::{Figure, Rgba};
use snakephase::gait::shaping::Shaping;
use snakephase::sim::kinematic::CommandInput;

/// Controller parameters (chosen; the paper gives none): a_d, φ_2, k_p.
const A_D: f64 = 0.0;
const PHI2: f64 = PI / 6.0;
const K_P: f64 = 0.3;
const CYCLES: usize = 4;

/// Builds Fig 11 and checks: α_2's offset decreases every cycle, and the
/// rotation per cycle goes from negative (< −0.1 rad) to about zero
/// (|Δθ| < 0.03 rad in the last cycle).
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let period = 2.0 * PI;
    let t_end = CYCLES as f64 * period;
    let dt = if opts.quick { 0.02 } else { 0.01 };
    let a1 = sinusoid(0.4, 0.3, 1.0, 0.0);
    let law = Shaping::eq14(a1.clone(), A_D, PHI2, K_P)?;
    let inputs = [
        CommandInput::Open(a1),
        CommandInput::Feedback(Arc::new(law)),
    ];
    let run = kinematic(4, (1, 3), inputs, vec![-0.4], t_end, dt).context("fig11 run")?;
    let tr = &run.trajectory;
    let theta_at = |t: f64| {
        let k = tr
            .t_secs
            .partition_point(|&s| s < t - 1e-9)
            .min(tr.len() - 1);
        tr.g_world[k][2]
    };
    let mut offs = Vec::new();
    let mut dth = Vec::new();
    for c in 0..CYCLES {
        let (t0, t1) = (c as f64 * period, (c + 1) as f64 * period);
        offs.push(simkit::mean_amp(tr, 1, t0, t1).map_or(0.0, |s| s.0));
        dth.push(theta_at(t1) - theta_at(t0));
    }
    let decreasing = tr.ending == snakephase::sim::Ending::Completed
        && offs.windows(2).all(|w| w[1] < w[0] - 0.02);
    let rot_ok = dth[0] < -0.1 && dth[CYCLES - 1].abs() < 0.03;

    let series = simkit::joint_series(tr, &[1, 2, 3], &[1, 3])
        .title("α_3 shapes α_2 (eq 14)")
        .at(0, 0);
    let loops = simkit::loops_panel(tr, 1, 2, 2 * CYCLES)
        .title("α_1–α_2: orange early, blue late")
        .at(0, 1)
        .span(2, 1);
    let fiber = simkit::workspace_panel(tr, Rgba::PALETTE[2])
        .title("Fiber trajectory of link 1")
        .at(1, 0);
    let (w, h) = opts.size((640, 480), (1100, 760));
    let figure = Figure::new(w, h)
        .grid(2, 2)
        .panel(series)
        .panel(loops)
        .panel(fiber)
        .scale(opts.scale);
    let claims = vec![
        claim(
            "offset-shifts-down",
            "The controller shifts α_2's offset downward over time (away from α_1 and α_3)",
            format!(
                "per-cycle α_2 offsets {} rad (each must drop by > 0.02)",
                nums(&offs)
            ),
            decreasing,
        ),
        claim(
            "turning-rises-to-zero",
            "The reorientation per cycle increases from negative to zero (Fig 4's dA_θ)",
            format!(
                "Δθ per cycle {} rad (first < −0.1, last within ±0.03)",
                nums(&dth)
            ),
            rot_ok,
        ),
    ];
    let caption = format!(
        "Fig 11. Four links (R = 1), α_1 = 0.3 cos t + 0.4 open loop, α_3 by the shaping law of \
         eq 14, α_3 = α_1(t − 2φ_2) + k_p(½(α_1 − α_2) − a_d), passive α_2 from −0.4 rad; {CYCLES} \
         cycles. Top left: joints (commanded dashed). Right: α_1–α_2 loops drifting from near the \
         α_1 axis toward the α_1 = −α_2 line. Bottom left: link 1's path. α_2's offset per cycle \
         {} rad ({}); rotation per cycle {} rad, negative to about zero ({}). Chosen (the paper \
         gives none): a_d = {A_D}, φ_2 = π/6, k_p = {K_P}, α_2(0) = −0.4.",
        nums(&offs),
        simkit::verdict(decreasing),
        nums(&dth),
        simkit::verdict(rot_ok)
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4")
        .param("α_1", "0.3 cos t + 0.4")
        .param("law", "eq 14")
        .param("a_d, φ_2, k_p", format!("{A_D}, π/6, {K_P} (chosen)"))
        .param("α_2(0)", "−0.4 rad (chosen)")
        .param("cycles", CYCLES.to_string())
        .claims(claims)
        .data("fig11.csv", simkit::trajectory_csv(tr)))
}
