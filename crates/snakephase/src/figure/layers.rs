//! The layers a panel stacks, back to front: heat maps, contours,
//! polylines, quivers, robot snapshots, markers, texts and filled shapes.
//! All positions are data coordinates; sizes are logical pixels.

use std::sync::Arc;

use super::{Colormap, Quiver, Rgba, ScalarGrid, ValueRange};

/// A heat map layer: a scalar grid coloured through a colormap in the
/// fragment shader. Masked cells are [`Rgba::MASKED`].
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    /// The values.
    pub grid: Arc<ScalarGrid>,
    /// The colour table.
    pub colormap: Colormap,
    /// The range mapped onto the table.
    pub range: ValueRange,
}

impl Heatmap {
    /// A heat map of `grid`.
    #[must_use]
    pub fn new(grid: Arc<ScalarGrid>, colormap: Colormap, range: ValueRange) -> Self {
        Self {
            grid,
            colormap,
            range,
        }
    }

    /// The resolved [lo, hi] (never empty).
    #[must_use]
    pub(crate) fn resolved_range(&self) -> (f64, f64) {
        self.range.resolve(|| self.grid.range())
    }
}

/// Contour levels.
#[derive(Clone, Debug, PartialEq)]
pub enum Levels {
    /// N levels evenly spaced strictly inside the value range (for a
    /// symmetric range and odd N, 0 is one of them).
    Count(usize),
    /// The given levels.
    Given(Vec<f64>),
}

/// Iso-lines of a scalar grid (marching squares, `contour`).
#[derive(Clone, Debug, PartialEq)]
pub struct Contours {
    /// The values.
    pub grid: Arc<ScalarGrid>,
    /// The levels.
    pub levels: Levels,
    /// Range the automatic levels divide; `None`: the symmetric range for
    /// signed data, else the data range (as a heat map of the grid uses).
    pub range: Option<(f64, f64)>,
    /// Line colour.
    pub color: Rgba,
    /// Line width, logical px.
    pub width: f32,
    /// Draw negative levels dashed (matplotlib's monochrome convention).
    pub negative_dashed: bool,
    /// Legend entry (a line sample in the contours' colour and width).
    pub label: Option<String>,
}

impl Contours {
    /// Black, 0.9 px contours with dashed negative levels.
    #[must_use]
    pub fn new(grid: Arc<ScalarGrid>, levels: Levels) -> Self {
        Self {
            grid,
            levels,
            range: None,
            color: Rgba([20, 20, 20, 255]),
            width: 0.9,
            negative_dashed: true,
            label: None,
        }
    }

    /// The levels to draw, ascending.
    #[must_use]
    pub(crate) fn resolved_levels(&self) -> Vec<f64> {
        match &self.levels {
            Levels::Given(v) => {
                let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
                v.sort_by(f64::total_cmp);
                v
            }
            Levels::Count(n) => {
                let (lo, hi) = self.range.unwrap_or_else(|| {
                    let (a, b) = self
                        .grid
                        .range()
                        .map_or((0.0, 1.0), |(a, b)| (f64::from(a), f64::from(b)));
                    if a < 0.0 && b > 0.0 {
                        let v = a.abs().max(b.abs());
                        (-v, v)
                    } else {
                        (a, b)
                    }
                });
                (1..=*n)
                    .map(|k| lo + (hi - lo) * k as f64 / (*n + 1) as f64)
                    .collect()
            }
        }
    }
}

/// A polyline in data coordinates: a gait loop, a trajectory, a time series.
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// The points.
    pub points: Vec<[f64; 2]>,
    /// Colour.
    pub color: Rgba,
    /// Width, logical px.
    pub width: f32,
    /// Dash pattern (on, off) in logical px, if dashed.
    pub dash: Option<(f32, f32)>,
    /// Number of arrowheads, evenly spaced by arc length, showing the direction of travel.
    pub arrows: usize,
    /// A filled marker at the first point.
    pub start_marker: bool,
    /// Arrowheads point along the net direction of travel (the chord over
    /// the arrow's share of the path) instead of the local tangent: for
    /// workspace paths that oscillate about their course.
    pub net_arrows: bool,
    /// Legend entry.
    pub label: Option<String>,
}

impl Polyline {
    /// A solid 1.5 px line in the first palette colour.
    #[must_use]
    pub fn new(points: Vec<[f64; 2]>) -> Self {
        Self {
            points,
            color: Rgba::PALETTE[0],
            width: 1.5,
            dash: None,
            arrows: 0,
            start_marker: false,
            net_arrows: false,
            label: None,
        }
    }
    /// `n` arrowheads along the net direction of travel (see
    /// [`Self::net_arrows`]).
    #[must_use]
    pub fn net_arrows(mut self, n: usize) -> Self {
        self.arrows = n;
        self.net_arrows = true;
        self
    }
    /// Sets the colour.
    #[must_use]
    pub fn color(mut self, c: Rgba) -> Self {
        self.color = c;
        self
    }
    /// Sets the width (logical px).
    #[must_use]
    pub fn width(mut self, w: f32) -> Self {
        self.width = w;
        self
    }
    /// Dashed: `on` px drawn, `off` px gap.
    #[must_use]
    pub fn dash(mut self, on: f32, off: f32) -> Self {
        self.dash = Some((on, off));
        self
    }
    /// `n` arrowheads along the path.
    #[must_use]
    pub fn arrows(mut self, n: usize) -> Self {
        self.arrows = n;
        self
    }
    /// A marker at the start.
    #[must_use]
    pub fn start_marker(mut self) -> Self {
        self.start_marker = true;
        self
    }
    /// A legend entry.
    #[must_use]
    pub fn label(mut self, l: impl Into<String>) -> Self {
        self.label = Some(l.into());
        self
    }
}

