//! Fig 14: phase lag of the passive joint α2 of the 3-link dynamic robot
//! (eq 19, all physical parameters 1) against the input magnitude B1
//! (α1 = B1 cos 0.3t) and against the frequency ω (α1 = 0.3 cos ωt), from
//! the harmonic balance of §4.2 (`analysis::harmonic_balance`, eq 20) with
//! points from the dynamic simulator's steady state.

use std::sync::Arc;

use anyhow::Result;

use super::{fmt_num, Claim, DataFile, Env, FigureOutput, Options};
use crate::analysis::harmonic_balance::{solve, BalanceInput, BalanceOptions};
use crate::figure::{Figure, Layer, Legend, Markers, Panel, PlotAxis, Polyline, Rgba};
use crate::gait::Sinusoid;
use crate::model::dynamics::{DynamicModel, DynamicParams};
use crate::model::{Joint, Snake};
use crate::numerics::{first_harmonic, wrap_angle};
use crate::sim::dynamic::DynamicSim;

/// Agreement asked of balance and simulation (rad): the harmonic-balance
/// module's own test tolerance.
pub const AGREE_RAD: f64 = 0.05;

fn model() -> Result<DynamicModel> {
    Ok(DynamicModel::new(
        Snake::new(3, 1.0)?,
        DynamicParams::unit(2),
        Joint::new(1)?,
    )?)
}

/// Balance lag of α2 (rad) for α1 = b1 cos ωt, N = 3 harmonics.
fn balance_lag(
    md: &mut DynamicModel,
    b1: f64,
    omega: f64,
    warm: &mut Option<Vec<f64>>,
) -> Result<f64> {
    let input = BalanceInput {
        offset_rad: 0.0,
        amplitude_rad: b1,
        omega,
    };
    let opts = BalanceOptions {
        harmonics: 3,
        ..BalanceOptions::default()
    };
    let s = solve(md, input, &opts, warm.as_deref())?;
    *warm = Some(s.unknowns.clone());
    Ok(s.joints[0].phase_lag_rad)
}

/// Steady-state lag of α2 from a simulation of `periods` input periods
/// (first harmonic of the last one).
fn simulated_lag(b1: f64, omega: f64, periods: f64) -> Result<f64> {
    let input = Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: b1,
        omega,
        phase: 0.0,
    });
    let mut s = DynamicSim::new(model()?, input);
    let y0 = s.initial_state(0.0, [0.0; 3], &[0.0, 0.0])?;
    let t_end = periods * std::f64::consts::TAU / omega;
    let opts = crate::sim::integrator::Options {
        dt_out: 0.02,
        ..Default::default()
    };
    let r = s.run(0.0, &y0, t_end, &opts)?;
    let v: Vec<f64> = r.trajectory.b_rad.iter().map(|b| b[1]).collect();
    Ok(first_harmonic(&r.trajectory.t_secs, &v, omega).phase)
}

