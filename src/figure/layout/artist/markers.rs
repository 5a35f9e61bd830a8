//! Markers: a filled disc, square or triangle per point.

use super::super::{Item, Metrics, Rect, Xf};
use crate::figure::{MarkerShape, Markers};

/// One filled item per point, `size` (logical px) across.
pub(super) fn items(mk: &Markers, xf: &Xf, m: &Metrics, clip: Option<Rect>, out: &mut Vec<Item>) {
    let size = mk.size * m.s;
    for &q in &mk.points {
        let c = xf.p(q);
        out.push(match mk.shape {
            MarkerShape::Circle => Item::Disc {
                center: c,
                radius: size / 2.0,
                color: mk.color,
                clip,
            },
            MarkerShape::Square => Item::Rect {
                rect: Rect {
                    x0: c[0] - size / 2.0,
                    y0: c[1] - size / 2.0,
                    x1: c[0] + size / 2.0,
                    y1: c[1] + size / 2.0,
                },
                color: mk.color,
                clip,
            },
            MarkerShape::Triangle => Item::Triangle {
                pts: [
                    [c[0], c[1] - size * 0.6],
                    [c[0] - size * 0.55, c[1] + size * 0.4],
                    [c[0] + size * 0.55, c[1] + size * 0.4],
                ],
                color: mk.color,
                clip,
            },
        });
    }
}
