//! Fig 7: passive joints α_3, α_4, α_5 of a 6-link robot with α_1, α_2
//! commanded as in Fig 6 (φ = π/6): each passive joint moves "opposite" to
//! its predecessor (zig-zag offsets) with magnitudes decaying down the chain.

use std::f64::consts::PI;

use anyhow::Context as _;

use super::simkit::{self, claim, kinematic, nums, open, sinusoid};
use super::{DataFile, Env, FigureOutput, Options};
use snakephase::figure::Figure;

/// One input of the decay scan: α_1 = A_1 cos t + o,
/// α_2 = A_2 cos(t + φ) − o (amplitudes A rad, lead φ rad of α_2, offset o rad).
#[derive(Clone, Copy, Debug)]
struct ScanInput {
    a1: f64,
    a2: f64,
    phi: f64,
    offset: f64,
}

/// The scan grid: full 5 × 6 × 12 × 2 = 720 inputs (A_1 0.1–0.5, A_2
/// 0.1–0.6 rad, φ = kπ/6, offset 0.2 or 0.4 rad); quick 2 × 6 = 12.
fn scan_grid(quick: bool) -> Vec<ScanInput> {
    let (a1s, a2s, phis, offs): (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) = if quick {
        (
            vec![0.3],
            vec![0.2, 0.4],
            [-3, -1, 0, 1, 2, 3]
                .iter()
                .map(|k| f64::from(*k) * PI / 6.0)
                .collect(),
            vec![0.4],
        )
    } else {
        (
            (1..=5).map(|k| 0.1 * f64::from(k)).collect(),
            (1..=6).map(|k| 0.1 * f64::from(k)).collect(),
            (-5..=6).map(|k| f64::from(k) * PI / 6.0).collect(),
            vec![0.2, 0.4],
        )
    };
    let mut g = Vec::new();
    for &a1 in &a1s {
        for &a2 in &a2s {
            for &phi in &phis {
                for &offset in &offs {
                    g.push(ScanInput {
                        a1,
                        a2,
                        phi,
                        offset,
                    });
                }
            }
        }
    }
    g
}

/// Last-cycle swings (half peak-to-peak, rad) of α_3..α_5 for one scan
/// input, or `None` when the run fails (a singular configuration).
fn scan_swings(i: ScanInput, t_end: f64, dt: f64) -> Option<[f64; 3]> {
    let run = kinematic(
        6,
        (1, 2),
        open(
            sinusoid(i.offset, i.a1, 1.0, 0.0),
            sinusoid(-i.offset, i.a2, 1.0, i.phi),
        ),
        vec![i.offset, -i.offset, i.offset],
        t_end,
        dt,
    )
    .ok()?;
    let tr = &run.trajectory;
    if tr.t_secs.last().copied().unwrap_or(0.0) < t_end - 1e-6 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, j) in (2..5).enumerate() {
        out[k] = simkit::mean_amp(tr, j, t_end - 2.0 * PI, t_end)?.1;
    }
    Some(out)
}

/// The decay scan's counts: (inputs scanned, inputs that ran the full time
/// (the others stopped at a singular or locked configuration), strict decay
/// among them, those with A_2 ≥ 0.4 and φ in [π/6, π/3], strict decay
/// among those).
fn decay_scan(quick: bool) -> (usize, usize, usize, usize, usize) {
    use rayon::prelude::*;
    let (t_end, dt) = if quick { (30.0, 0.1) } else { (60.0, 0.05) };
    let grid = scan_grid(quick);
    let total = grid.len();
    let res: Vec<(ScanInput, [f64; 3])> = grid
        .into_par_iter()
        .filter_map(|i| scan_swings(i, t_end, dt).map(|s| (i, s)))
        .collect();
    let strict = |s: &[f64; 3]| s[0] > s[1] && s[1] > s[2];
    let window =
        |i: &ScanInput| i.a2 >= 0.4 - 1e-9 && i.phi >= PI / 6.0 - 1e-9 && i.phi <= PI / 3.0 + 1e-9;
    let n = res.len();
    let k = res.iter().filter(|(_, s)| strict(s)).count();
    let nw = res.iter().filter(|(i, _)| window(i)).count();
    let kw = res.iter().filter(|(i, s)| window(i) && strict(s)).count();
    (total, n, k, nw, kw)
}

/// Builds Fig 7 and checks the zig-zag offsets (signs +, −, + with
/// |offset| > 0.2 rad over the last cycle) and the decay of magnitudes
/// down the chain (checked as stated: monotone, and the weaker "the last
/// passive joint swings least").
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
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
            sinusoid(-0.4, 0.4, 1.0, PI / 6.0),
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
    let (total, n, k, nw, kw) = decay_scan(opts.quick);
    let scan = if opts.quick {
        "quick: A_1 = 0.3, A_2 ∈ {0.2, 0.4} rad, φ ∈ {−π/2, −π/6, 0, π/6, π/3, π/2}, offsets ±0.4 rad, 30 s each"
    } else {
        "A_1 0.1–0.5 rad, A_2 0.1–0.6 rad, α_2 leading by φ = kπ/6, offsets ±0.2 or ±0.4 rad, 60 s each"
    };
    let caption = format!(
        "Fig 7. Six links (R = 1), α_1 = 0.3 cos t + 0.4, α_2 = 0.4 cos(t + π/6) − 0.4 commanded \
         (dashed), passive α_3, α_4, α_5 (solid), kinematic model, 60 s. Over the last cycle the \
         passive offsets are {} rad (zig-zag: {}) and the swings {} rad. The paper: magnitudes \
         decay down the chain; strictly monotone decay {} at this input, and the last joint \
         swings least ({}). The decay is not generic: of a scan of {total} inputs ({scan}), {n} \
         ran the full time (the others stopped at a singular or locked configuration), and \
         among those strict decay α_3 > α_4 > α_5 holds in {k} ({:.0} %); where α_2's amplitude is at least 0.4 \
         rad and it leads α_1 by π/6 to π/3 it holds in {kw} of {nw}. Chosen (the paper is \
         silent): six links (three passive joints shown), α_2's amplitude 0.4 rad (the paper's \
         Fig 6 inputs with α_2 = 0.3 cos(t + π/6) − 0.4 give swings 0.82, 0.86, 0.59 rad: no \
         strict decay), passive joints start at 0.4, −0.4, 0.4 rad (a straight chain is \
         singular).",
        nums(&offs),
        simkit::verdict(zig),
        nums(&amps),
        simkit::verdict(monotone),
        simkit::verdict(last_least),
        100.0 * k as f64 / n.max(1) as f64,
    );
    Ok(FigureOutput {
        figure,
        caption,
        params: vec![
            ("links".into(), "6 (chosen: three passive joints)".into()),
            ("α_1".into(), "0.3 cos t + 0.4".into()),
            (
                "α_2".into(),
                "0.4 cos(t + π/6) − 0.4 (amplitude chosen)".into(),
            ),
            (
                "decay scan".into(),
                format!("{n} inputs, strict decay in {k}"),
            ),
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
