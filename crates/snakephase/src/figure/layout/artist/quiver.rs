//! Quivers: a shaft and an arrowhead per arrow.

use super::super::geometry::arrowhead;
use super::super::{Cap, Item, Metrics, Rect, Xf};
use crate::figure::Quiver;

/// A butt-capped shaft (when longer than its head) and a head per arrow.
pub(super) fn items(q: &Quiver, xf: &Xf, m: &Metrics, clip: Option<Rect>, out: &mut Vec<Item>) {
    let width = q.width * m.s;
    for (t, h) in q.scaled() {
        let (a, b) = (xf.p(t), xf.p(h));
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = d[0].hypot(d[1]);
        if len < m.quiver_min_len {
            continue;
        }
        let dir = [d[0] / len, d[1] / len];
        let head = (0.35 * len).min(m.quiver_head_max).max(2.5 * width);
        if len > head {
            let end = [b[0] - dir[0] * head * 0.8, b[1] - dir[1] * head * 0.8];
            out.push(Item::Line {
                points: vec![a, end],
                width,
                color: q.color,
                dash: None,
                cap: Cap::Butt,
                clip,
            });
        }
        out.push(arrowhead(b, dir, head.min(len), q.color, clip));
    }
}
