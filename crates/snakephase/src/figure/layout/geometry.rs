//! Polyline geometry in device pixels: simplification, arc length, points
//! along a path, dash splitting and arrowheads.

use super::{Item, Rect};
use crate::figure::Rgba;

/// The polyline with every point dropped whose removal moves the drawn
/// path by at most `tol` px (Ramer–Douglas–Peucker: a point is kept where
/// some point between its kept neighbours lies farther than `tol` from the
/// chord joining them). The ends are kept, so a closed line stays closed.
/// Marching squares on a grid denser than the pixels gives several points
/// per pixel along a contour; at a sub-pixel `tol` the drawing is the same
/// with a fraction of the segments (matplotlib simplifies its paths the
/// same way, at 1/9 px).
pub(super) fn simplify(points: Vec<[f32; 2]>, tol: f32) -> Vec<[f32; 2]> {
    let n = points.len();
    if n <= 2 || tol.is_nan() || tol <= 0.0 {
        return points;
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut spans = vec![(0, n - 1)];
    while let Some((a, b)) = spans.pop() {
        if b <= a + 1 {
            continue;
        }
        let (far, d) = farthest_from_chord(&points, a, b);
        if d > tol {
            keep[far] = true;
            spans.push((a, far));
            spans.push((far, b));
        }
    }
    points
        .into_iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(p))
        .collect()
}

/// The point strictly between `a` and `b` farthest from the chord
/// `points[a]`–`points[b]` (the segment, so a closed loop's coinciding
/// ends measure from that point), and its distance in px.
fn farthest_from_chord(points: &[[f32; 2]], a: usize, b: usize) -> (usize, f32) {
    let (p, q) = (points[a], points[b]);
    let d = [q[0] - p[0], q[1] - p[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let mut best = (a + 1, -1.0f32);
    for (k, r) in points.iter().enumerate().take(b).skip(a + 1) {
        let w = [r[0] - p[0], r[1] - p[1]];
        let t = if len2 > 0.0 {
            ((w[0] * d[0] + w[1] * d[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let e = [w[0] - t * d[0], w[1] - t * d[1]];
        let dist2 = e[0] * e[0] + e[1] * e[1];
        if dist2 > best.1 {
            best = (k, dist2);
        }
    }
    (best.0, best.1.max(0.0).sqrt())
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
pub(crate) fn dashes(points: &[[f32; 2]], on: f32, off: f32) -> Vec<Vec<[f32; 2]>> {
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
    fn simplification_keeps_the_drawn_path_within_the_tolerance() {
        // A quarter circle of radius 100 px sampled every 0.5 px, and a
        // closed circle: few points remain, every dropped point lies
        // within the tolerance of the simplified path, the ends are kept.
        let arc: Vec<[f32; 2]> = (0..=314)
            .map(|k| {
                let a = k as f32 * 0.005;
                [100.0 * a.cos(), 100.0 * a.sin()]
            })
            .collect();
        let closed: Vec<[f32; 2]> = (0..=628)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 628.0;
                [50.0 + 40.0 * a.cos(), 60.0 + 40.0 * a.sin()]
            })
            .collect();
        for line in [arc, closed] {
            let tol = 1.0 / 9.0;
            let s = simplify(line.clone(), tol);
            assert!(s.len() * 8 < line.len(), "{} of {}", s.len(), line.len());
            assert_eq!(s.first(), line.first());
            assert_eq!(s.last(), line.last());
            for p in &line {
                let off = s
                    .windows(2)
                    .map(|w| {
                        let seg = [w[0], p.to_owned(), w[1]];
                        farthest_from_chord(&seg, 0, 2).1
                    })
                    .fold(f32::INFINITY, f32::min);
                assert!(off <= tol * 1.001, "{p:?} is {off} px off");
            }
        }
        // A corner is kept; collinear points go; short lines are unchanged.
        let corner = vec![
            [0.0, 0.0],
            [5.0, 0.0],
            [10.0, 0.0],
            [10.0, 5.0],
            [10.0, 10.0],
        ];
        assert_eq!(
            simplify(corner, 0.1),
            vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
        );
        assert_eq!(simplify(vec![[0.0, 0.0], [1.0, 1.0]], 0.1).len(), 2);
    }

    #[test]
    fn along_finds_midpoint() {
        let (p, d) = along(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]], 6.0).unwrap();
        assert_eq!(p, [4.0, 2.0]);
        assert_eq!(d, [0.0, 1.0]);
    }
}
