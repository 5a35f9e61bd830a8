//! The meaning of the total Lie bracket D(−A) = d(−A) + [X₁, X₂]
//! (`Component::TotalDA`, X = −A): the net body-frame displacement of a
//! tiny counter-clockwise circular loop of radius r about a point b of the
//! commanded plane, simulated with the kinematic model, divided by the
//! enclosed area πr², tends to D(−A)(b) as r → 0; d(−A) alone misses the
//! bracket term (O(1) in the lateral row).

use std::f64::consts::PI;
use std::sync::Arc;

use snakephase::field::area::{self, Height};
use snakephase::field::{cpu, Axis, BodyRow, Component, ShapeGrid, Slice};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::model::{Commanded, Joint, Snake};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicSetup};

fn circle(offset: f64, r: f64, phase: f64) -> Arc<dyn JointInput> {
    Arc::new(Sinusoid {
        offset,
        amplitude: r,
        omega: 1.0,
        phase,
    })
}

/// Net displacement (x, y, θ) in the body frame at the loop start of the
/// loop α_i = b_i + r cos t, α_j = b_j + r sin t over t ∈ [0, 2π], with the
/// passive joints starting at `passive`.
fn loop_displacement(
    snake: Snake,
    cmd: Commanded,
    b: [f64; 2],
    passive: &[f64],
    r: f64,
) -> [f64; 3] {
    let setup = KinematicSetup::new(
        snake,
        cmd,
        [
            CommandInput::Open(circle(b[0], r, 0.0)),
            CommandInput::Open(circle(b[1], r, -0.5 * PI)),
        ],
        passive.to_vec(),
    );
    let o = Options {
        rtol: 1e-12,
        atol: 1e-14,
        dt_out: 2.0 * PI,
        ..Options::default()
    };
    let run = simulate(setup, 2.0 * PI, &o).unwrap();
    let t = &run.trajectory;
    assert!((t.t_secs.last().unwrap() - 2.0 * PI).abs() < 1e-12);
    // g_0 = e: the world pose at the end is the displacement in the body
    // frame at the start.
    *t.g_world.last().unwrap()
}

/// The joint-angle vector at commanded point `b` with the passive joints at `passive`.
fn angles(snake: Snake, cmd: Commanded, b: [f64; 2], passive: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut p = passive.iter();
    for l in 0..snake.joints() {
        out.push(if l == cmd.first.index() {
            b[0]
        } else if l == cmd.second.index() {
            b[1]
        } else {
            *p.next().unwrap()
        });
    }
    out
}

struct Point {
    links: usize,
    cmd: (usize, usize),
    b: [f64; 2],
    passive: Vec<f64>,
}

fn point(links: usize, cmd: (usize, usize), b: [f64; 2], passive: &[f64]) -> Point {
    Point {
        links,
        cmd,
        b,
        passive: passive.to_vec(),
    }
}

/// D(−A) and d(−A) at the point, and the loop's displacement per area at
/// r = 0.04, 0.02, 0.01 extrapolated to r = 0 (the error has O(r) and O(r²)
/// terms: two Richardson steps).
fn measure(pt: &Point) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let snake = Snake::new(pt.links, 1.0).unwrap();
    let cmd = Commanded::new(&snake, pt.cmd.0, pt.cmd.1).unwrap();
    let c = snake
        .connection_curl(cmd, &angles(snake, cmd, pt.b, &pt.passive))
        .unwrap();
    let f = |r: f64| loop_displacement(snake, cmd, pt.b, &pt.passive, r).map(|v| v / (PI * r * r));
    let (f1, f2, f4) = (f(0.04), f(0.02), f(0.01));
    let limit = [0, 1, 2].map(|k| {
        let (r1, r2) = (2.0 * f2[k] - f1[k], 2.0 * f4[k] - f2[k]);
        (4.0 * r2 - r1) / 3.0
    });
    for k in 0..3 {
        eprintln!(
            "m={} cmd={:?} b={:?} row {k}: D(-A)={:+.6e} d(-A)={:+.6e} f(0.01)={:+.6e} limit={:+.6e} err={:.1e}",
            pt.links, pt.cmd, pt.b, c.total_curl()[k], c.d_neg_a[k], f4[k], limit[k], (limit[k] - c.total_curl()[k]).abs()
        );
    }
    (c.total_curl(), c.d_neg_a, limit)
}

/// Points off the singular configurations; for m = 4 with α1, α2 commanded
/// the connection does not depend on the passive α3 (the chained form), so
/// the passive joint's motion during the loop changes nothing.
#[test]
fn loop_displacement_per_area_tends_to_total_bracket() {
    let points = [
        point(3, (1, 2), [0.5, -0.3], &[]),
        point(3, (1, 2), [-0.8, 0.4], &[]),
        point(3, (1, 2), [1.2, -1.0], &[]),
        point(3, (1, 2), [0.3, 1.4], &[]),
        point(4, (1, 2), [0.6, -0.5], &[0.7]),
        point(4, (1, 2), [-0.4, 0.9], &[-1.1]),
    ];
    for pt in &points {
        let (total, curl, limit) = measure(pt);
        // Measured: at most 2.4e-5 (the y row at (0.5, −0.3)).
        for k in 0..3 {
            assert!(
                (limit[k] - total[k]).abs() < 1e-4,
                "row {k} at {:?}: {limit:?} vs D(-A) {total:?}",
                pt.b
            );
        }
        // The θ row is dA_θ exactly (rotations commute); the y row differs
        // by O(1): the connection has no lateral row, so dA_y = 0.
        assert_eq!(total[2], curl[2]);
        assert!(curl[1].abs() < 1e-12);
        assert!((limit[1] - curl[1]).abs() > 0.1, "{limit:?} vs {curl:?}");
    }
}

