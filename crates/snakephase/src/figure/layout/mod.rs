//! Layout: turns a [`Figure`] into a [`Scene`] of device-pixel primitives
//! (y down, origin top left). [`layout`] places panels in the figure grid;
//! for each panel `axes` fits ranges, ticks and margins and draws frame,
//! ticks and labels, one artist per layer kind (`artist`) draws the
//! layers, and `colorbar` and `legend` add theirs. Every size comes
//! from one [`Metrics`]. Both the GPU renderer and the SVG exporter draw
//! only what is in the scene.

mod artist;
mod axes;
mod colorbar;
mod geometry;
mod legend;
mod metrics;

use std::sync::Arc;

pub(crate) use geometry::dashes;
pub use metrics::Metrics;

use super::{Anchor, Aspect, Colormap, Figure, Panel, Rgba, ScalarGrid};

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
    pub(crate) fn w(&self) -> f32 {
        self.x1 - self.x0
    }
    /// Height.
    #[must_use]
    pub(crate) fn h(&self) -> f32 {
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

/// Data → device transform of one panel: data (x, y) in the axis ranges
/// `x`, `y` onto the plot rectangle, y pointing down.
#[derive(Clone, Copy, Debug)]
struct Xf {
    plot: Rect,
    x: (f64, f64),
    y: (f64, f64),
}

impl Xf {
    /// Device position of data point `d`.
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

/// Lays a figure out. Pure: the same figure always gives the same scene.
#[must_use]
pub fn layout(fig: &Figure) -> Scene {
    let (w, h) = fig.pixel_size();
    let m = Metrics::new(fig.font_size, fig.scale);
    let mut items = Vec::new();
    let mut top = 0.0;
    if let Some(t) = &fig.title {
        let size = m.figure_title_font;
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
        layout_panel(p, cell, &m, &mut items);
    }
    Scene {
        width: w,
        height: h,
        background: fig.background,
        items,
    }
}

/// One panel in its grid cell: grid lines, layers, frame and ticks, axis
/// labels and title, legend, colorbar (back to front). When the legend
/// would hide data in every corner and the y range is automatic, the panel
/// is laid out again with head room above the data for it.
fn layout_panel(p: &Panel, cell: Rect, m: &Metrics, items: &mut Vec<Item>) {
    let start = items.len();
    let (xr, yr) = axes::ranges(p);
    if let Some(roomier) = place_panel(p, cell, m, (xr, yr), true, items) {
        items.truncate(start);
        place_panel(p, cell, m, (xr, roomier), false, items);
    }
}

/// [`layout_panel`] over ranges `(xr, yr)`; returns a y range with head
/// room for the legend when `retry` and the legend hides data.
fn place_panel(
    p: &Panel,
    cell: Rect,
    m: &Metrics,
    (xr, yr): ((f64, f64), (f64, f64)),
    retry: bool,
    items: &mut Vec<Item>,
) -> Option<(f64, f64)> {
    let cbar = colorbar::Spec::of(p, m.tick_target(cell.h()));
    // The plot height before y ticks are known: the vertical margins do
    // not depend on them.
    let v_len = cell.h() - axes::Margins::of(p, &[], cbar.as_ref(), m).vertical();
    let yt = axes::fitted_ticks(&p.y.ticks, yr, v_len, false, m);
    let margins = axes::Margins::of(p, &yt, cbar.as_ref(), m);
    let plot = axes::plot_rect(p, cell, &margins, xr, yr)?;
    // Equal aspect may shorten the plot: thin (never widen) the y labels.
    let yt = axes::thinned(yt, yr, plot.h(), false, m);
    let xt = axes::fitted_ticks(&p.x.ticks, xr, plot.w(), true, m);
    let xf = Xf { plot, x: xr, y: yr };
    axes::grid_lines(p, &xf, &xt, &yt, m, items);
    let first = items.len();
    for l in &p.layers {
        artist::layer_items(l, &xf, m, Some(plot), items);
    }
    let drawn = first..items.len();
    axes::frame_and_ticks(&xf, &xt, &yt, m, items);
    axes::labels(p, plot, cell, margins.ytick_w, m, items);
    let mut roomier = None;
    if let Some(pos) = p.legend {
        let data = items[drawn].to_vec();
        let (hidden, band) = legend::items(p, pos, plot, m, &data, items);
        let free = plot.h() - band;
        if retry
            && hidden > 0
            && p.y.range.is_none()
            && p.aspect == Aspect::Auto
            && free > 0.4 * plot.h()
        {
            roomier = Some((yr.0, yr.0 + (yr.1 - yr.0) * f64::from(plot.h() / free)));
        }
    }
    if let Some(cb) = cbar {
        cb.items(p, plot, m, items);
    }
    roomier
}

/// The four frame rectangles of width `f` just outside `r` (top and bottom
/// extend over the corners).
fn frame_rects(r: Rect, f: f32) -> [Rect; 4] {
    [
        Rect {
            x0: r.x0 - f,
            y0: r.y0 - f,
            x1: r.x1 + f,
            y1: r.y0,
        },
        Rect {
            x0: r.x0 - f,
            y0: r.y1,
            x1: r.x1 + f,
            y1: r.y1 + f,
        },
        Rect {
            x0: r.x0 - f,
            y0: r.y0,
            x1: r.x0,
            y1: r.y1,
        },
        Rect {
            x0: r.x1,
            y0: r.y0,
            x1: r.x1 + f,
            y1: r.y1,
        },
    ]
}

/// Text metrics used for margins: the width of a line of markup, px.
fn text_width(s: &str, size: f32) -> f32 {
    super::text::layout_line(s, size).width
}
