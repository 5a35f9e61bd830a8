//! The GPU field pass against its CPU twin, on every test backend
//! (lavapipe and llvmpipe by default; `SNAKEPHASE_TEST_BACKENDS` narrows it).
//!
//! f32 must match the f64 CPU reference to 1e-4 relative outside a band
//! around singular configurations, f64 (lavapipe) to 1e-9.

#![allow(clippy::needless_range_loop)]

use crate::common::test_backends;
use snakephase::field::{cpu, Arctan, Axis, Component, Field, Precision, ShapeGrid, Slice};
use snakephase::gpu::{field_pass::FieldPass, Context};
use snakephase::model::{Commanded, Joint, Snake};

struct Case {
    name: &'static str,
    grid: ShapeGrid,
    component: Component,
    arctan: Option<Arctan>,
    /// f32 tolerance factor over the default 1e-4 (1 for every case away
    /// from singular surfaces).
    f32_slack: f64,
}

fn grid(m: usize, i: usize, j: usize, n: usize) -> ShapeGrid {
    let snake = Snake::new(m, 1.0).unwrap();
    let cmd = Commanded::new(&snake, i, j).unwrap();
    // An even n keeps grid points off the singular diagonal of a symmetric range.
    ShapeGrid::new(
        snake,
        cmd,
        Axis::new(-2.5, 2.5, n).unwrap(),
        Axis::new(-2.4, 2.6, n + 3).unwrap(),
    )
}

