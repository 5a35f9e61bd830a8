//! The `snakephase` command as a whole: parse, run, print the error once, exit code
//! (0 success, 1 failure while working, 2 bad input; 130, 143 and 129
//! after SIGINT, SIGTERM and SIGHUP, whose handler first removes the
//! run's uncommitted outputs). A closed standard output ends the run
//! quietly with 0, a full one with an error line and 1.

use std::io::Write as _;
use std::process::ExitCode;

use crate::cli;
use crate::cli::stdout::StdoutError;
use clap::Parser;

/// Set when SIGXFSZ arrives; nobody reads it. Catching the signal (its
/// default ends the process on the spot) makes a write past the file-size
/// limit fail with EFBIG instead, so the run ends through its error path,
/// which removes its temporary files.
static FILE_SIZE_LIMIT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// SIGINT, SIGTERM and SIGHUP end the run on a thread of their own: the
/// run's temporary files and the folders it created are removed
/// ([`snakephase::export::remove_uncommitted`], which waits for a commit
/// under way), then the process exits with 128 + the signal's number.
///
/// # Errors
/// The thread cannot be created: every command works on threads (the
/// worker pool, the GPU driver's), so a process or thread limit reached
/// (`ulimit -u`) is reported here, before the work, in its own words.
fn end_cleanly_on_signals() -> anyhow::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    signal_hook::flag::register(SIGXFSZ, &FILE_SIZE_LIMIT).ok();
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return Ok(());
    };
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                snakephase::export::remove_uncommitted();
                // `_exit`: no destructors or exit handlers of the threads
                // still working (the GPU driver's among them).
                signal_hook::low_level::exit(128 + signal);
            }
        });
    spawned.map(drop).map_err(|e| {
        anyhow::anyhow!(
            "cannot create threads ({e}): a limit on processes or threads (ulimit -u) is reached"
        )
    })
}

/// The panic message `println!` and `print!` give when standard output
/// fails; command code still printing through them (rather than
/// `outln!`) ends as a [`StdoutError`] would, never with a panic.
fn stdout_panic(payload: &(dyn std::any::Any + Send)) -> Option<std::io::Error> {
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())?;
    let rest = msg.strip_prefix("failed printing to stdout")?;
    let detail = rest.trim_start_matches(':').trim();
    let kind = if detail.contains("os error 32") {
        std::io::ErrorKind::BrokenPipe
    } else {
        std::io::ErrorKind::Other
    };
    Some(std::io::Error::new(kind, detail.to_string()))
}

/// Reports a failed write to standard output: nothing for a closed pipe
/// (exit 0), an error line for anything else (exit 1).
fn stdout_failed(e: &StdoutError) -> ExitCode {
    if e.is_closed_pipe() {
        return ExitCode::SUCCESS;
    }
    writeln!(std::io::stderr(), "error: {e}").ok();
    ExitCode::FAILURE
}

/// The binary's `main`: the command line of this process, run.
#[must_use]
pub fn main() -> ExitCode {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if stdout_panic(info.payload()).is_none() {
            default_hook(info);
        }
    }));
    let parsed = match cli::Cli::try_parse() {
        Ok(p) => p,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                return match e.print() {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(io) => stdout_failed(&StdoutError(io)),
                };
            }
            // No subcommand (or a command group without one): the help,
            // on stderr, as a usage error.
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                write!(std::io::stderr(), "{}", e.render()).ok();
                return ExitCode::from(2);
            }
            writeln!(std::io::stderr(), "{}", cli::one_line(&e.to_string())).ok();
            return ExitCode::from(2);
        }
    };
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        end_cleanly_on_signals()?;
        cli::run(parsed)
    }));
    let result = match ran {
        Ok(r) => r,
        Err(payload) => match stdout_panic(payload.as_ref()) {
            Some(e) => Err(StdoutError(e).into()),
            None => std::panic::resume_unwind(payload),
        },
    };
    match result.and_then(|()| report_created_folders()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<StdoutError>().is_some() => e
            .downcast_ref::<StdoutError>()
            .map_or(ExitCode::FAILURE, stdout_failed),
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            writeln!(std::io::stderr(), "error: {msg}").ok();
            if cli::is_usage(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// Lists the folders the run's committed outputs created.
fn report_created_folders() -> anyhow::Result<()> {
    for dir in snakephase::export::take_created_folders() {
        outln!("created folder {}", dir.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn a_missing_argument_is_named_on_the_one_line() {
        let text = "error: the following required arguments were not provided:\n  \
                    --commanded <I,J>\n\nUsage: snakephase optimize kinematic\n";
        assert_eq!(
            crate::cli::one_line(text),
            "error: the following required arguments were not provided: --commanded <I,J>"
        );
        assert_eq!(crate::cli::one_line(""), "error: invalid arguments");
        use clap::Parser;
        let e = crate::cli::Cli::try_parse_from(["snakephase", "optimize", "kinematic"])
            .expect_err("--harmonics is required");
        let line = crate::cli::one_line(&e.to_string());
        assert!(line.contains("--harmonics"), "{line}");
    }

    /// The panics of `println!` on a failed standard output are told from
    /// every other panic, a closed pipe from the rest.
    #[test]
    fn stdout_panics_are_recognised() {
        let pipe: Box<dyn std::any::Any + Send> =
            Box::new("failed printing to stdout: Broken pipe (os error 32)".to_string());
        let e = super::stdout_panic(pipe.as_ref()).expect("a stdout panic");
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe);
        let full: Box<dyn std::any::Any + Send> = Box::new(
            "failed printing to stdout: No space left on device (os error 28)".to_string(),
        );
        let e = super::stdout_panic(full.as_ref()).expect("a stdout panic");
        assert!(e.to_string().contains("No space left"), "{e}");
        let other: Box<dyn std::any::Any + Send> = Box::new("index out of bounds");
        assert!(super::stdout_panic(other.as_ref()).is_none());
    }

    /// clap's own consistency checks over every (deferred) subcommand.
    #[test]
    fn command_line_is_consistent() {
        crate::cli::Cli::command().debug_assert();
    }
}
