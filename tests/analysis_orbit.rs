//! Periodic orbits of the 3-link dynamic model by shooting (eqs 15–19, all
//! physical parameters 1, α1 = B1 cos ωt): lags, offsets and Floquet
//! multipliers against values measured with an independent implementation
//! of the same equations, and the period-by-period steady state.

use std::f64::consts::TAU;
use std::sync::Arc;

use snakephase::analysis::harmonic_balance::{solve, BalanceInput, BalanceOptions};
use snakephase::analysis::orbit::{
    find_orbits, shoot, start_from_balance, steady_state, Orbit, OrbitProblem, ShootOptions,
    SteadyOptions,
};
use snakephase::gait::Sinusoid;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};

fn model() -> DynamicModel {
    DynamicModel::new(
        Snake::new(3, 1.0).unwrap(),
        DynamicParams::unit(2),
        Joint::new(1).unwrap(),
    )
    .unwrap()
}

fn problem(b1: f64, omega: f64) -> OrbitProblem {
    let input = Arc::new(Sinusoid {
        offset: 0.0,
        amplitude: b1,
        omega,
        phase: 0.0,
    });
    OrbitProblem::new(model(), input, TAU / omega)
}

/// The harmonic-balance solution (N = 3) as a start at t = 0.
fn balance_start(b1: f64, omega: f64) -> Vec<f64> {
    let input = BalanceInput {
        offset_rad: 0.0,
        amplitude_rad: b1,
        omega,
    };
    let opts = BalanceOptions {
        harmonics: 3,
        ..BalanceOptions::default()
    };
    let sol = solve(&mut model(), input, &opts, None).unwrap();
    start_from_balance(&sol, omega, 0.0)
}

fn describe(o: &Orbit) -> String {
    format!(
        "lag {:.5} offset {:.5} mag {:.5} |mu| {:?} res {:.1e} it {}",
        o.lag_rad,
        o.joints[0].offset_rad,
        o.joints[0].magnitude_rad,
        o.floquet.iter().map(|m| m.modulus).collect::<Vec<_>>(),
        o.residual,
        o.iterations
    )
}

/// Fig 14's setting B1 = 0.123077, ω = 0.3: one periodic orbit, stable but
/// slow (independent value: multiplier 0.983 per period), lag 0.56971 rad.
#[test]
fn fig14_setting_has_one_slow_stable_orbit() {
    let (b1, w) = (0.123077, 0.3);
    let pb = problem(b1, w);
    let starts = vec![balance_start(b1, w), vec![0.0, 0.0]];
    let found = find_orbits(&pb, &starts, &ShootOptions::default()).unwrap();
    for o in &found.orbits {
        eprintln!("{}", describe(o));
    }
    assert!(found.failed.is_empty(), "{:?}", found.failed);
    assert_eq!(found.orbits.len(), 1);
    let o = &found.orbits[0];
    assert!(o.stable);
    assert!((o.lag_rad - 0.56971).abs() < 2e-3, "lag {}", o.lag_rad);
    let mu = o.floquet[0].modulus;
    assert!((mu - 0.983).abs() < 5e-3, "leading multiplier {mu}");
    // Symmetric orbit: no offset.
    assert!(o.joints[0].offset_rad.abs() < 1e-6);
}

/// A first-harmonic guess α2 = M cos(ωt − φ) at t = 0, as a start.
fn harmonic_guess(magnitude: f64, lag: f64, omega: f64) -> Vec<f64> {
    vec![magnitude * lag.cos(), magnitude * omega * lag.sin()]
}

/// B1 = 0.3, ω = 1.951282, past the symmetry-breaking pitchfork: the
/// symmetric orbit (lag −2.5066) is unstable (multiplier ≈ 6.1); the stable
/// steady states are a mirror pair with α2 offset ±0.2438 and lag −3.1141.
/// The harmonic balance (N = 1, 3, 5) lands on a third zero-offset orbit
/// near lag 0.23 rad, unstable too (|μ| ≈ 1.003).
#[test]
fn symmetry_breaking_pair_and_unstable_symmetric_orbit() {
    let (b1, w) = (0.3, 1.951282);
    let pb = problem(b1, w);
    let mut sim = pb.simulator();
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let settled = steady_state(
        &pb,
        &y0,
        &SteadyOptions {
            max_periods: 15,
            tol: 1e-12,
            ..SteadyOptions::default()
        },
    )
    .unwrap();
    let starts = vec![
        balance_start(b1, w),
        harmonic_guess(0.3, -2.5, w),
        settled.state.clone(),
    ];
    let found = find_orbits(&pb, &starts, &ShootOptions::default()).unwrap();
    for o in &found.orbits {
        eprintln!("{}", describe(o));
    }
    let stable: Vec<&Orbit> = found.orbits.iter().filter(|o| o.stable).collect();
    assert_eq!(stable.len(), 2, "a stable mirror pair");
    let mut offsets: Vec<f64> = stable.iter().map(|o| o.joints[0].offset_rad).collect();
    offsets.sort_by(f64::total_cmp);
    assert!((offsets[0] + 0.2438).abs() < 0.01, "{offsets:?}");
    assert!((offsets[1] - 0.2438).abs() < 0.01, "{offsets:?}");
    for o in &stable {
        assert!((o.lag_rad + 3.1141).abs() < 0.01, "lag {}", o.lag_rad);
        // The pair's multipliers are equal (mirror images).
        let d = o.floquet[0].modulus - stable[0].floquet[0].modulus;
        assert!(d.abs() < 1e-5, "{d}");
    }
    let sym: Vec<&Orbit> = found
        .orbits
        .iter()
        .filter(|o| (o.lag_rad + 2.5066).abs() < 0.01)
        .collect();
    assert_eq!(sym.len(), 1, "the symmetric orbit");
    assert!(sym[0].joints[0].offset_rad.abs() < 1e-4);
    assert!(!sym[0].stable);
    let mu = sym[0].floquet[0].modulus;
    assert!(mu > 1.0 && (mu - 6.1).abs() < 0.3, "multiplier {mu}");
    // Every orbit besides the pair is unstable.
    assert_eq!(
        found.orbits.iter().filter(|o| !o.stable).count(),
        found.orbits.len() - 2
    );
}

