//! Criterion benches of the figure renderer: layout (contours included)
//! and the whole render + readback + PNG encode of the Fig 4 two-panel
//! figure from a 512² CPU-evaluated field, on lavapipe.

use criterion::{criterion_group, criterion_main, Criterion};
use snakephase::field::{self, Arctan, Axis, BodyRow, Component, ShapeGrid};
use snakephase::figure::layout::layout;
use snakephase::figures::kit::fields::{field_figure, sinusoid_loop, FieldPanelOptions};
use snakephase::gpu::{Backend, Context};
use snakephase::model::{Commanded, Snake};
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

fn benches(c: &mut Criterion) {
    let fig = fig4(512);
    c.bench_function("layout fig4 512²", |b| b.iter(|| layout(&fig)));
    let ctx = Context::new(Backend::Vulkan).expect("lavapipe");
    c.bench_function("render+readback+png fig4 512² (lavapipe)", |b| {
        b.iter(|| render::render_png(&ctx, &fig).expect("render"))
    });
}

criterion_group! {
    name = figure;
    config = Criterion::default().sample_size(10);
    targets = benches
}
criterion_main!(figure);
