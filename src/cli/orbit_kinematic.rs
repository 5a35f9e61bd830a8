//! `snakephase orbit kinematic`: the periodic orbits of the kinematic model
//! (§3) under a periodic gait of the two commanded joints — the fixed
//! points of the passive joints' one-period return map, with their
//! multipliers, displacement per period, and where every start ends.

use crate::jobs::orbit_kinematic::{KinematicOrbitJob, MULTIPLIER_CONVENTION};
use anyhow::Result;
use snakephase::analysis::kinematic_orbit::{KinematicOrbitProblem, SearchOptions};

use super::parse::{frame, passive_inits, positive, with_default};
use super::robot_args::{EventArgs, KinematicRobotArgs};
use super::sim_args::{commanded_inputs, PERIOD};
use super::usage;

/// Default lattice starts per passive joint.
const PER_AXIS: usize = 5;
/// Most starts of one search.
const MAX_STARTS: usize = 243;

/// Arguments of `snakephase orbit kinematic`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "An orbit is a fixed point of the passive joints' return map \
    P(a_p(0)) = a_p(T); its multipliers are the eigenvalues of DP (stable when every modulus \
    is below 1). Starts that reach no orbit end at a lock (a passive joint at ±pi, Fig 6) or \
    at the singular set."
)]
pub(crate) struct Args {
    /// The robot and its commanded pair.
    #[command(flatten)]
    pub(crate) robot: KinematicRobotArgs,
    /// Gait of a commanded joint, `aK=EXPR` in t (seconds); one per
    /// commanded joint, periodic with the period.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub(crate) gait: Vec<String>,
    #[arg(long, help = with_default("Gait period T, s", "2*pi"))]
    pub(crate) period: Option<f64>,
    /// Initial angle of a passive joint, `aK=VALUE` (rad): the first start,
    /// iterated as a simulation would run it; others start at 0.
    #[arg(long = "init", value_name = "aK=VALUE", allow_hyphen_values = true)]
    pub(crate) init: Vec<String>,
    #[arg(long, value_name = "N", default_value_t = PER_AXIS,
        help = "Lattice starts per passive joint, evenly in [-(pi-0.5), pi-0.5]")]
    pub(crate) starts: usize,
    #[arg(
        long,
        value_name = "link:K|com",
        default_value = "link:1",
        help = "Frame of the displacement: link K's, or the links' centre of mass"
    )]
    pub(crate) frame: String,
    /// The events that end a start.
    #[command(flatten)]
    pub(crate) events: EventArgs,
    /// Outputs.
    #[command(flatten)]
    pub(crate) files: super::orbit::FilesArgs,
}

/// Validates the arguments into a job.
pub(crate) fn job(a: &Args) -> Result<KinematicOrbitJob> {
    let snake = a.robot.snake()?;
    let cmd = a.robot.commanded(&snake)?;
    let period = positive("period", a.period.unwrap_or(PERIOD))?;
    let inputs = commanded_inputs(&snake, cmd, &a.gait, 2.0 * period)?;
    let mut pb = KinematicOrbitProblem::new(snake, cmd, inputs, period);
    if !pb.inputs_are_periodic() {
        return Err(usage(format!(
            "the gait is not periodic with period {period} s (give --period, or a periodic gait)"
        )));
    }
    pb.frame = frame(&a.frame, &snake)?;
    if let Some(d) = a.events.det_tol()? {
        if d >= 1.0 {
            return Err(usage(format!("--det-tol {d} must be below 1")));
        }
        pb.det_tol = d;
    }
    if let Some(l) = a.events.lock_tol()? {
        pb.lock_tol = l;
    }
    let passive = pb.passive();
    let init = passive_inits(&snake, &passive, &a.init, "a3=0.5")?;
    if let Some((k, v)) = init
        .iter()
        .enumerate()
        .find(|(_, v)| v.abs() >= std::f64::consts::PI - pb.lock_tol)
    {
        return Err(usage(format!(
            "--init a{}={v}: the joint starts locked at ±pi",
            passive[k] + 1
        )));
    }
    let total = a
        .starts
        .checked_pow(passive.len() as u32)
        .unwrap_or(usize::MAX);
    if a.starts == 0 || total > MAX_STARTS {
        return Err(usage(format!(
            "--starts {} gives {} lattice starts over {} passive joints (1..={MAX_STARTS} allowed)",
            a.starts,
            if total == usize::MAX {
                "too many".to_string()
            } else {
                total.to_string()
            },
            passive.len()
        )));
    }
    let job = KinematicOrbitJob {
        problem: pb,
        gaits: a.gait.clone(),
        init,
        per_axis: a.starts,
        options: SearchOptions::default(),
        files: a.files.files(),
    };
    // Every output path is checked before any work.
    job.plan().map_err(usage)?;
    Ok(job)
}

/// Runs `snakephase orbit kinematic`: one block per distinct orbit.
///
/// # Errors
/// [`super::UsageError`] for bad input; I/O failures.
pub(crate) fn run(a: Args) -> Result<()> {
    let job = job(&a)?;
    let (s, written) = job.run()?;
    outln!("# {MULTIPLIER_CONVENTION}");
    outln!(
        "# {} periodic orbits; {} starts (the initial state and a {}-per-joint lattice): {}",
        s.orbits.len(),
        s.starts.len(),
        job.per_axis,
        s.fates_summary()
    );
    for (k, o) in s.orbits.iter().enumerate() {
        let state: Vec<String> = o
            .joints
            .iter()
            .zip(&o.state)
            .map(|(j, v)| format!("{j} = {v:.6}"))
            .collect();
        let mu = super::orbit::multipliers_text(&o.floquet);
        let d = o.displacement_body;
        outln!(
            "orbit {}: {}, {} rad at t0, multipliers [{}]",
            k + 1,
            if o.stable { "stable" } else { "UNSTABLE" },
            state.join(", "),
            mu
        );
        outln!(
            "  per period in frame {}: dx {:.6} R, dy {:.6} R, dtheta {:.6} rad; min |det| {:.3e}, \
             lock margin {:.4} rad",
            o.frame, d[0], d[1], d[2], o.min_det, o.lock_margin_rad
        );
    }
    if s.orbits.is_empty() {
        eprintln!("warning: no periodic orbit found: {}", s.fates_summary());
    }
    super::stdout::result(&[], &written)?;
    Ok(())
}
