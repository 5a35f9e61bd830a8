//! Filled shapes: an outline colour under a fill inset by the outline width.

use super::super::{Item, Metrics, Rect, Xf};
use crate::figure::Shape;

/// The outline disc or rectangle, then the fill inside it.
pub(super) fn items(sh: &Shape, xf: &Xf, m: &Metrics, clip: Option<Rect>, out: &mut Vec<Item>) {
    let o = m.shape_outline;
    match sh {
        Shape::Circle {
            center,
            radius,
            fill,
            stroke,
        } => {
            let c = xf.p(*center);
            let r = (*radius as f32) * xf.ppu();
            out.push(Item::Disc {
                center: c,
                radius: r,
                color: *stroke,
                clip,
            });
            out.push(Item::Disc {
                center: c,
                radius: (r - o).max(0.0),
                color: *fill,
                clip,
            });
        }
        Shape::Rect {
            min,
            max,
            fill,
            stroke,
        } => {
            let a = xf.p([min[0], max[1]]);
            let b = xf.p([max[0], min[1]]);
            out.push(Item::Rect {
                rect: Rect {
                    x0: a[0],
                    y0: a[1],
                    x1: b[0],
                    y1: b[1],
                },
                color: *stroke,
                clip,
            });
            out.push(Item::Rect {
                rect: Rect {
                    x0: a[0] + o,
                    y0: a[1] + o,
                    x1: b[0] - o,
                    y1: b[1] - o,
                },
                color: *fill,
                clip,
            });
        }
    }
}
