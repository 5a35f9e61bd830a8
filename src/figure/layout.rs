//! Layout: turns a [`Figure`] into a [`Scene`] of device-pixel primitives
//! (y down, origin top left). Computes panel rectangles in the grid, axis
//! ranges, ticks and their labels, margins that fit the labels, colorbars,
//! legends, contour polylines, arrowheads and robot drawings. Both the GPU
//! renderer and the SVG exporter draw only what is in the scene.

use std::sync::Arc;

use super::text::{cap_height, layout_line};
use super::{
    contour, ticks, Anchor, Aspect, Colormap, Figure, Layer, Legend, MarkerShape, Panel, Rgba,
    ScalarGrid, Shape, Ticks,
};

/// An axis-aligned rectangle in device pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f32,
    /// Top.
    pub y0: f32,
    /// Right.
    pub x1: f32,
    /// Bottom.
    pub y1: f32,
}

impl Rect {
    /// Width.
    #[must_use]
    pub fn w(&self) -> f32 {
        self.x1 - self.x0
    }
    /// Height.
    #[must_use]
    pub fn h(&self) -> f32 {
        self.y1 - self.y0
    }
}

/// Line end caps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cap {
    /// Round caps and joins (polylines).
    Round,
    /// Flat ends exactly at the end points (robot links, wheels).
    Butt,
}

/// A primitive in device pixels. `clip` restricts drawing to a rectangle
/// (a panel's plot area).
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// A heat map: the grid resampled over `rect`, whose left/right edges are
    /// fractional column indices `u.0`/`u.1` and top/bottom edges fractional
    /// row indices `v.0`/`v.1` (row 0 at the bottom of the data).
    Heatmap {
        /// Where.
        rect: Rect,
        /// Values.
        grid: Arc<ScalarGrid>,
        /// Colour table.
        colormap: Colormap,
        /// Value at t = 0 and t = 1.
        range: (f32, f32),
        /// Column index at the left and right edges.
        u: (f32, f32),
        /// Row index at the top and bottom edges.
        v: (f32, f32),
    },
    /// A colorbar: the colormap from t = 0 at the bottom to 1 at the top.
    Colorbar {
        /// Where.
        rect: Rect,
        /// Colour table.
        colormap: Colormap,
    },
    /// A polyline.
    Line {
        /// Points.
        points: Vec<[f32; 2]>,
        /// Width, device px.
        width: f32,
        /// Colour.
        color: Rgba,
        /// Dash (on, off), device px.
        dash: Option<(f32, f32)>,
        /// Caps.
        cap: Cap,
        /// Clip.
        clip: Option<Rect>,
    },
    /// A filled disc.
    Disc {
        /// Centre.
        center: [f32; 2],
        /// Radius, device px.
        radius: f32,
        /// Colour.
        color: Rgba,
        /// Clip.
        clip: Option<Rect>,
    },
    /// A filled triangle.
    Triangle {
        /// Corners.
        pts: [[f32; 2]; 3],
        /// Colour.
        color: Rgba,
        /// Clip.
        clip: Option<Rect>,
    },
    /// A filled axis-aligned rectangle (edges anti-aliased by area coverage).
    Rect {
        /// Where.
        rect: Rect,
        /// Colour.
        color: Rgba,
        /// Clip.
        clip: Option<Rect>,
    },
    /// One line of text.
    Text {
        /// Anchor point: x at the `anchor` end, y on the baseline (for
        /// rotated text, in the rotated frame).
        pos: [f32; 2],
        /// Markup.
        text: String,
        /// Font size, device px.
        size: f32,
        /// Colour.
        color: Rgba,
        /// Horizontal anchor.
        anchor: Anchor,
        /// Rotated 90° counter-clockwise (reads bottom to top).
        rotated: bool,
    },
}

/// Everything to draw, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Device px.
    pub width: u32,
    /// Device px.
    pub height: u32,
    /// Background.
    pub background: Rgba,
    /// Primitives, back to front.
    pub items: Vec<Item>,
}

