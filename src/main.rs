//! The `snakephase` binary: [`snakephase_cli::main`] on this process's
//! command line.

#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    snakephase_cli::main()
}
