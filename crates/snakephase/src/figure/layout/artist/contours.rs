//! Contours: marching-squares iso-lines, negative levels optionally dashed.

use rayon::prelude::*;

use super::super::geometry::simplify;
use super::super::{Cap, Item, Metrics, Rect, Xf};
use crate::figure::{contour, Contours};

/// One line item per iso-line of every level, levels in ascending order.
pub(super) fn items(c: &Contours, xf: &Xf, m: &Metrics, clip: Option<Rect>, out: &mut Vec<Item>) {
    let width = c.width * m.s;
    // All levels in one pass over the grid; simplify them in parallel, emit in order.
    let levels = c.resolved_levels();
    let lines = contour::contour_levels(&c.grid, &levels);
    let per_level: Vec<Vec<Item>> = lines
        .into_par_iter()
        .zip(levels.par_iter())
        .map(|(lines, &lv)| {
            let dash = (c.negative_dashed && lv < -1e-12).then_some(m.contour_dash);
            lines
                .into_iter()
                .filter_map(|line| {
                    let pts = simplify(line.iter().map(|&q| xf.p(q)).collect(), m.contour_tol);
                    (pts.len() >= 2).then_some(Item::Line {
                        points: pts,
                        width,
                        color: c.color,
                        dash,
                        cap: Cap::Round,
                        clip,
                    })
                })
                .collect()
        })
        .collect();
    out.extend(per_level.into_iter().flatten());
}
