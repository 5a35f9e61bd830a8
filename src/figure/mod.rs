//! Figures as plain data: a [`Figure`] is a grid of [`Panel`]s, each with two
//! axes and a stack of [`Layer`]s (heat maps, contours, polylines, quivers,
//! robot snapshots, markers, text, shapes). Nothing here touches the GPU:
//! [`layout::layout`] turns a figure into a [`layout::Scene`] of pixel-space
//! primitives that both the wgpu renderer (`render::render_png`) and the SVG
//! exporter (`render::svg::to_svg`) draw, so the two always agree.
//!
//! Units: data coordinates are whatever the axes show (radians for shape
//! spaces, link lengths R for workspaces). Every size in the figure (line
//! widths, font sizes, marker sizes, margins) is in *logical pixels*; the
//! output has `width × scale` by `height × scale` device pixels, so
//! `scale = 2` gives high-DPI output with the same layout.
//!
//! Text is a small markup: Unicode is drawn as is (α, θ, ξ, π), and `_x` or
//! `_{xy}` is a subscript, `^2` or `^{..}` a superscript (a smaller, shifted
//! run). So `"dA_θ"`, `"α_1"`, `"ξ_{θ}"` and `"π/2"` all render properly.
//!
//! # Building each kind of figure
//!
//! A shape-space height map with contours and a loop (Fig 4), one panel:
//! ```no_run
//! # use snakephase::figure::*;
//! # fn f(field: &snakephase::field::Field) {
//! let grid = std::sync::Arc::new(ScalarGrid::from_field(field, 0));
//! let pts: Vec<[f64; 2]> = (0..=200)
//!     .map(|k| { let t = k as f64 / 200.0 * std::f64::consts::TAU; [t.sin(), (t + 1.0).sin()] })
//!     .collect();
//! let panel = Panel::new(Axis::new("α_1").pi_ticks(), Axis::new("α_2").pi_ticks())
//!     .title("dA_x")
//!     .equal_aspect()
//!     .layer(Layer::Heatmap(Heatmap::new(grid.clone(), Colormap::RED_BLUE, ValueRange::Symmetric)))
//!     .layer(Layer::Contours(Contours::new(grid, Levels::Count(7))))
//!     .layer(Layer::Polyline(Polyline::new(pts).color(Rgba::BLACK).width(2.0).arrows(3).start_marker()))
//!     .colorbar(Colorbar::new("dA_x"));
//! let fig = Figure::new(560, 480).panel(panel);
//! # }
//! ```
//! Two panels side by side: `Figure::new(1100, 480).grid(1, 2).panel(p1.at(0, 0)).panel(p2.at(0, 1))`.
//!
//! A time series: a panel with automatic axes and one [`Polyline`] per
//! signal, each with `.label("α_1")` for the legend (`.legend(Legend::UpperRight)`);
//! `.dash(6.0, 4.0)` for commanded inputs drawn dashed (Fig 6).
//!
//! A quiver plot (Fig 12): `Layer::Quiver(Quiver::from_field(&field, 21))`
//! sub-samples a two-channel field (A_x, J_k) to about 21 arrows per axis.
//!
//! A workspace path with the robot (Figs 8, 11, 24): an equal-aspect panel
//! with a `Polyline` of (x, y) positions (`.arrows(n).start_marker()`),
//! `Layer::Robot(RobotSnapshot::new(snake, angles, [x, y, θ]))` for each
//! snapshot (`.fade(f)` mixes it toward the background; `.commanded(vec![1])`
//! highlights joints), [`robot_row`] for a row of faded snapshots, and an
//! obstacle as `Layer::Shape(Shape::circle([x, y], r))`.
//!
//! Mixed multi-panel figures (Figs 11, 16): `Figure::grid(rows, cols)` and
//! `Panel::at(row, col).span(rows, cols)` place panels of any kind.

pub mod contour;
pub mod fields;
pub mod layout;
pub mod quiver;
pub mod text;
pub mod ticks;

use std::sync::Arc;

use crate::field::Field;
use crate::model::Snake;

pub use quiver::Quiver;

