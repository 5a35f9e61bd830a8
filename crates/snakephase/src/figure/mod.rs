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
//! let grid = std::sync::Arc::new(ScalarGrid::from_fn((-2.5, 2.5), (-2.5, 2.5), 64, 64, |x, y| {
//!     (x * y).sin()
//! }));
//! let pts: Vec<[f64; 2]> = (0..=200)
//!     .map(|k| { let t = k as f64 / 200.0 * std::f64::consts::TAU; [t.sin(), (t + 1.0).sin()] })
//!     .collect();
//! let panel = Panel::new(PlotAxis::new("α_1").pi_ticks(), PlotAxis::new("α_2").pi_ticks())
//!     .title("dA_x")
//!     .equal_aspect()
//!     .layer(Layer::Heatmap(Heatmap::new(grid.clone(), Colormap::RED_BLUE, ValueRange::Symmetric)))
//!     .layer(Layer::Contours(Contours::new(grid, Levels::Count(7))))
//!     .layer(Layer::Polyline(Polyline::new(pts).color(Rgba::BLACK).width(2.0).arrows(3).start_marker()))
//!     .colorbar(Colorbar::new("dA_x"));
//! let fig = Figure::new(560, 480).panel(panel);
//! ```
//! Two panels side by side: `Figure::new(1100, 480).grid(1, 2).panel(p1.at(0, 0)).panel(p2.at(0, 1))`.
//!
//! A time series: a panel with automatic axes and one [`Polyline`] per
//! signal, each with `.label("α_1")` for the legend (`.legend(Legend::UpperRight)`);
//! `.dash(6.0, 4.0)` for commanded inputs drawn dashed (Fig 6).
//!
//! A quiver plot (Fig 12): `Layer::Quiver(Quiver::new(arrows, spacing))`
//! with (base point, vector) pairs on a sub-sampled grid.
//!
//! A workspace path with the robot (Figs 8, 11, 24): an equal-aspect panel
//! with a `Polyline` of (x, y) positions (`.arrows(n).start_marker()`),
//! `Layer::Robot(RobotSnapshot::new(link_poses_world, link_length))` for each
//! snapshot (`.fade(f)` mixes it toward the background; `.commanded(vec![1])`
//! highlights joints), and an obstacle as `Layer::Shape(Shape::circle([x, y], r))`.
//!
//! This module knows nothing of the robot model or of evaluated fields:
//! `crate::plots` builds layers from those (snapshots from a snake,
//! heat maps and quivers from a field, axis labels of joints).
//!
//! Mixed multi-panel figures (Figs 11, 16): `Figure::grid(rows, cols)` and
//! `Panel::at(row, col).span(rows, cols)` place panels of any kind.

pub mod axes;
pub mod colour;
pub mod contour;
pub mod grid;
pub mod layers;
pub mod layout;
pub mod panel;
pub mod quiver;
pub mod text;
pub mod ticks;

pub use axes::{Aspect, Colorbar, Legend, PlotAxis, Ticks};
pub use colour::{Colormap, Rgba};
pub use grid::{ScalarGrid, ValueRange};
pub use layers::{
    Anchor, Contours, Heatmap, Layer, Levels, MarkerShape, Markers, Polyline, RobotSnapshot, Shape,
    TextLabel,
};
pub use panel::{Figure, Panel};
pub use quiver::Quiver;
