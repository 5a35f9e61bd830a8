//! The snakephase application: the command line ([`main`], which the
//! `snakephase` binary runs), its jobs and the figure catalogue, and the
//! facade [`embed`] for programs that embed it (the Python package in
//! `python/`), which runs a command as the binary does — the same flags,
//! defaults, checks, messages and jobs — and hands the results back in
//! memory instead of writing files. Everything else is crate-private.

#![forbid(unsafe_code)]

#[macro_use]
mod cli;
mod figures;
#[cfg(test)]
mod golden;
mod jobs;
mod run;

pub mod embed;

pub use run::main;