/// An sRGB colour with straight (not premultiplied) alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    /// Opaque black.
    pub const BLACK: Self = Self([0, 0, 0, 255]);
    /// Opaque white.
    pub const WHITE: Self = Self([255, 255, 255, 255]);
    /// Dark grey for axes and text.
    pub const DARK: Self = Self([34, 34, 34, 255]);
    /// Neutral grey for masked (singular) heat-map cells.
    pub const MASKED: Self = Self([190, 190, 190, 255]);
    /// matplotlib's tab10 palette, for series without a colour of their own.
    pub const PALETTE: [Self; 6] = [
        Self([31, 119, 180, 255]),
        Self([255, 127, 14, 255]),
        Self([44, 160, 44, 255]),
        Self([214, 39, 40, 255]),
        Self([148, 103, 189, 255]),
        Self([140, 86, 75, 255]),
    ];

    /// An opaque colour.
    #[must_use]
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self([r, g, b, 255])
    }

    /// This colour mixed toward `toward` by `t` in 0..=1 (0 = unchanged).
    /// Used for fading snapshots: opaque mixing never double-blends where
    /// two strokes of one snapshot overlap.
    #[must_use]
    pub fn mix(self, toward: Self, t: f32) -> Self {
        let t = t.clamp(0.0, 1.0);
        let mut out = [0u8; 4];
        for (k, o) in out.iter_mut().enumerate() {
            let a = f32::from(self.0[k]);
            let b = f32::from(toward.0[k]);
            *o = (a + (b - a) * t).round() as u8;
        }
        Self(out)
    }

    /// `#rrggbb` for SVG.
    #[must_use]
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0[0], self.0[1], self.0[2])
    }
}

/// A colour table: diverging tables for signed fields (centred at 0),
/// sequential ones for magnitudes. Backed by the `colorous` gradients.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Colormap {
    /// Name as `--colormap` takes it.
    pub name: &'static str,
    /// Whether it is a diverging table (its middle is the zero of a signed field).
    pub diverging: bool,
}

impl Colormap {
    /// ColorBrewer RdBu: negative red, positive blue, as the paper's Fig 4
    /// (the text of §3.3: "negative regions of dA_θ (shown as red in Figure 4)").
    pub const RED_BLUE: Self = Self {
        name: "rdbu",
        diverging: true,
    };
    /// Viridis, for sign-definite quantities.
    pub const VIRIDIS: Self = Self {
        name: "viridis",
        diverging: false,
    };

    /// Every accepted name, diverging ones first.
    pub const NAMES: [&'static str; 12] = [
        "rdbu", "rdylbu", "spectral", "piyg", "prgn", "puor", "brbg", "viridis", "plasma",
        "inferno", "magma", "cividis",
    ];

    /// Looks a colormap up by name (case-insensitive).
    ///
    /// # Errors
    /// A message listing the accepted names.
    pub fn parse(name: &str) -> Result<Self, String> {
        let lower = name.trim().to_ascii_lowercase();
        Self::NAMES
            .iter()
            .position(|n| *n == lower)
            .map(|i| Self {
                name: Self::NAMES[i],
                diverging: i < 7,
            })
            .ok_or_else(|| {
                format!(
                    "unknown colormap '{name}' (expected one of {})",
                    Self::NAMES.join(", ")
                )
            })
    }

    fn gradient(self) -> colorous::Gradient {
        match self.name {
            "rdylbu" => colorous::RED_YELLOW_BLUE,
            "spectral" => colorous::SPECTRAL,
            "piyg" => colorous::PINK_GREEN,
            "prgn" => colorous::PURPLE_GREEN,
            "puor" => colorous::PURPLE_ORANGE,
            "brbg" => colorous::BROWN_GREEN,
            "viridis" => colorous::VIRIDIS,
            "plasma" => colorous::PLASMA,
            "inferno" => colorous::INFERNO,
            "magma" => colorous::MAGMA,
            "cividis" => colorous::CIVIDIS,
            _ => colorous::RED_BLUE,
        }
    }

    /// Entries in the lookup table uploaded to the GPU.
    pub const LUT_SIZE: usize = 256;

    /// The lookup table: [`Self::LUT_SIZE`] RGBA8 entries from t = 0 to 1.
    #[must_use]
    pub fn lut(self) -> Vec<[u8; 4]> {
        let g = self.gradient();
        (0..Self::LUT_SIZE)
            .map(|i| {
                let c = g.eval_continuous(i as f64 / (Self::LUT_SIZE - 1) as f64);
                [c.r, c.g, c.b, 255]
            })
            .collect()
    }

