//! Fig 7: passive joints α_3, α_4, α_5 of a 6-link robot with α_1, α_2
//! commanded as in Fig 6 (φ = π/6): each passive joint moves "opposite" to
//! its predecessor (zig-zag offsets) with magnitudes decaying down the chain.

use std::f64::consts::PI;

use anyhow::Context as _;

use super::simkit::{self, claim, kinematic, nums, open, sinusoid};
use super::{DataFile, Env, FigureOutput, Options};
use crate::figure::Figure;

/// Builds Fig 7 and checks the zig-zag offsets (signs +, −, + with
/// |offset| > 0.2 rad over the last cycle) and the decay of magnitudes
/// down the chain (checked as stated: monotone, and the weaker "the last
/// passive joint swings least").
///
/// # Errors
/// Simulation failures.
pub fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let t_end = 60.0;
    let dt = if opts.quick { 0.05 } else { 0.01 };
    // Six links: Fig 7 shows three passive joints α_3..α_5, so m = 6 (a
    // 5-link robot has only α_3, α_4; by the chained form its α_3, α_4 are
    // exactly those of the 6-link robot, tests/sim_kinematic_paper.rs).
    let run = kinematic(
        6,
        (1, 2),
        open(
            sinusoid(0.4, 0.3, 1.0, 0.0),
            sinusoid(-0.4, 0.3, 1.0, PI / 6.0),
        ),
        vec![0.4, -0.4, 0.4],
        t_end,
        dt,
    )
    .context("fig07 run")?;
    let tr = &run.trajectory;
    let stats: Vec<(f64, f64)> = (2..5)
        .map(|j| simkit::mean_amp(tr, j, t_end - 2.0 * PI, t_end).unwrap_or((0.0, 0.0)))
        .collect();
    let offs: Vec<f64> = stats.iter().map(|s| s.0).collect();
    let amps: Vec<f64> = stats.iter().map(|s| s.1).collect();
    let zig = offs[0] > 0.2 && offs[1] < -0.2 && offs[2] > 0.2;
    let monotone = amps[0] > amps[1] && amps[1] > amps[2];
    let last_least = amps[2] < amps[0] && amps[2] < amps[1] && offs[2].abs() < offs[1].abs();
    let claims = vec![
        claim(
            "offsets-alternate",
            "Each passive joint moves opposite to its predecessor: offsets alternate (α_3 > 0, α_4 < 0, α_5 > 0, |offset| > 0.2 rad)",
            format!("last-cycle offsets α_3..α_5 = {} rad", nums(&offs)),
            zig,
        ),
        claim(
            "magnitudes-decay",
            "Magnitudes decay going down the chain (strictly: |α_3| > |α_4| > |α_5| swings)",
            format!("last-cycle half peak-to-peak α_3..α_5 = {} rad", nums(&amps)),
            monotone,
        ),
        claim(
            "last-swings-least",
            "The last passive joint α_5 has the smallest swing and a smaller offset than α_4",
            format!("amplitudes {}; |offsets| {}", nums(&amps), nums(&offs.iter().map(|o| o.abs()).collect::<Vec<_>>())),
            last_least,
        ),
    ];
    let panel = simkit::joint_series(tr, &[1, 2, 3, 4, 5], &[1, 2])
        .title("Six links, α_1, α_2 commanded (φ = π/6)");
    let (w, h) = opts.size((640, 360), (1000, 460));
    let figure = Figure::new(w, h).panel(panel).scale(opts.scale);
    let caption = format!(
        "Fig 7. Six links (R = 1), α_1 = 0.3 cos t + 0.4, α_2 = 0.3 cos(t + π/6) − 0.4 commanded \
         (dashed), passive α_3, α_4, α_5 (solid), kinematic model, 60 s. Over the last cycle the \
         passive offsets are {} rad (zig-zag: {}) and the swings {} rad. The paper: magnitudes \
         decay down the chain; strictly monotone decay {} here (α_4 swings slightly more than \
         α_3), while the last joint swings least ({}). Chosen (the paper is silent): six links \
         (three passive joints shown), passive joints start at 0.4, −0.4, 0.4 rad (a straight \
         chain is singular).",
        nums(&offs),
        simkit::verdict(zig),
        nums(&amps),
        simkit::verdict(monotone),
        simkit::verdict(last_least)
    );
    Ok(FigureOutput {
        figure,
        caption,
        params: vec![
            ("links".into(), "6 (chosen: three passive joints)".into()),
            ("α_1".into(), "0.3 cos t + 0.4".into()),
            ("α_2".into(), "0.3 cos(t + π/6) − 0.4".into()),
            ("α_3..α_5 (0)".into(), "0.4, −0.4, 0.4 rad (chosen)".into()),
            ("t_end".into(), "60 s".into()),
        ],
        claims,
        data: vec![DataFile {
            name: "fig07.csv".into(),
            bytes: simkit::trajectory_csv(tr),
        }],
    })
}
