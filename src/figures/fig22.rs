//! Fig 22: simulated amplitude and frequency sweeps of the 3-link robot at
//! tuned values (the paper: "the values of the frequencies and amplitudes
//! are different owing to parameter tuning"), shape-space loops only.

use super::simkit::{self, claim, nums};
use super::sweepfig;
use super::{fmt_num, DataFile, Env, FigureOutput, Options};
use snakephase::analysis::sweep::SweepPoint;
use snakephase::figure::Figure;

/// Amplitude sweep frequency (Hz) and frequency sweep amplitude (deg),
/// chosen where the unit-parameter model's lag is near a quarter period.
const AMP_SWEEP_HZ: f64 = 0.1;
const FREQ_SWEEP_DEG: f64 = 30.0;

/// Builds Fig 22 and checks the same trends as Figs 20 and 21 at the tuned
/// values: ρ increases with amplitude, decreases with frequency.
///
/// # Errors
/// Simulation failures.
pub(crate) fn build(_env: &Env, opts: &Options) -> anyhow::Result<FigureOutput> {
    let (cycles, spc) = if opts.quick {
        (80, 40)
    } else {
        (sweepfig::MAX_CYCLES, 200)
    };
    let amp_pts: Vec<SweepPoint> = [20.0f64, 30.0, 40.0, 50.0, 60.0, 70.0]
        .iter()
        .map(|a| SweepPoint {
            amplitude_rad: a.to_radians(),
            frequency_hz: AMP_SWEEP_HZ,
        })
        .collect();
    let freq_pts: Vec<SweepPoint> = [0.05, 0.1, 0.15, 0.2, 0.3]
        .iter()
        .map(|&f| SweepPoint {
            amplitude_rad: FREQ_SWEEP_DEG.to_radians(),
            frequency_hz: f,
        })
        .collect();
    let (ra, csv_a) = sweepfig::run(&amp_pts, cycles, spc)?;
    let (rf, csv_f) = sweepfig::run(&freq_pts, cycles, spc)?;
    let rho_a: Vec<f64> = ra.iter().map(|r| r.rho).collect();
    let rho_f: Vec<f64> = rf.iter().map(|r| r.rho).collect();
    let amp_ok = rho_a.windows(2).all(|w| w[1] > w[0]);
    let freq_ok = rho_f.windows(2).all(|w| w[1] < w[0]);
    let top = sweepfig::loops_panel(&ra, |p| format!("{:.0}°", p.amplitude_rad.to_degrees()))
        .title(format!(
            "Amplitude sweep at {AMP_SWEEP_HZ} Hz, 20° light to 70° dark"
        ))
        .at(0, 0);
    let bottom = sweepfig::loops_panel(&rf, |p| format!("{} Hz", p.frequency_hz))
        .title(format!(
            "Frequency sweep at {FREQ_SWEEP_DEG}°, 0.05 Hz light to 0.3 Hz dark"
        ))
        .at(1, 0);
    let (w, h) = opts.size((420, 512), (620, 1000));
    let figure = Figure::new(w, h)
        .grid(2, 1)
        .panel(top)
        .panel(bottom)
        .scale(opts.scale);
    let claims = vec![
        claim(
            "amplitude-sweep-turns",
            "Simulated amplitude sweep: the loops turn toward the α_1–α_2 diagonal as amplitude grows (as in Fig 20)",
            format!("ρ at 20°..70° = {} (increasing required)", nums(&rho_a)),
            amp_ok,
        ),
        claim(
            "frequency-sweep-turns",
            "Simulated frequency sweep: the loops turn away from the α_1–α_2 diagonal as frequency grows (as in Fig 21)",
            format!("ρ at 0.05..0.3 Hz = {} (decreasing required)", nums(&rho_f)),
            freq_ok,
        ),
    ];
    let gap = closing_gap(&ra).max(closing_gap(&rf));
    let why = if amp_ok {
        String::new()
    } else {
        format!(" {}", sweepfig::amplitude_trend_note(&ra, "20°", "70°"))
    };
    let caption = format!(
        "Fig 22. Simulated sweeps, three links, dynamic model of the physically scaled robot (link 0.2 m, fitted spring and damper), from rest, \
         each run to steady state (period-to-period change below 1e-5, at most {cycles} periods; the periods used and any unsettled or folded run are listed below), last period drawn. Top: A = 20°..70° at {AMP_SWEEP_HZ} Hz; \
         bottom: f = 0.05..0.3 Hz at {FREQ_SWEEP_DEG}° (values chosen: the paper's are not given). \
         Every drawn loop is a whole steady period: it closes to within {} rad. The large-amplitude \
         loops cross themselves, and at α_1 = ±A, where α_1 turns, they turn back sharply, which can look like an open end. \
         Amplitude trend {}; frequency trend {}.{why} Amplitude runs: {}. Frequency runs: {}.",
        fmt_num(gap),
        simkit::verdict(amp_ok),
        simkit::verdict(freq_ok),
        sweepfig::summary(&ra),
        sweepfig::summary(&rf)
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
            (
                "amplitude sweep".into(),
                format!("20..70° at {AMP_SWEEP_HZ} Hz (chosen)"),
            ),
            (
                "frequency sweep".into(),
                format!("0.05..0.3 Hz at {FREQ_SWEEP_DEG}° (chosen)"),
            ),
        ],
        claims,
        data: vec![
            DataFile {
                name: "fig22_amplitude.csv".into(),
                bytes: csv_a.into_bytes(),
            },
            DataFile {
                name: "fig22_frequency.csv".into(),
                bytes: csv_f.into_bytes(),
            },
        ],
    })
}

/// The largest distance (rad, max norm over the joints) between the first
/// and last sample of the drawn last period of the runs: 0 for a closed
/// loop.
fn closing_gap(runs: &[sweepfig::SweptRun]) -> f64 {
    runs.iter()
        .filter_map(|r| {
            let tr = r.result.trajectory.as_ref()?;
            let t_end = *tr.t_secs.last()?;
            let period = 1.0 / r.point.frequency_hz;
            let from = tr.t_secs.partition_point(|&t| t < t_end - period - 1e-9);
            let (a, b) = (tr.b_rad.get(from)?, tr.b_rad.last()?);
            Some(
                a.iter()
                    .zip(b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs())),
            )
        })
        .fold(0.0, f64::max)
}
