//! Axes of a panel: data ranges, ticks, the margins that fit their labels,
//! the plot rectangle, grid lines, the frame with its ticks, axis labels
//! and the title.

use super::colorbar::Spec;
use super::{frame_rects, text_width, Item, Metrics, Rect, Xf};
use crate::figure::text::cap_height;
use crate::figure::ticks::{self, Tick};
use crate::figure::{Anchor, Aspect, Layer, Panel, Rgba, Shape, Ticks};

fn expand(b: &mut Option<[f64; 4]>, p: [f64; 2]) {
    if !(p[0].is_finite() && p[1].is_finite()) {
        return;
    }
    *b = Some(match *b {
        None => [p[0], p[0], p[1], p[1]],
        Some([a, c, d, e]) => [a.min(p[0]), c.max(p[0]), d.min(p[1]), e.max(p[1])],
    });
}

/// Data bounds of a panel's layers: (bounds, whether a grid layer fixed them).
fn data_bounds(panel: &Panel) -> (Option<[f64; 4]>, bool) {
    let mut b = None;
    let mut exact = false;
    for l in &panel.layers {
        match l {
            Layer::Heatmap(h) => {
                expand(&mut b, [h.grid.x.0, h.grid.y.0]);
                expand(&mut b, [h.grid.x.1, h.grid.y.1]);
                exact = true;
            }
            Layer::Contours(c) => {
                expand(&mut b, [c.grid.x.0, c.grid.y.0]);
                expand(&mut b, [c.grid.x.1, c.grid.y.1]);
                exact = true;
            }
            Layer::Polyline(p) => p.points.iter().for_each(|&q| expand(&mut b, q)),
            Layer::Markers(m) => m.points.iter().for_each(|&q| expand(&mut b, q)),
            Layer::Quiver(q) => {
                for (t, h) in q.scaled() {
                    expand(&mut b, t);
                    expand(&mut b, h);
                }
            }
            Layer::Robot(r) => {
                let half = 0.5 * r.link_length;
                for &[x, y, th] in &r.link_poses_world {
                    expand(&mut b, [x + half * th.cos(), y + half * th.sin()]);
                    expand(&mut b, [x - half * th.cos(), y - half * th.sin()]);
                }
            }
            Layer::Text(t) => expand(&mut b, t.pos),
            Layer::Shape(Shape::Circle { center, radius, .. }) => {
                expand(&mut b, [center[0] - radius, center[1] - radius]);
                expand(&mut b, [center[0] + radius, center[1] + radius]);
            }
            Layer::Shape(Shape::Rect { min, max, .. }) => {
                expand(&mut b, *min);
                expand(&mut b, *max);
            }
        }
    }
    (b, exact)
}

fn padded(lo: f64, hi: f64, pad: bool) -> (f64, f64) {
    if hi > lo {
        if pad {
            let m = 0.04 * (hi - lo);
            (lo - m, hi + m)
        } else {
            (lo, hi)
        }
    } else {
        let m = lo.abs().max(1.0) * 0.5;
        (lo - m, lo + m)
    }
}

/// The x and y ranges of a panel: the axis's own, else the data bounds
/// (exact for grid layers, else 4% padded); never empty.
pub(super) fn ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let (bounds, exact) = data_bounds(p);
    let b = bounds.unwrap_or([0.0, 1.0, 0.0, 1.0]);
    let xr = p.x.range.unwrap_or_else(|| padded(b[0], b[1], !exact));
    let yr = p.y.range.unwrap_or_else(|| padded(b[2], b[3], !exact));
    let nonempty = |r: (f64, f64)| {
        if r.1 > r.0 {
            r
        } else {
            padded(r.0, r.0, false)
        }
    };
    (nonempty(xr), nonempty(yr))
}

