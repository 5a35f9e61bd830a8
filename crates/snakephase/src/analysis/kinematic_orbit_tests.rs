//! The kinematic model's return map (§3): fixed points against a long
//! simulation, multipliers of the variational equation against finite
//! differences of the map, and the displacement per period in another
//! frame against the simulated link poses.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use crate::analysis::kinematic_orbit::{
    find_orbits, lattice_starts, multipliers, KinematicOrbitProblem, SearchOptions,
};
use crate::gait::{JointInput, Sinusoid};
use crate::model::{Commanded, Snake};
use crate::sim::frame::BodyFrame;
use crate::sim::integrator::Options;
use crate::sim::kinematic::{simulate, CommandInput, KinematicSetup};
use crate::sim::{relative, Ending};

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
