//! Supplement Sec. III: the area between a half-period sinusoid and an N-link
//! convex linkage fitted to it, N = 2..256, on log-log axes with the fitted
//! slope and the supplement's lower bound (`serpentine::linkage`).

use anyhow::{anyhow, Result};

use super::{fmt_num, Claim, Env, FigureOutput, Options};
use snakephase::figure::{Figure, Layer, Legend, Markers, Panel, PlotAxis, Polyline, Rgba};
use snakephase::serpentine::linkage::{
    linkage_series, loglog_slope, supplement_lower_bound, Fit, Sinusoid,
};

/// Builds the linkage-error figure.
///
/// # Errors
/// A linkage fit that fails to converge.
pub(crate) fn build(_env: &Env, opts: &Options) -> Result<FigureOutput> {
    let (amplitude, wavelength) = (1.0, 4.0);
    let s = Sinusoid::new(amplitude, wavelength)?;
    let hi = if opts.quick { 64 } else { 256 };
    let series = linkage_series(&s, 2, hi, Fit::Inscribed)?;
    let (slope, intercept) =
        loglog_slope(&series).ok_or_else(|| anyhow!("no positive area errors"))?;
    let l10 = std::f64::consts::LN_10;
    let pts: Vec<[f64; 2]> = series
        .iter()
        .map(|&(n, e)| [n.log10(), e.log10()])
        .collect();
    let fit: Vec<[f64; 2]> = [2.0f64, hi as f64]
        .iter()
        .map(|&n| [n.log10(), (intercept + slope * n.ln()) / l10])
        .collect();
    let bound: Vec<[f64; 2]> = (2..=hi)
        .map(|n| [(n as f64).log10(), supplement_lower_bound(&s, n).log10()])
        .collect();
    let mut marks = Markers::new(pts);
    marks.label = Some("area error".into());
    marks.color = Rgba::PALETTE[0];
    let panel = Panel::new(
        PlotAxis::new("N (links)").log10().grid(),
        PlotAxis::new("area error (length²)").log10().grid(),
    )
    .title("N-link linkage vs sinusoid")
    .layer(Layer::Markers(marks))
    .layer(Layer::Polyline(
        Polyline::new(fit)
            .color(Rgba::PALETTE[3])
            .width(2.0)
            .label(format!("fit, slope {}", fmt_num(slope))),
    ))
    .layer(Layer::Polyline(
        Polyline::new(bound)
            .color(Rgba::PALETTE[2])
            .width(1.5)
            .label("supplement lower bound"),
    ))
    .legend(Legend::UpperRight);
    let figure = Figure::new(640, 440)
        .panel(panel)
        .title("Supplement Sec. III");
    let above_bound = series
        .iter()
        .all(|&(n, e)| e >= supplement_lower_bound(&s, n as usize));
    let claims = vec![
        // The slope sits at the Ω(1/N²) end; 0.01 allows the fit's rounding.
        Claim::new(
            "slope-in-range",
            "the area error of an N-link fit lies between O(1/N) and Ω(1/N²): log-log slope in [−2, −1]",
            format!("slope {} over N = 2..{hi}", fmt_num(slope)),
            (-2.01..=-1.0).contains(&slope),
        ),
        Claim::new(
            "above-lower-bound",
            "no fit beats the supplement's lower bound πAλ/(48 N_d²)",
            format!("every N = 2..{hi} above it: {above_bound}"),
            above_bound,
        ),
    ];
    let mut csv = snakephase::export::Table::new(&["N", "area_error", "lower_bound"]);
    for &(n, e) in &series {
        csv.row([
            n.to_string(),
            e.to_string(),
            supplement_lower_bound(&s, n as usize).to_string(),
        ]);
    }
    Ok(FigureOutput::new(figure, format!(
            "Area between a half-period sinusoid (A = {amplitude}, λ = {wavelength}) and the inscribed N-link \
             linkage of the same chord, N = 2..{hi} (dots), its least-squares log-log fit (slope {}) and the \
             supplement's lower bound. Claim: the error lies between O(1/N) and Ω(1/N²).",
            fmt_num(slope)
        )).param("A", fmt_num(amplitude)).param("λ", fmt_num(wavelength)).param("N", format!("2..{hi}")).param("fit", "inscribed").claims(claims).data("supp-linkage.csv", csv.into_bytes()))
}
