//! Polyline geometry in device pixels: simplification, arc length, points
//! along a path, dash splitting and arrowheads.

use super::{Item, Rect};
use crate::figure::Rgba;

/// Drops points closer than `tol` px to the last kept one (keeps the ends).
pub(super) fn simplify(points: Vec<[f32; 2]>, tol: f32) -> Vec<[f32; 2]> {
    if points.len() <= 2 {
        return points;
    }
    let mut out = Vec::with_capacity(points.len());
    out.push(points[0]);
    for p in &points[1..points.len() - 1] {
        let l = out[out.len() - 1];
        if (p[0] - l[0]).hypot(p[1] - l[1]) >= tol {
            out.push(*p);
        }
    }
    out.push(points[points.len() - 1]);
    out
}

/// An arrowhead with its tip at `tip`, pointing along unit `dir`.
pub(super) fn arrowhead(
    tip: [f32; 2],
    dir: [f32; 2],
    len: f32,
    color: Rgba,
    clip: Option<Rect>,
) -> Item {
    let n = [-dir[1], dir[0]];
    let base = [tip[0] - dir[0] * len, tip[1] - dir[1] * len];
    let hw = 0.45 * len;
    Item::Triangle {
        pts: [
            tip,
            [base[0] + n[0] * hw, base[1] + n[1] * hw],
            [base[0] - n[0] * hw, base[1] - n[1] * hw],
        ],
        color,
        clip,
    }
}

/// Position and unit direction at arc length `at` along a polyline.
pub(super) fn along(points: &[[f32; 2]], at: f32) -> Option<([f32; 2], [f32; 2])> {
    let mut acc = 0.0;
    for w in points.windows(2) {
        let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
        let len = d[0].hypot(d[1]);
        if len <= 0.0 {
            continue;
        }
        if acc + len >= at {
            let t = (at - acc) / len;
            return Some((
                [w[0][0] + d[0] * t, w[0][1] + d[1] * t],
                [d[0] / len, d[1] / len],
            ));
        }
        acc += len;
    }
    None
}

pub(super) fn path_length(points: &[[f32; 2]]) -> f32 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// Splits a polyline into its dashes: `on` px drawn, `off` px skipped, the
/// pattern running continuously along the whole path.
#[must_use]
pub fn dashes(points: &[[f32; 2]], on: f32, off: f32) -> Vec<Vec<[f32; 2]>> {
    let mut out = Vec::new();
    if on <= 0.0 || off <= 0.0 {
        out.push(points.to_vec());
        return out;
    }
    let mut cur: Vec<[f32; 2]> = Vec::new();
    let mut drawing = true;
    let mut left = on;
    if let Some(&p) = points.first() {
        cur.push(p);
    }
    for w in points.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        loop {
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = d[0].hypot(d[1]);
            if len <= left {
                left -= len;
                if drawing {
                    cur.push(b);
                }
                break;
            }
            let t = left / len;
            let q = [a[0] + d[0] * t, a[1] + d[1] * t];
            if drawing {
                cur.push(q);
                out.push(std::mem::take(&mut cur));
                left = off;
            } else {
                cur.push(q);
                left = on;
            }
            drawing = !drawing;
            a = q;
        }
    }
    if drawing && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dash_pattern_lengths() {
        let d = dashes(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], 3.0, 2.0);
        // 20 px of path: dashes at 0–3, 5–8, 10–13, 15–18.
        assert_eq!(d.len(), 4);
        for dash in &d {
            assert!((path_length(dash) - 3.0).abs() < 1e-4);
        }
    }

    #[test]
    fn along_finds_midpoint() {
        let (p, d) = along(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]], 6.0).unwrap();
        assert_eq!(p, [4.0, 2.0]);
        assert_eq!(d, [0.0, 1.0]);
    }
}