/// Data → device transform of one panel.
#[derive(Clone, Copy, Debug)]
struct Xf {
    plot: Rect,
    x: (f64, f64),
    y: (f64, f64),
}

impl Xf {
    fn p(&self, d: [f64; 2]) -> [f32; 2] {
        let fx = (d[0] - self.x.0) / (self.x.1 - self.x.0);
        let fy = (d[1] - self.y.0) / (self.y.1 - self.y.0);
        [
            self.plot.x0 + (fx as f32) * self.plot.w(),
            self.plot.y1 - (fy as f32) * self.plot.h(),
        ]
    }
    /// Device px per data unit along x.
    fn ppu(&self) -> f32 {
        self.plot.w() / (self.x.1 - self.x.0) as f32
    }
}

/// Text metrics used for margins.
fn text_width(s: &str, size: f32) -> f32 {
    layout_line(s, size).width
}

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
                let half = 0.5 * r.snake.link_length();
                for [x, y, th] in r.link_poses_world() {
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

fn resolve_ticks(t: &Ticks, r: (f64, f64), target: usize) -> Vec<ticks::Tick> {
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
        Ticks::Given(v) => v.iter().filter(|(x, _)| inside(*x)).cloned().collect(),
        Ticks::None => Vec::new(),
    }
}

/// Sizes derived from the figure's base font size and scale.
#[derive(Clone, Copy)]
struct Metrics {
    s: f32,
    tick_font: f32,
    label_font: f32,
    title_font: f32,
    tick_len: f32,
    frame: f32,
}

/// Lays a figure out. Pure: the same figure always gives the same scene.
#[must_use]
pub fn layout(fig: &Figure) -> Scene {
    let (w, h) = fig.pixel_size();
    let s = fig.scale.max(0.01);
    let m = Metrics {
        s,
        tick_font: fig.font_size * s,
        label_font: fig.font_size * 1.17 * s,
        title_font: fig.font_size * 1.33 * s,
        tick_len: 4.0 * s,
        frame: (1.0 * s).max(1.0),
    };
    let mut items = Vec::new();
    let mut top = 0.0;
    if let Some(t) = &fig.title {
        let size = fig.font_size * 1.5 * s;
        top = size * 1.9;
        items.push(Item::Text {
            pos: [w as f32 / 2.0, size * 1.35],
            text: t.clone(),
            size,
            color: Rgba::DARK,
            anchor: Anchor::Center,
            rotated: false,
        });
    }
    let (rows, cols) = fig.grid;
    let cw = w as f32 / cols as f32;
    let ch = (h as f32 - top) / rows as f32;
    for p in &fig.panels {
        let (r, c) = p.cell;
        let (sr, sc) = p.span;
        let cell = Rect {
            x0: c as f32 * cw,
            y0: top + r as f32 * ch,
            x1: ((c + sc).min(cols)) as f32 * cw,
            y1: top + ((r + sr).min(rows)) as f32 * ch,
        };
        layout_panel(p, cell, m, &mut items);
    }
    Scene {
        width: w,
        height: h,
        background: fig.background,
        items,
    }
}

