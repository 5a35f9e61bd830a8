//! Heat maps: the visible part of the grid as one resampled quad.

use super::super::{Item, Rect, Xf};
use crate::figure::Heatmap;

/// The heat-map item of `h` over the part of its grid inside the axes.
pub(super) fn items(h: &Heatmap, xf: &Xf, out: &mut Vec<Item>) {
    let g = &h.grid;
    let (lo, hi) = h.resolved_range();
    // The visible part of the grid.
    let gx0 = g.x.0.max(xf.x.0);
    let gx1 = g.x.1.min(xf.x.1);
    let gy0 = g.y.0.max(xf.y.0);
    let gy1 = g.y.1.min(xf.y.1);
    if gx1 <= gx0 || gy1 <= gy0 {
        return;
    }
    let a = xf.p([gx0, gy1]);
    let b = xf.p([gx1, gy0]);
    let ix = |x: f64| ((x - g.x.0) / (g.x.1 - g.x.0) * (g.nx - 1) as f64) as f32;
    let iy = |y: f64| ((y - g.y.0) / (g.y.1 - g.y.0) * (g.ny - 1) as f64) as f32;
    out.push(Item::Heatmap {
        rect: Rect {
            x0: a[0],
            y0: a[1],
            x1: b[0],
            y1: b[1],
        },
        grid: g.clone(),
        colormap: h.colormap,
        range: (lo as f32, hi as f32),
        u: (ix(gx0), ix(gx1)),
        v: (iy(gy1), iy(gy0)),
    });
}
