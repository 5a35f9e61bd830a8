//! The command line: one file per subcommand, each turning raw arguments
//! into a checked configuration before any work starts.

pub mod balance;
pub mod field;
pub mod figures;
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

/// Parses `aK=VALUE` (a constant expression, `pi` allowed) as given to
/// `--init`; `example` shows the form in the error message.
pub(crate) fn parse_init(text: &str, example: &str) -> anyhow::Result<(usize, f64)> {
    let bad = || {
        usage(format!(
            "--init '{text}' is not of the form aK=VALUE (e.g. {example})"
        ))
    };
    let (lhs, rhs) = text.split_once('=').ok_or_else(bad)?;
    let k: usize = lhs
        .trim()
        .strip_prefix('a')
        .and_then(|n| n.parse().ok())
        .ok_or_else(bad)?;
    let e = crate::expr::Expr::parse(rhs.trim(), &[]).map_err(usage)?;
    let v = e.eval(|_| f64::NAN);
    if !v.is_finite() {
        return Err(usage(format!("--init '{text}' is not a finite number")));
    }
    Ok((k, v))
}

/// Reads a `--config` TOML file into `T` (whose serde derive denies unknown
/// keys); unreadable or invalid files are usage errors.
pub(crate) fn read_toml<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| usage(format!("cannot read config {}: {e}", path.display())))?;
    toml::from_str(&text).map_err(|e| usage(format!("config {}: {}", path.display(), e.message())))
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

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate a shape-space field (connection, height function, Jacobian
    /// exterior derivative) over a grid, on the GPU or the CPU.
    Field(field::Args),
    /// The serpentine supplement: δ_opt(N), PD joint response, linkage fit,
    /// friction-snake sweep.
    Serpentine(serpentine::Args),
    /// Simulate the robot (kinematic model of §3) and write its trajectory.
    Simulate(simulate::Args),
    /// Amplitude or frequency sweeps of the dynamic model (Table 1, Figs 20–22), to CSV.
    Sweep(sweep::Args),
    /// Harmonic balance of the passive joints (§4.2, eq 20) and Fig 14-style phase maps.
    Balance(balance::Args),
    /// Every simulated figure of the paper and supplement, each checked against its claim.
    Figures(figures::Args),
}

/// Runs the parsed command.
///
/// # Errors
/// [`UsageError`] for bad input, anything else for failures while working.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Field(a) => field::run(a),
        Command::Serpentine(a) => serpentine::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Balance(a) => balance::run(a),
        Command::Figures(a) => figures::run(a),
    }
}
