//! Fig 20 (simulation analogue): amplitude sweep 20°–70° at 0.3 Hz of a
//! 3-link dynamic robot; shape-space loops and workspace paths, Table 1's
//! amplitude rows as CSV.

use super::simkit::{self, claim, nums};
use super::sweepfig;
use super::{DataFile, Env, FigureOutput, Options};
use snakephase::analysis::sweep::SweepPoint;
use snakephase::figure::Figure;

/// Builds Fig 20 and checks the paper's statements: the loops turn from the
/// −α_1–α_2 diagonal toward the α_1–α_2 diagonal as the amplitude grows
/// (ρ increases, negative at 20°, positive at 70°), and displacement per
/// cycle increases with amplitude.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let amps = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0];
    let f = 0.3;
    let points: Vec<SweepPoint> = amps
        .iter()
        .map(|a: &f64| SweepPoint {
            amplitude_rad: a.to_radians(),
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
    // Lag of α_2 behind α_1 in [0, 2π) rad, in seconds (Table 1's unit).
    let lag: Vec<f64> = runs.iter().map(sweepfig::lag_secs).collect();
    let n = rho.len();
    let align_ok = rho.windows(2).all(|w| w[1] > w[0]) && rho[0] < 0.0 && rho[n - 1] > 0.0;
    let disp_ok = dpc.windows(2).all(|w| w[1] > w[0]);
    let lag_ok = lag.windows(2).all(|w| w[1] < w[0]);
    let loops = sweepfig::loops_panel(&runs, |p| format!("{:.0}°", p.amplitude_rad.to_degrees()))
        .title("Shape space: last period, 20° light to 70° dark")
        .at(0, 0);
    let paths = sweepfig::paths_panel(&runs, 0.3)
        .title("Workspace: link 1, last 10 periods, net motion along x")
        .at(1, 0);
    let (w, h) = opts.size((512, 512), (900, 900));
    let figure = Figure::new(w, h)
        .grid(2, 1)
        .panel(loops)
        .panel(paths)
        .scale(opts.scale);
    let claims = vec![
        claim(
            "loops-turn-with-amplitude",
            "As amplitude grows the loops move from alignment with the −α_1–α_2 diagonal to the α_1–α_2 diagonal",
            format!("ρ(α_1, α_2) at 20°..70° = {} (increasing, < 0 at 20°, > 0 at 70° required)", nums(&rho)),
            align_ok,
        ),
        claim(
            "displacement-grows",
            "Larger amplitudes give a higher displacement per cycle",
            format!(
                "displacement per steady cycle (the last period's) = {} m (increasing required)",
                nums(&dpc)
            ),
            disp_ok,
        ),
        claim(
            "lag-falls-with-amplitude",
            "Table 1: the phase shift (s) decreases with amplitude (1.43 s at 30° to 0.740 s at 70°)",
            format!("simulated lag = {} s (decreasing required)", nums(&lag)),
            lag_ok,
        ),
    ];
    let why = if align_ok && disp_ok && lag_ok {
        String::new()
    } else {
        format!(" {}", sweepfig::amplitude_trend_note(&runs, "20°", "70°"))
    };
    let caption = format!(
        "Fig 20 (simulation analogue of the experiment). Three links, dynamic model of the physically scaled robot (link length \
         0.2 m; masses chosen; spring and damper fitted by `snakephase fit` to Table 1's seven phase shifts: the amplitude rows are this figure's lag claim, the frequency rows fig21's), α_1 = A cos(2π·0.3 t) from rest, A = 20°..70°, each run to steady state (period-to-period change below 1e-5, at most {cycles} periods; the periods used and any unsettled or folded run are listed below). \
         Top: last-period α_1–α_2 loops. Bottom: link-1 paths over the last 10 periods (steady state), offset \
         0.3 m apart, each path reoriented so its net displacement runs along +x. Displacement per cycle is the last period's, on the settled orbit (from rest the start-up transient would count). Loop alignment {}; displacement per cycle {}; lag {}.{why} Table 1 columns in \
         fig20_table1.csv (m/s and m instead of cm/s and cm). {}",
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
            ("amplitudes".into(), "20, 30, 40, 50, 60, 70°".into()),
            ("frequency".into(), "0.3 Hz".into()),
            (
                "periods per run".into(),
                format!("to steady state, at most {cycles}"),
            ),
        ],
        claims,
        data: vec![DataFile {
            name: "fig20_table1.csv".into(),
            bytes: csv.into_bytes(),
        }],
    })
}
