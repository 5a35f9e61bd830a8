//! Fig 13: the dynamic model (eq 15) of a 4-link robot driven only at α_1;
//! without springs the passive α_2, α_3 drift, with springs they oscillate.

use std::f64::consts::PI;

use anyhow::Context as _;

use super::simkit::{self as simkit, claim, nums, sinusoid};
use super::{Env, FigureOutput, Options};

/// Builds Fig 13 and checks: springs off → α_2's last-period offset drifts
/// beyond 0.3 rad; springs on → α_2, α_3 offsets within 0.05 rad of 0 and
/// amplitudes within 15% of α_1's 0.3 rad.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let t_end = 80.0;
    let dt = if opts.quick { 0.1 } else { 0.05 };
    let omega = 0.5;
    let period = 2.0 * PI / omega;
    let input = sinusoid(0.0, 0.3, omega, 0.0);
    let free = simkit::dynamic(
        simkit::unit_model(4, Some(vec![1.0, 0.0, 0.0]))?,
        input.clone(),
        &[0.0; 3],
        t_end,
        dt,
    )
    .context("fig13 run without springs")?;
    let sprung = simkit::dynamic(simkit::unit_model(4, None)?, input, &[0.0; 3], t_end, dt)
        .context("fig13 run with springs")?;
    let (tf, ts) = (&free.trajectory, &sprung.trajectory);
    let last =
        |tr, j| simkit::mean_amp(tr, j, t_end - period, t_end).unwrap_or((f64::NAN, f64::NAN));
    let (off2_free, amp2_free) = last(tf, 1);
    let (off3_free, _) = last(tf, 2);
    let s2 = last(ts, 1);
    let s3 = last(ts, 2);
    let drift_ok = off2_free.abs() > 0.3;
    let spring_ok = [s2, s3]
        .iter()
        .all(|(o, a)| o.abs() < 0.05 && (a - 0.3).abs() < 0.15 * 0.3);
    let figure = simkit::stacked_series(
        [
            (tf, "No springs on α_2, α_3: the passive joints drift"),
            (
                ts,
                "Springs k_2 = k_3 = 1: the passive joints oscillate about 0",
            ),
        ],
        &[1, 2, 3],
        &[1],
        opts,
    );
    let claims = vec![
        claim(
            "free-joints-drift",
            "Without springs the completely passive α_2 and α_3 drift away from the origin",
            format!(
                "last-period offsets α_2, α_3 = {} rad (|α_2| > 0.3 required); α_2 amplitude {} rad",
                nums(&[off2_free, off3_free]),
                nums(&[amp2_free])
            ),
            drift_ok,
        ),
        claim(
            "springs-hold-origin",
            "With stabilising springs α_2, α_3 oscillate about the origin with about α_1's amplitude and offset",
            format!(
                "last-period (offset, amplitude) α_2 = ({}), α_3 = ({}) rad; required |offset| < 0.05, amplitude within 15% of 0.3",
                nums(&[s2.0, s2.1]),
                nums(&[s3.0, s3.1])
            ),
            spring_ok,
        ),
    ];
    let caption = format!(
        "Fig 13. Dynamic model (eq 15), four links, R = 1, link and joint masses, inertia, \
         springs and dampers all 1 (the paper's values); α_1 = 0.3 cos 0.5t commanded (dashed), \
         from rest, 80 s. Top: springs removed from α_2, α_3 (k_2 = k_3 = 0): α_2 drifts to an \
         offset of {} rad ({}). Bottom: k_2 = k_3 = 1: α_2, α_3 oscillate with offsets {} rad and \
         amplitudes {} rad against α_1's 0 and 0.3 ({}). Chosen: the rest start b(0) = 0.",
        nums(&[off2_free]),
        simkit::verdict(drift_ok),
        nums(&[s2.0, s3.0]),
        nums(&[s2.1, s3.1]),
        simkit::verdict(spring_ok)
    );
    Ok(FigureOutput::new(figure, caption)
        .param("links", "4")
        .param("α_1", "0.3 cos 0.5t")
        .param("masses, J, k, d", "1 (k_2 = k_3 = 0 in the top run)")
        .param("b(0)", "0 from rest (chosen)")
        .param("t_end", "80 s")
        .claims(claims)
        .data("fig13_no_springs.csv", simkit::trajectory_csv(tf))
        .data("fig13_springs.csv", simkit::trajectory_csv(ts)))
}
