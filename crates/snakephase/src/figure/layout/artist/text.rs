//! Text labels at data positions.

use super::super::{Item, Metrics, Xf};
use crate::figure::text::cap_height;
use crate::figure::TextLabel;

/// The text, vertically centred on its position (never clipped).
pub(super) fn items(t: &TextLabel, xf: &Xf, m: &Metrics, out: &mut Vec<Item>) {
    let size = t.size * m.s;
    let p = xf.p(t.pos);
    out.push(Item::Text {
        pos: [p[0], p[1] + 0.5 * cap_height(size)],
        text: t.text.clone(),
        size,
        color: t.color,
        anchor: t.anchor,
        rotated: false,
    });
}
