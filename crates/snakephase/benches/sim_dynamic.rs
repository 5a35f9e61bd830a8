//! Dynamic-model benchmarks (§4): integrator steps per second at m = 3, 8,
//! 32 on the Fig 13 gait (α1 = 0.3 cos 0.5t, every parameter 1) to t = 80 s
//! at rtol 1e-8, atol 1e-10; and a 64-run parallel sweep (3 links, 8
//! amplitudes × 8 frequencies, 4 periods each).

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use snakephase::analysis::sweep::{self, Sweep, SweepPoint};
use snakephase::gait::Sinusoid;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};
use snakephase::sim::dynamic::DynamicSim;
use snakephase::sim::integrator::Options;

fn model(links: usize) -> Option<DynamicModel> {
    let snake = Snake::new(links, 1.0).ok()?;
    DynamicModel::new(snake, DynamicParams::unit(links - 1), Joint::new(1).ok()?).ok()
}

fn fig13(links: usize, opts: &Options) -> Option<usize> {
    let input = Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: 0.3,
        omega: 0.5,
        phase: 0.0,
    });
    let mut sim = DynamicSim::new(model(links)?, input);
    let y0 = sim
        .initial_state(0.0, [0.0; 3], &vec![0.0; links - 1])
        .ok()?;
    sim.run(0.0, &y0, 80.0, opts)
        .ok()
        .map(|r| r.trajectory.stats.steps)
}

fn dynamic(c: &mut Criterion) {
    let mut g = c.benchmark_group("dynamic");
    g.sample_size(10);
    let opts = Options {
        dt_out: 0.1,
        ..Options::default()
    };
    for links in [3usize, 8, 32] {
        let Some(steps) = fig13(links, &opts) else {
            eprintln!("dynamic m = {links}: skipped, the run fails");
            continue;
        };
        g.throughput(Throughput::Elements(steps as u64));
        g.bench_function(format!("fig13_m{links}_t80_steps{steps}"), |b| {
            b.iter(|| fig13(black_box(links), &opts))
        });
    }
    g.finish();
}

fn dynamic_sweep(c: &mut Criterion) {
    let mut g = c.benchmark_group("dynamic_sweep");
    g.sample_size(10);
    let Some(model) = model(3) else { return };
    let points: Vec<SweepPoint> = (0..64)
        .map(|k| SweepPoint {
            amplitude_rad: (20.0 + 7.0 * (k / 8) as f64).to_radians(),
            frequency_hz: 0.05 + 0.05 * (k % 8) as f64,
        })
        .collect();
    let sw = Sweep {
        model,
        offset_rad: 0.0,
        steady_tol: 0.0,
        max_cycles: 4,
        samples_per_cycle: 50,
        options: Options::default(),
        points,
        keep_trajectory: false,
    };
    g.throughput(Throughput::Elements(64));
    g.bench_function("runs64_m3_cycles4", |b| {
        b.iter(|| sweep::run(black_box(&sw), &|| {}))
    });
    g.finish();
}

criterion_group!(benches, dynamic, dynamic_sweep);
criterion_main!(benches);
