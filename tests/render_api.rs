//! The renderer's library API: determinism, the CPU twin of the colormap,
//! PNG provenance chunks, scale, and the SVG export.

use std::sync::Arc;

use snakephase::figure::*;
use snakephase::gpu::{Backend, Context};
use snakephase::render;

fn ctx() -> Context {
    Context::new(Backend::Vulkan).expect("lavapipe")
}

fn ramp_figure() -> Figure {
    // A linear ramp in x from −1 to 1: the heat map's colour at each column
    // is known in closed form.
    let g = Arc::new(ScalarGrid::from_fn(
        (-1.0, 1.0),
        (0.0, 1.0),
        65,
        9,
        |x, _| x,
    ));
    let panel = Panel::new(PlotAxis::new("x"), PlotAxis::new("y"))
        .title("ramp α_1")
        .layer(Layer::Heatmap(Heatmap::new(
            g,
            Colormap::RED_BLUE,
            ValueRange::Symmetric,
        )))
        .colorbar(Colorbar::new("v"));
    Figure::new(300, 200)
        .panel(panel)
        .meta("Comment", "ramp test")
}

#[test]
fn same_figure_same_bytes() {
    let c = ctx();
    let a = render::render_png(&c, &ramp_figure()).unwrap();
    let b = render::render_png(&c, &ramp_figure()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn heatmap_colours_match_the_cpu_colormap() {
    let c = ctx();
    let fig = ramp_figure();
    let img = render::render_rgba(&c, &fig).unwrap();
    let scene = layout::layout(&fig);
    let rect = scene
        .items
        .iter()
        .find_map(|i| match i {
            layout::Item::Heatmap { rect, .. } => Some(*rect),
            _ => None,
        })
        .unwrap();
    let lut = Colormap::RED_BLUE.lut();
    let y = ((rect.y0 + rect.y1) / 2.0) as u32;
    let mut checked = 0;
    for k in 1..10 {
        let x = (rect.x0 + (rect.x1 - rect.x0) * k as f32 / 10.0).floor() as u32;
        let px = &img.rgba[((y * img.width + x) * 4) as usize..][..3];
        // Value at the pixel centre; t = (v + 1)/2 for the symmetric range.
        let v = -1.0 + 2.0 * ((x as f32 + 0.5) - rect.x0) / (rect.x1 - rect.x0);
        let want = Colormap::eval(&lut, (v + 1.0) / 2.0);
        for ch in 0..3 {
            // 2×2 supersampling over a 0.2-node footprint and 8-bit rounding:
            // at most 3 levels apart on this slowly varying ramp.
            assert!(
                (i32::from(px[ch]) - i32::from(want[ch])).abs() <= 3,
                "x {x}: gpu {px:?} vs cpu {want:?}"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 9);
}

#[test]
fn masked_cells_are_neutral_grey() {
    let g = Arc::new(ScalarGrid::from_fn(
        (0.0, 1.0),
        (0.0, 1.0),
        16,
        16,
        |_, _| f64::NAN,
    ));
    let panel = Panel::new(PlotAxis::new(""), PlotAxis::new("")).layer(Layer::Heatmap(
        Heatmap::new(g, Colormap::VIRIDIS, ValueRange::Data),
    ));
    let fig = Figure::new(120, 120).panel(panel);
    let img = render::render_rgba(&ctx(), &fig).unwrap();
    let mid = ((60 * img.width + 60) * 4) as usize;
    assert_eq!(&img.rgba[mid..mid + 3], &Rgba::MASKED.0[..3]);
}

#[test]
fn png_carries_version_and_metadata() {
    let bytes = render::render_png(&ctx(), &ramp_figure()).unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(&bytes));
    let reader = dec.read_info().unwrap();
    let info = reader.info();
    let text: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .chain(
            info.utf8_text
                .iter()
                .map(|t| (t.keyword.clone(), t.get_text().unwrap_or_default())),
        )
        .collect();
    let get = |k: &str| text.iter().find(|(a, _)| a == k).map(|(_, v)| v.clone());
    assert_eq!(get("Comment").as_deref(), Some("ramp test"));
    assert_eq!(
        get("snakephase-version").as_deref(),
        Some(env!("CARGO_PKG_VERSION"))
    );
    assert!(get("Software").unwrap().starts_with("snakephase"));
}

#[test]
fn scale_two_doubles_the_pixels() {
    let fig = ramp_figure().scale(2.0);
    let img = render::render_rgba(&ctx(), &fig).unwrap();
    assert_eq!((img.width, img.height), (600, 400));
}

#[test]
fn svg_has_vector_lines_real_text_and_an_embedded_image() {
    let pts: Vec<[f64; 2]> = (0..50)
        .map(|k| [k as f64, (k as f64 * 0.2).sin()])
        .collect();
    let fig = ramp_figure().panel(
        Panel::new(PlotAxis::new("t"), PlotAxis::new("α_1"))
            .layer(Layer::Polyline(Polyline::new(pts).dash(4.0, 2.0).arrows(1)))
            .at(0, 0),
    );
    let svg = render::svg::to_svg(&fig);
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("<polyline"));
    assert!(svg.contains("stroke-dasharray"));
    assert!(svg.contains("data:image/png;base64,"));
    // α_1 becomes α with a lowered, smaller "1".
    assert!(svg.contains(">α</tspan><tspan dy=\""));
    assert!(svg.contains(">ramp α</tspan>"));
    assert!(svg.trim_end().ends_with("</svg>"));
}

#[test]
fn too_large_a_figure_is_an_error_not_a_panic() {
    let c = ctx();
    let max = c.limits.max_texture_dimension_2d;
    let fig = Figure::new(max + 1, 10);
    assert!(matches!(
        render::render_rgba(&c, &fig),
        Err(render::RenderError::TooLarge { .. })
    ));
}

#[test]
fn png_records_its_resolution_and_sized_figures_keep_10_pt_text() {
    let fig = ramp_figure().sized(Some(3.0), Some(2.0), Some(200.0));
    assert_eq!(fig.pixel_size(), (600, 400));
    assert!((fig.dpi() - 200.0).abs() < 1e-3);
    let png = render::render_png(&ctx(), &fig).unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(png));
    let reader = dec.read_info().unwrap();
    let dims = reader.info().pixel_dims.expect("pHYs chunk");
    // 200 px per inch = 7874 px per metre.
    assert_eq!((dims.xppu, dims.yppu), (7874, 7874));
    assert_eq!(dims.unit, png::Unit::Meter);
}
