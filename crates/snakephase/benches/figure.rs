//! Criterion benches of the figure renderer: layout (contours included)
//! and the whole render + readback + PNG encode of the Fig 4 two-panel
//! figure from a 512² CPU-evaluated field, on lavapipe; marching squares
//! of seven levels on a 1024² field; PNG encoding of the rendered
//! 1100×470 figure at several compression settings, with adaptive row
//! filters and unfiltered (what `export::encode_png_dpi` writes: zlib 3,
//! no filter).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use snakephase::field::{self, Arctan, Axis, BodyRow, Component, ShapeGrid};
use snakephase::figure::layout::layout;
use snakephase::figure::{contour, ScalarGrid};
use snakephase::gpu::{Backend, Context};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{field_figure, sinusoid_loop, FieldPanelOptions};
use snakephase::render;

fn fig4(n: usize) -> snakephase::figure::Figure {
    let snake = Snake::new(3, 1.0).expect("snake");
    let cmd = Commanded::new(&snake, 1, 2).expect("joints");
    let ax = Axis::new(-2.5, 2.5, n).expect("axis");
    let grid = ShapeGrid::new(snake, cmd, ax, ax);
    let fields: Vec<_> = [Component::DA(BodyRow::X), Component::DA(BodyRow::Theta)]
        .iter()
        .map(|&c| field::cpu::evaluate(&grid, c, Some(Arctan(10.0))).expect("field"))
        .collect();
    let opts = FieldPanelOptions {
        contours: 7,
        quiver: false,
        gait_loop: Some(sinusoid_loop(
            0.3,
            1.0,
            -0.3,
            1.0,
            std::f64::consts::FRAC_PI_2,
            240,
        )),
        colormap: None,
    };
    field_figure(&fields, &opts)
}

/// PNG bytes of `img` at deflate setting `compression` with row filter `filter`.
fn encode_at(
    img: &render::Image,
    compression: png::DeflateCompression,
    filter: png::Filter,
) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, img.width, img.height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_deflate_compression(compression);
    enc.set_filter(filter);
    let mut w = enc.write_header().expect("header");
    w.write_image_data(&img.rgba).expect("data");
    w.finish().expect("finish");
    out
}

fn contours(c: &mut Criterion) {
    let n = 1024;
    let g = ScalarGrid::from_fn((-2.5, 2.5), (-2.5, 2.5), n, n, |x, y| {
        (1.3 * x).sin() * (0.9 * y).cos() + 0.2 * x * y
    });
    let levels: Vec<f64> = (1..=7).map(|k| -1.0 + 0.25 * f64::from(k)).collect();
    c.bench_function("contour 1024² × 7 levels, one pass", |b| {
        b.iter(|| contour::contour_levels(black_box(&g), &levels))
    });
    c.bench_function("contour 1024² × 7 levels, a pass per level", |b| {
        b.iter(|| {
            levels
                .iter()
                .map(|&lv| contour::contour(black_box(&g), lv))
                .collect::<Vec<_>>()
        })
    });
}

fn benches(c: &mut Criterion) {
    let fig = fig4(512);
    c.bench_function("layout fig4 512²", |b| b.iter(|| layout(&fig)));
    let ctx = Context::new(Backend::Vulkan).expect("lavapipe");
    c.bench_function("render+readback+png fig4 512² (lavapipe)", |b| {
        b.iter(|| render::render_png(&ctx, &fig).expect("render"))
    });
    let img = render::render_rgba(&ctx, &fig).expect("render");
    let settings = [
        ("balanced (zlib 6)", png::DeflateCompression::Level(6)),
        ("zlib 3", png::DeflateCompression::Level(3)),
        ("zlib 1", png::DeflateCompression::Level(1)),
        (
            "fast (fdeflate)",
            png::DeflateCompression::FdeflateUltraFast,
        ),
    ];
    let filters = [
        ("adaptive", png::Filter::Adaptive),
        ("unfiltered", png::Filter::NoFilter),
    ];
    for (fname, filter) in filters {
        for (name, comp) in settings {
            let bytes = encode_at(&img, comp, filter).len();
            eprintln!(
                "png {name} {fname} {}×{}: {bytes} bytes",
                img.width, img.height
            );
            c.bench_function(
                &format!("png encode {}×{} {name} {fname}", img.width, img.height),
                |b| b.iter(|| encode_at(black_box(&img), comp, filter)),
            );
        }
    }
}

criterion_group! {
    name = figure;
    config = Criterion::default().sample_size(10);
    targets = contours, benches
}
criterion_main!(figure);
