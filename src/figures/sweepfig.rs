//! Shared machinery of the sweep figures (Figs 20–22, Table 1): a 3-link
//! dynamic robot, physically scaled ([`fitted_model`]: link length 0.2 m,
//! the spring and damper fitted to Table 1's phase shifts), driven at
//! α_1 = A cos 2πft from rest,
//! one run per point, each to its steady state. The Table 1 columns come
//! from [`snakephase::analysis::sweep`] (its definitions of speed, displacement
//! and phase), and the drawn loops and paths are the same runs' kept
//! samples ([`snakephase::analysis::sweep::Sweep::keep_trajectory`]). The loop alignment is the correlation coefficient ρ
//! of (α_1, α_2) over the last period: ρ > 0 is alignment with the
//! α_1 = α_2 diagonal, ρ < 0 with the α_1 = −α_2 diagonal.

use anyhow::Context as _;

use snakephase::analysis::sweep::{self, PointStatus, Sweep, SweepPoint, SweepResult};
use snakephase::figure::Panel;
use snakephase::model::dynamics::SCALED_ROBOT;
use snakephase::plots::sweep::{sweep_panels, SweptRunPlot};
use snakephase::sim::integrator::Options as SimOptions;
use snakephase::sim::Trajectory;

/// One swept run: the library's metrics and its kept trajectory, ρ.
pub(crate) struct SweptRun {
    /// The point.
    pub(crate) point: SweepPoint,
    /// Speed, displacement, phase, status and periods (Table 1's columns).
    pub(crate) result: SweepResult,
    /// Correlation of α_1 and α_2 over the last period (loop alignment;
    /// NaN for a folded run).
    pub(crate) rho: f64,
    /// Displacement per input period at steady state (length unit; NaN
    /// when folded): the distance link 1 moves over the run's last period,
    /// when the passive joints have settled on their periodic orbit. (The
    /// run's net displacement from rest over its number of periods would
    /// include the start-up transient.)
    pub(crate) displacement_per_cycle: f64,
}

impl SweptRun {
    /// Whether the run folded (a passive joint reached ±π).
    #[must_use]
    pub(crate) fn folded(&self) -> bool {
        matches!(self.result.status, PointStatus::Folded { .. })
    }
}

/// Link length of the physical robot, m (Dear et al., IJRR 2020: three
/// links about 24 inches long in all): the scaled robot of `snakephase fit`.
pub(crate) const LINK_LENGTH_M: f64 = SCALED_ROBOT.link_length_m;
/// Link mass (kg), joint mass (kg) and link inertia (kg·m²) of the
/// physically scaled robot ([`SCALED_ROBOT`], the defaults of
/// `snakephase fit`).
pub(crate) const MASSES: (f64, f64, f64) = (
    SCALED_ROBOT.mass_link_kg,
    SCALED_ROBOT.mass_joint_kg,
    SCALED_ROBOT.inertia_kg_m2,
);
/// Spring (N·m/rad) and damper (N·m·s/rad) on every joint, fitted by
/// `snakephase fit` (defaults: Table 1's seven phase shifts; RMS residual
/// 0.2502 s, where the fit stops at a local minimum, at 0.012826 and
/// 0.006725, within 0.2 % of these; of its other starts one ends at a
/// second minimum, 0.2621 s at the spring's upper bound 1 N·m/rad).
pub(crate) const FITTED: (f64, f64) = (0.012_840, 0.006_733);

/// The physically scaled 3-link robot with the fitted spring and damper,
/// α_1 commanded.
///
/// # Errors
/// Model failures (none for these constants).
pub(crate) fn fitted_model() -> anyhow::Result<snakephase::model::dynamics::DynamicModel> {
    let snake = snakephase::model::Snake::new(3, LINK_LENGTH_M)?;
    let params = snakephase::model::dynamics::DynamicParams {
        mass_link_kg: MASSES.0,
        mass_joint_kg: MASSES.1,
        inertia_kg_m2: MASSES.2,
        spring_nm_per_rad: vec![FITTED.0; 2],
        damping_nms_per_rad: vec![FITTED.1; 2],
    };
    Ok(snakephase::model::dynamics::DynamicModel::new(
        snake,
        params,
        snakephase::model::Joint::new(1)?,
    )?)
}

/// Cap of periods per run in the full-size figures.
pub(crate) const MAX_CYCLES: usize = 400;

/// `title` with the frequencies of the folded runs (not drawn) named, e.g.
/// "…; folded: 0.6, 0.8 Hz".
#[must_use]
pub(crate) fn folded_note(title: &str, runs: &[SweptRun]) -> String {
    let folded: Vec<String> = runs
        .iter()
        .filter(|r| r.folded())
        .map(|r| r.point.frequency_hz.to_string())
        .collect();
    if folded.is_empty() {
        title.to_string()
    } else {
        format!("{title}; folded: {} Hz", folded.join(", "))
    }
}