/// The simulated steady state agrees with the shooting orbit: from rest at
/// B1 = 0.3, ω = 1.951282 the run settles (|μ| ≈ 0.87 per period) onto one
/// of the mirror pair; shooting from the last state, or accelerating the
/// search by shooting once the change is below 1e-2, gives the same orbit.
#[test]
fn steady_state_agrees_with_shooting() {
    let pb = problem(0.3, 1.951282);
    let mut sim = pb.simulator();
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let plain = SteadyOptions {
        tol: 1e-9,
        ..SteadyOptions::default()
    };
    let st = steady_state(&pb, &y0, &plain).unwrap();
    eprintln!(
        "{} periods, change {:.1e}, contraction {:.4}",
        st.periods, st.change, st.contraction
    );
    assert!(st.converged && st.orbit.is_none());
    // The pair's multipliers are a complex pair (|μ| ≈ 0.870): the change
    // shrinks by about that per period, with a rotation.
    assert!(
        st.contraction > 0.7 && st.contraction < 0.95,
        "{}",
        st.contraction
    );
    let o = shoot(&pb, &st.state, &ShootOptions::default()).unwrap();
    let gap = o
        .state
        .iter()
        .zip(&st.state)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(gap < 1e-7, "steady state {gap} from the orbit");
    assert!(o.stable && (o.joints[0].offset_rad.abs() - 0.2438).abs() < 0.01);
    let fast = steady_state(
        &pb,
        &y0,
        &SteadyOptions {
            shoot_below: Some(1e-2),
            ..plain
        },
    )
    .unwrap();
    eprintln!("accelerated: {} periods", fast.periods);
    let fo = fast.orbit.as_ref().expect("shooting finished the search");
    assert!(fast.converged && fast.periods < st.periods / 3);
    let gap = fo
        .state
        .iter()
        .zip(&o.state)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(gap < 1e-6, "{gap}");
}

/// Fig 14's setting is slow to settle (leading multiplier 0.983): 30
/// periods from rest hit the cap, still about 10 % of the orbit's size
/// away from it (measured: 0.011 against |s*| = 0.105), with the change
/// shrinking by only ~0.93 per period over the last ten; shooting from
/// there lands on the orbit.
#[test]
fn fig14_setting_settles_slowly() {
    let pb = problem(0.123077, 0.3);
    let mut sim = pb.simulator();
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.0]).unwrap();
    let st = steady_state(
        &pb,
        &y0,
        &SteadyOptions {
            max_periods: 30,
            tol: 1e-9,
            ..SteadyOptions::default()
        },
    )
    .unwrap();
    assert!(!st.converged && st.periods == 30);
    let o = shoot(&pb, &st.state, &ShootOptions::default()).unwrap();
    let norm = |s: &[f64]| s.iter().map(|v| v * v).sum::<f64>().sqrt();
    let gap: Vec<f64> = st.state.iter().zip(&o.state).map(|(p, q)| p - q).collect();
    let left = norm(&gap) / norm(&o.state);
    eprintln!(
        "30 periods: change {:.2e}, contraction {:.4}, distance {left:.3} of |s*|",
        st.change, st.contraction
    );
    assert!(left > 0.05, "{left}");
    assert!(
        st.contraction > 0.9 && st.contraction < 0.99,
        "{}",
        st.contraction
    );
    assert!((o.lag_rad - 0.56971).abs() < 2e-3);
}

mod kinematic {
    //! The kinematic model's return map (§3): fixed points against a long
    //! simulation, multipliers of the variational equation against finite
    //! differences of the map, and the displacement per period in another
    //! frame against the simulated link poses.

    use std::f64::consts::{PI, TAU};
    use std::sync::Arc;

