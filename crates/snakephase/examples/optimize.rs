//! A gait for the 3-link robot of Dear et al., IJRR 2020, that moves
//! furthest per cycle: both commanded joints as 2-harmonic Fourier series
//! within ±1.2 rad, found by a scan of ellipses, a particle swarm and a
//! local refinement on a small budget. The distance per cycle grows
//! without bound toward the singular line α1 = α2 (the connection blows
//! up there), so the optimum lies near it; the problem's margin |det| ≥ D
//! (checked along the whole run) keeps it off. Prints the best gait as
//! expressions `simulate` takes.
//!
//! `cargo run --release -p snakephase --example optimize`

use snakephase::model::{Commanded, Snake};
use snakephase::optimize::{optimize_kinematic, KinematicProblem, SearchSettings};

fn main() -> anyhow::Result<()> {
    let snake = Snake::new(3, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let problem = KinematicProblem::new(snake, cmd, 2, 1.2);
    let settings = SearchSettings {
        budget: 200,
        ..SearchSettings::default()
    };
    let res = optimize_kinematic(&problem, &settings, &|_| {})?;
    println!(
        "{} simulations: displacement per cycle {:.4} (units of link length; the best ellipse gave {:.4}), smallest |det| {:.2e} against the margin D = {:.0e}",
        res.evaluations,
        res.evaluation.value,
        res.start.value,
        res.evaluation.min_det.unwrap_or(f64::NAN),
        problem.det_min
    );
    for (joint, g) in [cmd.first, cmd.second].iter().zip(&res.gaits) {
        println!("--gait 'a{}={}'", joint.number(), g.to_expression());
    }
    Ok(())
}
