//! Golden images of every kind of figure, rendered on lavapipe and on
//! llvmpipe and compared with NVIDIA FLIP against `tests/golden/*.png`
//! (comparison: `tests/common/golden.rs`). Fields are evaluated by the CPU
//! reference on small grids so the goldens test the renderer only.

use std::f64::consts::PI;
use std::sync::Arc;

use crate::common::golden::{check, Thresholds};
use snakephase::field::{self, Arctan, Axis as GridAxis, BodyRow, Component, ShapeGrid};
use snakephase::figure::*;
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{field_figure, quiver_of, sinusoid_loop, FieldPanelOptions};
use snakephase::plots::robot::{robot_row, snapshot};

/// One threshold for both backends. Measured on the 2-core build machine
/// (Mesa llvmpipe LLVM 15.0.6, 256 bits, through Vulkan = lavapipe, which
/// renders the goldens, and through GL): lavapipe reproduces its goldens
/// exactly (mean 0, p99.9 0); llvmpipe/GL differs only in the heat-map
/// fragment arithmetic: worst case heightmap_two_panel, mean 1e-5 and
/// p99.9 2.2e-3; text_greek_subscripts p99.9 1e-4; all others 0. The limits leave ≥ 10× headroom over
/// that and are well below what a real change gives: removing the gait loop
/// from heightmap_two_panel gives mean 0.0156 and p99.9 0.98
/// (`golden_detects_a_missing_loop`).
const LIMITS: Thresholds = Thresholds {
    mean: 0.001,
    percentile: 0.999,
    at_percentile: 0.05,
};

fn three_link_grid(n: usize) -> ShapeGrid {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let ax = GridAxis::new(-2.5, 2.5, n).unwrap();
    ShapeGrid::new(snake, cmd, ax, ax)
}

fn heightmap_figure(with_loop: bool) -> Figure {
    let grid = three_link_grid(96);
    let fields: Vec<_> = [Component::DA(BodyRow::X), Component::DA(BodyRow::Theta)]
        .iter()
        .map(|&c| field::cpu::evaluate(&grid, c, Some(Arctan(10.0))).unwrap())
        .collect();
    let opts = FieldPanelOptions {
        contours: 7,
        quiver: false,
        gait_loop: with_loop.then(|| sinusoid_loop(0.3, 1.0, -0.3, 1.0, PI / 2.0, 120)),
        colormap: None,
    };
    let mut fig = field_figure(&fields, &opts);
    fig.width = 512;
    fig.height = 240;
    fig.font_size = 9.0;
    fig
}

/// Fig 4: dA_x and dA_θ of the 3-link robot, arctan 10, 7 contours, a loop.
#[test]
fn golden_heightmap_two_panel() {
    check("heightmap_two_panel", &heightmap_figure(true), LIMITS);
}

/// The comparison can fail: the same figure without its gait loop is far
/// outside the limits.
#[test]
fn golden_detects_a_missing_loop() {
    let ctx = crate::common::golden::context(snakephase::gpu::Backend::Vulkan);
    let with = snakephase::render::render_rgba(&ctx, &heightmap_figure(true)).unwrap();
    let without = snakephase::render::render_rgba(&ctx, &heightmap_figure(false)).unwrap();
    let (mean, pct, _) = crate::common::golden::flip_stats(&with, &without, LIMITS.percentile);
    eprintln!("missing loop: FLIP mean {mean:.5}, p99.9 {pct:.5}");
    assert!(
        mean > 3.0 * LIMITS.mean && pct > 3.0 * LIMITS.at_percentile,
        "mean {mean}, p {pct}"
    );
}

