//! The command line: one file per subcommand, each turning raw arguments
//! into a checked configuration before any work starts, then handing it to
//! a job of [`crate::jobs`] and printing what the job reports.
//! Options shared by several commands are declared once, as `clap::Args`
//! groups that each command flattens: the robot in `robot_args`, the GPU
//! backend, `--timing` and the output files in `common_args`, a
//! simulation's integration and drawing in `sim_args`; value parsers are in
//! `parse`, and `--config` files are read by `config`.
//! Commands print through `stdout`'s `outln!`, which returns write errors.

#[macro_use]
pub(crate) mod stdout;

pub(crate) mod balance;
pub(crate) mod common_args;
pub(crate) mod compare;
pub(crate) mod config;
pub(crate) mod field;
pub(crate) mod figures;
pub(crate) mod fit;
pub(crate) mod info;
pub(crate) mod optimize;
pub(crate) mod orbit;
pub(crate) mod orbit_kinematic;
pub(crate) mod orbit_start;
pub(crate) mod parse;
pub(crate) mod robot_args;
pub(crate) mod serpentine;
pub(crate) mod sim_args;
pub(crate) mod simulate;
pub(crate) mod simulate_dynamic;
pub(crate) mod slice_from;
pub(crate) mod sweep;

use clap::{Parser, Subcommand};

/// A mistake in what the user asked for: printed as one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct UsageError(pub String);

/// Wraps any validation error as a [`UsageError`].
pub(crate) fn usage(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(UsageError(e.to_string()))
}

/// Whether `e` is about the user's input (exit code 2) rather than a
/// failure while working: a [`UsageError`], a job's
/// [`crate::jobs::InputError`], an unreadable input file or an
/// output path that cannot be used.
pub(crate) fn is_usage(e: &anyhow::Error) -> bool {
    e.downcast_ref::<UsageError>().is_some()
        || e.downcast_ref::<crate::jobs::InputError>().is_some()
        || e.downcast_ref::<snakephase::export::InputFileError>()
            .is_some()
        || e.downcast_ref::<snakephase::export::OutputError>()
            .is_some_and(snakephase::export::OutputError::is_bad_input)
}