    /// CPU twin of `colormap()` in `shaders/shared/colormap.wgsl`: the LUT
    /// linearly interpolated at t (clamped to 0..=1), rounded to 8 bits.
    #[must_use]
    pub fn eval(lut: &[[u8; 4]], t: f32) -> [u8; 4] {
        let x = t.clamp(0.0, 1.0) * (lut.len() - 1) as f32;
        let i = (x.floor() as usize).min(lut.len() - 2);
        let f = x - i as f32;
        let mut out = [255u8; 4];
        for k in 0..3 {
            let a = f32::from(lut[i][k]) / 255.0;
            let b = f32::from(lut[i + 1][k]) / 255.0;
            out[k] = ((a + (b - a) * f) * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8;
        }
        out
    }
}

/// A scalar field on a regular grid, as a heat map or contours draw it:
/// `values[iy * nx + ix]` at x = x_lo + ix·(x_hi − x_lo)/(nx − 1), the same
/// for y (row 0 at the bottom). Cells with `valid == false` are masked.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarGrid {
    /// x of column 0 and of column nx − 1.
    pub x: (f64, f64),
    /// y of row 0 and of row ny − 1.
    pub y: (f64, f64),
    /// Columns.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Values, row-major; masked points hold 0.
    pub values: Vec<f32>,
    /// Validity mask.
    pub valid: Vec<bool>,
}

impl ScalarGrid {
    /// Channel `channel` of a field (non-finite values are masked).
    #[must_use]
    pub fn from_field(field: &Field, channel: usize) -> Self {
        Self::from_fn_field(field, |v| v[channel.min(v.len() - 1)])
    }

    /// The Euclidean norm of a two-channel field (|A_x| for a vector component).
    #[must_use]
    pub fn magnitude_of(field: &Field) -> Self {
        Self::from_fn_field(field, |v| v.iter().map(|c| c * c).sum::<f64>().sqrt())
    }

    fn from_fn_field(field: &Field, f: impl Fn(&[f64]) -> f64) -> Self {
        let (nx, ny, ch) = (field.nx(), field.ny(), field.channels());
        let mut values = vec![0f32; nx * ny];
        let mut valid = vec![false; nx * ny];
        let mut buf = vec![0.0; ch];
        for iy in 0..ny {
            for ix in 0..nx {
                let mut ok = true;
                for (c, b) in buf.iter_mut().enumerate() {
                    match field.get(ix, iy, c) {
                        Some(v) => *b = v,
                        None => ok = false,
                    }
                }
                if ok {
                    let v = f(&buf) as f32;
                    if v.is_finite() {
                        values[iy * nx + ix] = v;
                        valid[iy * nx + ix] = true;
                    }
                }
            }
        }
        Self {
            x: (field.grid.x.lo, field.grid.x.hi),
            y: (field.grid.y.lo, field.grid.y.hi),
            nx,
            ny,
            values,
            valid,
        }
    }

    /// A grid sampled from `f(x, y)`; non-finite results are masked.
    #[must_use]
    pub fn from_fn(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        f: impl Fn(f64, f64) -> f64,
    ) -> Self {
        let nx = nx.max(2);
        let ny = ny.max(2);
        let mut values = vec![0f32; nx * ny];
        let mut valid = vec![false; nx * ny];
        for iy in 0..ny {
            let yv = y.0 + (y.1 - y.0) * iy as f64 / (ny - 1) as f64;
            for ix in 0..nx {
                let xv = x.0 + (x.1 - x.0) * ix as f64 / (nx - 1) as f64;
                let v = f(xv, yv) as f32;
                if v.is_finite() {
                    values[iy * nx + ix] = v;
                    valid[iy * nx + ix] = true;
                }
            }
        }
        Self {
            x,
            y,
            nx,
            ny,
            values,
            valid,
        }
    }

    /// Smallest and largest valid value.
    #[must_use]
    pub fn range(&self) -> Option<(f32, f32)> {
        let mut out: Option<(f32, f32)> = None;
        for (v, ok) in self.values.iter().zip(&self.valid) {
            if *ok {
                out = Some(match out {
                    None => (*v, *v),
                    Some((lo, hi)) => (lo.min(*v), hi.max(*v)),
                });
            }
        }
        out
    }
}

/// How a heat map's value range is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ValueRange {
    /// [−v, v] with v the largest |value|: 0 sits at the colormap's middle.
    Symmetric,
    /// [min, max] of the valid values.
    Data,
    /// A given [lo, hi].
    Fixed(f64, f64),
}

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
    pub fn resolved_range(&self) -> (f64, f64) {
        let (lo, hi) = match self.range {
            ValueRange::Fixed(lo, hi) => (lo, hi),
            ValueRange::Data => self
                .grid
                .range()
                .map_or((0.0, 1.0), |(a, b)| (f64::from(a), f64::from(b))),
            ValueRange::Symmetric => {
                let v = self
                    .grid
                    .range()
                    .map_or(1.0, |(a, b)| f64::from(a.abs().max(b.abs())));
                (-v, v)
            }
        };
        if hi > lo {
            (lo, hi)
        } else {
            let m = lo.abs().max(1e-12);
            (lo - m, lo + m)
        }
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

/// Iso-lines of a scalar grid (marching squares, [`contour`]).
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
        }
    }

    /// The levels to draw, ascending.
    #[must_use]
    pub fn resolved_levels(&self) -> Vec<f64> {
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
            label: None,
        }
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