/// Fig 12: the ξ_x vector field with a trajectory through α1 = α2 where α̇1 = −α̇2.
#[test]
fn golden_quiver() {
    let grid = three_link_grid(64);
    let f = field::cpu::evaluate(&grid, Component::A(BodyRow::X), None).unwrap();
    let traj: Vec<[f64; 2]> = (0..=100)
        .map(|k| {
            let t = PI * 2.0 * k as f64 / 100.0;
            [1.2 * t.cos(), -1.2 * t.cos() + 0.6 * t.sin()]
        })
        .collect();
    let panel = Panel::new(PlotAxis::new("α_1"), PlotAxis::new("α_2"))
        .equal_aspect()
        .title("ξ_x row of −A")
        .layer(Layer::Quiver(quiver_of(&f, 15)))
        .layer(Layer::Polyline(
            Polyline::new(traj)
                .color(Rgba::PALETTE[3])
                .width(2.0)
                .arrows(2)
                .start_marker(),
        ));
    let mut fig = Figure::new(340, 320).panel(panel);
    fig.font_size = 10.0;
    check("quiver", &fig, LIMITS);
}

fn zigzag(k: usize) -> Vec<f64> {
    let t = k as f64 * 0.9;
    vec![
        0.5 * t.cos(),
        0.5 * (t + 2.0).cos(),
        0.45 * (t + 4.0).cos(),
        0.4 * (t + 6.0).cos(),
    ]
}

/// Figs 8 and 24: a row of 5-link snapshots, the oldest faded, commanded
/// joints α1, α2 highlighted.
#[test]
fn golden_robot_row() {
    let snake = Snake::new(5, 1.0).unwrap();
    let poses: Vec<[f64; 3]> = (0..4)
        .map(|k| [k as f64 * 6.0, 0.0, 0.1 * k as f64])
        .collect();
    let angles: Vec<Vec<f64>> = (0..4).map(zigzag).collect();
    let panel = Panel::new(
        PlotAxis::new("x / R"),
        PlotAxis::new("y / R").range(-1.0, 1.6),
    )
    .equal_aspect()
    .title("5-link snapshots")
    .layers(robot_row(snake, &poses, &angles, &[1, 2], 0.7));
    let mut fig = Figure::new(512, 180).panel(panel);
    fig.font_size = 10.0;
    check("robot_row", &fig, LIMITS);
}

fn workspace_path() -> Vec<[f64; 2]> {
    (0..=150)
        .map(|k| {
            let s = k as f64 / 150.0 * 10.0;
            [s, 1.5 * (s / 3.0).sin() + 0.15 * (3.0 * s).sin()]
        })
        .collect()
}

/// Fig 24: a workspace path with direction arrows, a start marker, an
/// obstacle and robot snapshots.
#[test]
fn golden_workspace_path() {
    let snake = Snake::new(4, 1.0).unwrap();
    let path = workspace_path();
    let snaps: Vec<Layer> = [20usize, 75, 130]
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let p = path[k];
            let q = path[k + 1];
            let th = (q[1] - p[1]).atan2(q[0] - p[0]);
            Layer::Robot(
                snapshot(snake, &[0.4, -0.5, 0.4], [p[0], p[1], th])
                    .commanded(vec![1])
                    .fade(0.6 - 0.3 * i as f32),
            )
        })
        .collect();
    let panel = Panel::new(PlotAxis::new("x / R").grid(), PlotAxis::new("y / R").grid())
        .equal_aspect()
        .title("workspace")
        .layer(Layer::Shape(Shape::circle([5.0, -1.2], 0.9)))
        .layer(Layer::Polyline(
            Polyline::new(path)
                .width(1.8)
                .arrows(4)
                .start_marker()
                .label("path"),
        ))
        .layers(snaps)
        .legend(Legend::UpperRight);
    let mut fig = Figure::new(420, 300).panel(panel);
    fig.font_size = 10.0;
    check("workspace_path", &fig, LIMITS);
}