/// Geometric-phase fields, simulations and figures for wheeled snake robots
/// with passive joints (Dear et al., IJRR 2020).
#[derive(Debug, Parser)]
#[command(name = "snakephase", version, about, max_term_width = 100)]
pub(crate) struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// Subcommands. Each one's arguments are built only when it is the one
/// invoked (`defer`): the whole tree cost a millisecond of start-up.
#[derive(Debug, Subcommand)]
#[command(defer = true)]
pub(crate) enum Command {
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
pub(crate) fn run(cli: Cli) -> anyhow::Result<()> {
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

/// clap's error as one line: its first paragraph (the error, and for a
/// missing argument the indented list of what is missing), lines joined.
pub(crate) fn one_line(text: &str) -> String {
    let joined = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ");
    if joined.is_empty() {
        "error: invalid arguments".into()
    } else {
        joined
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory as _;

    use super::Cli;

    /// Every leaf command, with its path of names.
    fn leaves() -> Vec<(String, clap::Command)> {
        let mut root = Cli::command();
        root.build();
        let mut todo = vec![(String::new(), root)];
        let mut out = Vec::new();
        while let Some((path, cmd)) = todo.pop() {
            let subs: Vec<clap::Command> = cmd
                .get_subcommands()
                .filter(|s| s.get_name() != "help")
                .cloned()
                .collect();
            if subs.is_empty() {
                out.push((path, cmd));
            } else {
                for s in subs {
                    let p = format!("{path} {}", s.get_name()).trim().to_string();
                    todo.push((p, s));
                }
            }
        }
        out
    }

    /// What one declaration fixes: the help, the value's name, the env
    /// var, clap's own defaults, whether it is required and how it is set.
    fn signature(a: &clap::Arg) -> String {
        format!(
            "help {:?}; value {:?}; env {:?}; defaults {:?}; required {}; action {:?}",
            a.get_help().map(ToString::to_string),
            a.get_value_names(),
            a.get_env(),
            a.get_default_values(),
            a.is_required_set(),
            a.get_action(),
        )
    }

    /// Each shared flag is one declaration: wherever it appears it has the
    /// same help, value, env var and default. `--backend` always reads
    /// WGPU_BACKEND, `--links` always defaults to the robot's [`LINKS`]
    /// (not on `serpentine`, whose `--links` are ranges of link counts of
    /// other models; `fit` has the link length of the robot it fits).
    ///
    /// [`LINKS`]: super::robot_args::LINKS
    #[test]
    fn each_shared_flag_is_declared_once() {
        let leaves = leaves();
        assert!(leaves.len() >= 18, "{}", leaves.len());
        let shared = [
            "backend",
            "timing",
            "links",
            "commanded",
            "link-length",
            "det-tol",
            "lock-tol",
            "spring",
            "damping",
            "mass-link",
            "mass-joint",
            "inertia",
        ];
        let own_robot = |path: &str, flag: &str| {
            path.starts_with("serpentine")
                || (path == "fit"
                    && ["link-length", "mass-link", "mass-joint", "inertia"].contains(&flag))
        };
        let mut seen: std::collections::BTreeMap<&str, Vec<(String, String)>> =
            std::collections::BTreeMap::new();
        for (path, cmd) in &leaves {
            for a in cmd.get_arguments() {
                let Some(long) = a.get_long() else { continue };
                if let Some(flag) = shared.iter().find(|f| **f == long) {
                    if !own_robot(path, flag) {
                        seen.entry(flag)
                            .or_default()
                            .push((path.clone(), signature(a)));
                    }
                }
            }
        }
        for (flag, uses) in &seen {
            let first = &uses[0].1;
            for (path, sig) in uses {
                assert_eq!(
                    sig, first,
                    "--{flag} of `{path}` differs from `{}`'s",
                    uses[0].0
                );
            }
        }
        let count = |f: &str| seen.get(f).map_or(0, Vec::len);
        assert!(count("backend") >= 8, "{seen:#?}");
        assert!(count("timing") >= 5, "{seen:#?}");
        // Every command with a robot: field, simulate ×2, sweep ×2,
        // balance, orbit ×2, fit, optimize ×2.
        assert_eq!(count("links"), 11, "{seen:#?}");
        assert_eq!(count("commanded"), 4, "{seen:#?}");
        let help = |f: &str| seen[f][0].1.clone();
        assert!(
            help("backend").contains("WGPU_BACKEND")
                && help("backend").contains("env Some(\"WGPU_BACKEND\")"),
            "{}",
            help("backend")
        );
        assert!(
            help("backend").contains("[default: auto]"),
            "{}",
            help("backend")
        );
        let links = format!("[default: {}]", super::robot_args::LINKS);
        assert!(help("links").contains(&links), "{}", help("links"));
        assert!(
            help("links").contains("required false"),
            "{}",
            help("links")
        );
    }

    /// Output files are one kind of option everywhere: `--csv FILE` and the
    /// like take one path, have no default, and their ids (the keys of a
    /// `--config` file) are their names.
    #[test]
    fn output_files_are_alike() {
        let mut n = 0;
        for (path, cmd) in leaves() {
            for a in cmd.get_arguments() {
                let Some(long) = a.get_long() else { continue };
                if !["csv", "json", "npy", "png", "svg", "gif"].contains(&long) || path == "info" {
                    continue;
                }
                n += 1;
                let names: Vec<String> = a
                    .get_value_names()
                    .unwrap_or_default()
                    .iter()
                    .map(ToString::to_string)
                    .collect();
                assert_eq!(names, ["FILE"], "{path} --{long}");
                assert_eq!(a.get_id().as_str(), long, "{path} --{long}");
                assert!(a.get_default_values().is_empty(), "{path} --{long}");
                assert!(a.get_env().is_none(), "{path} --{long}");
                assert!(
                    matches!(a.get_action(), clap::ArgAction::Set),
                    "{path} --{long}"
                );
                let help = a.get_help().map(ToString::to_string).unwrap_or_default();
                assert!(!help.is_empty(), "{path} --{long} has no help");
            }
        }
        assert!(n >= 18, "only {n} output files");
    }
}
