//! A kinematic run of the 4-link robot of Dear et al., IJRR 2020 (§3):
//! joints 1 and 2 commanded by sinusoids a third of a period apart about
//! offsets ±0.4 rad, joint 3 passive; its displacement per cycle in link 1's frame, the
//! body-velocity integral of eq 10 beside it, and the cycle from which the
//! passive joint repeats itself (the steady state).
//!
//! `cargo run --release -p snakephase --example simulate`

use std::sync::Arc;

use snakephase::analysis::steady::{cycles, steady_from};
use snakephase::gait::parse_gaits;
use snakephase::model::{Commanded, Snake};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{simulate, CommandInput, KinematicSetup};

fn main() -> anyhow::Result<()> {
    let snake = Snake::new(4, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let gaits = parse_gaits(&["a1=0.4+0.3*cos(t); a2=-0.4+0.3*cos(t + 2*pi/3)"])?;
    let [a1, a2] = [&gaits[0], &gaits[1]].map(|g| CommandInput::Open(Arc::new(g.input.clone())));
    let setup = KinematicSetup::new(snake, cmd, [a1, a2], vec![0.3]);
    let period = std::f64::consts::TAU;
    let run = simulate(setup, 20.0 * period, &Options::default())?;
    println!("ending: {:?}", run.trajectory.ending);
    let per_cycle = cycles(&run.trajectory, Some(&run.zeta), period)?;
    for (k, c) in per_cycle.iter().enumerate() {
        let bvi = c.bvi.unwrap_or([f64::NAN; 3]);
        println!(
            "cycle {:2}: displacement (x, y, theta) = ({:+.4}, {:+.4}, {:+.4}), BVI x {:+.4}, passive joint mismatch {:.1e} rad",
            k + 1,
            c.displacement_body[0],
            c.displacement_body[1],
            c.displacement_body[2],
            bvi[0],
            c.joint_mismatch_rad
        );
    }
    match steady_from(&per_cycle, 1e-5) {
        Some(k) => println!("steady from cycle {}", k + 1),
        None => println!("not steady within the run"),
    }
    Ok(())
}
