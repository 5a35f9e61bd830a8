//! Gait optimisation benchmarks. `objective`: simulations per second of the
//! kinematic objective (W = 4 warm-up + C = 6 measured cycles, rtol 1e-8) at
//! m = 4 and m = 8 on the offset ellipse α₁ = 0.35 + 0.3 cos t,
//! α₂ = −0.35 + 0.3 cos(t + π/2); at m = 8 with the margin D = 1e-9, since
//! the row-normalised |det| of an 8-link robot is far below the default D
//! everywhere (every start would be rejected without a simulation). `search`: one optimisation at the default
//! budget for m = 4, N = 3, B = 0.7.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use snakephase::model::{Commanded, Snake};
use snakephase::optimize::{optimize_kinematic, FourierGait, KinematicProblem, SearchSettings};

fn problem(links: usize) -> Option<KinematicProblem> {
    let snake = Snake::new(links, 1.0).ok()?;
    let cmd = Commanded::new(&snake, 1, 2).ok()?;
    Some(KinematicProblem::new(snake, cmd, 3, 0.7))
}

fn gaits() -> Option<[FourierGait; 2]> {
    let phi = PI / 2.0;
    Some([
        FourierGait::new(0.35, vec![0.3, 0.0, 0.0], vec![0.0; 3], 1.0).ok()?,
        FourierGait::new(
            -0.35,
            vec![0.3 * phi.cos(), 0.0, 0.0],
            vec![-0.3 * phi.sin(), 0.0, 0.0],
            1.0,
        )
        .ok()?,
    ])
}

fn objective(c: &mut Criterion) {
    let mut g = c.benchmark_group("objective");
    g.sample_size(20);
    g.throughput(Throughput::Elements(1));
    for links in [4usize, 8] {
        let (Some(mut p), Some(gs)) = (problem(links), gaits()) else {
            continue;
        };
        if links > 4 {
            p.det_min = 1e-9;
        }
        let e = p.evaluate(&gs);
        eprintln!(
            "objective m = {links}: feasible {} value {}",
            e.feasible, e.value
        );
        g.bench_function(format!("m{links}"), |b| {
            b.iter(|| p.evaluate(black_box(&gs)))
        });
    }
    g.finish();
}

fn search(c: &mut Criterion) {
    let mut g = c.benchmark_group("search");
    g.sample_size(10);
    let Some(p) = problem(4) else {
        return;
    };
    let s = SearchSettings::default();
    g.throughput(Throughput::Elements(s.budget as u64));
    g.bench_function("m4_n3_default_budget", |b| {
        b.iter(|| optimize_kinematic(black_box(&p), &s, &|_| {}))
    });
    g.finish();
}

criterion_group!(benches, objective, search);
criterion_main!(benches);
