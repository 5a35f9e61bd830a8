//! Polylines: the line, arrowheads along it and a start marker.

use super::super::geometry::{along, arrowhead, path_length};
use super::super::{Cap, Item, Metrics, Rect, Xf};
use crate::figure::{Polyline, Rgba};

/// The line, then its arrowheads (evenly spaced by arc length), then the
/// start marker (a white ring around a disc of the line's colour).
pub(super) fn items(pl: &Polyline, xf: &Xf, m: &Metrics, clip: Option<Rect>, out: &mut Vec<Item>) {
    let s = m.s;
    let pts: Vec<[f32; 2]> = pl.points.iter().map(|&q| xf.p(q)).collect();
    let width = pl.width * s;
    out.push(Item::Line {
        points: pts.clone(),
        width,
        color: pl.color,
        dash: pl.dash.map(|(a, b)| (a * s, b * s)),
        cap: Cap::Round,
        clip,
    });
    if pl.arrows > 0 {
        let len = path_length(&pts);
        let head = (6.0 * width).max(m.path_head_min);
        for k in 0..pl.arrows {
            let at = (k as f32 + 0.5) / pl.arrows as f32 * len;
            let net = |(p, d): ([f32; 2], [f32; 2])| {
                // Chord over the arrow's share of the path, centred on it.
                let half = 0.5 * len / pl.arrows as f32;
                match (
                    along(&pts, (at - half).max(0.0)),
                    along(&pts, (at + half).min(len)),
                ) {
                    (Some((a, _)), Some((b, _))) => {
                        let c = [b[0] - a[0], b[1] - a[1]];
                        let n = c[0].hypot(c[1]);
                        (p, if n > 1e-3 { [c[0] / n, c[1] / n] } else { d })
                    }
                    _ => (p, d),
                }
            };
            let placed = along(&pts, at).map(|pd| if pl.net_arrows { net(pd) } else { pd });
            if let Some((p, d)) = placed {
                let tip = [p[0] + d[0] * head * 0.5, p[1] + d[1] * head * 0.5];
                out.push(arrowhead(tip, d, head, pl.color, clip));
            }
        }
    }
    if pl.start_marker {
        if let Some(&p0) = pts.first() {
            let r = (2.4 * width).max(m.start_marker_min);
            out.push(Item::Disc {
                center: p0,
                radius: r,
                color: Rgba::WHITE,
                clip,
            });
            out.push(Item::Disc {
                center: p0,
                radius: r - m.start_marker_ring,
                color: pl.color,
                clip,
            });
        }
    }
}
