//! Simulation benchmarks: one function per group. `kinematic`: integrator
//! steps per second of the kinematic model (§3) at m = 3, 8, 32, on the
//! Fig 6/7 gait (α1 = 0.3 cos t + 0.4, α2 = 0.3 cos(t + π/6) − 0.4, passive
//! joints starting in a ±0.4 zig-zag), rtol 1e-8, atol 1e-10, to t = 40 s.
//! `connection`: one constraint solve of the right-hand side at the same
//! zig-zag, allocating ([`Snake::connection`]) against reused buffers
//! ([`Snake::connection_with`]).

use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::model::{Commanded, ConnectionWork, Snake};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicSetup};

fn kinematic_setup(links: usize) -> Option<KinematicSetup> {
    let snake = Snake::new(links, 1.0).ok()?;
    let cmd = Commanded::new(&snake, 1, 2).ok()?;
    let sin = |offset: f64, phase: f64| -> Arc<dyn JointInput> {
        Arc::new(Sinusoid {
            offset,
            amplitude: 0.3,
            omega: 1.0,
            phase,
        })
    };
    let init = (0..links - 3)
        .map(|k| if k % 2 == 0 { 0.4 } else { -0.4 })
        .collect();
    Some(KinematicSetup::new(
        snake,
        cmd,
        [
            CommandInput::Open(sin(0.4, 0.0)),
            CommandInput::Open(sin(-0.4, PI / 6.0)),
        ],
        init,
    ))
}

fn kinematic(c: &mut Criterion) {
    let mut g = c.benchmark_group("kinematic");
    g.sample_size(20);
    let opts = Options::default();
    for links in [3usize, 8, 32] {
        let Some(setup) = kinematic_setup(links) else {
            continue;
        };
        // The step count is deterministic: measure it once for throughput.
        let steps = match simulate(setup.clone(), 40.0, &opts) {
            Ok(r) => r.trajectory.stats.steps,
            Err(e) => {
                eprintln!("kinematic m = {links}: skipped, the run fails: {e}");
                continue;
            }
        };
        g.throughput(Throughput::Elements(steps as u64));
        g.bench_function(format!("m{links}_t40_steps{steps}"), |b| {
            b.iter(|| simulate(black_box(setup.clone()), 40.0, &opts))
        });
    }
    g.finish();
}

fn connection(c: &mut Criterion) {
    let mut g = c.benchmark_group("connection");
    for links in [3usize, 8, 32] {
        let (Ok(snake), b) = (
            Snake::new(links, 1.0),
            (0..links - 1)
                .map(|k| if k % 2 == 0 { 0.4 } else { -0.4 })
                .collect::<Vec<f64>>(),
        ) else {
            continue;
        };
        let Ok(cmd) = Commanded::new(&snake, 1, 2) else {
            continue;
        };
        g.bench_function(format!("m{links}_allocating"), |bch| {
            bch.iter(|| {
                snake
                    .connection(cmd, black_box(&b))
                    .map(|c| c.det_normalized)
            })
        });
        let mut work = ConnectionWork::default();
        g.bench_function(format!("m{links}_reused"), |bch| {
            bch.iter(|| {
                snake
                    .connection_with(cmd, black_box(&b), &mut work)
                    .map(|c| c.det_normalized)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, kinematic, connection);
criterion_main!(benches);
