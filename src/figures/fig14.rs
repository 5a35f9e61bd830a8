//! Fig 14: phase lag of the passive joint α2 of the 3-link dynamic robot
//! (eq 19, all physical parameters 1) against the input magnitude B1
//! (α1 = B1 cos 0.3t) and against the frequency ω (α1 = 0.3 cos ωt).
//!
//! The curve is the harmonic balance of §4.2 (eq 20) with N chosen per
//! point by convergence (N = 3 where it agrees with N = 7 to 1e-3 rad,
//! else N = 7), each point's stability from the Floquet multipliers of
//! the periodic orbit it seeds ([`snakephase::analysis::orbit::shoot`]); the
//! points are the stable periodic orbits (true steady states) found by
//! shooting from the balance solution and from a simulated end state.
//! Lag convention: lag = wrap(φ_2 − φ_1) ((−π, π], continued along each
//! branch), positive = α2 later; the paper's wording is checked under lag
//! and under lead = 2π − lag.

use std::sync::Arc;

use anyhow::Result;

use super::{fmt_num, Claim, DataFile, Env, FigureOutput, Options};
use snakephase::analysis::harmonic_balance::{
    solve, BalanceInput, BalanceOptions, BalanceSolution,
};
use snakephase::analysis::orbit::{
    find_orbits, shoot, start_from_balance, steady_state, Orbit, OrbitProblem, ShootOptions,
    SteadyOptions,
};
use snakephase::figure::{
    Anchor, Figure, Layer, Legend, MarkerShape, Markers, Panel, PlotAxis, Polyline, Rgba, TextLabel,
};
use snakephase::gait::Sinusoid;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};
use snakephase::numerics::wrap_angle;
use snakephase::plots::balance::branch_layers;

/// Agreement asked of the stable balance branch and the steady states
/// found by shooting (rad).
pub(crate) const AGREE_RAD: f64 = 1e-3;

/// A steady state whose α2 offset is below this (rad) is the symmetric
/// orbit; above it, one of a symmetry-broken mirror pair.
pub(crate) const SYMMETRIC_OFFSET_RAD: f64 = 1e-3;

/// N = 3 is used where it agrees with N = 7 to this (rad).
pub(crate) const N_AGREE_RAD: f64 = 1e-3;

fn model() -> Result<DynamicModel> {
    Ok(DynamicModel::new(
        Snake::new(3, 1.0)?,
        DynamicParams::unit(2),
        Joint::new(1)?,
    )?)
}

fn problem(b1: f64, omega: f64) -> Result<OrbitProblem> {
    let input = Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: b1,
        omega,
        phase: 0.0,
    });
    Ok(OrbitProblem::new(
        model()?,
        input,
        std::f64::consts::TAU / omega,
    ))
}

/// One point of a balance curve.
struct CurvePoint {
    x: f64,
    /// Lag of α2 (rad), continued along the curve.
    lag: f64,
    /// Harmonics used.
    n: usize,
    /// The balance solution used.
    sol: BalanceSolution,
    /// Stability of the orbit it seeds (`None`: shooting found no orbit
    /// near it, a spurious root).
    stable: Option<bool>,
    /// Leading multiplier modulus of that orbit.
    mu: f64,
}

/// Balance solutions N = 3 and N = 7 (warm-started along the curve); N = 3
/// where the two agree.
fn balance_point(
    md: &mut DynamicModel,
    input: BalanceInput,
    warm: &mut [Option<Vec<f64>>; 2],
) -> Result<(BalanceSolution, usize)> {
    let mut sols = Vec::new();
    for (k, n) in [3, 7].into_iter().enumerate() {
        let opts = BalanceOptions {
            harmonics: n,
            ..BalanceOptions::default()
        };
        let s = solve(md, input, &opts, warm[k].as_deref())?;
        warm[k] = Some(s.unknowns.clone());
        sols.push(s);
    }
    let d = wrap_angle(sols[0].joints[0].phase_lag_rad - sols[1].joints[0].phase_lag_rad);
    let s7 = sols
        .pop()
        .ok_or_else(|| anyhow::anyhow!("no N = 7 solve"))?;
    let s3 = sols
        .pop()
        .ok_or_else(|| anyhow::anyhow!("no N = 3 solve"))?;
    Ok(if d.abs() < N_AGREE_RAD {
        (s3, 3)
    } else {
        (s7, 7)
    })
}