#[allow(clippy::too_many_lines)]
fn layout_panel(p: &Panel, cell: Rect, m: Metrics, items: &mut Vec<Item>) {
    let s = m.s;
    let (bounds, exact) = data_bounds(p);
    let b = bounds.unwrap_or([0.0, 1.0, 0.0, 1.0]);
    let xr = p.x.range.unwrap_or_else(|| padded(b[0], b[1], !exact));
    let yr = p.y.range.unwrap_or_else(|| padded(b[2], b[3], !exact));
    let xr = if xr.1 > xr.0 {
        xr
    } else {
        padded(xr.0, xr.0, false)
    };
    let yr = if yr.1 > yr.0 {
        yr
    } else {
        padded(yr.0, yr.0, false)
    };
    // About one tick per 100 logical px (matplotlib shows 5 on a 4-inch axis).
    let target = |len: f32| ((len / (100.0 * s)) as usize).clamp(3, 8);
    let xt = resolve_ticks(&p.x.ticks, xr, target(cell.w()));
    let yt = resolve_ticks(&p.y.ticks, yr, target(cell.h()));

    // The heat map the colorbar describes, and the contour levels it marks.
    let heat = p.layers.iter().find_map(|l| match l {
        Layer::Heatmap(h) => Some(h),
        _ => None,
    });
    let cbar = p.colorbar.as_ref().zip(heat);
    let cbar_range = heat.map(super::Heatmap::resolved_range);
    let cbar_ticks = cbar_range
        .map(|(lo, hi)| ticks::nice(lo, hi, target(cell.h()).max(5)))
        .unwrap_or_default();

    let pad = 6.0 * s;
    let ytick_w = yt
        .iter()
        .map(|t| text_width(&t.1, m.tick_font))
        .fold(0.0, f32::max);
    let left =
        pad + if p.y.label.is_empty() {
            0.0
        } else {
            m.label_font * 1.95
        } + ytick_w
            + m.tick_len
            + 4.0 * s;
    let bottom =
        pad + if p.x.label.is_empty() {
            0.0
        } else {
            m.label_font * 1.45
        } + m.tick_font * 1.25
            + m.tick_len
            + 3.0 * s;
    let top = pad
        + if p.title.is_some() {
            m.title_font * 1.6
        } else {
            4.0 * s
        };
    let bar_gap = 12.0 * s;
    let bar_w = 14.0 * s;
    let right = if let Some((cb, _)) = cbar {
        let lw = cbar_ticks
            .iter()
            .map(|t| text_width(&t.1, m.tick_font))
            .fold(0.0, f32::max);
        pad + bar_gap
            + bar_w
            + m.tick_len
            + 4.0 * s
            + lw
            + if cb.label.is_empty() {
                0.0
            } else {
                m.label_font * 1.6
            }
    } else {
        pad + 10.0 * s
    };
    let mut plot = Rect {
        x0: cell.x0 + left,
        y0: cell.y0 + top,
        x1: cell.x1 - right,
        y1: cell.y1 - bottom,
    };
    if plot.w() < 8.0 || plot.h() < 8.0 {
        return;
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
    plot = Rect {
        x0: plot.x0.round(),
        y0: plot.y0.round(),
        x1: plot.x1.round(),
        y1: plot.y1.round(),
    };
    let xf = Xf { plot, x: xr, y: yr };
    let clip = Some(plot);
    let grid_color = Rgba::rgb(225, 225, 225);
    if p.x.grid {
        for (v, _) in &xt {
            let x = xf.p([*v, yr.0])[0];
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
        for (v, _) in &yt {
            let y = xf.p([xr.0, *v])[1];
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

    for l in &p.layers {
        layer_items(l, &xf, m, clip, items);
    }

    // Frame, ticks, tick labels.
    let f = m.frame;
    let dark = Rgba::DARK;
    for r in [
        Rect {
            x0: plot.x0 - f,
            y0: plot.y0 - f,
            x1: plot.x1 + f,
            y1: plot.y0,
        },
        Rect {
            x0: plot.x0 - f,
            y0: plot.y1,
            x1: plot.x1 + f,
            y1: plot.y1 + f,
        },
        Rect {
            x0: plot.x0 - f,
            y0: plot.y0,
            x1: plot.x0,
            y1: plot.y1,
        },
        Rect {
            x0: plot.x1,
            y0: plot.y0,
            x1: plot.x1 + f,
            y1: plot.y1,
        },
    ] {
        items.push(Item::Rect {
            rect: r,
            color: dark,
            clip: None,
        });
    }
    for (v, label) in &xt {
        let x = xf.p([*v, yr.0])[0];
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
                plot.y1 + f + m.tick_len + 3.0 * s + cap_height(m.tick_font),
            ],
            text: label.clone(),
            size: m.tick_font,
            color: dark,
            anchor: Anchor::Center,
            rotated: false,
        });
    }
    for (v, label) in &yt {
        let y = xf.p([xr.0, *v])[1];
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
                plot.x0 - f - m.tick_len - 3.0 * s,
                y + 0.5 * cap_height(m.tick_font),
            ],
            text: label.clone(),
            size: m.tick_font,
            color: dark,
            anchor: Anchor::Right,
            rotated: false,
        });
    }
    if !p.x.label.is_empty() {
        items.push(Item::Text {
            pos: [
                0.5 * (plot.x0 + plot.x1),
                plot.y1 + f + m.tick_len + 3.0 * s + m.tick_font * 1.25 + m.label_font * 1.0,
            ],
            text: p.x.label.clone(),
            size: m.label_font,
            color: dark,
            anchor: Anchor::Center,
            rotated: false,
        });
    }
    if !p.y.label.is_empty() {
        // Rotated: the baseline is a vertical line at this x.
        items.push(Item::Text {
            pos: [
                // Subscripts hang below the (vertical) baseline by about 0.45 em.
                plot.x0 - f - m.tick_len - 4.0 * s - ytick_w - m.label_font * 0.8,
                0.5 * (plot.y0 + plot.y1),
            ],
            text: p.y.label.clone(),
            size: m.label_font,
            color: dark,
            anchor: Anchor::Center,
            rotated: true,
        });
    }
    if let Some(t) = &p.title {
        items.push(Item::Text {
            pos: [0.5 * (plot.x0 + plot.x1), plot.y0 - f - m.title_font * 0.55],
            text: t.clone(),
            size: m.title_font,
            color: dark,
            anchor: Anchor::Center,
            rotated: false,
        });
    }

    if let Some(pos) = p.legend {
        legend_items(p, pos, plot, m, items);
    }

    if let (Some((cb, hm)), Some((lo, hi))) = (cbar, cbar_range) {
        let bar = Rect {
            x0: plot.x1 + bar_gap,
            y0: plot.y0,
            x1: (plot.x1 + bar_gap + bar_w).round(),
            y1: plot.y1,
        };
        items.push(Item::Colorbar {
            rect: bar,
            colormap: hm.colormap,
        });
        let vy = |v: f64| bar.y1 - (((v - lo) / (hi - lo)) as f32) * bar.h();
        // Contour levels of the first contour layer, as lines across the bar.
        if let Some(c) = p.layers.iter().find_map(|l| match l {
            Layer::Contours(c) => Some(c),
            _ => None,
        }) {
            for lv in c.resolved_levels() {
                if lv > lo && lv < hi {
                    let y = vy(lv);
                    items.push(Item::Rect {
                        rect: Rect {
                            x0: bar.x0,
                            y0: y - 0.5 * f,
                            x1: bar.x1,
                            y1: y + 0.5 * f,
                        },
                        color: c.color,
                        clip: None,
                    });
                }
            }
        }
        for r in [
            Rect {
                x0: bar.x0 - f,
                y0: bar.y0 - f,
                x1: bar.x1 + f,
                y1: bar.y0,
            },
            Rect {
                x0: bar.x0 - f,
                y0: bar.y1,
                x1: bar.x1 + f,
                y1: bar.y1 + f,
            },
            Rect {
                x0: bar.x0 - f,
                y0: bar.y0,
                x1: bar.x0,
                y1: bar.y1,
            },
            Rect {
                x0: bar.x1,
                y0: bar.y0,
                x1: bar.x1 + f,
                y1: bar.y1,
            },
        ] {
            items.push(Item::Rect {
                rect: r,
                color: dark,
                clip: None,
            });
        }
        let mut lw = 0.0f32;
        for (v, label) in &cbar_ticks {
            let y = vy(*v);
            items.push(Item::Rect {
                rect: Rect {
                    x0: bar.x1 + f,
                    y0: y - 0.5 * f,
                    x1: bar.x1 + f + m.tick_len,
                    y1: y + 0.5 * f,
                },
                color: dark,
                clip: None,
            });
            items.push(Item::Text {
                pos: [
                    bar.x1 + f + m.tick_len + 3.0 * s,
                    y + 0.5 * cap_height(m.tick_font),
                ],
                text: label.clone(),
                size: m.tick_font,
                color: dark,
                anchor: Anchor::Left,
                rotated: false,
            });
            lw = lw.max(text_width(label, m.tick_font));
        }
        if !cb.label.is_empty() {
            items.push(Item::Text {
                pos: [
                    bar.x1 + f + m.tick_len + 3.0 * s + lw + m.label_font * 1.1,
                    0.5 * (bar.y0 + bar.y1),
                ],
                text: cb.label.clone(),
                size: m.label_font,
                color: dark,
                anchor: Anchor::Center,
                rotated: true,
            });
        }
    }
}