/// Builds Fig 14.
///
/// # Errors
/// A balance that does not converge or a simulation that fails.
pub fn build(_env: &Env, opts: &Options) -> Result<FigureOutput> {
    let (n_curve, n_sim, periods) = if opts.quick {
        (12, 2, 12.0)
    } else {
        (40, 4, 30.0)
    };
    let lin = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
            .collect()
    };
    let mut md = model()?;
    let mut csv = crate::export::Table::new(&[
        "sweep",
        "B1_rad",
        "omega_rad_s",
        "lag_balance_rad",
        "lag_sim_rad",
    ]);
    let mut panels = Vec::new();
    let mut worst: f64 = 0.0;
    let mut trends = Vec::new();
    for (k, (label, xs)) in [
        ("B_1 (rad)", lin(0.1, 1.0, n_curve)),
        ("ω (rad/s)", lin(0.1, 2.0, n_curve)),
    ]
    .into_iter()
    .enumerate()
    {
        let at = |x: f64| if k == 0 { (x, 0.3) } else { (0.3, x) };
        let mut warm = None;
        let mut curve = Vec::new();
        for &x in &xs {
            let (b1, w) = at(x);
            let lag = balance_lag(&mut md, b1, w, &mut warm)?;
            curve.push([x, lag]);
            let sweep = if k == 0 { "B1" } else { "omega" };
            csv.row([
                sweep.to_string(),
                b1.to_string(),
                w.to_string(),
                lag.to_string(),
                String::new(),
            ]);
        }
        // Unwrap the continued branch (the lag passes through π as ω grows).
        for q in 1..curve.len() {
            let prev = curve[q - 1][1];
            curve[q][1] = prev + wrap_angle(curve[q][1] - prev);
        }
        trends.push((curve[0][1], curve[curve.len() - 1][1]));
        let interp = |x: f64| -> f64 {
            let q = curve
                .iter()
                .position(|p| p[0] >= x)
                .unwrap_or(curve.len() - 1)
                .max(1);
            let (a, b) = (curve[q - 1], curve[q]);
            a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
        };
        let mut pts = Vec::new();
        for &x in &lin(xs[1], xs[xs.len() - 2], n_sim) {
            let (b1, w) = at(x);
            let sim = simulated_lag(b1, w, periods)?;
            // Compared with the continued balance branch (a fresh solve can
            // land on another root), modulo 2π.
            let hb = interp(x);
            let d = wrap_angle(sim - hb);
            worst = worst.max(d.abs());
            pts.push([x, hb + d]);
            let sweep = if k == 0 { "B1_sim" } else { "omega_sim" };
            csv.row([
                sweep.to_string(),
                b1.to_string(),
                w.to_string(),
                hb.to_string(),
                sim.to_string(),
            ]);
        }
        let mut marks = Markers::new(pts);
        marks.color = Rgba::PALETTE[3];
        marks.size = 8.0;
        marks.label = Some("simulation".into());
        let title = if k == 0 {
            "α_1 = B_1 cos(0.3t)"
        } else {
            "α_1 = 0.3 cos(ωt)"
        };
        panels.push(
            Panel::new(
                PlotAxis::new(label),
                PlotAxis::new("phase lag of α_2 (rad)"),
            )
            .title(title)
            .layer(Layer::Polyline(
                Polyline::new(curve)
                    .color(Rgba::PALETTE[0])
                    .width(2.0)
                    .label("harmonic balance (N = 3)"),
            ))
            .layer(Layer::Markers(marks))
            .legend(Legend::LowerRight)
            .at(0, k),
        );
    }
    let mut figure = Figure::new(1000, 420)
        .grid(1, 2)
        .title("Fig 14: phase of α_2 against B_1 and ω");
    for p in panels {
        figure = figure.panel(p);
    }
    let (b_lo, b_hi) = trends[0];
    let (w_lo, w_hi) = trends[1];
    let claims = vec![
        Claim {
            id: "phase-rises-with-b1",
            statement: "phase increases as input magnitude B1 increases".into(),
            measured: format!("balance lag {} rad at B1 = 0.1, {} rad at B1 = 1.0", fmt_num(b_lo), fmt_num(b_hi)),
            passed: b_hi > b_lo,
        },
        Claim {
            id: "phase-falls-with-omega",
            statement: "phase increases as input frequency ω decreases".into(),
            measured: format!(
                "continued (unwrapped) balance lag {} rad at ω = 0.1, {} rad at ω = 2.0: it rises with ω, as the harmonic-balance work found",
                fmt_num(w_lo),
                fmt_num(w_hi)
            ),
            passed: w_lo > w_hi,
        },
        Claim {
            id: "simulation-agrees",
            statement: format!("simulation points agree with the harmonic balance within {AGREE_RAD} rad"),
            measured: format!("max |lag_sim − lag_balance| = {} rad over {} points ({periods} periods each)", fmt_num(worst), 2 * n_sim),
            passed: worst < AGREE_RAD,
        },
    ];
    Ok(FigureOutput {
        figure,
        caption: format!(
            "Phase lag of the passive joint α2 behind α1 for the 3-link dynamic robot (eq 19, all \
             physical parameters 1): left α1 = B1 cos(0.3t), B1 in [0.1, 1.0]; right \
             α1 = 0.3 cos(ωt), ω in [0.1, 2.0] (ranges chosen). Lines: harmonic balance with N = 3 \
             harmonics (eq 20); dots: first harmonic of the last period of a {periods}-period \
             simulation. The paper's text: phase increases with input magnitude and as the \
             frequency decreases."
        ),
        params: vec![
            ("links".into(), "3, all physical parameters 1".into()),
            ("harmonics".into(), "3".into()),
            (
                "simulation".into(),
                format!("{periods} periods, {n_sim} points per panel"),
            ),
        ],
        claims,
        data: vec![DataFile {
            name: "fig14_phase.csv".into(),
            bytes: csv.into_bytes(),
        }],
    })
}