/// The orbit seeded by a balance solution, if shooting lands near it.
fn seeded_orbit(b1: f64, omega: f64, sol: &BalanceSolution) -> Result<Option<Orbit>> {
    let pb = problem(b1, omega)?;
    let start = start_from_balance(sol, omega, 0.0);
    Ok(shoot(&pb, &start, &ShootOptions::default())
        .ok()
        .filter(|o| wrap_angle(o.lag_rad - sol.joints[0].phase_lag_rad).abs() < 0.1))
}

/// The stable periodic orbits found from the balance solution and from the
/// state after 8 periods from rest.
fn steady_orbits(b1: f64, omega: f64, sol: &BalanceSolution) -> Result<Vec<Orbit>> {
    let pb = problem(b1, omega)?;
    let mut starts = vec![start_from_balance(sol, omega, 0.0)];
    let y0 = pb.simulator().initial_state(0.0, [0.0; 3], &[0.0, 0.0])?;
    let settle = SteadyOptions {
        max_periods: 8,
        ..SteadyOptions::default()
    };
    if let Ok(r) = steady_state(&pb, &y0, &settle) {
        starts.push(r.state);
    }
    let found = find_orbits(&pb, &starts, &ShootOptions::default())?;
    Ok(found.orbits.into_iter().filter(|o| o.stable).collect())
}

/// The balance curve over `xs` (B1 or ω by `at`), continued and classified.
fn curve(xs: &[f64], at: impl Fn(f64) -> (f64, f64)) -> Result<Vec<CurvePoint>> {
    let mut md = model()?;
    let mut warm = [None, None];
    let mut out: Vec<CurvePoint> = Vec::new();
    for &x in xs {
        let (b1, w) = at(x);
        let input = BalanceInput {
            offset_rad: 0.0,
            amplitude_rad: b1,
            omega: w,
        };
        let (sol, n) = balance_point(&mut md, input, &mut warm)?;
        let raw = sol.joints[0].phase_lag_rad;
        let lag = out.last().map_or(raw, |p| p.lag + wrap_angle(raw - p.lag));
        let orbit = seeded_orbit(b1, w, &sol)?;
        out.push(CurvePoint {
            x,
            lag,
            n,
            stable: orbit.as_ref().map(|o| o.stable),
            mu: orbit
                .as_ref()
                .and_then(|o| o.floquet.first())
                .map_or(f64::NAN, |m| m.modulus),
            sol,
        });
    }
    Ok(out)
}

/// The located loss of stability of a curve: where the leading Floquet
/// multiplier of the symmetric orbit crosses |μ| = 1.
#[derive(Clone, Copy, Debug)]
struct Fork {
    /// x (ω or B1) of the crossing.
    x: f64,
    /// Continued balance lag there (rad).
    lag: f64,
    /// Width of the final bracket in x.
    bracket: f64,
}

/// Bracket width to which the loss of stability is bisected (in x).
pub(crate) const FORK_TOL: f64 = 1e-4;

/// Where the curve's stability changes from stable to unstable: bisection
/// on the sign of |μ|_max − 1 of the orbit seeded by the balance solution
/// (warm-started from the stable end of the bracket), to [`FORK_TOL`].
fn stability_loss(c: &[CurvePoint], at: &impl Fn(f64) -> (f64, f64)) -> Result<Option<Fork>> {
    let Some(w) = c
        .windows(2)
        .find(|w| w[0].stable == Some(true) && w[1].stable == Some(false))
    else {
        return Ok(None);
    };
    let (mut lo, mut hi) = (w[0].x, w[1].x);
    let (mut lag_lo, mut lag_hi) = (w[0].lag, w[1].lag);
    let mut warm = w[0].sol.unknowns.clone();
    let opts = BalanceOptions {
        harmonics: w[0].n,
        ..BalanceOptions::default()
    };
    let mut md = model()?;
    while hi - lo > FORK_TOL {
        let mid = 0.5 * (lo + hi);
        let (b1, om) = at(mid);
        let input = BalanceInput {
            offset_rad: 0.0,
            amplitude_rad: b1,
            omega: om,
        };
        let sol = solve(&mut md, input, &opts, Some(&warm))?;
        let lag = lag_lo + wrap_angle(sol.joints[0].phase_lag_rad - lag_lo);
        let stable = seeded_orbit(b1, om, &sol)?.is_some_and(|o| o.stable);
        if stable {
            (lo, lag_lo) = (mid, lag);
            warm = sol.unknowns;
        } else {
            (hi, lag_hi) = (mid, lag);
        }
    }
    Ok(Some(Fork {
        x: 0.5 * (lo + hi),
        lag: 0.5 * (lag_lo + lag_hi),
        bracket: hi - lo,
    }))
}

