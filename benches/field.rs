//! Field engine throughput: Mpts/s of dA_x at 512² and 2048², m = 3 and 8,
//! for the GPU pass in f32 (lavapipe and llvmpipe) and f64 (lavapipe) and the
//! CPU twin. Run: `cargo bench --bench field`. Criterion's "thrpt" line is
//! the throughput in grid points per second.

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
}

criterion_group!(benches, bench);
criterion_main!(benches);
