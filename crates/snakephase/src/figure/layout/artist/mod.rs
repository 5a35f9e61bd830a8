//! One artist per layer kind: each turns its layer into display items in
//! device pixels, clipped to the panel's plot area.

mod contours;
mod heatmap;
mod markers;
pub(super) use markers::marker;
mod polyline;
mod quiver;
mod robot;
mod shapes;
mod text;

use super::{Item, Metrics, Rect, Xf};
use crate::figure::Layer;

/// The items of one layer, appended to `out` back to front.
pub(super) fn layer_items(
    l: &Layer,
    xf: &Xf,
    m: &Metrics,
    clip: Option<Rect>,
    out: &mut Vec<Item>,
) {
    match l {
        Layer::Heatmap(h) => heatmap::items(h, xf, out),
        Layer::Contours(c) => contours::items(c, xf, m, clip, out),
        Layer::Polyline(p) => polyline::items(p, xf, m, clip, out),
        Layer::Quiver(q) => quiver::items(q, xf, m, clip, out),
        Layer::Robot(r) => robot::items(r, xf, m, clip, out),
        Layer::Markers(mk) => markers::items(mk, xf, m, clip, out),
        Layer::Text(t) => text::items(t, xf, m, out),
        Layer::Shape(s) => shapes::items(s, xf, m, clip, out),
    }
}
