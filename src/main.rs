//! The `snakephase` binary: parse, run, print the error once, exit code
//! (0 success, 1 failure while working, 2 bad input).

use std::process::ExitCode;

mod cli;

use clap::Parser;

fn main() -> ExitCode {
    let parsed = match cli::Cli::try_parse() {
        Ok(p) => p,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // No subcommand (or a command group without one): the help,
            // on stderr, as a usage error.
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                eprint!("{}", e.render());
                return ExitCode::from(2);
            }
            eprintln!("{}", one_line(&e.to_string()));
            return ExitCode::from(2);
        }
    };
    match cli::run(parsed) {
        Ok(()) => {
            for dir in snakephase::export::take_created_folders() {
                println!("created folder {}", dir.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("error: {msg}");
            if cli::is_usage(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// clap's error as one line: its first paragraph (the error, and for a
/// missing argument the indented list of what is missing), lines joined.
fn one_line(text: &str) -> String {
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
    use clap::CommandFactory;

    #[test]
    fn a_missing_argument_is_named_on_the_one_line() {
        let text = "error: the following required arguments were not provided:\n  \
                    --commanded <I,J>\n\nUsage: snakephase optimize kinematic\n";
        assert_eq!(
            super::one_line(text),
            "error: the following required arguments were not provided: --commanded <I,J>"
        );
        assert_eq!(super::one_line(""), "error: invalid arguments");
        use clap::Parser;
        let e = super::cli::Cli::try_parse_from(["snakephase", "optimize", "kinematic"])
            .expect_err("--commanded is required");
        let line = super::one_line(&e.to_string());
        assert!(line.contains("--commanded"), "{line}");
    }

    /// clap's own consistency checks over every (deferred) subcommand.
    #[test]
    fn command_line_is_consistent() {
        super::cli::Cli::command().debug_assert();
    }
}
