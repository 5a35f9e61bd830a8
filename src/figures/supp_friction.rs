//! Beyond the supplement: the speed-maximising phase step δ of a planar
//! N-link snake with anisotropic viscous friction (Liljebäck-style,
//! `serpentine::friction`) against the closed-form δ_opt(N).

use anyhow::Result;

use super::{fmt_num, Claim, Env, FigureOutput, Options};
use snakephase::figure::{Figure, Layer, Legend, Markers, Panel, PlotAxis, Polyline, Rgba};
use snakephase::serpentine::friction::{self, FrictionSnake, SweepSettings};

/// Builds the friction-sweep figure.
///
/// # Errors
/// Invalid sweep parameters (none with the embedded defaults).
pub(crate) fn build(_env: &Env, opts: &Options) -> Result<FigureOutput> {
    // Small amplitude, where Liljebäck's linearised model applies; c_n/c_t = 10.
    let (alpha, omega, length, mass, ct, cn) = (0.05, 1.0, 0.14, 1.0, 1.0, 10.0);
    let (lo, hi) = if opts.quick { (3, 6) } else { (3, 20) };
    let st = SweepSettings {
        grid: if opts.quick { 16 } else { 40 },
        settle_periods: 2,
        measure_periods: 3,
        steps_per_period: if opts.quick { 100 } else { 200 },
        refine_tol_rad: 1e-3,
    };
    let ground = FrictionSnake::new(lo, length, mass, ct, cn)?;
    let (_, optima) = friction::sweep(lo, hi, &ground, alpha, omega, st, &|| {})?;
    let sim: Vec<[f64; 2]> = optima
        .iter()
        .map(|o| [o.links as f64, o.delta_sim])
        .collect();
    let closed: Vec<[f64; 2]> = optima
        .iter()
        .map(|o| [o.links as f64, o.delta_opt])
        .collect();
    let worst = optima
        .iter()
        .map(|o| (o.delta_sim / o.delta_opt - 1.0).abs())
        .fold(0.0f64, f64::max);
    let min_ratio = optima
        .iter()
        .map(|o| o.speed_at_delta_opt / o.speed_max)
        .fold(f64::INFINITY, f64::min);
    let mut marks = Markers::new(sim);
    marks.label = Some("simulated optimum".into());
    marks.color = Rgba::PALETTE[0];
    let panel = Panel::new(
        PlotAxis::new("N (links)").integer_ticks(),
        PlotAxis::new("δ (rad)"),
    )
    .title("speed-maximising δ")
    .layer(Layer::Markers(marks))
    .layer(Layer::Polyline(
        Polyline::new(closed)
            .color(Rgba::PALETTE[3])
            .width(2.0)
            .label("δ_{opt}(N), closed form"),
    ))
    .legend(Legend::UpperRight);
    let figure = Figure::new(640, 440)
        .panel(panel)
        .title("Friction snake vs δ_{opt}");
    let claims = vec![
        Claim::new(
            "optimum-matches",
            "at small amplitude the simulated speed-maximising δ is δ_{opt}(N) (within 2 %)",
            format!(
                "largest relative gap {} % over N = {lo}..{hi}",
                fmt_num(100.0 * worst)
            ),
            worst <= 0.02,
        ),
        Claim::new(
            "near-best-speed",
            "δ_{opt}(N) gives nearly the best speed (≥ 94 % of the simulated maximum)",
            format!("worst speed ratio {}", fmt_num(min_ratio)),
            min_ratio >= 0.94,
        ),
    ];
    let mut csv = snakephase::export::Table::new(&[
        "N",
        "delta_sim_rad",
        "delta_opt_rad",
        "speed_max_m_s",
        "speed_at_delta_opt_m_s",
    ]);
    for o in &optima {
        let vals = [o.delta_sim, o.delta_opt, o.speed_max, o.speed_at_delta_opt];
        csv.row(std::iter::once(o.links.to_string()).chain(vals.map(|v| v.to_string())));
    }
    Ok(FigureOutput::new(figure, format!(
            "Planar N-link snake with viscous anisotropic ground friction (c_t = {ct}, c_n = {cn}, links \
             {length} m, {mass} kg) under lateral undulation φ_i = α sin(ωt + (i−1)δ), α = {alpha} rad, ω = \
             {omega} rad/s (chosen). Dots: the δ of the fastest forward speed in simulation; line: the \
             closed-form δ_{{opt}}(N). Claim: they agree at small amplitude; at larger α or c_n/c_t the simulated \
             optimum falls below δ_{{opt}}, since the closed form comes from a model linearised in the amplitude."
        )).param("α (rad)", fmt_num(alpha)).param("ω (rad/s)", fmt_num(omega)).param("c_t, c_n", format!("{ct}, {cn}")).param("N", format!("{lo}..{hi}")).claims(claims).data("supp-friction.csv", csv.into_bytes()))
}