    use snakephase::analysis::kinematic_orbit::{
        find_orbits, lattice_starts, multipliers, KinematicOrbitProblem, SearchOptions,
    };
    use snakephase::gait::{JointInput, Sinusoid};
    use snakephase::model::{Commanded, Snake};
    use snakephase::sim::frame::BodyFrame;
    use snakephase::sim::integrator::Options;
    use snakephase::sim::kinematic::{simulate, CommandInput, KinematicSetup};
    use snakephase::sim::{relative, Ending};

    fn sinusoid(offset: f64, phase: f64) -> Arc<dyn JointInput> {
        Arc::new(Sinusoid {
            offset,
            amplitude: 0.3,
            omega: 1.0,
            phase,
        })
    }

    /// a1 = 0.4 + 0.3 cos t, a2 = −0.4 + 0.3 cos(t + φ) on an m-link robot.
    fn problem(links: usize, phi: f64) -> KinematicOrbitProblem {
        let snake = Snake::new(links, 1.0).unwrap();
        let cmd = Commanded::new(&snake, 1, 2).unwrap();
        KinematicOrbitProblem::new(snake, cmd, [sinusoid(0.4, 0.0), sinusoid(-0.4, phi)], TAU)
    }

    /// The stable orbit is where a long run from rest settles: 40 periods
    /// of the plain simulator end on the fixed point, and the last
    /// period's displacement is the orbit's.
    #[test]
    fn fixed_point_is_where_a_long_run_settles() {
        for links in [4, 5] {
            let pb = problem(links, 2.0 * PI / 3.0);
            let starts = lattice_starts(pb.passive().len(), 2);
            let found = find_orbits(&pb, &starts, false, &SearchOptions::default()).unwrap();
            let o = &found.orbits[0];
            assert!(o.stable, "{o:?}");
            let mut setup = KinematicSetup::new(
                pb.snake,
                pb.commanded,
                pb.inputs.clone().map(CommandInput::Open),
                vec![0.0; pb.passive().len()],
            );
            setup.lock_tol = 1e-3;
            let opts = Options {
                rtol: 1e-11,
                atol: 1e-13,
                dt_out: TAU / 8.0,
                ..Options::default()
            };
            let run = simulate(setup, 40.0 * TAU, &opts).unwrap();
            let tr = &run.trajectory;
            assert_eq!(tr.ending, Ending::Completed);
            let last = tr.len() - 1;
            for (k, &p) in pb.passive().iter().enumerate() {
                let err = (tr.b_rad[last][p] - o.state[k]).abs();
                assert!(err < 1e-8, "m = {links}: a{} {err:e}", p + 1);
            }
            let d = relative(tr.g_world[last - 8], tr.g_world[last]);
            for i in 0..3 {
                assert!((d[i] - o.displacement_body[i]).abs() < 1e-7, "{d:?} {o:?}");
            }
        }
    }

    /// Multipliers from the variational equation against central
    /// differences of the simulated return map (two passive joints).
    #[test]
    fn variational_multipliers_match_finite_differences() {
        let pb = problem(5, 2.0 * PI / 3.0);
        let found = find_orbits(&pb, &[vec![0.0, 0.0]], true, &SearchOptions::default()).unwrap();
        let s = &found.orbits[0].state;
        let var = pb.monodromy_variational(s, 2048).unwrap();
        let fd = pb.monodromy_fd(s, 1e-5).unwrap();
        let diff = (&var - &fd).amax();
        assert!(diff < 1e-6, "variational {var} vs fd {fd}");
        let (mv, mf) = (multipliers(&var), multipliers(&fd));
        for (a, b) in mv.iter().zip(&mf) {
            assert!((a.modulus - b.modulus).abs() < 1e-5, "{mv:?} {mf:?}");
        }
    }

    /// The displacement per period in link 3's frame and the centre of
    /// mass's, against the world poses of the simulated links over the
    /// orbit's period (link 3's pose read off the sampled trajectory).
    #[test]
    fn frame_displacement_matches_the_link_poses() {
        let mut pb = problem(4, 2.0 * PI / 3.0);
        let found = find_orbits(&pb, &[vec![0.0]], true, &SearchOptions::default()).unwrap();
        let s = found.orbits[0].state.clone();
        let tr = pb.run(&s, 1, 16).unwrap().trajectory;
        let last = tr.len() - 1;
        let link3 = |k: usize| tr.link_poses_world(&pb.snake, k)[2];
        let want = relative(link3(0), link3(last));
        let com = |k: usize| {
            let p = tr.link_poses_world(&pb.snake, k);
            let n = p.len() as f64;
            [0, 1, 2].map(|i| p.iter().map(|q| q[i]).sum::<f64>() / n)
        };
        let want_com = relative(com(0), com(last));
        for (frame, want) in [(BodyFrame::Link(3), want), (BodyFrame::Com, want_com)] {
            pb.frame = frame;
            let got = find_orbits(
                &pb,
                std::slice::from_ref(&s),
                true,
                &SearchOptions::default(),
            )
            .unwrap()
            .orbits[0]
                .displacement_body;
            for i in 0..3 {
                assert!(
                    (got[i] - want[i]).abs() < 1e-9,
                    "{frame}: {got:?} vs {want:?}"
                );
            }
        }
    }
}