/// With the passive joint inside the commanded chain (m = 4, α1 and α3
/// commanded, or α2 and α3), −A depends on the passive angle, which moves
/// by O(r) during the loop (ḃ_p = J ḃ_c): the limit then includes the
/// derivative along that motion, and a slice at the passive joint's
/// initial value does not give it in the x and θ rows. Measured differences
/// 0.2 to 0.7; the y row still agrees.
#[test]
fn moving_passive_joint_in_the_chain_changes_the_limit() {
    for pt in [
        point(4, (1, 3), [0.6, -0.5], &[0.7]),
        point(4, (2, 3), [-0.4, 0.9], &[-1.1]),
    ] {
        let (total, _, limit) = measure(&pt);
        assert!((limit[1] - total[1]).abs() < 1e-3, "{limit:?} {total:?}");
        for k in [0, 2] {
            assert!((limit[k] - total[k]).abs() > 0.1, "{limit:?} {total:?}");
        }
        // The limit is D(−A) with the passive motion included:
        // ∂_i → ∂_i + J₁ ∂_p, ∂_j → ∂_j + J₂ ∂_p (∂_p by central differences
        // here, in a test only), i.e. D(−A) + ∂_p X₂ J₁ − ∂_p X₁ J₂.
        let snake = Snake::new(pt.links, 1.0).unwrap();
        let cmd = Commanded::new(&snake, pt.cmd.0, pt.cmd.1).unwrap();
        let b = angles(snake, cmd, pt.b, &pt.passive);
        let jac = snake.connection(cmd, &b).unwrap().jac[0];
        let p = (0..3)
            .find(|&l| !cmd.contains(Joint::new(l + 1).unwrap()))
            .unwrap();
        let h = 1e-5;
        let at = |d: f64| {
            let mut bb = b.clone();
            bb[p] += d;
            snake.connection(cmd, &bb).unwrap().neg_a
        };
        let (up, dn) = (at(h), at(-h));
        for k in 0..3 {
            let dp = |c: usize| (up[k][c] - dn[k][c]) / (2.0 * h);
            let want = total[k] + dp(1) * jac[0] - dp(0) * jac[1];
            eprintln!(
                "row {k}: limit {:+.6e} vs D(-A) with passive motion {want:+.6e}",
                limit[k]
            );
            // Measured: at most 1.2e-4 (x row, α1 and α3 commanded).
            assert!(
                (limit[k] - want).abs() < 1e-3,
                "row {k}: {} vs {want}",
                limit[k]
            );
        }
    }
}

/// The corrected displacement estimate of a finite loop (area integral of
/// D(−A)) against the simulated displacement and the Stokes estimate
/// (area integral of d(−A)).
#[test]
fn corrected_estimate_beats_stokes_on_a_small_loop() {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let (b, r) = ([0.5, -0.3], 0.05);
    let sim = loop_displacement(snake, cmd, b, &[], r);
    let n = 2000;
    let lp: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / n as f64;
            [b[0] + r * t.cos(), b[1] + r * t.sin()]
        })
        .collect();
    let total = area::corrected_displacement(&snake, cmd, &lp, &[], 200).unwrap();
    let curl = area::area_integral_refined(&snake, cmd, &lp, &[], 200, Height::Curl, 1).unwrap();
    // Clockwise: the sign flips.
    let rev: Vec<[f64; 2]> = lp.iter().rev().copied().collect();
    let back = area::corrected_displacement(&snake, cmd, &rev, &[], 200).unwrap();
    eprintln!("sim {sim:?}\ncorrected {total:?}\nstokes {curl:?}");
    for k in 0..3 {
        assert!((back[k] + total[k]).abs() < 1e-12);
    }
    assert_eq!(total[2], curl[2]);
    assert!(curl[1] == 0.0);
    // Leading order only: the displacement per area has an O(r) term
    // (about 1.3·r in the y row here, the tests above), so at r = 0.05 the
    // corrected estimate is measured 16 % low in y; Stokes misses y entirely.
    let rel = |a: f64| (a - sim[1]).abs() / sim[1].abs();
    assert!(rel(total[1]) < 0.25, "{total:?} vs {sim:?}");
    assert!(rel(curl[1]) > 0.99);
}

/// The field component evaluates the same D(−A) as the model.
#[test]
fn field_component_is_the_model_total_curl() {
    let snake = Snake::new(4, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let grid = ShapeGrid::new(
        snake,
        cmd,
        Axis::new(-1.0, 1.2, 9).unwrap(),
        Axis::new(-0.9, 1.1, 7).unwrap(),
    )
    .with_slice(Joint::new(3).unwrap(), Slice::constant(0.7))
    .unwrap();
    for (k, row) in [BodyRow::X, BodyRow::Y, BodyRow::Theta]
        .into_iter()
        .enumerate()
    {
        let c = Component::parse(&format!("DA_{}", ["x", "y", "theta"][k])).unwrap();
        assert_eq!(c, Component::TotalDA(row));
        assert_eq!(Component::parse(&c.name()).unwrap(), c);
        let f = cpu::evaluate(&grid, c, None).unwrap();
        for iy in 0..7 {
            for ix in 0..9 {
                let want = snake
                    .connection_curl(cmd, &grid.angles_at(ix, iy))
                    .ok()
                    .map(|cc| cc.total_curl()[k]);
                assert_eq!(f.get(ix, iy, 0), want);
            }
        }
    }
}