/// Drops points closer than `tol` px to the last kept one (keeps the ends).
fn simplify(points: Vec<[f32; 2]>, tol: f32) -> Vec<[f32; 2]> {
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
fn arrowhead(tip: [f32; 2], dir: [f32; 2], len: f32, color: Rgba, clip: Option<Rect>) -> Item {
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
fn along(points: &[[f32; 2]], at: f32) -> Option<([f32; 2], [f32; 2])> {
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

fn path_length(points: &[[f32; 2]]) -> f32 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

#[allow(clippy::too_many_lines)]
fn layer_items(l: &Layer, xf: &Xf, m: Metrics, clip: Option<Rect>, items: &mut Vec<Item>) {
    let s = m.s;
    match l {
        Layer::Heatmap(h) => {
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
            items.push(Item::Heatmap {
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
        Layer::Contours(c) => {
            use rayon::prelude::*;
            let width = c.width * s;
            // Levels are independent: extract them in parallel, emit in order.
            let per_level: Vec<Vec<Item>> = c
                .resolved_levels()
                .par_iter()
                .map(|&lv| {
                    let dash = (c.negative_dashed && lv < -1e-12).then_some((4.0 * s, 2.5 * s));
                    contour::contour(&c.grid, lv)
                        .into_iter()
                        .filter_map(|line| {
                            let pts = simplify(line.iter().map(|&q| xf.p(q)).collect(), 0.75 * s);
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
            items.extend(per_level.into_iter().flatten());
        }
        Layer::Polyline(pl) => {
            let pts: Vec<[f32; 2]> = pl.points.iter().map(|&q| xf.p(q)).collect();
            let width = pl.width * s;
            items.push(Item::Line {
                points: pts.clone(),
                width,
                color: pl.color,
                dash: pl.dash.map(|(a, b)| (a * s, b * s)),
                cap: Cap::Round,
                clip,
            });
            if pl.arrows > 0 {
                let len = path_length(&pts);
                let head = (6.0 * width).max(12.0 * s);
                for k in 0..pl.arrows {
                    let at = (k as f32 + 0.5) / pl.arrows as f32 * len;
                    if let Some((p, d)) = along(&pts, at) {
                        let tip = [p[0] + d[0] * head * 0.5, p[1] + d[1] * head * 0.5];
                        items.push(arrowhead(tip, d, head, pl.color, clip));
                    }
                }
            }
            if pl.start_marker {
                if let Some(&p0) = pts.first() {
                    let r = (2.4 * width).max(5.0 * s);
                    items.push(Item::Disc {
                        center: p0,
                        radius: r,
                        color: Rgba::WHITE,
                        clip,
                    });
                    items.push(Item::Disc {
                        center: p0,
                        radius: r - 1.2 * s,
                        color: pl.color,
                        clip,
                    });
                }
            }
        }
        Layer::Quiver(q) => {
            let width = q.width * s;
            for (t, h) in q.scaled() {
                let (a, b) = (xf.p(t), xf.p(h));
                let d = [b[0] - a[0], b[1] - a[1]];
                let len = d[0].hypot(d[1]);
                if len < 0.5 * s {
                    continue;
                }
                let dir = [d[0] / len, d[1] / len];
                let head = (0.35 * len).min(7.0 * s).max(2.5 * width);
                if len > head {
                    let end = [b[0] - dir[0] * head * 0.8, b[1] - dir[1] * head * 0.8];
                    items.push(Item::Line {
                        points: vec![a, end],
                        width,
                        color: q.color,
                        dash: None,
                        cap: Cap::Butt,
                        clip,
                    });
                }
                items.push(arrowhead(b, dir, head.min(len), q.color, clip));
            }
        }
        Layer::Robot(r) => {
            let ppu = xf.ppu();
            let rl = r.snake.link_length();
            let bg = Rgba::WHITE;
            let link_c = r.color.mix(bg, r.fade);
            let wheel_c = Rgba::rgb(20, 20, 20).mix(bg, r.fade);
            let joint_c = Rgba::rgb(235, 235, 235).mix(bg, r.fade);
            let joint_edge = Rgba::rgb(20, 20, 20).mix(bg, r.fade);
            let cmd_c = Rgba::rgb(230, 90, 20).mix(bg, r.fade);
            let poses = r.link_poses_world();
            let bar_w = (0.12 * rl as f32 * ppu).max(2.0 * s);
            let wheel_w = (0.08 * rl as f32 * ppu).max(1.5 * s);
            let jr = (0.075 * rl as f32 * ppu).max(2.2 * s);
            let half = 0.5 * rl;
            let ends = |p: &[f64; 3]| {
                let (sn, cs) = p[2].sin_cos();
                (
                    xf.p([p[0] - half * cs, p[1] - half * sn]),
                    xf.p([p[0] + half * cs, p[1] + half * sn]),
                )
            };
            for p in &poses {
                let (a, b) = ends(p);
                items.push(Item::Line {
                    points: vec![a, b],
                    width: bar_w,
                    color: link_c,
                    dash: None,
                    cap: Cap::Butt,
                    clip,
                });
            }
            for p in &poses {
                // Wheel axle across the link centre.
                let (sn, cs) = p[2].sin_cos();
                let wl = 0.22 * rl;
                let a = xf.p([p[0] + wl * sn, p[1] - wl * cs]);
                let b = xf.p([p[0] - wl * sn, p[1] + wl * cs]);
                items.push(Item::Line {
                    points: vec![a, b],
                    width: wheel_w,
                    color: wheel_c,
                    dash: None,
                    cap: Cap::Butt,
                    clip,
                });
            }
            for (k, p) in poses.iter().enumerate().take(poses.len().saturating_sub(1)) {
                let (_, b) = ends(p);
                let joint = k + 1;
                let cmd = r.commanded.contains(&joint);
                let rad = if cmd { jr * 1.35 } else { jr };
                items.push(Item::Disc {
                    center: b,
                    radius: rad,
                    color: joint_edge,
                    clip,
                });
                items.push(Item::Disc {
                    center: b,
                    radius: rad - (0.9 * s).min(rad * 0.4),
                    color: if cmd { cmd_c } else { joint_c },
                    clip,
                });
            }
        }
        Layer::Markers(mk) => {
            let size = mk.size * s;
            for &q in &mk.points {
                let c = xf.p(q);
                items.push(match mk.shape {
                    MarkerShape::Circle => Item::Disc {
                        center: c,
                        radius: size / 2.0,
                        color: mk.color,
                        clip,
                    },
                    MarkerShape::Square => Item::Rect {
                        rect: Rect {
                            x0: c[0] - size / 2.0,
                            y0: c[1] - size / 2.0,
                            x1: c[0] + size / 2.0,
                            y1: c[1] + size / 2.0,
                        },
                        color: mk.color,
                        clip,
                    },
                    MarkerShape::Triangle => Item::Triangle {
                        pts: [
                            [c[0], c[1] - size * 0.6],
                            [c[0] - size * 0.55, c[1] + size * 0.4],
                            [c[0] + size * 0.55, c[1] + size * 0.4],
                        ],
                        color: mk.color,
                        clip,
                    },
                });
            }
        }
        Layer::Text(t) => {
            let size = t.size * s;
            let p = xf.p(t.pos);
            items.push(Item::Text {
                pos: [p[0], p[1] + 0.5 * cap_height(size)],
                text: t.text.clone(),
                size,
                color: t.color,
                anchor: t.anchor,
                rotated: false,
            });
        }
        Layer::Shape(Shape::Circle {
            center,
            radius,
            fill,
            stroke,
        }) => {
            let c = xf.p(*center);
            let r = (*radius as f32) * xf.ppu();
            items.push(Item::Disc {
                center: c,
                radius: r,
                color: *stroke,
                clip,
            });
            items.push(Item::Disc {
                center: c,
                radius: (r - 1.5 * s).max(0.0),
                color: *fill,
                clip,
            });
        }
        Layer::Shape(Shape::Rect {
            min,
            max,
            fill,
            stroke,
        }) => {
            let a = xf.p([min[0], max[1]]);
            let b = xf.p([max[0], min[1]]);
            let o = 1.5 * s;
            items.push(Item::Rect {
                rect: Rect {
                    x0: a[0],
                    y0: a[1],
                    x1: b[0],
                    y1: b[1],
                },
                color: *stroke,
                clip,
            });
            items.push(Item::Rect {
                rect: Rect {
                    x0: a[0] + o,
                    y0: a[1] + o,
                    x1: b[0] - o,
                    y1: b[1] - o,
                },
                color: *fill,
                clip,
            });
        }
    }
}

fn legend_items(p: &Panel, pos: Legend, plot: Rect, m: Metrics, items: &mut Vec<Item>) {
    let s = m.s;
    let entries: Vec<(&str, &Layer)> = p
        .layers
        .iter()
        .filter_map(|l| match l {
            Layer::Polyline(pl) => pl.label.as_deref().map(|t| (t, l)),
            Layer::Markers(mk) => mk.label.as_deref().map(|t| (t, l)),
            _ => None,
        })
        .collect();
    if entries.is_empty() {
        return;
    }
    let font = m.tick_font;
    let row = font * 1.45;
    let sample = 24.0 * s;
    let tw = entries
        .iter()
        .map(|(t, _)| text_width(t, font))
        .fold(0.0, f32::max);
    let bw = 8.0 * s + sample + 6.0 * s + tw + 8.0 * s;
    let bh = row * entries.len() as f32 + 8.0 * s;
    let inset = 8.0 * s;
    let (x0, y0) = match pos {
        Legend::UpperRight => (plot.x1 - inset - bw, plot.y0 + inset),
        Legend::UpperLeft => (plot.x0 + inset, plot.y0 + inset),
        Legend::LowerRight => (plot.x1 - inset - bw, plot.y1 - inset - bh),
        Legend::LowerLeft => (plot.x0 + inset, plot.y1 - inset - bh),
    };
    let bx = Rect {
        x0,
        y0,
        x1: x0 + bw,
        y1: y0 + bh,
    };
    let f = m.frame;
    items.push(Item::Rect {
        rect: Rect {
            x0: bx.x0 - f,
            y0: bx.y0 - f,
            x1: bx.x1 + f,
            y1: bx.y1 + f,
        },
        color: Rgba::rgb(200, 200, 200),
        clip: None,
    });
    items.push(Item::Rect {
        rect: bx,
        color: Rgba([255, 255, 255, 235]),
        clip: None,
    });
    for (k, (text, l)) in entries.iter().enumerate() {
        let cy = y0 + 4.0 * s + row * (k as f32 + 0.5);
        let sx0 = x0 + 8.0 * s;
        match l {
            Layer::Polyline(pl) => items.push(Item::Line {
                points: vec![[sx0, cy], [sx0 + sample, cy]],
                width: pl.width * s,
                color: pl.color,
                dash: pl.dash.map(|(a, b)| (a * s, b * s)),
                cap: Cap::Butt,
                clip: None,
            }),
            Layer::Markers(mk) => items.push(Item::Disc {
                center: [sx0 + sample / 2.0, cy],
                radius: mk.size * s / 2.0,
                color: mk.color,
                clip: None,
            }),
            _ => {}
        }
        items.push(Item::Text {
            pos: [sx0 + sample + 6.0 * s, cy + 0.5 * cap_height(font)],
            text: (*text).to_string(),
            size: font,
            color: Rgba::DARK,
            anchor: Anchor::Left,
            rotated: false,
        });
    }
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
