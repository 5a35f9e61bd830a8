//! Markers: a filled disc, square or triangle per point.

use super::super::{Item, Metrics, Rect, Xf};
use crate::figure::{MarkerShape, Markers, Rgba};

/// One filled item per point, `size` (logical px) across.
pub(super) fn items(mk: &Markers, xf: &Xf, m: &Metrics, clip: Option<Rect>, out: &mut Vec<Item>) {
    let size = mk.size * m.s;
    for &q in &mk.points {
        out.push(marker(mk.shape, xf.p(q), size, mk.color, clip));
    }
}

/// The filled item of one marker of `shape`, `size` px across, centred at
/// `c` (px): what the plot draws and what its legend entry shows.
pub(in crate::figure::layout) fn marker(
    shape: MarkerShape,
    c: [f32; 2],
    size: f32,
    color: Rgba,
    clip: Option<Rect>,
) -> Item {
    match shape {
        MarkerShape::Circle => Item::Disc {
            center: c,
            radius: size / 2.0,
            color,
            clip,
        },
        MarkerShape::Square => Item::Rect {
            rect: Rect {
                x0: c[0] - size / 2.0,
                y0: c[1] - size / 2.0,
                x1: c[0] + size / 2.0,
                y1: c[1] + size / 2.0,
            },
            color,
            clip,
        },
        MarkerShape::Triangle => Item::Triangle {
            pts: [
                [c[0], c[1] - size * 0.6],
                [c[0] - size * 0.55, c[1] + size * 0.4],
                [c[0] + size * 0.55, c[1] + size * 0.4],
            ],
            color,
            clip,
        },
    }
}