/// The ticks of an axis over range `r`, about `target` of them when automatic.
pub(super) fn resolve_ticks(t: &Ticks, r: (f64, f64), target: usize) -> Vec<Tick> {
    let inside = |v: f64| v >= r.0 - 1e-9 * (r.1 - r.0) && v <= r.1 + 1e-9 * (r.1 - r.0);
    match t {
        Ticks::Auto => ticks::nice(r.0, r.1, target),
        Ticks::Pi => {
            // Too short a range for π/4 steps to show three ticks: nice numbers.
            let t = ticks::pi_multiples(r.0, r.1);
            if t.len() >= 3 {
                t
            } else {
                ticks::nice(r.0, r.1, target)
            }
        }
        Ticks::Integer => ticks::integers(r.0, r.1, target),
        Ticks::Log10 => ticks::log10_decades(r.0, r.1),
        Ticks::Given(v) => v.iter().filter(|(x, _)| inside(*x)).cloned().collect(),
        Ticks::None => Vec::new(),
    }
}

/// Whether tick labels `t` along an axis of `len` px over range `r` keep a
/// gap of at least one em between neighbours: along x their widths, along
/// y their line height (1.4 em).
fn labels_fit(t: &[Tick], r: (f64, f64), len: f32, along_x: bool, m: &Metrics) -> bool {
    let per = len / (r.1 - r.0) as f32;
    t.windows(2).all(|w| {
        let d = ((w[1].0 - w[0].0) as f32 * per).abs();
        let need = if along_x {
            0.5 * (text_width(&w[0].1, m.tick_font) + text_width(&w[1].1, m.tick_font))
                + m.tick_font
        } else {
            1.4 * m.tick_font
        };
        d >= need
    })
}

/// The ticks of an axis of `len` px over range `r`: about one per
/// [`Metrics::tick_spacing`], fewer until their labels do not crowd
/// (automatic and integer ticks ask for fewer, π and given ticks keep
/// every second, third, … one, keeping 0).
pub(super) fn fitted_ticks(
    t: &Ticks,
    r: (f64, f64),
    len: f32,
    along_x: bool,
    m: &Metrics,
) -> Vec<Tick> {
    let mut target = m.tick_target(len);
    let mut ticks = resolve_ticks(t, r, target);
    while matches!(t, Ticks::Auto | Ticks::Integer)
        && target > 2
        && !labels_fit(&ticks, r, len, along_x, m)
    {
        target -= 1;
        ticks = resolve_ticks(t, r, target);
    }
    thinned(ticks, r, len, along_x, m)
}

/// `t` thinned to every `k`-th tick (keeping the one at 0, else the
/// first) for the smallest `k` whose labels fit; `t` when they already do.
pub(super) fn thinned(
    t: Vec<Tick>,
    r: (f64, f64),
    len: f32,
    along_x: bool,
    m: &Metrics,
) -> Vec<Tick> {
    if labels_fit(&t, r, len, along_x, m) {
        return t;
    }
    let anchor = t.iter().position(|x| x.0.abs() < 1e-12).unwrap_or(0);
    for k in 2..t.len().max(2) {
        let sub: Vec<Tick> = t
            .iter()
            .enumerate()
            .filter(|(i, _)| i.abs_diff(anchor) % k == 0)
            .map(|(_, x)| x.clone())
            .collect();
        if labels_fit(&sub, r, len, along_x, m) {
            return sub;
        }
    }
    t.get(anchor).cloned().into_iter().collect()
}

/// Space between a panel's cell and its plot rectangle, device px.
pub(super) struct Margins {
    left: f32,
    right: f32,
    top: f32,
    bottom: f32,
    /// Width of the widest y tick label.
    pub(super) ytick_w: f32,
}

impl Margins {
    /// The top and bottom margins together.
    pub(super) fn vertical(&self) -> f32 {
        self.top + self.bottom
    }
}

impl Margins {
    /// Margins that fit the tick labels `yt`, the axis labels, the title and
    /// the colorbar of `p`.
    pub(super) fn of(p: &Panel, yt: &[Tick], cbar: Option<&Spec>, m: &Metrics) -> Self {
        let ytick_w = yt
            .iter()
            .map(|t| text_width(&t.1, m.tick_font))
            .fold(0.0, f32::max);
        let ylabel = if p.y.label.is_empty() {
            0.0
        } else {
            m.label_font * 1.95
        };
        let left = m.pad + ylabel + ytick_w + m.tick_len + m.y_label_gap;
        let xlabel = if p.x.label.is_empty() {
            0.0
        } else {
            m.label_font * 1.45
        };
        let bottom = m.pad + xlabel + m.tick_font * 1.25 + m.tick_len + m.tick_label_gap;
        let top = m.pad
            + if p.title.is_some() {
                m.title_font * 1.6
            } else {
                m.untitled_top
            };
        let right = cbar.map_or(m.pad + m.right_pad, |cb| cb.margin(m))
            + super::legend::outside_width(p, m);
        Self {
            left,
            right,
            top,
            bottom,
            ytick_w,
        }
    }
}

