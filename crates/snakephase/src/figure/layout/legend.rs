//! The legend of a panel's labelled polylines, contours and markers.

use super::artist::marker;
use super::{text_width, Cap, Item, Metrics, Rect};
use crate::figure::text::cap_height;
use crate::figure::{Anchor, Layer, Legend, Panel, Rgba};

/// How many of the drawn points of `data` (line vertices, disc centres,
/// triangle corners) fall inside `r`.
fn covered(data: &[Item], r: Rect) -> usize {
    let inside = |p: &[f32; 2]| p[0] >= r.x0 && p[0] <= r.x1 && p[1] >= r.y0 && p[1] <= r.y1;
    data.iter()
        .map(|i| match i {
            Item::Line { points, .. } => points.iter().filter(|p| inside(p)).count(),
            Item::Disc { center, .. } => usize::from(inside(center)),
            Item::Triangle { pts, .. } => pts.iter().filter(|p| inside(p)).count(),
            _ => 0,
        })
        .sum()
}

/// A framed box inside the plot with a sample and the text of every
/// labelled polyline, contour and marker layer (a marker's sample is the
/// marker as drawn), in layer order: at `pos`, or, when
/// the box would hide drawn data there (`data`: the panel's layer items),
/// in the corner that hides the least (matplotlib's "best"). Returns how
/// many drawn points it hides and the height it takes from the plot's top
/// (box and inset), px.
pub(super) fn items(
    p: &Panel,
    pos: Legend,
    plot: Rect,
    m: &Metrics,
    data: &[Item],
    items: &mut Vec<Item>,
) -> (usize, f32) {
    let s = m.s;
    let entries = entries(p);
    if entries.is_empty() {
        return (0, 0.0);
    }
    let font = m.tick_font;
    let row = font * 1.45;
    let sample = m.legend_sample;
    let (bw, bh) = box_size(&entries, m);
    let inset = m.legend_inset;
    let at = |pos: Legend| {
        let (x0, y0) = match pos {
            Legend::UpperRight => (plot.x1 - inset - bw, plot.y0 + inset),
            Legend::UpperLeft => (plot.x0 + inset, plot.y0 + inset),
            Legend::LowerRight => (plot.x1 - inset - bw, plot.y1 - inset - bh),
            Legend::LowerLeft => (plot.x0 + inset, plot.y1 - inset - bh),
            Legend::OutsideRight => (plot.x1 + inset, plot.y0),
        };
        Rect {
            x0,
            y0,
            x1: x0 + bw,
            y1: y0 + bh,
        }
    };
    let corners = [
        pos,
        Legend::UpperRight,
        Legend::UpperLeft,
        Legend::LowerRight,
        Legend::LowerLeft,
    ];
    // The first corner with the fewest hidden points (the asked one on
    // ties); outside the plot it hides nothing.
    let (hidden, bx) = if pos == Legend::OutsideRight {
        (0, at(pos))
    } else {
        corners
            .iter()
            .map(|&c| (covered(data, at(c)), at(c)))
            .min_by_key(|&(n, _)| n)
            .unwrap_or_else(|| (0, at(pos)))
    };
    let (x0, y0) = (bx.x0, bx.y0);
    let f = m.frame;
    items.push(Item::Rect {
        rect: Rect {
            x0: bx.x0 - f,
            y0: bx.y0 - f,
            x1: bx.x1 + f,
            y1: bx.y1 + f,
        },
        color: Rgba::rgb(200, 200, 200),
        clip: None,
    });
    items.push(Item::Rect {
        rect: bx,
        color: Rgba([255, 255, 255, 235]),
        clip: None,
    });
    for (k, (text, l)) in entries.iter().enumerate() {
        let cy = y0 + 0.5 * m.legend_vpad + row * (k as f32 + 0.5);
        let sx0 = x0 + m.legend_inset;
        match l {
            Layer::Polyline(pl) => items.push(Item::Line {
                points: vec![[sx0, cy], [sx0 + sample, cy]],
                width: pl.width * s,
                color: pl.color,
                dash: pl.dash.map(|(a, b)| (a * s, b * s)),
                cap: Cap::Butt,
                clip: None,
            }),
            Layer::Contours(c) => items.push(Item::Line {
                points: vec![[sx0, cy], [sx0 + sample, cy]],
                width: c.width * s,
                color: c.color,
                dash: None,
                cap: Cap::Butt,
                clip: None,
            }),
            Layer::Markers(mk) => items.push(marker(
                mk.shape,
                [sx0 + sample / 2.0, cy],
                mk.size * s,
                mk.color,
                None,
            )),
            _ => {}
        }
        items.push(Item::Text {
            pos: [
                sx0 + sample + m.legend_text_gap,
                cy + 0.5 * cap_height(font),
            ],
            text: (*text).to_string(),
            size: font,
            color: Rgba::DARK,
            anchor: Anchor::Left,
            rotated: false,
        });
    }
    let band = if pos == Legend::OutsideRight {
        0.0
    } else {
        bh + 2.0 * inset
    };
    (hidden, band)
}

