//! The command line: one file per subcommand, each turning raw arguments
//! into a checked configuration before any work starts, then handing it to
//! a job of [`snakephase::jobs`] and printing what the job reports.
//! Options shared by several commands are declared once (`parse`,
//! `robot_args`, `simulate::RunArgs`); `--config` files are read by `config`.
//! Commands print through `stdout`'s `outln!`, which returns write errors.

#[macro_use]
pub mod stdout;

pub mod balance;
pub mod compare;
pub mod config;
pub mod field;
pub mod figures;
pub mod fit;
pub mod info;
pub mod optimize;
pub mod orbit;
pub mod orbit_kinematic;
pub mod parse;
pub mod robot_args;
pub mod serpentine;
pub mod simulate;
pub mod simulate_dynamic;
pub mod sweep;

use clap::{Parser, Subcommand};

/// A mistake in what the user asked for: printed as one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Wraps any validation error as a [`UsageError`].
pub fn usage(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(UsageError(e.to_string()))
}

/// Whether `e` is about the user's input (exit code 2) rather than a
/// failure while working: a [`UsageError`], a job's
/// [`snakephase::jobs::InputError`], an unreadable input file or an
/// output path that cannot be used.
pub fn is_usage(e: &anyhow::Error) -> bool {
    e.downcast_ref::<UsageError>().is_some()
        || e.downcast_ref::<snakephase::jobs::InputError>().is_some()
        || e.downcast_ref::<snakephase::export::InputFileError>()
            .is_some()
        || e.downcast_ref::<snakephase::export::OutputError>()
            .is_some_and(snakephase::export::OutputError::is_bad_input)
}

/// Geometric-phase fields, simulations and figures for wheeled snake robots
/// with passive joints (Dear et al., IJRR 2020).
#[derive(Debug, Parser)]
#[command(name = "snakephase", version, about, max_term_width = 100)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands. Each one's arguments are built only when it is the one
/// invoked (`defer`): the whole tree cost a millisecond of start-up.
#[derive(Debug, Subcommand)]
#[command(defer = true)]
pub enum Command {
    /// Evaluate a shape-space field (connection, height function, Jacobian
    /// exterior derivative) over a grid, on the GPU or the CPU.
    Field(field::Args),
    /// The serpentine supplement: δ_opt(N), PD joint response, linkage fit,
    /// friction-snake sweep.
    Serpentine(serpentine::Args),
    /// Simulate the robot (kinematic model of §3 or dynamic model of §4) and
    /// write its trajectory.
    Simulate(Box<simulate::Args>),
    /// Amplitude or frequency sweeps of the dynamic model (Table 1, Figs 20–22), to CSV.
    Sweep(sweep::Args),
    /// Harmonic balance of the passive joints (§4.2, eq 20) and Fig 14-style phase maps.
    Balance(balance::Args),
    /// Periodic orbits (steady states) of the kinematic or dynamic model, with
    /// Floquet stability and the displacement per period.
    Orbit(orbit::Args),
    /// Fit springs and dampers to measured steady-state phase shifts (Table 1).
    Fit(fit::Args),
    /// Every simulated figure of the paper and supplement, each checked against its claim.
    Figures(figures::Args),
    /// Optimise a Fourier gait on the simulated passive-joint kinematics.
    Optimize(optimize::Args),
    /// GPU adapters on each backend, their features and limits, the shader cache.
    Info(info::Args),
    /// Compare two PNGs with NVIDIA FLIP, as the golden tests do (exit 1 when
    /// they differ beyond the thresholds).
    Compare(compare::Args),
}

/// Runs the parsed command.
///
/// # Errors
/// [`UsageError`] for bad input, anything else for failures while working.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Field(a) => field::run(a),
        Command::Serpentine(a) => serpentine::run(a),
        Command::Simulate(a) => simulate::run(*a),
        Command::Sweep(a) => sweep::run(a),
        Command::Balance(a) => balance::run(a),
        Command::Orbit(a) => orbit::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Figures(a) => figures::run(a),
        Command::Optimize(a) => optimize::run(a),
        Command::Info(a) => info::run(a),
        Command::Compare(a) => compare::run(a),
    }
}
