//! Robot snapshots: link bars, wheel axles and joints.

use super::super::{Cap, Item, Metrics, Rect, Xf};
use crate::figure::{Rgba, RobotSnapshot};

/// Link bars, then a wheel axle across every link centre, then a joint
/// disc (dark edge, light or highlighted fill) between consecutive links.
/// Widths are fractions of the link length with a floor in device px.
pub(super) fn items(
    r: &RobotSnapshot,
    xf: &Xf,
    m: &Metrics,
    clip: Option<Rect>,
    out: &mut Vec<Item>,
) {
    let ppu = xf.ppu();
    let rl = r.link_length;
    let bg = Rgba::WHITE;
    let link_c = r.color.mix(bg, r.fade);
    let wheel_c = Rgba::rgb(20, 20, 20).mix(bg, r.fade);
    let joint_c = Rgba::rgb(235, 235, 235).mix(bg, r.fade);
    let joint_edge = Rgba::rgb(20, 20, 20).mix(bg, r.fade);
    let cmd_c = Rgba::rgb(230, 90, 20).mix(bg, r.fade);
    let poses = &r.link_poses_world;
    let bar_w = (0.12 * rl as f32 * ppu).max(m.link_min);
    let wheel_w = (0.08 * rl as f32 * ppu).max(m.wheel_min);
    let jr = (0.075 * rl as f32 * ppu).max(m.joint_min);
    let half = 0.5 * rl;
    let ends = |p: &[f64; 3]| {
        let (sn, cs) = p[2].sin_cos();
        (
            xf.p([p[0] - half * cs, p[1] - half * sn]),
            xf.p([p[0] + half * cs, p[1] + half * sn]),
        )
    };
    let bar = |a, b, width, color| Item::Line {
        points: vec![a, b],
        width,
        color,
        dash: None,
        cap: Cap::Butt,
        clip,
    };
    for p in poses {
        let (a, b) = ends(p);
        out.push(bar(a, b, bar_w, link_c));
    }
    for p in poses {
        // Wheel axle across the link centre.
        let (sn, cs) = p[2].sin_cos();
        let wl = 0.22 * rl;
        let a = xf.p([p[0] + wl * sn, p[1] - wl * cs]);
        let b = xf.p([p[0] - wl * sn, p[1] + wl * cs]);
        out.push(bar(a, b, wheel_w, wheel_c));
    }
    for (k, p) in poses.iter().enumerate().take(poses.len().saturating_sub(1)) {
        let (_, b) = ends(p);
        let joint = k + 1;
        let cmd = r.commanded.contains(&joint);
        let rad = if cmd { jr * 1.35 } else { jr };
        out.push(Item::Disc {
            center: b,
            radius: rad,
            color: joint_edge,
            clip,
        });
        out.push(Item::Disc {
            center: b,
            radius: rad - m.joint_edge.min(rad * 0.4),
            color: if cmd { cmd_c } else { joint_c },
            clip,
        });
    }
}