fn cases() -> Vec<Case> {
    let j = |k| Joint::new(k).unwrap();
    let fig9 = |eps: f64| {
        let g = grid(4, 1, 3, 48);
        let s = Slice::parse(&format!("0.5*a1+0.5*a3-{eps}"), g.commanded).unwrap();
        g.with_slice(j(2), s).unwrap()
    };
    let m8 = {
        let mut g = grid(8, 1, 2, 40);
        for (k, v) in [(3, 0.4), (4, -0.7), (5, 1.1), (6, 0.2), (7, -0.3)] {
            g = g.with_slice(j(k), Slice::constant(v)).unwrap();
        }
        g
    };
    let long = |m: usize| {
        let mut g = grid(m, 2, 5, 24);
        for k in (1..m).filter(|&k| k != 2 && k != 5) {
            g = g
                .with_slice(j(k), Slice::constant(0.35 * (k as f64 * 1.7).sin()))
                .unwrap();
        }
        g
    };
    vec![
        // Larger robots: the generated solve grows like m³ (compile ~4 s at m = 16).
        Case {
            name: "m12 dJ_7",
            grid: long(12),
            component: Component::parse("dJ_7").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m16 dA_theta",
            grid: long(16),
            component: Component::parse("dA_theta").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m3 dA_x",
            grid: grid(3, 1, 2, 64),
            component: Component::parse("dA_x").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m3 dA_theta arctan",
            grid: grid(3, 1, 2, 64),
            component: Component::parse("dA_theta").unwrap(),
            arctan: Some(Arctan(10.0)),
            f32_slack: 1.0,
        },
        Case {
            name: "m3 A_x",
            grid: grid(3, 1, 2, 64),
            component: Component::parse("A_x").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m3 det",
            grid: grid(3, 1, 2, 64),
            component: Component::Det,
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m4 dJ_3 at a3=pi-0.01 (Fig 5)",
            grid: grid(4, 1, 2, 48)
                .with_slice(j(3), Slice::constant(std::f64::consts::PI - 0.01))
                .unwrap(),
            component: Component::parse("dJ_3").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        // Fig 9's slice lies everywhere within ε = 0.01 rad of the singular
        // surface of eq 13: the condition number ~1/ε costs f32 two digits.
        Case {
            name: "m4 dJ_2 Fig 9 slice eps=0.01",
            grid: fig9(0.01),
            component: Component::parse("dJ_2").unwrap(),
            arctan: None,
            f32_slack: 10.0,
        },
        Case {
            name: "m4 dJ_2 slice eps=0.2",
            grid: fig9(0.2),
            component: Component::parse("dJ_2").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m4 J_2 slice eps=0.2",
            grid: fig9(0.2),
            component: Component::parse("J_2").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m8 dA_x",
            grid: m8.clone(),
            component: Component::parse("dA_x").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m3 DA_x",
            grid: grid(3, 1, 2, 64),
            component: Component::parse("DA_x").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m3 DA_y",
            grid: grid(3, 1, 2, 64),
            component: Component::parse("DA_y").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m3 DA_theta arctan",
            grid: grid(3, 1, 2, 64),
            component: Component::parse("DA_theta").unwrap(),
            arctan: Some(Arctan(10.0)),
            f32_slack: 1.0,
        },
        Case {
            name: "m4 DA_y (a2, a3) at a1=0.3",
            grid: {
                let g = grid(4, 2, 3, 48);
                g.with_slice(j(1), Slice::constant(0.3)).unwrap()
            },
            component: Component::parse("DA_y").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m8 DA_x",
            grid: m8.clone(),
            component: Component::parse("DA_x").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m8 DA_y",
            grid: m8.clone(),
            component: Component::parse("DA_y").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
        Case {
            name: "m8 dJ_5",
            grid: m8,
            component: Component::parse("dJ_5").unwrap(),
            arctan: None,
            f32_slack: 1.0,
        },
    ]
}

/// Compares `gpu` with `cpu` where the constraint system is well
/// conditioned: |normalised det| above `band` times its largest value on the
/// grid (the Hadamard ratio shrinks with m). Returns the largest error
/// |gpu − cpu| / max(|cpu|, 0.05·max|cpu|): pointwise relative where the
/// value is at least 5 % of the field's largest magnitude in the compared
/// region, norm-wise relative below that. Near zero crossings (dA_θ changes
/// sign on α_1 = −α_2) f32 rounding of the O(max) terms that cancel there
/// makes a pointwise relative error meaningless.
fn compare(gpu: &Field, cpu: &Field, det: &Field, band: f64) -> (f64, usize) {
    let mut worst = 0.0f64;
    let band = band * det.range(0).map_or(1.0, |(lo, hi)| lo.abs().max(hi.abs()));
    let in_band = |ix: usize, iy: usize| det.get(ix, iy, 0).unwrap_or(0.0).abs() >= band;
    let mut vmax = 0.0f64;
    for iy in 0..cpu.ny() {
        for ix in 0..cpu.nx() {
            for c in 0..cpu.channels() {
                if in_band(ix, iy) {
                    vmax = vmax.max(cpu.get(ix, iy, c).unwrap_or(0.0).abs());
                }
            }
        }
    }
    let floor = 0.05 * vmax;
    let mut compared = 0;
    for iy in 0..cpu.ny() {
        for ix in 0..cpu.nx() {
            let d = det.get(ix, iy, 0).unwrap_or(0.0);
            if !in_band(ix, iy) {
                continue;
            }
            for c in 0..cpu.channels() {
                let (Some(want), Some(got)) = (cpu.get(ix, iy, c), gpu.get(ix, iy, c)) else {
                    panic!(
                        "point ({ix},{iy}) valid on one side only: cpu {:?} gpu {:?}",
                        cpu.get(ix, iy, c),
                        gpu.get(ix, iy, c)
                    );
                };
                let rel = (got - want).abs() / want.abs().max(floor);
                if rel > worst && std::env::var("SNAKEPHASE_DEBUG_TWIN").is_ok() {
                    eprintln!("  worst so far at ({ix},{iy}) c{c}: cpu {want:.6e} gpu {got:.6e} det {d:.3e} rel {rel:.2e}");
                }
                worst = worst.max(rel);
                compared += 1;
            }
        }
    }
    (worst, compared)
}

fn run(precision: Precision, tol: f64, band: f64) {
    for backend in test_backends() {
        let ctx = Context::new(backend).unwrap_or_else(|e| panic!("{backend:?}: {e}"));
        if precision == Precision::F64 && !ctx.has_f64() {
            // llvmpipe/GL has no f64: the CLI reports that as an error (tested in cli_field.rs).
            continue;
        }
        let mut passes: Vec<(usize, FieldPass)> = Vec::new();
        for case in cases() {
            let m = case.grid.snake.links();
            if !passes.iter().any(|(l, _)| *l == m) {
                passes.push((m, FieldPass::new(&ctx, precision, m).unwrap()));
            }
            let pass = &passes.iter().find(|(l, _)| *l == m).unwrap().1;
            // A small budget forces several tiles, so tiling is tested too.
            let gpu = pass
                .evaluate(&ctx, &case.grid, case.component, case.arctan, 8 << 10)
                .unwrap();
            let cpu = cpu::evaluate(&case.grid, case.component, case.arctan).unwrap();
            let det = cpu::evaluate(&case.grid, Component::Det, None).unwrap();
            let (worst, n) = compare(&gpu, &cpu, &det, band);
            let tol = if precision == Precision::F32 {
                tol * case.f32_slack
            } else {
                tol
            };
            assert!(
                n > case.grid.points() / 3,
                "{}: only {n} points compared",
                case.name
            );
            assert!(
                worst < tol,
                "{backend:?} {precision:?} {}: max rel err {worst:.3e} > {tol:.0e}",
                case.name
            );
            eprintln!(
                "{backend:?} {precision:?} {:32} max rel err {worst:.2e} over {n} values",
                case.name
            );
        }
    }
}

#[test]
fn gpu_f32_matches_cpu() {
    // Band: f32 rounding of the matrix entries (~1e-7) is amplified by the
    // condition number, which grows like 1/det near singular lines.
    run(Precision::F32, 1e-4, 2e-2);
}

#[test]
fn gpu_f64_matches_cpu() {
    run(Precision::F64, 1e-9, 1e-4);
}

/// Masked means masked: at a singular grid point (the straight 3-link
/// robot, [8, 8] of a 17² grid over [−2, 2]²) every component holds the
/// CPU's finite fill value and mask flag, in f32 and f64, det included
/// (its zero pivot once made the GPU's det NaN).
#[test]
fn singular_point_is_finite_and_masked_like_the_cpu() {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let ax = Axis::new(-2.0, 2.0, 17).unwrap();
    let g = ShapeGrid::new(snake, cmd, ax, ax);
    assert_eq!(g.angles_at(8, 8), vec![0.0, 0.0]);
    let p = 8 * 17 + 8;
    for backend in test_backends() {
        let ctx = Context::new(backend).unwrap_or_else(|e| panic!("{backend:?}: {e}"));
        for precision in [Precision::F32, Precision::F64] {
            if precision == Precision::F64 && !ctx.has_f64() {
                continue;
            }
            let pass = FieldPass::new(&ctx, precision, 3).unwrap();
            for name in ["det", "A_x", "dA_x", "DA_y", "DA_theta"] {
                let c = Component::parse(name).unwrap();
                let gpu = pass.evaluate(&ctx, &g, c, None, 1 << 20).unwrap();
                let cpu = cpu::evaluate(&g, c, None).unwrap();
                let values = |f: &Field| -> Vec<f64> {
                    let ch = f.channels();
                    (0..ch)
                        .map(|k| match &f.values {
                            snakephase::field::Values::F32(v) => f64::from(v[p * ch + k]),
                            snakephase::field::Values::F64(v) => v[p * ch + k],
                        })
                        .collect()
                };
                let (gv, cv) = (values(&gpu), values(&cpu));
                eprintln!(
                    "{backend:?} {precision:?} {name}: gpu {gv:?} valid {} cpu {cv:?} valid {}",
                    gpu.valid[p], cpu.valid[p]
                );
                assert!(
                    gv.iter().all(|v| v.is_finite()),
                    "{backend:?} {precision:?} {name}: {gv:?}"
                );
                assert_eq!(
                    gpu.valid[p], cpu.valid[p],
                    "{backend:?} {precision:?} {name}"
                );
                assert_eq!(gv, cv, "{backend:?} {precision:?} {name}");
                // Every masked point holds 0, as on the CPU.
                let all = |f: &Field| -> bool {
                    (0..f.valid.len()).all(|q| {
                        f.valid[q]
                            || match &f.values {
                                snakephase::field::Values::F32(v) => v
                                    [q * f.channels()..(q + 1) * f.channels()]
                                    .iter()
                                    .all(|&x| x == 0.0),
                                snakephase::field::Values::F64(v) => v
                                    [q * f.channels()..(q + 1) * f.channels()]
                                    .iter()
                                    .all(|&x| x == 0.0),
                            }
                    })
                };
                assert!(all(&gpu) && all(&cpu), "{backend:?} {precision:?} {name}");
            }
        }
    }
}

/// Several components from one pass (one solve per point, tiles in flight
/// two at a time, a partial last tile) hold what each evaluated alone
/// holds: the same masks and the same values up to rounding, on the dense
/// (m = 3) and the chained (m = 9) solve.
#[test]
fn components_together_match_each_alone() {
    let values = |f: &Field| -> Vec<f64> {
        match &f.values {
            snakephase::field::Values::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            snakephase::field::Values::F64(v) => v.clone(),
        }
    };
    for backend in test_backends() {
        let ctx = Context::new(backend).unwrap_or_else(|e| panic!("{backend:?}: {e}"));
        for (m, names) in [
            (3, &["dA_x", "A_y", "det", "DA_theta", "dA_theta"][..]),
            (9, &["dA_theta", "J_4", "dJ_4", "det", "A_x"][..]),
        ] {
            let g = grid(m, 1, 2, 30);
            let cs: Vec<Component> = names.iter().map(|n| Component::parse(n).unwrap()).collect();
            let pass = FieldPass::new(&ctx, Precision::F32, m).unwrap();
            // A few hundred points per tile: several tiles, the last one partial.
            let together = pass
                .evaluate_many(&ctx, &g, &cs, Some(Arctan(3.0)), 16 << 10)
                .unwrap();
            assert_eq!(together.len(), cs.len());
            for (f, &c) in together.iter().zip(&cs) {
                let alone = pass
                    .evaluate(&ctx, &g, c, Some(Arctan(3.0)), 1 << 20)
                    .unwrap();
                assert_eq!(f.component, c);
                assert_eq!(f.valid, alone.valid, "{backend:?} m={m} {}", c.name());
                for (a, b) in values(f).iter().zip(values(&alone)) {
                    assert!(
                        (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                        "{backend:?} m={m} {}: {a} vs {b}",
                        c.name()
                    );
                }
            }
        }
    }
}