/// The labelled layers of `p`, in layer order, with their texts.
fn entries(p: &Panel) -> Vec<(&str, &Layer)> {
    p.layers
        .iter()
        .filter_map(|l| match l {
            Layer::Polyline(pl) => pl.label.as_deref().map(|t| (t, l)),
            Layer::Contours(c) => c.label.as_deref().map(|t| (t, l)),
            Layer::Markers(mk) => mk.label.as_deref().map(|t| (t, l)),
            _ => None,
        })
        .collect()
}

/// Width and height of the legend box of `entries`, px.
fn box_size(entries: &[(&str, &Layer)], m: &Metrics) -> (f32, f32) {
    let font = m.tick_font;
    let tw = entries
        .iter()
        .map(|(t, _)| text_width(t, font))
        .fold(0.0, f32::max);
    let bw = m.legend_inset + m.legend_sample + m.legend_text_gap + tw + m.legend_inset;
    let bh = font * 1.45 * entries.len() as f32 + m.legend_vpad;
    (bw, bh)
}

/// The room right of the plot a legend outside it takes, px (0 for a
/// legend inside the plot or one with no entries).
pub(super) fn outside_width(p: &Panel, m: &Metrics) -> f32 {
    if p.legend != Some(Legend::OutsideRight) {
        return 0.0;
    }
    let entries = entries(p);
    if entries.is_empty() {
        return 0.0;
    }
    box_size(&entries, m).0 + m.legend_inset + m.frame
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::figure::layout::{layout, Item};
    use crate::figure::{
        Contours, Figure, Layer, Legend, Levels, MarkerShape, Markers, Panel, PlotAxis, Rgba,
        ScalarGrid,
    };

    /// Each legend entry's sample is what its layer draws: a square for
    /// square markers, a triangle for triangles, a line for labelled
    /// contours.
    #[test]
    fn legend_samples_match_the_drawn_markers_and_contours() {
        let square = Rgba::rgb(10, 200, 10);
        let triangle = Rgba::rgb(200, 10, 200);
        let contour = Rgba::rgb(250, 120, 10);
        let mk = |shape, color, label: &str| {
            Layer::Markers(Markers {
                points: vec![[0.2, 0.2]],
                shape,
                size: 9.0,
                color,
                label: Some(label.into()),
            })
        };
        let values: Vec<f32> = (0..16).map(|k| k as f32 - 7.5).collect();
        let grid = Arc::new(ScalarGrid::new(
            (0.0, 1.0),
            (0.0, 1.0),
            4,
            4,
            values,
            vec![true; 16],
        ));
        let mut c = Contours::new(grid, Levels::Given(vec![0.0]));
        c.color = contour;
        c.label = Some("det = 0".into());
        let panel = Panel::new(PlotAxis::new("x"), PlotAxis::new("y"))
            .layer(mk(MarkerShape::Square, square, "square"))
            .layer(mk(MarkerShape::Triangle, triangle, "triangle"))
            .layer(Layer::Contours(c))
            .legend(Legend::UpperRight);
        let scene = layout(&Figure::new(400, 300).panel(panel));
        let texts: Vec<&str> = scene
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Text { text, .. } => Some(text.as_str()),
                _ => None,
            })
            .collect();
        for t in ["square", "triangle", "det = 0"] {
            assert!(texts.contains(&t), "{texts:?}");
        }
        let count = |f: &dyn Fn(&Item) -> bool| scene.items.iter().filter(|i| f(i)).count();
        // The plot's marker and the legend's sample, each of its own shape.
        assert_eq!(
            count(&|i| matches!(i, Item::Rect { color, .. } if *color == square)),
            2
        );
        assert_eq!(
            count(&|i| matches!(i, Item::Triangle { color, .. } if *color == triangle)),
            2
        );
        assert_eq!(
            count(
                &|i| matches!(i, Item::Disc { color, .. } if *color == square || *color == triangle)
            ),
            0
        );
        assert!(
            count(&|i| matches!(i, Item::Line { color, clip: None, .. } if *color == contour)) >= 1
        );
    }
}