/// The curve with the located fork inserted twice (the end of the stable
/// run and the start of the unstable one), so the line style changes there.
fn with_fork(c: &[CurvePoint], fork: Option<Fork>) -> Vec<(f64, f64, Option<bool>)> {
    let mut out = Vec::with_capacity(c.len() + 2);
    for p in c {
        if let Some(f) = fork {
            if out
                .last()
                .is_some_and(|l: &(f64, f64, Option<bool>)| l.0 < f.x)
                && p.x >= f.x
            {
                out.push((f.x, f.lag, Some(true)));
                out.push((f.x, f.lag, Some(false)));
            }
        }
        out.push((p.x, p.lag, p.stable));
    }
    out
}

/// Lag of the curve at `x` by linear interpolation.
fn interp(c: &[CurvePoint], x: f64) -> (f64, Option<bool>) {
    let q = c
        .iter()
        .position(|p| p.x >= x)
        .unwrap_or(c.len() - 1)
        .max(1);
    let (a, b) = (&c[q - 1], &c[q]);
    let f = (x - a.x) / (b.x - a.x);
    let st = if a.stable == b.stable { a.stable } else { None };
    (a.lag + (b.lag - a.lag) * f, st)
}

/// One panel's data: the curve, the steady states and the CSV rows.
struct PanelData {
    curve: Vec<CurvePoint>,
    /// The located loss of stability, if the curve loses it.
    fork: Option<Fork>,
    /// (x, continued lag, lag, offset) of each stable orbit at a point.
    steady: Vec<[f64; 4]>,
    /// Largest |lag_orbit − lag_balance| where the branch is stable.
    worst: f64,
    /// Points compared.
    compared: usize,
}

fn panel_data(xs: &[f64], sim_xs: &[f64], at: impl Fn(f64) -> (f64, f64)) -> Result<PanelData> {
    let c = curve(xs, &at)?;
    let (mut steady, mut worst, mut compared) = (Vec::new(), 0.0f64, 0);
    for &x in sim_xs {
        let (b1, w) = at(x);
        let (hb, st) = interp(&c, x);
        let q = c.iter().position(|p| p.x >= x).unwrap_or(c.len() - 1);
        for o in steady_orbits(b1, w, &c[q].sol)? {
            let cont = hb + wrap_angle(o.lag_rad - hb);
            if st == Some(true) {
                worst = worst.max((cont - hb).abs());
                compared += 1;
            }
            steady.push([x, cont, o.lag_rad, o.joints[0].offset_rad]);
        }
    }
    let fork = stability_loss(&c, &at)?;
    Ok(PanelData {
        curve: c,
        fork,
        steady,
        worst,
        compared,
    })
}

