//! Fig 21 (simulation analogue): frequency sweep 0.2–1 Hz at 55° of a
//! 3-link dynamic robot; shape-space loops and workspace paths, Table 1's
//! frequency rows as CSV.

use super::simkit::{self, claim, nums};
use super::sweepfig;
use super::{DataFile, Env, FigureOutput, Options};
use snakephase::analysis::sweep::SweepPoint;
use snakephase::figure::{Figure, Layer};

/// Builds Fig 21 and checks the paper's statements: with rising frequency
/// the loops become anti-aligned with the α_1–α_2 diagonal (ρ decreases)
/// and the displacement per cycle drops; Table 1's lag (s) decreases.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let freqs = [0.2, 0.4, 0.6, 0.8, 1.0];
    let amp = 55f64.to_radians();
    let points: Vec<SweepPoint> = freqs
        .iter()
        .map(|&f| SweepPoint {
            amplitude_rad: amp,
            frequency_hz: f,
        })
        .collect();
    let (cycles, spc) = if opts.quick {
        (80, 40)
    } else {
        (sweepfig::MAX_CYCLES, 200)
    };
    let (runs, csv) = sweepfig::run(&points, cycles, spc)?;
    let rho: Vec<f64> = runs.iter().map(|r| r.rho).collect();
    let dpc: Vec<f64> = runs.iter().map(|r| r.displacement_per_cycle).collect();
    let lag: Vec<f64> = runs.iter().map(sweepfig::lag_secs).collect();
    let n = rho.len();
    let align_ok = rho.windows(2).all(|w| w[1] < w[0]);
    let disp_ok = dpc[n - 1] < 0.5 * dpc[0];
    let lag_ok = lag[1] < lag[0];
    let loops = sweepfig::loops_panel(&runs, |p| format!("{} Hz", p.frequency_hz))
        .title(sweepfig::folded_note(
            "Last period, 0.2 Hz light to 1 Hz dark",
            &runs,
        ))
        .at(0, 0);
    let mut paths = sweepfig::paths_panel(&runs, 0.3)
        .title("Workspace: link 1, last 10 periods, net motion along x")
        .at(1, 0);
    // Arrowheads along each path's net direction of travel (the wiggles
    // within a period run back and forth).
    for l in &mut paths.layers {
        if let Layer::Polyline(line) = l {
            *line = line.clone().net_arrows(3);
        }
    }
    let (w, h) = opts.size((512, 512), (900, 900));
    let figure = Figure::new(w, h)
        .grid(2, 1)
        .panel(loops)
        .panel(paths)
        .scale(opts.scale);
    let claims = vec![
        claim(
            "loops-turn-with-frequency",
            "As frequency increases the loops become more anti-aligned with the α_1–α_2 diagonal",
            format!(
                "ρ(α_1, α_2) at 0.2..1 Hz = {} (decreasing required)",
                nums(&rho)
            ),
            align_ok,
        ),
        claim(
            "anti-alignment-slower",
            "Anti-alignment produces markedly less displacement per cycle than alignment",
            format!(
                "displacement per steady cycle (the last period's) = {} m (1 Hz below half of 0.2 Hz required)",
                nums(&dpc)
            ),
            disp_ok,
        ),
        claim(
            "lag-falls-with-frequency",
            "Table 1: the phase shift (s) drops from 1.10 s at 0.2 Hz to 0.666 s at 0.4 Hz",
            format!(
                "simulated lag = {} s (0.4 Hz below 0.2 Hz required)",
                nums(&lag)
            ),
            lag_ok,
        ),
    ];
    let caption = format!(
        "Fig 21 (simulation analogue of the experiment). Three links, dynamic model of the physically scaled robot (link length \
         0.2 m; masses chosen; spring and damper fitted by `snakephase fit` to Table 1's seven phase shifts: the frequency rows are this figure's lag claim, the amplitude rows fig20's), α_1 = 55° cos 2πft from rest, f = 0.2..1 Hz, each run to steady state (period-to-period change below 1e-5, at most {cycles} periods; the periods used and any unsettled or folded run are listed below). \
         Top: last-period α_1–α_2 loops. Bottom: link-1 paths over the last 10 periods (steady state), offset \
         0.3 m apart, each path reoriented so its net displacement runs along +x (arrowheads: net direction of travel). Displacement per cycle is the last period's, on the settled orbit (from rest the start-up transient would count). Anti-alignment with frequency {}; displacement drop {}; lag {}. Table 1 \
         columns in fig21_table1.csv (m/s and m). {}",
        simkit::verdict(align_ok),
        simkit::verdict(disp_ok),
        simkit::verdict(lag_ok),
        sweepfig::summary(&runs)
    );
    Ok(FigureOutput {
        figure,
        caption,
        params: vec![
            (
                "links".into(),
                "3 (dynamic, link 0.2 m, fitted spring 0.01284 N·m/rad, damper 0.006733 N·m·s/rad)"
                    .into(),
            ),
            ("frequencies".into(), "0.2, 0.4, 0.6, 0.8, 1 Hz".into()),
            ("amplitude".into(), "55°".into()),
            (
                "periods per run".into(),
                format!("to steady state, at most {cycles}"),
            ),
        ],
        claims,
        data: vec![DataFile {
            name: "fig21_table1.csv".into(),
            bytes: csv.into_bytes(),
        }],
    })
}
