//! The legend of a panel's labelled polylines and markers.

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
/// labelled polyline and marker layer, in layer order: at `pos`, or, when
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
    let entries: Vec<(&str, &Layer)> = p
        .layers
        .iter()
        .filter_map(|l| match l {
            Layer::Polyline(pl) => pl.label.as_deref().map(|t| (t, l)),
            Layer::Markers(mk) => mk.label.as_deref().map(|t| (t, l)),
            _ => None,
        })
        .collect();
    if entries.is_empty() {
        return (0, 0.0);
    }
    let font = m.tick_font;
    let row = font * 1.45;
    let sample = m.legend_sample;
    let tw = entries
        .iter()
        .map(|(t, _)| text_width(t, font))
        .fold(0.0, f32::max);
    let bw = m.legend_inset + sample + m.legend_text_gap + tw + m.legend_inset;
    let bh = row * entries.len() as f32 + m.legend_vpad;
    let inset = m.legend_inset;
    let at = |pos: Legend| {
        let (x0, y0) = match pos {
            Legend::UpperRight => (plot.x1 - inset - bw, plot.y0 + inset),
            Legend::UpperLeft => (plot.x0 + inset, plot.y0 + inset),
            Legend::LowerRight => (plot.x1 - inset - bw, plot.y1 - inset - bh),
            Legend::LowerLeft => (plot.x0 + inset, plot.y1 - inset - bh),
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
    // The first corner with the fewest hidden points (the asked one on ties).
    let (hidden, bx) = corners
        .iter()
        .map(|&c| (covered(data, at(c)), at(c)))
        .min_by_key(|&(n, _)| n)
        .unwrap_or_else(|| (0, at(pos)));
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
            Layer::Markers(mk) => items.push(Item::Disc {
                center: [sx0 + sample / 2.0, cy],
                radius: mk.size * s / 2.0,
                color: mk.color,
                clip: None,
            }),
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
    (hidden, bh + 2.0 * inset)
}