/// Fig 11: time series (top left), shape-space loops (right, two rows
/// tall), workspace (bottom left).
#[test]
fn golden_multi_panel() {
    let ts: Vec<f64> = (0..=200).map(|k| k as f64 * 0.1).collect();
    let series = |f: &dyn Fn(f64) -> f64| ts.iter().map(|&t| [t, f(t)]).collect::<Vec<_>>();
    let a1 = series(&|t| 0.5 * t.cos());
    let a2 = series(&|t| 0.4 * (t + 2.0).cos() - 0.02 * t);
    let a3 = series(&|t| (0.4 - 0.01 * t) * (t + 4.0).cos() - 0.03 * t);
    let top = Panel::new(PlotAxis::new("t (s)"), PlotAxis::new("angle (rad)"))
        .title("joints")
        .layer(Layer::Polyline(
            Polyline::new(a1.clone())
                .color(Rgba::PALETTE[1])
                .dash(5.0, 3.0)
                .label("α_1"),
        ))
        .layer(Layer::Polyline(
            Polyline::new(a2.clone())
                .color(Rgba::PALETTE[0])
                .label("α_2"),
        ))
        .layer(Layer::Polyline(
            Polyline::new(a3).color(Rgba::PALETTE[2]).label("α_3"),
        ))
        .legend(Legend::LowerLeft)
        .at(0, 0);
    let shape: Vec<[f64; 2]> = a1.iter().zip(&a2).map(|(p, q)| [p[1], q[1]]).collect();
    let right = Panel::new(
        PlotAxis::new("α_1").pi_ticks(),
        PlotAxis::new("α_2").pi_ticks(),
    )
    .equal_aspect()
    .title("shape space")
    .layer(Layer::Polyline(
        Polyline::new(shape)
            .color(Rgba::PALETTE[0])
            .arrows(3)
            .start_marker(),
    ))
    .at(0, 1)
    .span(2, 1);
    let bottom = Panel::new(PlotAxis::new("x / R"), PlotAxis::new("y / R"))
        .equal_aspect()
        .title("fiber")
        .layer(Layer::Polyline(
            Polyline::new(workspace_path())
                .color(Rgba::DARK)
                .arrows(3)
                .start_marker(),
        ))
        .at(1, 0);
    let mut fig = Figure::new(512, 400)
        .grid(2, 2)
        .title("shaping controller")
        .panel(top)
        .panel(right)
        .panel(bottom);
    fig.font_size = 9.0;
    check("multi_panel", &fig, LIMITS);
}

/// Greek letters, subscripts and π fractions in labels, titles and text layers.
#[test]
fn golden_text_greek_subscripts() {
    let g = Arc::new(ScalarGrid::from_fn((0.0, PI), (0.0, PI), 32, 32, |x, y| {
        (x - y).sin()
    }));
    let panel = Panel::new(
        PlotAxis::new("α_1 (rad)").pi_ticks(),
        PlotAxis::new("ξ_θ").pi_ticks(),
    )
    .title("dA_θ, dA_x, J_{12}, π/2")
    .equal_aspect()
    .layer(Layer::Heatmap(Heatmap::new(
        g,
        Colormap::RED_BLUE,
        ValueRange::Symmetric,
    )))
    .layers(
        [
            ([0.3, 2.6], "αβγδεθλμξπσφω ΔΘΞΠΣΦΩ"),
            ([0.3, 1.6], "ξ_x = −A_{x1} dα_1/dt, x^2 ₀₁₂"),
        ]
        .map(|(pos, text)| {
            Layer::Text(TextLabel {
                pos,
                text: text.into(),
                size: 12.0,
                color: Rgba::BLACK,
                anchor: Anchor::Left,
            })
        }),
    )
    .colorbar(Colorbar::new("sin(α_1 − ξ_θ)"));
    let mut fig = Figure::new(400, 300).panel(panel);
    fig.font_size = 11.0;
    check("text_greek_subscripts", &fig, LIMITS);
}

/// The SVG of a figure rasterised by resvg (the bundled font loaded, as the
/// SVG embeds it; resvg reads no `@font-face`).
fn svg_raster(fig: &Figure) -> snakephase::render::Image {
    let svg = snakephase::render::svg::to_svg(fig);
    let mut opt = resvg::usvg::Options::default();
    opt.fontdb_mut()
        .load_font_data(snakephase::figure::text::FONT_BYTES.to_vec());
    let tree = resvg::usvg::Tree::from_str(&svg, &opt).expect("the SVG parses");
    let (w, h) = fig.pixel_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h).expect("non-empty");
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    // The background is opaque, so premultiplied RGBA is plain RGBA.
    snakephase::render::Image {
        width: w,
        height: h,
        rgba: pixmap.data().to_vec(),
    }
}

