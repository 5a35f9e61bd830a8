//! Panels of an optimisation: the singular set and the |det| margin of a
//! det field, and the convergence of the objective over the evaluations.

use std::sync::Arc;

use crate::field::Field;
use crate::figure::{
    Contours, Layer, Legend, Levels, MarkerShape, Markers, Panel, PlotAxis, Polyline, Rgba,
};
use crate::optimize::{OptimizeResult, Stage};
use crate::plots::fields::channel_grid;

/// The singular set det = 0 (orange) and the margin |det| = D (purple) of
/// a det field as contour layers, each with its legend entry (shown where
/// the panel has a legend).
#[must_use]
pub fn det_contours(det: &Field, det_min: Option<f64>) -> Vec<Layer> {
    let grid = Arc::new(channel_grid(det, 0));
    let mut zero = Contours::new(grid.clone(), Levels::Given(vec![0.0]));
    zero.color = Rgba::PALETTE[1];
    zero.width = 2.0;
    zero.label = Some("det = 0 (singular)".into());
    let mut out = vec![Layer::Contours(zero)];
    if let Some(d) = det_min {
        let mut m = Contours::new(grid, Levels::Given(vec![-d, d]));
        m.color = Rgba::PALETTE[4];
        m.width = 1.2;
        m.negative_dashed = false;
        let shown = if d >= 0.1 {
            format!("{d:.2}")
        } else {
            format!("{d:.1e}")
        };
        m.label = Some(format!("|det| = {shown} (margin)"));
        out.push(Layer::Contours(m));
    }
    out
}

/// Best value so far against simulations, one point per batch (feasible
/// best values only), coloured by stage, with the best single-harmonic
/// start as a dashed line.
#[must_use]
pub fn convergence_panel(res: &OptimizeResult, ylabel: &str) -> Panel {
    let floor = -crate::optimize::objective::PENALTY;
    let pts = |stage: Option<Stage>| -> Vec<[f64; 2]> {
        res.log
            .iter()
            .filter(|l| l.best > floor && stage.is_none_or(|s| l.stage == s))
            .map(|l| [l.evaluations as f64, l.best])
            .collect()
    };
    let mut panel = Panel::new(PlotAxis::new("simulations"), PlotAxis::new(ylabel))
        .title("Convergence (best so far)")
        .legend(Legend::UpperLeft);
    panel = panel.layer(Layer::Polyline(
        Polyline::new(pts(None)).color(Rgba::DARK).width(1.4),
    ));
    for (k, stage) in [Stage::Scan, Stage::Swarm, Stage::Refine]
        .into_iter()
        .enumerate()
    {
        let p = pts(Some(stage));
        if p.is_empty() {
            continue;
        }
        panel = panel.layer(Layer::Markers(Markers {
            points: p,
            shape: MarkerShape::Circle,
            size: 4.0,
            color: Rgba::PALETTE[k],
            label: Some(stage.name().to_string()),
        }));
    }
    let x1 = res.evaluations as f64;
    if res.start.feasible {
        panel = panel.layer(Layer::Polyline(
            Polyline::new(vec![[0.0, res.start.value], [x1, res.start.value]])
                .color(Rgba::PALETTE[3])
                .width(1.2)
                .dash(6.0, 4.0)
                .label("single-harmonic start"),
        ));
    }
    panel
}

#[cfg(test)]
mod tests {
    use super::det_contours;
    use crate::field::{cpu, Axis, Component, ShapeGrid};
    use crate::figure::layout::{layout, Item};
    use crate::figure::{Figure, Legend, Panel, PlotAxis};
    use crate::model::{Commanded, Snake};

    /// The singular set and the margin lines are legend entries.
    #[test]
    fn singular_set_and_margin_are_in_the_legend() {
        let snake = Snake::new(3, 1.0).unwrap();
        let cmd = Commanded::new(&snake, 1, 2).unwrap();
        let axis = Axis::new(-2.5, 2.5, 48).unwrap();
        let det = cpu::evaluate(
            &ShapeGrid::new(snake, cmd, axis, axis),
            Component::Det,
            None,
        )
        .unwrap();
        let panel = Panel::new(PlotAxis::new("α_1"), PlotAxis::new("α_2"))
            .layers(det_contours(&det, Some(0.05)))
            .legend(Legend::LowerLeft);
        let scene = layout(&Figure::new(500, 400).panel(panel));
        let texts: Vec<&str> = scene
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Text { text, .. } => Some(text.as_str()),
                _ => None,
            })
            .collect();
        assert!(texts.contains(&"det = 0 (singular)"), "{texts:?}");
        assert!(texts.contains(&"|det| = 5.0e-2 (margin)"), "{texts:?}");
    }
}