/// A multi-link robot at one configuration (Figs 1, 8, 24), as drawn: the
/// world pose of every link centre and the common link length. Each link
/// is a bar of length `link_length` centred on its pose with a wheel axle
/// across its centre; joints sit between consecutive links.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSnapshot {
    /// World (x, y, θ) of every link centre, link 1 first (x, y in data
    /// units, θ in radians).
    pub link_poses_world: Vec<[f64; 3]>,
    /// Length of one link, data units.
    pub link_length: f64,
    /// Commanded joints (1-based), drawn highlighted.
    pub commanded: Vec<usize>,
    /// Link colour.
    pub color: Rgba,
    /// Fade toward the background, 0 (none) to 1 (gone).
    pub fade: f32,
}

impl RobotSnapshot {
    /// A snapshot in dark blue with no joint highlighted.
    #[must_use]
    pub fn new(link_poses_world: Vec<[f64; 3]>, link_length: f64) -> Self {
        Self {
            link_poses_world,
            link_length,
            commanded: Vec::new(),
            color: Rgba::rgb(40, 70, 130),
            fade: 0.0,
        }
    }
    /// Highlights these joints (1-based).
    #[must_use]
    pub fn commanded(mut self, joints: Vec<usize>) -> Self {
        self.commanded = joints;
        self
    }
    /// Fades toward the background.
    #[must_use]
    pub fn fade(mut self, f: f32) -> Self {
        self.fade = f;
        self
    }
}

/// Marker shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerShape {
    /// A filled disc.
    Circle,
    /// A filled square.
    Square,
    /// A filled upward triangle.
    Triangle,
}

/// Scattered markers (simulation points over a curve, Fig 14).
#[derive(Clone, Debug, PartialEq)]
pub struct Markers {
    /// Positions, data coordinates.
    pub points: Vec<[f64; 2]>,
    /// Shape.
    pub shape: MarkerShape,
    /// Size (diameter), logical px.
    pub size: f32,
    /// Colour.
    pub color: Rgba,
    /// Legend entry.
    pub label: Option<String>,
}

impl Markers {
    /// 6 px discs in the first palette colour.
    #[must_use]
    pub fn new(points: Vec<[f64; 2]>) -> Self {
        Self {
            points,
            shape: MarkerShape::Circle,
            size: 6.0,
            color: Rgba::PALETTE[0],
            label: None,
        }
    }
}

/// Horizontal anchor of a text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The position is the left end.
    Left,
    /// The position is the centre.
    Center,
    /// The position is the right end.
    Right,
}

/// A text at a data position (left-anchored, vertically centred).
#[derive(Clone, Debug, PartialEq)]
pub struct TextLabel {
    /// Position, data coordinates.
    pub pos: [f64; 2],
    /// Text (markup, see the module docs).
    pub text: String,
    /// Font size, logical px.
    pub size: f32,
    /// Colour.
    pub color: Rgba,
    /// Horizontal anchor.
    pub anchor: Anchor,
}

/// A filled shape in data coordinates (an obstacle, Fig 24).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A circle.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius, data units (drawn as an ellipse on unequal axes).
        radius: f64,
        /// Fill.
        fill: Rgba,
        /// Outline.
        stroke: Rgba,
    },
    /// An axis-aligned rectangle.
    Rect {
        /// Lower-left corner.
        min: [f64; 2],
        /// Upper-right corner.
        max: [f64; 2],
        /// Fill.
        fill: Rgba,
        /// Outline.
        stroke: Rgba,
    },
}

impl Shape {
    /// A grey obstacle disc.
    #[must_use]
    pub fn circle(center: [f64; 2], radius: f64) -> Self {
        Self::Circle {
            center,
            radius,
            fill: Rgba::rgb(200, 200, 200),
            stroke: Rgba::rgb(90, 90, 90),
        }
    }
}

/// One thing drawn in a panel, in order (first at the back).
#[derive(Clone, Debug, PartialEq)]
pub enum Layer {
    /// A heat map.
    Heatmap(Heatmap),
    /// Contour lines.
    Contours(Contours),
    /// A polyline.
    Polyline(Polyline),
    /// A vector field.
    Quiver(Quiver),
    /// The robot.
    Robot(RobotSnapshot),
    /// Markers.
    Markers(Markers),
    /// A text.
    Text(TextLabel),
    /// A filled shape.
    Shape(Shape),
}