/// The m-link robot at one configuration (Figs 1, 8, 24).
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSnapshot {
    /// The robot (m, R).
    pub snake: Snake,
    /// Joint angles α_1..α_{m−1}, radians.
    pub angles_rad: Vec<f64>,
    /// World pose (x, y, θ) of link 1's centre.
    pub pose_world: [f64; 3],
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
    pub fn new(snake: Snake, angles_rad: Vec<f64>, pose_world: [f64; 3]) -> Self {
        Self {
            snake,
            angles_rad,
            pose_world,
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

    /// World (x, y, θ) of every link centre: the model's
    /// `Snake::link_poses_body` composed with `pose_world`.
    #[must_use]
    pub fn link_poses_world(&self) -> Vec<[f64; 3]> {
        let [x0, y0, th0] = self.pose_world;
        let (s, c) = th0.sin_cos();
        self.snake
            .link_poses_body(&self.angles_rad)
            .into_iter()
            .map(|[x, y, th]| [x0 + c * x - s * y, y0 + s * x + c * y, th0 + th])
            .collect()
    }
}

/// Snapshots along a path, the oldest most faded (Figs 8, 24): `poses[k]`
/// and `angles[k]` for each, fading from `max_fade` to 0.
#[must_use]
pub fn robot_row(
    snake: Snake,
    poses_world: &[[f64; 3]],
    angles_rad: &[Vec<f64>],
    commanded: &[usize],
    max_fade: f32,
) -> Vec<Layer> {
    let n = poses_world.len().min(angles_rad.len());
    (0..n)
        .map(|k| {
            let fade = if n > 1 {
                max_fade * (1.0 - k as f32 / (n - 1) as f32)
            } else {
                0.0
            };
            Layer::Robot(
                RobotSnapshot::new(snake, angles_rad[k].clone(), poses_world[k])
                    .commanded(commanded.to_vec())
                    .fade(fade),
            )
        })
        .collect()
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
    /// A grey obstacle rectangle.
    #[must_use]
    pub fn rect(min: [f64; 2], max: [f64; 2]) -> Self {
        Self::Rect {
            min,
            max,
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

/// Tick placement of an axis.
#[derive(Clone, Debug, PartialEq)]
pub enum Ticks {
    /// "Nice" numbers (1, 2, 2.5, 5 × 10^k), about 5–8 ticks.
    Auto,
    /// Multiples of π/2 (or π/4 on short ranges), labelled −π, −π/2, 0, π/2, π.
    Pi,
    /// Given positions and labels.
    Given(Vec<(f64, String)>),
    /// No ticks.
    None,
}

/// One axis of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Label (markup).
    pub label: String,
    /// The range; `None` fits the data (heat maps exactly, others with 4% padding).
    pub range: Option<(f64, f64)>,
    /// Ticks.
    pub ticks: Ticks,
    /// Grid lines at the ticks.
    pub grid: bool,
}

impl Axis {
    /// An axis with automatic range and nice ticks.
    #[must_use]
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            range: None,
            ticks: Ticks::Auto,
            grid: false,
        }
    }
    /// Fixes the range.
    #[must_use]
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
    /// Ticks at multiples of π/2.
    #[must_use]
    pub fn pi_ticks(mut self) -> Self {
        self.ticks = Ticks::Pi;
        self
    }
    /// Grid lines.
    #[must_use]
    pub fn grid(mut self) -> Self {
        self.grid = true;
        self
    }
}

/// Where a legend sits inside the plot area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// Top right.
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

/// A colorbar right of the panel for the panel's first heat map, with nice
/// ticks and lines at the contour levels of the panel's first contour layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Colorbar {
    /// Label beside the bar (markup).
    pub label: String,
}

impl Colorbar {
    /// A labelled colorbar.
    #[must_use]
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
        }
    }
}

/// How the plot area's shape is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aspect {
    /// Fill the cell.
    Auto,
    /// One data unit is as long on x as on y (shape spaces, workspaces).
    Equal,
}

