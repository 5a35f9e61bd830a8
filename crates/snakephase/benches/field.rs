//! Field engine throughput: Mpts/s of dA_x at 512² and 2048², m = 3 and 8,
//! for the GPU pass in f32 (lavapipe and llvmpipe) and f64 (lavapipe) and the
//! CPU twin; and the compute of the two-component Fig 4 figure (dA_x and
//! dA_theta, m = 3, 1024², f32) as one pass and as two. Run: `cargo bench
//! --bench field`. Criterion's "thrpt" line is the throughput in grid
//! points per second.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use snakephase::field::{cpu, Axis, Component, Precision, ShapeGrid, Slice};
use snakephase::gpu::{field_pass::FieldPass, Backend, Context};
use snakephase::model::{Commanded, Joint, Snake};

fn grid(m: usize, n: usize) -> ShapeGrid {
    let snake = Snake::new(m, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let mut g = ShapeGrid::new(
        snake,
        cmd,
        Axis::new(-2.5, 2.5, n).unwrap(),
        Axis::new(-2.5, 2.5, n).unwrap(),
    );
    for k in 3..m {
        g = g
            .with_slice(
                Joint::new(k).unwrap(),
                Slice::constant(0.3 * (k as f64).sin()),
            )
            .unwrap();
    }
    g
}

fn bench(c: &mut Criterion) {
    let component = Component::parse("dA_x").unwrap();
    // The CLI default (`--memory-budget-mib 8`).
    let budget = 8u64 << 20;
    let mut group = c.benchmark_group("field_dA_x");
    group.sample_size(10);
    let engines: Vec<(&str, Option<(Backend, Precision)>)> = vec![
        ("cpu_f64", None),
        ("lavapipe_f32", Some((Backend::Vulkan, Precision::F32))),
        ("lavapipe_f64", Some((Backend::Vulkan, Precision::F64))),
        ("llvmpipe_f32", Some((Backend::Gl, Precision::F32))),
    ];
    for (name, engine) in engines {
        let ctx = engine.map(|(b, _)| Context::new(b).expect("adapter"));
        for m in [3usize, 8] {
            let pass =
                engine.map(|(_, p)| FieldPass::new(ctx.as_ref().unwrap(), p, m).expect("pipeline"));
            for n in [512usize, 2048] {
                let g = grid(m, n);
                group.throughput(Throughput::Elements((n * n) as u64));
                group.bench_with_input(BenchmarkId::new(format!("{name}_m{m}"), n), &g, |b, g| {
                    match &pass {
                        None => b.iter(|| cpu::evaluate(g, component, None).unwrap()),
                        Some(p) => b.iter(|| {
                            p.evaluate(ctx.as_ref().unwrap(), g, component, None, budget)
                                .unwrap()
                        }),
                    }
                });
            }
        }
    }
    group.finish();
    two_components(c, budget);
}

/// dA_x and dA_theta over the Fig 4 grid: one pass storing both against one
/// pass per component (the pipelines compiled before timing).
fn two_components(c: &mut Criterion, budget: u64) {
    let cs = [
        Component::parse("dA_x").unwrap(),
        Component::parse("dA_theta").unwrap(),
    ];
    let g = grid(3, 1024);
    let mut group = c.benchmark_group("field_fig4_dA_x_dA_theta");
    group.sample_size(10);
    group.throughput(Throughput::Elements((1024 * 1024) as u64));
    let ctx = Context::new(Backend::Vulkan).expect("adapter");
    let pass = FieldPass::new(&ctx, Precision::F32, 3).expect("pipeline");
    group.bench_function("lavapipe_f32_one_pass", |b| {
        b.iter(|| pass.evaluate_many(&ctx, &g, &cs, None, budget).unwrap())
    });
    group.bench_function("lavapipe_f32_pass_per_component", |b| {
        b.iter(|| {
            cs.iter()
                .map(|&c| pass.evaluate(&ctx, &g, c, None, budget).unwrap())
                .collect::<Vec<_>>()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
