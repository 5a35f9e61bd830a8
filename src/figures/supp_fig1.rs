//! Supplement Fig 1: the optimal serpentine phase step δ_opt(N) (exact root,
//! `serpentine::delta_opt`) against the large-N form 4.10/N + 2.15/N² (eq 4).

use anyhow::Result;

use super::{fmt_num, Claim, Env, FigureOutput, Options};
use snakephase::figure::{Figure, Layer, Legend, Markers, Panel, PlotAxis, Polyline, Rgba};
use snakephase::serpentine::delta_opt::{delta_table, max_errors};

/// The supplement's stated bound on the relative error of eq 4 for N = 3..30.
pub(crate) const BOUND: f64 = 0.0275;

/// Builds supplement Fig 1.
///
/// # Errors
/// A δ_opt root that cannot be bracketed.
pub(crate) fn build(_env: &Env, _opts: &Options) -> Result<FigureOutput> {
    let rows = delta_table(3, 30)?;
    let exact: Vec<[f64; 2]> = rows
        .iter()
        .map(|r| [r.links as f64, r.delta_exact])
        .collect();
    let approx: Vec<[f64; 2]> = rows
        .iter()
        .map(|r| [r.links as f64, r.delta_asym])
        .collect();
    let mut marks = Markers::new(exact.clone());
    marks.label = Some("δ_{opt} exact".into());
    marks.color = Rgba::PALETTE[0];
    let panel = Panel::new(
        PlotAxis::new("N (links)").integer_ticks(),
        PlotAxis::new("δ (rad)"),
    )
    .title("δ_{opt}(N)")
    .layer(Layer::Markers(marks))
    .layer(Layer::Polyline(
        Polyline::new(approx)
            .color(Rgba::PALETTE[3])
            .width(2.0)
            .label("4.10/N + 2.15/N²"),
    ))
    .legend(Legend::UpperRight);
    let figure = Figure::new(640, 440).panel(panel).title("Supplement Fig 1");
    let [_, _, (err, at)] = max_errors(&rows);
    let claim = Claim::new(
        "asymptotic-within-bound",
        "4.10/N + 2.15/N² is within 2.75 % of δ_{opt} for N = 3..30",
        format!("max relative error {} % at N = {at}", fmt_num(100.0 * err)),
        err <= BOUND,
    );
    let mut csv =
        snakephase::export::Table::new(&["N", "delta_exact_rad", "delta_asym_rad", "rel_error"]);
    for r in &rows {
        let vals = [r.delta_exact, r.delta_asym, r.errors()[2]];
        csv.row(std::iter::once(r.links.to_string()).chain(vals.map(|v| v.to_string())));
    }
    Ok(FigureOutput::new(
        figure,
        "Optimal phase step δ_{opt} between neighbouring joints of the serpentine \
                  (supplement), exact root (dots) against the large-N form 4.10/N + 2.15/N² \
                  (line), N = 3..30. Claim: the approximation is within 2.75 % over that range.",
    )
    .param("N", "3..30")
    .claims([claim])
    .data("supp-fig1_delta.csv", csv.into_bytes()))
}
