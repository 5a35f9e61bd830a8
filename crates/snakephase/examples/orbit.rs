//! The steady state of a passive joint: the 4-link robot of Dear et al.,
//! IJRR 2020 (§3, Fig 10) with joints 1 and 2 commanded and joint 3 free.
//! Its one-period return map is searched for fixed points from a lattice of
//! starts; each orbit comes with its Floquet multipliers (stable when every
//! |μ| < 1), its displacement per period and its margins from the singular
//! set and from a lock at ±π.
//!
//! `cargo run --release -p snakephase --example orbit`

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use snakephase::analysis::kinematic_orbit::{
    find_orbits, lattice_starts, KinematicOrbitProblem, SearchOptions,
};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::model::{Commanded, Snake};

fn main() -> anyhow::Result<()> {
    let snake = Snake::new(4, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let gait = |offset: f64, phase: f64| -> Arc<dyn JointInput> {
        Arc::new(Sinusoid {
            offset,
            amplitude: 0.3,
            omega: 1.0,
            phase,
        })
    };
    let problem = KinematicOrbitProblem::new(
        snake,
        cmd,
        [gait(0.4, 0.0), gait(-0.4, 2.0 * PI / 3.0)],
        TAU,
    );
    let search = find_orbits(
        &problem,
        &lattice_starts(1, 7),
        false,
        &SearchOptions::default(),
    )
    .map_err(|fate| anyhow::anyhow!("no orbit: {fate}"))?;
    println!("starts: {}", search.fates_summary());
    for (k, o) in search.orbits.iter().enumerate() {
        let mu: Vec<String> = o
            .floquet
            .iter()
            .map(|m| format!("{:.4}", m.modulus))
            .collect();
        println!(
            "orbit {}: {} = {:+.4} rad, {}, |mu| = [{}], displacement per period ({:+.4}, {:+.4}, {:+.4}) in {}, min |det| {:.3}, lock margin {:.3} rad",
            k + 1,
            o.joints.join(", "),
            o.state[0],
            if o.stable { "stable" } else { "unstable" },
            mu.join(", "),
            o.displacement_body[0],
            o.displacement_body[1],
            o.displacement_body[2],
            o.frame,
            o.min_det,
            o.lock_margin_rad
        );
    }
    Ok(())
}