fn lin(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// The two panels (one lag axis for both) and the CSV of curves and steady states.
fn draw(
    specs: &[(&str, &str, Vec<f64>); 2],
    data: &[PanelData],
) -> (Vec<Panel>, snakephase::export::Table) {
    let mut csv = snakephase::export::Table::new(&[
        "sweep",
        "x",
        "lag_balance_rad_continued",
        "harmonics",
        "stable",
        "leading_multiplier",
        "lag_orbit_rad_wrapped",
        "offset_orbit_rad",
    ]);
    // One lag domain for both panels.
    let all: Vec<f64> = data
        .iter()
        .flat_map(|d| {
            d.curve
                .iter()
                .map(|p| p.lag)
                .chain(d.steady.iter().map(|s| s[1]))
        })
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pad = 0.08 * (hi - lo).max(0.5);
    let (ylo, yhi) = (lo - pad, hi + 2.5 * pad);
    let mut panels = Vec::new();
    for (k, ((sweep, label, _), d)) in specs.iter().zip(data).enumerate() {
        for p in &d.curve {
            csv.row([
                sweep.to_string(),
                p.x.to_string(),
                p.lag.to_string(),
                p.n.to_string(),
                p.stable.map_or("spurious".into(), |s| s.to_string()),
                p.mu.to_string(),
                String::new(),
                String::new(),
            ]);
        }
        if let Some(f) = d.fork {
            csv.row([
                format!("{sweep}_fork"),
                f.x.to_string(),
                f.lag.to_string(),
                String::new(),
                "fork".into(),
                "1".into(),
                String::new(),
                String::new(),
            ]);
        }
        for s in &d.steady {
            csv.row([
                format!("{sweep}_steady"),
                s[0].to_string(),
                String::new(),
                String::new(),
                "true".into(),
                String::new(),
                s[2].to_string(),
                s[3].to_string(),
            ]);
        }
        let pick = |sym: bool| -> Vec<[f64; 2]> {
            d.steady
                .iter()
                .filter(|s| (s[3].abs() < SYMMETRIC_OFFSET_RAD) == sym)
                .map(|s| [s[0], s[1]])
                .collect()
        };
        let mut marks = Markers::new(pick(true));
        marks.color = Rgba::PALETTE[3];
        marks.size = 8.0;
        marks.label = Some("steady state, symmetric orbit".into());
        let mut pair = Markers::new(pick(false));
        pair.color = Rgba::PALETTE[2];
        pair.shape = MarkerShape::Square;
        pair.size = 9.0;
        pair.label = Some("steady state, mirror pair (α_2 offset ≠ 0)".into());
        let title = if k == 0 {
            "α_1 = B_1 cos(0.3t)"
        } else {
            "α_1 = 0.3 cos(ωt)"
        };
        let mut panel = Panel::new(
            PlotAxis::new(*label),
            PlotAxis::new("lag of α_2 behind α_1 (rad)").range(ylo, yhi),
        )
        .title(title);
        for l in branch_layers(&with_fork(&d.curve, d.fork)) {
            panel = panel.layer(l);
        }
        panel = panel.layer(Layer::Markers(marks));
        if !pair.points.is_empty() {
            panel = panel.layer(Layer::Markers(pair));
        }
        if let Some(Fork { x: xp, .. }) = d.fork {
            panel = panel
                .layer(Layer::Polyline(
                    Polyline::new(vec![[xp, ylo], [xp, yhi]])
                        .color(Rgba::MASKED)
                        .width(1.0)
                        .dash(3.0, 3.0),
                ))
                // In the head room above every lag drawn (the data end at
                // `hi`), left of the fork's line: clear of the curves.
                .layer(Layer::Text(TextLabel {
                    pos: [xp, hi + 1.4 * pad],
                    text: format!("pitchfork ω ≈ {xp:.3}  "),
                    size: 11.0,
                    color: Rgba::DARK,
                    anchor: Anchor::Right,
                }));
        }
        panels.push(panel.legend(Legend::UpperLeft).at(0, k));
    }
    (panels, csv)
}

/// Builds Fig 14.
///
/// # Errors
/// A balance that does not converge or a simulation that fails.
pub(crate) fn build(_env: &Env, opts: &Options) -> Result<FigureOutput> {
    let (n_curve, n_sim) = if opts.quick { (8, 2) } else { (40, 5) };
    let specs: [(&str, &str, Vec<f64>); 2] = [
        ("B1", "B_1 (rad)", lin(0.1, 1.0, n_curve)),
        ("omega", "ω (rad/s)", lin(0.1, 2.0, n_curve)),
    ];
    let mut data = Vec::new();
    for (k, (_, _, xs)) in specs.iter().enumerate() {
        let at = move |x: f64| if k == 0 { (x, 0.3) } else { (0.3, x) };
        let sim_xs = lin(xs[1], xs[xs.len() - 2], n_sim);
        data.push(panel_data(xs, &sim_xs, at)?);
    }
    let (panels, csv) = draw(&specs, &data);
    let mut figure = Figure::new(1000, 420)
        .grid(1, 2)
        .title("Fig 14: lag of α_2 against B_1 and ω (stable solid, unstable dashed)");
    for p in panels {
        figure = figure.panel(p);
    }
    let ends = |d: &PanelData| (d.curve[0].lag, d.curve[d.curve.len() - 1].lag);
    let ((b_lo, b_hi), (w_lo, w_hi)) = (ends(&data[0]), ends(&data[1]));
    let tau = std::f64::consts::TAU;
    let worst = data[0].worst.max(data[1].worst);
    let compared = data[0].compared + data[1].compared;
    let claims = vec![
        Claim {
            id: "phase-rises-with-b1",
            statement: "phase increases as input magnitude B1 increases".into(),
            measured: format!("lag {} rad at B1 = 0.1, {} rad at B1 = 1.0", fmt_num(b_lo), fmt_num(b_hi)),
            passed: b_hi > b_lo,
        },
        Claim {
            id: "phase-falls-with-omega",
            statement: "phase increases as input frequency ω decreases".into(),
            measured: format!(
                "continued lag {} rad at ω = 0.1, {} rad at ω = 2.0: it rises with ω",
                fmt_num(w_lo),
                fmt_num(w_hi)
            ),
            passed: w_lo > w_hi,
        },
        Claim {
            id: "lead-rises-with-b1",
            statement: "lead convention (lead = 2π − lag): phase increases as input magnitude B1 increases".into(),
            measured: format!("lead {} rad at B1 = 0.1, {} rad at B1 = 1.0", fmt_num(tau - b_lo), fmt_num(tau - b_hi)),
            passed: b_lo > b_hi,
        },
        Claim {
            id: "lead-falls-with-omega",
            statement: "lead convention (lead = 2π − lag): phase increases as input frequency ω decreases".into(),
            measured: format!("lead {} rad at ω = 0.1, {} rad at ω = 2.0", fmt_num(tau - w_lo), fmt_num(tau - w_hi)),
            passed: w_hi > w_lo,
        },
        Claim {
            id: "orbits-agree",
            statement: format!("steady states (stable orbits by shooting) agree with the stable balance branch within {AGREE_RAD} rad"),
            measured: format!("max |lag_orbit − lag_balance| = {} rad over {compared} points on the stable branch", fmt_num(worst)),
            passed: compared > 0 && worst < AGREE_RAD,
        },
    ];
    let fork = data[1]
        .fork
        .map_or("nowhere in the range".to_string(), |f| {
            format!(
                "at ω = {:.4} rad/s (bisection on the sign of |μ|max − 1 to a bracket of {:.1e} rad/s; a \
             multiplier crosses +1: a symmetry-breaking pitchfork)",
                f.x, f.bracket
            )
        });
    let pair: Vec<&[f64; 4]> = data[1]
        .steady
        .iter()
        .filter(|s| s[3].abs() >= SYMMETRIC_OFFSET_RAD)
        .collect();
    let pair_text = if pair.is_empty() {
        "no asymmetric steady state was found at the simulated points".to_string()
    } else {
        let off = pair.iter().map(|s| s[3].abs()).fold(0.0, f64::max);
        let (l0, l1) = pair
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s[2]), b.max(s[2]))
            });
        let lags = if l1 - l0 < 1e-3 {
            fmt_num(l0)
        } else {
            format!("{}…{}", fmt_num(l0), fmt_num(l1))
        };
        format!(
            "beyond it the steady states found are a mirror pair (squares, drawn over each \
             other: equal lag) with α2 offset ±{} rad and lag {lags} rad (wrapped), off the \
             symmetric branch",
            fmt_num(off)
        )
    };
    let n7 = data
        .iter()
        .flat_map(|d| d.curve.iter())
        .filter(|p| p.n == 7)
        .count();
    Ok(FigureOutput {
        figure,
        caption: format!(
            "Lag of the passive joint α2 behind α1 (rad, continued along the branch; positive = \
             α2 later) for the 3-link dynamic robot (eq 19, all physical parameters 1): left \
             α1 = B1 cos(0.3t), B1 in [0.1, 1.0]; right α1 = 0.3 cos(ωt), ω in [0.1, 2.0] (ranges \
             chosen), both on one lag axis. Lines: harmonic balance (eq 20), N = 3 where it agrees \
             with N = 7 to {N_AGREE_RAD} rad, else N = 7 ({n7} of {} points); solid where the \
             periodic orbit it seeds is stable (every Floquet multiplier inside the unit circle), \
             dashed where unstable. Markers: every stable periodic orbit (true steady state) found by \
             shooting from the balance solution and from the state 8 periods after rest. The \
             symmetric orbit loses stability {fork}; {pair_text}. The paper's text (phase increases \
             with input magnitude and as the frequency decreases) holds under lag for B1 \
             (lag {} → {} rad) but not for ω (continued lag {} → {} rad from ω = 0.1 to 2: it \
             rises with ω); under lead = 2π − lag the ω half holds and the B1 half fails. No one \
             convention makes both halves hold in this model.",
            2 * n_curve,
            fmt_num(b_lo),
            fmt_num(b_hi),
            fmt_num(w_lo),
            fmt_num(w_hi)
        ),
        params: vec![
            ("links".into(), "3, all physical parameters 1".into()),
            (
                "harmonics".into(),
                format!("3 or 7 by convergence ({N_AGREE_RAD} rad)"),
            ),
            (
                "steady states".into(),
                format!("shooting, {n_sim} points per panel"),
            ),
        ],
        claims,
        data: vec![DataFile {
            name: "fig14_phase.csv".into(),
            bytes: csv.into_bytes(),
        }],
    })
}
