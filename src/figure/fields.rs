//! Shape-space panels of evaluated fields (Figs 4, 5, 9, 12, 15): a heat
//! map with its colorbar, optional contours, vector arrows, and a gait loop.
//! Used by `snakephase field` and the figure catalogue.

use std::sync::Arc;

use crate::field::{Component, Field};

use super::{
    component_label, joint_label, ticks, Axis, Colorbar, Colormap, Contours, Figure, Heatmap,
    Layer, Levels, Panel, Polyline, Quiver, Rgba, ScalarGrid, Ticks, ValueRange,
};

/// What to draw over each field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FieldPanelOptions {
    /// Number of contour levels (0: none).
    pub contours: usize,
    /// Arrows for two-channel components (A_*, J_*) instead of a heat map
    /// of their magnitude.
    pub quiver: bool,
    /// A gait loop in the commanded plane, drawn with its direction.
    pub gait_loop: Option<Vec<[f64; 2]>>,
    /// Colormap; `None`: diverging RdBu for signed data, viridis otherwise.
    pub colormap: Option<Colormap>,
}

/// The sinusoidal gait α_i = o₁ + a₁ sin t, α_j = o₂ + a₂ sin(t + φ) over
/// one period, `n` segments (the closed loop repeats its first point).
#[must_use]
pub fn sinusoid_loop(
    offset1: f64,
    amp1: f64,
    offset2: f64,
    amp2: f64,
    phase_rad: f64,
    n: usize,
) -> Vec<[f64; 2]> {
    let n = n.max(8);
    (0..=n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            [
                offset1 + amp1 * t.sin(),
                offset2 + amp2 * (t + phase_rad).sin(),
            ]
        })
        .collect()
}

fn angle_axis(label: String, lo: f64, hi: f64) -> Axis {
    let mut a = Axis::new(label);
    if ticks::pi_multiples(lo, hi).len() >= 5 {
        a.ticks = Ticks::Pi;
    }
    a
}

/// The panel of one field.
#[must_use]
pub fn field_panel(field: &Field, opts: &FieldPanelOptions) -> Panel {
    let g = &field.grid;
    let x = angle_axis(joint_label(g.commanded.first.number()), g.x.lo, g.x.hi);
    let y = angle_axis(joint_label(g.commanded.second.number()), g.y.lo, g.y.hi);
    let name = component_label(field.component);
    let mut panel = Panel::new(x, y).equal_aspect().title(name.clone());
    let vector = field.channels() == 2;
    if vector && opts.quiver {
        panel = panel.layer(Layer::Quiver(Quiver::from_field(field, 21)));
    } else {
        let grid = Arc::new(if vector {
            ScalarGrid::magnitude_of(field)
        } else {
            ScalarGrid::from_field(field, 0)
        });
        let signed = grid.range().is_some_and(|(lo, hi)| lo < 0.0 && hi > 0.0);
        let cmap = opts.colormap.unwrap_or(if signed {
            Colormap::RED_BLUE
        } else {
            Colormap::VIRIDIS
        });
        let range = if cmap.diverging {
            ValueRange::Symmetric
        } else {
            ValueRange::Data
        };
        let heat = Heatmap::new(grid.clone(), cmap, range);
        let (lo, hi) = heat.resolved_range();
        panel = panel.layer(Layer::Heatmap(heat));
        if opts.contours > 0 {
            let mut c = Contours::new(grid, Levels::Count(opts.contours));
            c.range = Some((lo, hi));
            panel = panel.layer(Layer::Contours(c));
        }
        let shown = if vector { format!("|{name}|") } else { name };
        let label = match field.arctan {
            Some(k) => format!("atan({}·{shown})/{}", trim(k.0), trim(k.0)),
            None => shown,
        };
        panel = panel.colorbar(Colorbar::new(label));
    }
    if let Some(pts) = &opts.gait_loop {
        panel = panel.layer(Layer::Polyline(
            Polyline::new(pts.clone())
                .color(Rgba::BLACK)
                .width(2.2)
                .arrows(3)
                .start_marker(),
        ));
    }
    panel
}

fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// One panel per field, side by side, each 550 × 470 logical px.
#[must_use]
pub fn field_figure(fields: &[Field], opts: &FieldPanelOptions) -> Figure {
    let n = fields.len().max(1);
    let mut fig = Figure::new(550 * n as u32, 470).grid(1, n);
    // matplotlib's default 10 pt at 100 dpi is 13.9 px; 13 px matches it.
    fig.font_size = 13.0;
    for (k, f) in fields.iter().enumerate() {
        fig = fig.panel(field_panel(f, opts).at(0, k));
    }
    fig
}

/// Whether a component is drawn as arrows under `--quiver`.
#[must_use]
pub fn is_vector(c: Component) -> bool {
    c.channels() == 2
}
