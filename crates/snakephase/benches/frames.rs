//! Criterion benches of the animation of a run: building one frame's
//! figure, rendering it (lavapipe) and encoding consecutive frames, for a
//! 5-link kinematic run with a 256² height map at 640×360 px.

use criterion::{criterion_group, criterion_main, Criterion};
use snakephase::field;
use snakephase::gait::parse_gait;
use snakephase::gpu::{Backend, Context};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::run::frame_figure;
use snakephase::plots::run_figure::{
    cycle_numbers, height_grid, height_of, plot, Drawing, RunView,
};
use snakephase::render::gif::GifWriter;
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicSetup};

fn benches(c: &mut Criterion) {
    let snake = Snake::new(5, 1.0).expect("snake");
    let cmd = Commanded::new(&snake, 1, 2).expect("joints");
    let input =
        |g: &str| CommandInput::Open(std::sync::Arc::new(parse_gait(g).expect("gait").input));
    let setup = KinematicSetup::new(
        snake,
        cmd,
        [input("a1=0.6+0.4*cos(t)"), input("a2=-0.6+0.4*sin(t)")],
        vec![0.1, 0.0],
    );
    let run = simulate(setup, 40.0, &Options::default()).expect("run");
    let commanded = [cmd.first.index(), cmd.second.index()];
    let view = RunView {
        snake,
        trajectory: &run.trajectory,
        zeta: Some(&run.zeta),
        commanded: &commanded,
        pair: (cmd.first.index(), cmd.second.index()),
        period_secs: std::f64::consts::TAU,
    };
    let d = Drawing::default();
    let numbers = cycle_numbers(&view).expect("numbers");
    let ctx = Context::new(Backend::Vulkan).expect("lavapipe");
    let grid = height_grid(&view, &numbers.slices, d.height, d.res).expect("grid");
    let height = field::cpu::evaluate(&grid, d.height, None).expect("height");
    let p = plot(&view, &d, &numbers, Some(height_of(&height)));
    let (w, h) = d.gif_size;
    let k = run.trajectory.len() / 2;
    c.bench_function("frame figure 640x360", |b| {
        b.iter(|| frame_figure(&p, k, w, h))
    });
    let fig = frame_figure(&p, k, w, h);
    c.bench_function("frame render+readback 640x360 (lavapipe)", |b| {
        b.iter(|| snakephase::render::render_rgba(&ctx, &fig).expect("render"))
    });
    // Eight consecutive frames: the encoder stores what changed between them.
    let n = run.trajectory.len();
    let imgs: Vec<_> = (0..8)
        .map(|f| {
            let fig = frame_figure(&p, (n / 2 + f * n / 240).min(n - 1), w, h);
            snakephase::render::render_rgba(&ctx, &fig).expect("render")
        })
        .collect();
    c.bench_function("gif palette+encode 8 frames 640x360", |b| {
        b.iter(|| {
            let mut g = GifWriter::new(w, h, 20).expect("gif");
            g.push_all(&imgs).expect("frames");
            g.finish().expect("finish")
        })
    });
}

criterion_group! {
    name = frames;
    config = Criterion::default().sample_size(10);
    targets = benches
}
criterion_main!(frames);
