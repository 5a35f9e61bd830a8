//! Fig 6: a 4-link robot with α_1, α_2 commanded (eq 7); the relative phase
//! of the inputs decides whether the passive α_3 locks at ±π (α_2 lagging)
//! or oscillates (α_2 leading).

use std::f64::consts::PI;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, kinematic, open, sinusoid};
use super::{fmt_num, Env, FigureOutput, Options};
use snakephase::figure::{Anchor, Layer, Legend, Markers, Panel, Polyline, Rgba, TextLabel};
use snakephase::sim::{Ending, Trajectory};

/// α_3(0) (rad): the paper says only that α_3 "starts out very close to π".
const A3_INIT: f64 = 2.8;

/// Builds Fig 6 and checks: lag (φ = 4π/3) → α_3 within 0.01 rad of ±π
/// after 30 s or a lock event; lead (φ = π/6) → α_3 keeps oscillating
/// (half peak-to-peak > 0.5 rad over the last cycle, no event).
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let t_end = 40.0;
    let dt = if opts.quick { 0.05 } else { 0.01 };
    let run = |phi: f64| {
        kinematic(
            4,
            (1, 2),
            open(sinusoid(0.4, 0.3, 1.0, 0.0), sinusoid(-0.4, 0.3, 1.0, phi)),
            vec![A3_INIT],
            t_end,
            dt,
        )
    };
    let lag = run(4.0 * PI / 3.0).context("fig06 lag run")?;
    let lead = run(PI / 6.0).context("fig06 lead run")?;

    // Lag claim.
    let tl = &lag.trajectory;
    let worst_after_30 = tl
        .t_secs
        .iter()
        .zip(&tl.b_rad)
        .filter(|(t, _)| **t >= 30.0)
        .map(|(_, b)| PI - b[2].abs())
        .fold(0.0f64, f64::max);
    let last_gap = tl.b_rad.last().map_or(f64::NAN, |b| PI - b[2].abs());
    let (lag_ok, lag_measured) = match tl.ending {
        Ending::Locked { t_secs, joint } => (
            joint.number() == 3 && last_gap < 0.01,
            format!(
                "locked event on α_{} at t = {} s, |π − |α_3|| = {} rad there",
                joint.number(),
                fmt_num(t_secs),
                fmt_num(last_gap)
            ),
        ),
        e => {
            let reached = tl.t_secs.last().copied().unwrap_or(0.0) >= 30.0;
            (
                reached && worst_after_30 < 0.01,
                format!(
                    "run {}; max |π − |α_3|| after 30 s = {} rad",
                    e.kind(),
                    fmt_num(worst_after_30)
                ),
            )
        }
    };
    // Lead claim.
    let tr = &lead.trajectory;
    let period = 2.0 * PI;
    let (_, amp) = simkit::mean_amp(tr, 2, t_end - period, t_end).unwrap_or((0.0, 0.0));
    let lead_ok = tr.ending == Ending::Completed && amp > 0.5;
    let lead_measured = format!(
        "run {}; α_3 half peak-to-peak over the last cycle {} rad (> 0.5 required)",
        tr.ending.kind(),
        fmt_num(amp)
    );

    let top = mark_lock(
        simkit::joint_series(tl, &[1, 2, 3], &[1, 2])
            .title("α_2 lags α_1 (φ = 4π/3): α_3 locks at π"),
        tl,
        t_end,
    );
    let bottom = simkit::joint_series(tr, &[1, 2, 3], &[1, 2])
        .title("α_2 leads α_1 (φ = π/6): α_3 oscillates");
    let figure = simkit::stacked(top, bottom, opts);
    let claims = vec![
        claim(
            "lag-locks",
            "α_2 lagging α_1 (φ = 4π/3): α_3 moves to the stationary configuration ±π (within 0.01 rad after 30 s, or a lock event)",
            lag_measured,
            lag_ok,
        ),
        claim(
            "lead-oscillates",
            "α_2 leading α_1 (φ = π/6): α_3 oscillates",
            lead_measured,
            lead_ok,
        ),
    ];
    let caption = format!(
        "Fig 6. Four links (R = 1), α_1 = 0.3 cos t + 0.4 and α_2 = 0.3 cos(t + φ) − 0.4 commanded \
         (dashed), passive α_3 (solid), kinematic model (eq 7), 40 s. Top: φ = 4π/3 (α_2 lags): \
         α_3 is drawn to π (dashed line) and the run stops at the lock event ({}, red line and disc). Bottom: φ = π/6 (α_2 leads): \
         α_3 is first drawn toward π, then swings by {} rad. Chosen (the paper is silent): \
         α_3(0) = {A3_INIT} rad, lock tolerance 1e-3 rad. Claims: lag locks ({}), lead oscillates ({}).",
        tl.ending.kind(),
        fmt_num(amp),
        simkit::verdict(lag_ok),
        simkit::verdict(lead_ok)
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4")
        .param("α_1", "0.3 cos t + 0.4")
        .param("α_2", "0.3 cos(t + φ) − 0.4, φ = 4π/3 and π/6")
        .param("α_3(0)", format!("{A3_INIT} rad (chosen)"))
        .param("t_end", "40 s")
        .param("dt_out", format!("{dt} s"))
        .claims(claims)
        .data("fig06_lag.csv", simkit::trajectory_csv(tl))
        .data("fig06_lead.csv", simkit::trajectory_csv(tr)))
}

/// The lag panel with the reference line α = π (dashed grey) and, when the
/// run ended in a lock event, a vertical red line at the event time, s,
/// labelled with it, and a red disc on α_3 there. The legend sits at the
/// lower right, in the empty time after the event, clear of the π line.
fn mark_lock(p: Panel, tl: &Trajectory, t_end: f64) -> Panel {
    let pi = simkit::reference_line(0.0, t_end, PI, Rgba::rgb(90, 90, 90)).label("α = π");
    let p = p.layer(Layer::Polyline(pi)).legend(Legend::LowerRight);
    let (Ending::Locked { t_secs, .. }, Some(b)) = (tl.ending, tl.b_rad.last()) else {
        return p;
    };
    let lo = tl
        .b_rad
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let red = Rgba::PALETTE[3];
    let line = Polyline::new(vec![[t_secs, lo], [t_secs, PI]])
        .color(red)
        .width(1.4)
        .dash(5.0, 3.0);
    let label = TextLabel {
        pos: [t_secs + 0.015 * t_end, PI - 0.7],
        text: format!("lock, t = {t_secs:.2} s"),
        size: snakephase::figure::text::DEFAULT_FONT_EM,
        color: red,
        anchor: Anchor::Left,
    };
    let mut m = Markers::new(vec![[t_secs, b[2]]]);
    m.size = 10.0;
    m.color = red;
    p.layer(Layer::Polyline(line))
        .layer(Layer::Markers(m))
        .layer(Layer::Text(label))
}
