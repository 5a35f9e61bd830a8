//! Shared machinery of the sweep figures (Figs 20–22, Table 1): a 3-link
//! dynamic robot (all parameters 1) driven at α_1 = A cos 2πft from rest,
//! one run per point. The Table 1 columns come from
//! [`crate::analysis::sweep`] (its definitions of speed, displacement and
//! phase); the drawn loops and paths come from the same runs repeated here
//! with dense output. The loop alignment is the correlation coefficient ρ
//! of (α_1, α_2) over the last period: ρ > 0 is alignment with the
//! α_1 = α_2 diagonal, ρ < 0 with the α_1 = −α_2 diagonal.

use anyhow::Context as _;
use rayon::prelude::*;

use super::simkit;
use crate::analysis::sweep::{self, Sweep, SweepPoint, SweepResult};
use crate::figure::{Layer, Legend, Panel, PlotAxis, Polyline, Rgba};
use crate::sim::integrator::Options as SimOptions;
use crate::sim::Trajectory;

/// One swept run: the library's metrics, the drawn trajectory, ρ.
pub struct SweptRun {
    /// The point.
    pub point: SweepPoint,
    /// Speed, displacement and phase (Table 1's columns).
    pub result: SweepResult,
    /// Dense trajectory of the same run.
    pub trajectory: Trajectory,
    /// Correlation of α_1 and α_2 over the last period (loop alignment).
    pub rho: f64,
    /// Net displacement per input period (R).
    pub displacement_per_cycle: f64,
}

/// Runs every point (in parallel) for `cycles` input periods.
///
/// # Errors
/// Any run's failure.
pub fn run(
    points: &[SweepPoint],
    cycles: f64,
    samples_per_cycle: usize,
) -> anyhow::Result<(Vec<SweptRun>, String)> {
    let model = simkit::unit_model(3, None)?;
    let sw = Sweep {
        model: model.clone(),
        offset_rad: 0.0,
        cycles,
        samples_per_cycle,
        options: SimOptions::default(),
        points: points.to_vec(),
        keep_trajectory: false,
    };
    let results = sweep::run(&sw, false);
    let csv = sweep::csv_text(&sw.points, &results);
    let runs: Vec<anyhow::Result<SweptRun>> = points
        .par_iter()
        .zip(results)
        .map(|(&p, r)| {
            let result = r.with_context(|| format!("sweep point {p:?}"))?;
            let omega = 2.0 * std::f64::consts::PI * p.frequency_hz;
            let period = 1.0 / p.frequency_hz;
            let t_end = cycles * period;
            let run = simkit::dynamic(
                model.clone(),
                simkit::sinusoid(0.0, p.amplitude_rad, omega, 0.0),
                &[0.0; 2],
                t_end,
                period / samples_per_cycle as f64,
            )?;
            let tr = run.trajectory;
            let from = tr.t_secs.partition_point(|&t| t < t_end - period - 1e-9);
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
            let rho = sxy / (sxx * syy).sqrt().max(1e-300);
            Ok(SweptRun {
                point: p,
                displacement_per_cycle: result.net_displacement / cycles,
                result,
                trajectory: tr,
                rho,
            })
        })
        .collect();
    Ok((runs.into_iter().collect::<anyhow::Result<Vec<_>>>()?, csv))
}

/// Colour of run `k` of `n`: light to dark along viridis-like blues.
fn shade(k: usize, n: usize) -> Rgba {
    let f = if n > 1 {
        k as f32 / (n - 1) as f32
    } else {
        1.0
    };
    Rgba::PALETTE[1].mix(Rgba::PALETTE[0], f)
}

/// The shape-space panel: the last period of each run as a loop.
#[must_use]
pub fn loops_panel(runs: &[SweptRun], label: impl Fn(&SweepPoint) -> String) -> Panel {
    let mut p = Panel::new(PlotAxis::new("α_1 (rad)"), PlotAxis::new("α_2 (rad)")).equal_aspect();
    let n = runs.len();
    for (k, r) in runs.iter().enumerate() {
        let tr = &r.trajectory;
        let t_end = tr.t_secs.last().copied().unwrap_or(0.0);
        let from = tr
            .t_secs
            .partition_point(|&t| t < t_end - 1.0 / r.point.frequency_hz - 1e-9);
        let pts: Vec<[f64; 2]> = tr.b_rad[from..].iter().map(|b| [b[0], b[1]]).collect();
        p = p.layer(Layer::Polyline(
            Polyline::new(pts)
                .color(shade(k, n))
                .width(1.8)
                .arrows(1)
                .label(label(&r.point)),
        ));
    }
    p.legend(Legend::UpperLeft)
}

/// The workspace panel: each run's path of link 1, started at (0, k·gap)
/// with the initial heading along x (the paper places them "at regular
/// intervals" and reorients them).
#[must_use]
pub fn paths_panel(runs: &[SweptRun], gap: f64) -> Panel {
    // Not equal-aspect: the offset runs span far more y than x, and an
    // equal-aspect panel became a narrow strip with colliding x tick labels.
    let mut p = Panel::new(PlotAxis::new("x (R)"), PlotAxis::new("y (R), runs offset"));
    let n = runs.len();
    for (k, r) in runs.iter().enumerate() {
        let tr = &r.trajectory;
        let g0 = tr.g_world[0];
        let pts: Vec<[f64; 2]> = tr
            .g_world
            .iter()
            .map(|g| {
                let rel = crate::sim::relative(g0, *g);
                [rel[0], rel[1] + gap * k as f64]
            })
            .collect();
        p = p.layer(Layer::Polyline(
            Polyline::new(pts)
                .color(shade(k, n))
                .width(1.6)
                .start_marker(),
        ));
    }
    p
}

/// Table 1's columns per run, with ρ and displacement per cycle, as text.
#[must_use]
pub fn summary(runs: &[SweptRun]) -> String {
    runs.iter()
        .map(|r| {
            format!(
                "{:.0}°/{} Hz: v = {:.3} R/s, d = {:.2} R, lag = {:.3} s ({:.2} rad), ρ = {:.2}",
                r.point.amplitude_rad.to_degrees(),
                r.point.frequency_hz,
                r.result.mean_forward_speed,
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
pub fn lag_secs(r: &SweptRun) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * r.point.frequency_hz;
    r.result
        .phase_shift_rad
        .rem_euclid(2.0 * std::f64::consts::PI)
        / omega
}