/// The plot rectangle inside `cell`, shrunk and centred to equal aspect
/// when asked, rounded to whole pixels; `None` when too small to draw.
pub(super) fn plot_rect(
    p: &Panel,
    cell: Rect,
    mg: &Margins,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Option<Rect> {
    let mut plot = Rect {
        x0: cell.x0 + mg.left,
        y0: cell.y0 + mg.top,
        x1: cell.x1 - mg.right,
        y1: cell.y1 - mg.bottom,
    };
    if plot.w() < 8.0 || plot.h() < 8.0 {
        return None;
    }
    if p.aspect == Aspect::Equal {
        let data_aspect = ((yr.1 - yr.0) / (xr.1 - xr.0)) as f32;
        let want_h = plot.w() * data_aspect;
        if want_h <= plot.h() {
            let extra = plot.h() - want_h;
            plot.y0 += extra / 2.0;
            plot.y1 -= extra / 2.0;
        } else {
            let want_w = plot.h() / data_aspect;
            let extra = plot.w() - want_w;
            // Keep the labels next to the plot: shift the whole block.
            plot.x0 += extra / 2.0;
            plot.x1 -= extra / 2.0;
        }
    }
    Some(Rect {
        x0: plot.x0.round(),
        y0: plot.y0.round(),
        x1: plot.x1.round(),
        y1: plot.y1.round(),
    })
}

/// Light grid lines at the ticks of axes that ask for them.
pub(super) fn grid_lines(
    p: &Panel,
    xf: &Xf,
    xt: &[Tick],
    yt: &[Tick],
    m: &Metrics,
    items: &mut Vec<Item>,
) {
    let plot = xf.plot;
    let clip = Some(plot);
    let grid_color = Rgba::rgb(225, 225, 225);
    if p.x.grid {
        for (v, _) in xt {
            let x = xf.p([*v, xf.y.0])[0];
            items.push(Item::Rect {
                rect: Rect {
                    x0: x - 0.5 * m.frame,
                    y0: plot.y0,
                    x1: x + 0.5 * m.frame,
                    y1: plot.y1,
                },
                color: grid_color,
                clip,
            });
        }
    }
    if p.y.grid {
        for (v, _) in yt {
            let y = xf.p([xf.x.0, *v])[1];
            items.push(Item::Rect {
                rect: Rect {
                    x0: plot.x0,
                    y0: y - 0.5 * m.frame,
                    x1: plot.x1,
                    y1: y + 0.5 * m.frame,
                },
                color: grid_color,
                clip,
            });
        }
    }
}

/// The frame around the plot, tick marks outside it and their labels.
pub(super) fn frame_and_ticks(
    xf: &Xf,
    xt: &[Tick],
    yt: &[Tick],
    m: &Metrics,
    items: &mut Vec<Item>,
) {
    let plot = xf.plot;
    let f = m.frame;
    let dark = Rgba::DARK;
    for r in frame_rects(plot, f) {
        items.push(Item::Rect {
            rect: r,
            color: dark,
            clip: None,
        });
    }
    for (v, label) in xt {
        let x = xf.p([*v, xf.y.0])[0];
        items.push(Item::Rect {
            rect: Rect {
                x0: x - 0.5 * f,
                y0: plot.y1 + f,
                x1: x + 0.5 * f,
                y1: plot.y1 + f + m.tick_len,
            },
            color: dark,
            clip: None,
        });
        items.push(Item::Text {
            pos: [
                x,
                plot.y1 + f + m.tick_len + m.tick_label_gap + cap_height(m.tick_font),
            ],
            text: label.clone(),
            size: m.tick_font,
            color: dark,
            anchor: Anchor::Center,
            rotated: false,
        });
    }
    for (v, label) in yt {
        let y = xf.p([xf.x.0, *v])[1];
        items.push(Item::Rect {
            rect: Rect {
                x0: plot.x0 - f - m.tick_len,
                y0: y - 0.5 * f,
                x1: plot.x0 - f,
                y1: y + 0.5 * f,
            },
            color: dark,
            clip: None,
        });
        items.push(Item::Text {
            pos: [
                plot.x0 - f - m.tick_len - m.tick_label_gap,
                y + 0.5 * cap_height(m.tick_font),
            ],
            text: label.clone(),
            size: m.tick_font,
            color: dark,
            anchor: Anchor::Right,
            rotated: false,
        });
    }
}

/// The x label under the tick labels, the y label (rotated) left of them,
/// and the title above the plot.
/// Labels and titles wider than `room` px get a smaller font (at least
/// 0.6 × `size`) so that they fit their cell.
pub(super) fn labels(
    p: &Panel,
    plot: Rect,
    cell: Rect,
    ytick_w: f32,
    m: &Metrics,
    items: &mut Vec<Item>,
) {
    let f = m.frame;
    let dark = Rgba::DARK;
    let text = |pos, text: &String, size: f32, rotated, room: f32| {
        let w = text_width(text, size);
        let size = if w > room && w > 0.0 {
            size * (room / w).max(0.6)
        } else {
            size
        };
        Item::Text {
            pos,
            text: text.clone(),
            size,
            color: dark,
            anchor: Anchor::Center,
            rotated,
        }
    };
    let room_x = cell.w() - 2.0 * m.pad;
    let room_y = cell.h() - 2.0 * m.pad;
    if !p.x.label.is_empty() {
        let y =
            plot.y1 + f + m.tick_len + m.tick_label_gap + m.tick_font * 1.25 + m.label_font * 1.0;
        items.push(text(
            [0.5 * (plot.x0 + plot.x1), y],
            &p.x.label,
            m.label_font,
            false,
            room_x,
        ));
    }
    if !p.y.label.is_empty() {
        // Rotated: the baseline is a vertical line at this x.
        // Subscripts hang below the (vertical) baseline by about 0.45 em.
        let x = plot.x0 - f - m.tick_len - m.y_label_gap - ytick_w - m.label_font * 0.8;
        items.push(text(
            [x, 0.5 * (plot.y0 + plot.y1)],
            &p.y.label,
            m.label_font,
            true,
            room_y,
        ));
    }
    if let Some(t) = &p.title {
        let y = plot.y0 - f - m.title_font * 0.55;
        // Centred on the plot, so its room is twice the nearer cell edge.
        let mid = 0.5 * (plot.x0 + plot.x1);
        let room = 2.0 * (mid - cell.x0).min(cell.x1 - mid) - 2.0 * m.pad;
        items.push(text(
            [mid, y],
            t,
            m.title_font,
            false,
            room.max(room_x * 0.5),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Neighbouring x tick labels of a narrow panel keep a gap; π ticks
    /// keep 0 when thinned.
    #[test]
    fn narrow_panels_get_fewer_ticks_that_do_not_overlap() {
        let m = Metrics::new(crate::figure::text::DEFAULT_FONT_EM, 1.0);
        let r = (0.0, 12_345.678);
        let t = fitted_ticks(&Ticks::Auto, r, 120.0, true, &m);
        assert!(t.len() >= 2 && labels_fit(&t, r, 120.0, true, &m), "{t:?}");
        let wide = fitted_ticks(&Ticks::Auto, r, 800.0, true, &m);
        assert!(wide.len() > t.len());
        let pi = std::f64::consts::PI;
        let t = fitted_ticks(&Ticks::Pi, (-pi, pi), 90.0, true, &m);
        assert!(t.iter().any(|x| x.1 == "0") && labels_fit(&t, (-pi, pi), 90.0, true, &m));
        let t = fitted_ticks(&Ticks::Integer, (0.5, 3.5), 300.0, true, &m);
        assert!(t.iter().all(|x| x.0.fract() == 0.0), "{t:?}");
    }
}