/// One panel: axes, layers, optional legend and colorbar, in a grid cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Title above the plot (markup).
    pub title: Option<String>,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Aspect.
    pub aspect: Aspect,
    /// Layers, back to front.
    pub layers: Vec<Layer>,
    /// Legend of labelled polylines and markers.
    pub legend: Option<Legend>,
    /// Colorbar.
    pub colorbar: Option<Colorbar>,
    /// Grid cell (row, column), 0-based from the top left.
    pub cell: (usize, usize),
    /// Rows and columns spanned.
    pub span: (usize, usize),
}

impl Panel {
    /// An empty panel in cell (0, 0).
    #[must_use]
    pub fn new(x: Axis, y: Axis) -> Self {
        Self {
            title: None,
            x,
            y,
            aspect: Aspect::Auto,
            layers: Vec::new(),
            legend: None,
            colorbar: None,
            cell: (0, 0),
            span: (1, 1),
        }
    }
    /// Sets the title.
    #[must_use]
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = Some(t.into());
        self
    }
    /// Equal aspect.
    #[must_use]
    pub fn equal_aspect(mut self) -> Self {
        self.aspect = Aspect::Equal;
        self
    }
    /// Adds a layer on top.
    #[must_use]
    pub fn layer(mut self, l: Layer) -> Self {
        self.layers.push(l);
        self
    }
    /// Adds layers on top.
    #[must_use]
    pub fn layers(mut self, l: impl IntoIterator<Item = Layer>) -> Self {
        self.layers.extend(l);
        self
    }
    /// A legend.
    #[must_use]
    pub fn legend(mut self, l: Legend) -> Self {
        self.legend = Some(l);
        self
    }
    /// A colorbar.
    #[must_use]
    pub fn colorbar(mut self, c: Colorbar) -> Self {
        self.colorbar = Some(c);
        self
    }
    /// Places the panel in grid cell (row, col).
    #[must_use]
    pub fn at(mut self, row: usize, col: usize) -> Self {
        self.cell = (row, col);
        self
    }
    /// Spans `rows × cols` cells.
    #[must_use]
    pub fn span(mut self, rows: usize, cols: usize) -> Self {
        self.span = (rows.max(1), cols.max(1));
        self
    }
}

/// A whole figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Width, logical px.
    pub width: u32,
    /// Height, logical px.
    pub height: u32,
    /// Device pixels per logical pixel (2 for high-DPI).
    pub scale: f32,
    /// Background.
    pub background: Rgba,
    /// Title over all panels (markup).
    pub title: Option<String>,
    /// Grid rows and columns.
    pub grid: (usize, usize),
    /// Panels.
    pub panels: Vec<Panel>,
    /// Base font size, logical px (tick labels; labels and titles are larger).
    pub font_size: f32,
    /// Extra PNG text chunks / SVG metadata (key, value): the command line
    /// or configuration that made the figure.
    pub metadata: Vec<(String, String)>,
}

impl Figure {
    /// An empty white figure of `width × height` logical px, one cell.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            scale: 1.0,
            background: Rgba::WHITE,
            title: None,
            grid: (1, 1),
            panels: Vec::new(),
            font_size: 12.0,
            metadata: Vec::new(),
        }
    }
    /// A grid of `rows × cols` cells.
    #[must_use]
    pub fn grid(mut self, rows: usize, cols: usize) -> Self {
        self.grid = (rows.max(1), cols.max(1));
        self
    }
    /// Adds a panel.
    #[must_use]
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }
    /// Sets the title.
    #[must_use]
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = Some(t.into());
        self
    }
    /// Sets the scale.
    #[must_use]
    pub fn scale(mut self, s: f32) -> Self {
        self.scale = s;
        self
    }
    /// Adds a metadata entry.
    #[must_use]
    pub fn meta(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.metadata.push((key.into(), value.into()));
        self
    }
    /// Output size in device pixels.
    #[must_use]
    pub fn pixel_size(&self) -> (u32, u32) {
        (
            ((self.width as f32) * self.scale).round().max(1.0) as u32,
            ((self.height as f32) * self.scale).round().max(1.0) as u32,
        )
    }
}

/// The display name of a field component in figure markup: `dA_x`,
/// `dA_θ`, `A_θ`, `dJ_3`, `det`.
#[must_use]
pub fn component_label(c: crate::field::Component) -> String {
    c.name().replace("theta", "θ")
}

/// The axis name of a joint: `α_3` (renders as α₃).
#[must_use]
pub fn joint_label(joint_number: usize) -> String {
    format!("α_{{{joint_number}}}")
}