/// Correlation of (α_1, α_2) over the last `samples` + 1 samples.
fn last_period_rho(tr: &Trajectory, samples: usize) -> f64 {
    let from = tr.len().saturating_sub(samples + 1);
    let a: Vec<[f64; 2]> = tr.b_rad[from..].iter().map(|b| [b[0], b[1]]).collect();
    let n = a.len().max(1) as f64;
    let (m0, m1) = (
        a.iter().map(|v| v[0]).sum::<f64>() / n,
        a.iter().map(|v| v[1]).sum::<f64>() / n,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for v in &a {
        let (dx, dy) = (v[0] - m0, v[1] - m1);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    sxy / (sxx * syy).sqrt().max(1e-300)
}

/// Runs every point (in parallel) to its steady state, at most
/// `max_cycles` input periods, keeping each run's samples; a folded run is
/// kept, marked as folded.
///
/// # Errors
/// Any run's failure other than a fold.
pub(crate) fn run(
    points: &[SweepPoint],
    max_cycles: usize,
    samples_per_cycle: usize,
) -> anyhow::Result<(Vec<SweptRun>, String)> {
    let model = fitted_model()?;
    let sw = Sweep {
        model,
        offset_rad: 0.0,
        steady_tol: sweep::STEADY_TOL,
        max_cycles,
        samples_per_cycle,
        options: SimOptions::default(),
        points: points.to_vec(),
        keep_trajectory: true,
    };
    let results = sweep::run(&sw, &|| {});
    let csv = sweep::csv_text(&sw.points, &results);
    let runs = points
        .iter()
        .zip(results)
        .map(|(&p, r)| {
            let result = r.with_context(|| format!("sweep point {p:?}"))?;
            let rho = result
                .trajectory
                .as_ref()
                .map_or(f64::NAN, |t| last_period_rho(t, samples_per_cycle));
            Ok(SweptRun {
                point: p,
                // The sweep's speed is the last period's displacement over
                // the period.
                displacement_per_cycle: result.mean_forward_speed / p.frequency_hz,
                result,
                rho,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((runs, csv))
}

/// The runs as the sweep panels draw them, each labelled by `label`.
fn plotted<'a>(
    runs: &'a [SweptRun],
    label: impl Fn(&SweepPoint) -> String,
) -> Vec<SweptRunPlot<'a>> {
    runs.iter()
        .map(|r| SweptRunPlot {
            point: r.point,
            trajectory: r.result.trajectory.as_ref(),
            label: label(&r.point),
        })
        .collect()
}

/// The shape-space panel: the last period of each run as a loop
/// ([`sweep_panels`]).
#[must_use]
pub(crate) fn loops_panel(runs: &[SweptRun], label: impl Fn(&SweepPoint) -> String) -> Panel {
    sweep_panels(&plotted(runs, label), 0.0).loops
}

/// The workspace panel: the last periods of each run's path of link 1, the
/// runs `gap` m apart ([`sweep_panels`]); folded runs are left out.
#[must_use]
pub(crate) fn paths_panel(runs: &[SweptRun], gap: f64) -> Panel {
    sweep_panels(&plotted(runs, |_| String::new()), gap).paths
}

/// Table 1's columns per run, with ρ, the displacement per steady cycle and
/// the run's whole displacement from rest, as text.
#[must_use]
pub(crate) fn summary(runs: &[SweptRun]) -> String {
    runs.iter()
        .map(|r| {
            let (a, f) = (r.point.amplitude_rad.to_degrees(), r.point.frequency_hz);
            if let PointStatus::Folded { t_secs } = r.result.status {
                return format!("{a:.0}°/{f} Hz: folded (α_2 reached ±π) at t = {t_secs:.1} s");
            }
            let settled = match r.result.status {
                PointStatus::Steady => "steady",
                _ => "NOT settled",
            };
            format!(
                "{a:.0}°/{f} Hz ({settled} after {} periods): v = {:.4} m/s, {:.4} m per steady cycle, {:.3} m from rest in all, lag = {:.3} s ({:.2} rad), ρ = {:.2}",
                r.result.periods,
                r.result.mean_forward_speed,
                r.displacement_per_cycle,
                r.result.net_displacement,
                lag_secs(r),
                r.result
                    .phase_shift_rad
                    .rem_euclid(2.0 * std::f64::consts::PI),
                r.rho
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Lag of α_2 behind α_1 (s), taken in [0, 2π) rad and divided by ω, so
/// that it is positive as in Table 1.
#[must_use]
pub(crate) fn lag_secs(r: &SweptRun) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * r.point.frequency_hz;
    r.result
        .phase_shift_rad
        .rem_euclid(2.0 * std::f64::consts::PI)
        / omega
}

/// Why an amplitude sweep's claims fail, from its runs: how the fitted
/// model's lag, loop alignment ρ and displacement per steady cycle move
/// from the first to the last amplitude (`first`, `last` name them), set
/// against Table 1's measured lags, and why a refit cannot help
/// ([`REFIT_CANNOT_REVERSE`]).
#[must_use]
pub(crate) fn amplitude_trend_note(runs: &[SweptRun], first: &str, last: &str) -> String {
    let ok: Vec<&SweptRun> = runs.iter().filter(|r| !r.folded()).collect();
    let (Some(a), Some(b)) = (ok.first(), ok.last()) else {
        return String::new();
    };
    let (la, lb) = (lag_secs(a), lag_secs(b));
    let moves = |x: f64, y: f64| if y > x { "rises" } else { "falls" };
    let f = a.point.frequency_hz;
    format!(
        "Why the amplitude trends fail: at {f} Hz the fitted model's lag of α_2 behind α_1 {} with amplitude \
         ({la:.3} s at {first} to {lb:.3} s at {last}), where the robot's fell (Table 1: 1.43 s at 30° to 0.740 s at 70° at 0.3 Hz); \
         so its loops turn the other way (ρ {:.2} at {first} to {:.2} at {last}) and its displacement per steady cycle {} \
         ({:.4} m to {:.4} m). {REFIT_CANNOT_REVERSE}",
        moves(la, lb),
        a.rho,
        b.rho,
        moves(a.displacement_per_cycle, b.displacement_per_cycle),
        a.displacement_per_cycle,
        b.displacement_per_cycle,
    )
}

/// Why refitting the spring and damper cannot rescue the amplitude trends:
/// the lag's trend with amplitude measured over the plausible range of
/// both (`sweep amplitude --amplitudes-deg 30,70` of the scaled robot on a
/// 4×4 grid; the test below re-measures the pairs it names).
pub(crate) const REFIT_CANNOT_REVERSE: &str = "No spring and damper reverse this: over springs \
    1e-3..1 N·m/rad and dampers 1e-3..1 N·m·s/rad (a 4×4 grid, 30° and 70° at 0.3 Hz), every \
    pair whose lag lies in the measured range rises with amplitude (1.21 s to 1.30 s at \
    k = d = 0.01, 1.24 s to 1.32 s at k = d = 0.1, 0.58 s to 0.75 s at k = 1, d = 0.1); the lag \
    falls only where it stays at 0 or half a period for every amplitude, and then by 0.005 s \
    at most: the trend is the model's, not the fit's.";

#[cfg(test)]
mod tests {
    use super::*;

    /// The pairs [`REFIT_CANNOT_REVERSE`] names, and the fitted one: the
    /// steady lag (s, in [0, T)) rises from 30° to 70° at 0.3 Hz.
    #[test]
    fn no_plausible_spring_and_damper_make_the_lag_fall_with_amplitude() {
        for (k, d) in [(0.01, 0.01), (0.1, 0.1), (1.0, 0.1), FITTED] {
            let mut model = fitted_model().unwrap();
            let mut params = model.params().clone();
            params.spring_nm_per_rad = vec![k; 2];
            params.damping_nms_per_rad = vec![d; 2];
            model = snakephase::model::dynamics::DynamicModel::new(
                *model.snake(),
                params,
                model.commanded(),
            )
            .unwrap();
            let sw = Sweep {
                model,
                offset_rad: 0.0,
                steady_tol: sweep::STEADY_TOL,
                max_cycles: 300,
                samples_per_cycle: 64,
                options: SimOptions::default(),
                points: [30f64, 70.0]
                    .iter()
                    .map(|a| SweepPoint {
                        amplitude_rad: a.to_radians(),
                        frequency_hz: 0.3,
                    })
                    .collect(),
                keep_trajectory: false,
            };
            let lag: Vec<f64> = sweep::run(&sw, &|| {})
                .into_iter()
                .map(|r| {
                    let r = r.unwrap();
                    assert_eq!(r.status, PointStatus::Steady, "k {k}, d {d}");
                    r.phase_shift_rad.rem_euclid(std::f64::consts::TAU)
                        / (std::f64::consts::TAU * 0.3)
                })
                .collect();
            assert!(
                (0.5..1.5).contains(&lag[0]) && lag[1] > lag[0] + 0.05,
                "k {k}, d {d}: lag {lag:?}"
            );
        }
    }
}