/// The SVG export draws what the PNG draws, text at the same size: the
/// heat-map figure's SVG rasterised by resvg against its lavapipe PNG.
/// Measured: mean 0.041, p99 0.42 (anti-aliasing of contour lines and
/// glyph edges, and the dashed diagonal, which resvg and the shader dash
/// differently); the same figure with its text 16 % larger (as the SVG
/// drew it when the PNG took the font size as ascent−descent height) gives
/// mean 0.21, p99 0.99. The limits, mean 0.08 and p99 0.70, leave 2× over
/// the first and sit 2.6× under the second.
#[test]
fn svg_rasterised_matches_the_png() {
    let fig = heightmap_figure(true);
    let ctx = crate::common::golden::context(snakephase::gpu::Backend::Vulkan);
    let png = snakephase::render::render_rgba(&ctx, &fig).unwrap();
    let svg = svg_raster(&fig);
    let mut big = fig.clone();
    big.font_size *= 1.164;
    let svg_big = svg_raster(&big);
    let limits = Thresholds {
        mean: 0.08,
        percentile: 0.99,
        at_percentile: 0.70,
    };
    let same = snakephase::render::compare::compare(&png, &svg, limits).unwrap();
    let wrong = snakephase::render::compare::compare(&png, &svg_big, limits).unwrap();
    eprintln!(
        "SVG vs PNG: mean {:.4}, p99 {:.4}; 16 % larger text: mean {:.4}, p99 {:.4}",
        same.mean, same.at_percentile, wrong.mean, wrong.at_percentile
    );
    if let Ok(dir) = std::env::var("SNAKEPHASE_SVG_RASTER_DIR") {
        let dir = std::path::PathBuf::from(dir);
        for (name, img) in [
            ("png", &png),
            ("svg", &svg),
            (
                "difference",
                &snakephase::render::Image {
                    width: png.width,
                    height: png.height,
                    rgba: same.difference_rgba.clone(),
                },
            ),
        ] {
            let bytes =
                snakephase::export::encode_png(img.width, img.height, &img.rgba, &[]).unwrap();
            std::fs::write(dir.join(format!("svg_vs_png-{name}.png")), bytes).unwrap();
        }
    }
    assert!(same.within, "SVG raster differs from the PNG");
    assert!(!wrong.within, "a 16 % text size error goes unnoticed");
}

/// The orbit figure of `orbit kinematic --png`: the 4-link robot's stable
/// orbit behind the commanded pair (loop, passive joints settling from
/// every start, link 1's path), the multipliers in the caption.
#[test]
fn orbit_figure_kinematic() {
    use snakephase::analysis::kinematic_orbit::{
        find_orbits, lattice_starts, KinematicOrbitProblem, SearchOptions,
    };
    use snakephase::gait::{JointInput, Sinusoid};
    let snake = Snake::new(4, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let gait = |offset: f64, phase: f64| -> Arc<dyn JointInput> {
        Arc::new(Sinusoid {
            offset,
            amplitude: 0.3,
            omega: 1.0,
            phase,
        })
    };
    let pb = KinematicOrbitProblem::new(
        snake,
        cmd,
        [gait(0.4, 0.0), gait(-0.4, 2.0 * PI / 3.0)],
        2.0 * PI,
    );
    let search = find_orbits(&pb, &lattice_starts(1, 5), false, &SearchOptions::default()).unwrap();
    assert!(search.orbits[0].stable);
    let fig = snakephase::plots::orbit_figure::orbit_figure(&pb, &search, 1000, 480).scale(0.5);
    check("orbit_figure_kinematic", &fig, LIMITS);
}
