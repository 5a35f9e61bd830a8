//! Standard output that reports its errors instead of panicking (as
//! `println!` does): the commands print through `outln!` and `out!`,
//! which return a [`StdoutError`] to the caller's `?`. The binary ends a
//! closed pipe quietly (exit 0, as ripgrep does: the reader has what it
//! wanted) and any other failure (a full device) with one error line and
//! exit 1; outputs already committed stay.

use std::io::Write as _;

/// Standard output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to standard output: {0}")]
pub(crate) struct StdoutError(pub std::io::Error);

impl StdoutError {
    /// Whether the reader closed the pipe (`| head`).
    #[must_use]
    pub(crate) fn is_closed_pipe(&self) -> bool {
        self.0.kind() == std::io::ErrorKind::BrokenPipe
    }
}

/// Writes `args` to standard output and flushes it.
///
/// # Errors
/// [`StdoutError`] when the write fails (closed pipe, full device).
pub(crate) fn write_fmt(args: std::fmt::Arguments<'_>) -> Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.flush())
        .map_err(StdoutError)
}

/// `println!` that returns a [`StdoutError`] through `?` instead of
/// panicking.
macro_rules! outln {
    () => {
        $crate::cli::stdout::write_fmt(format_args!("\n"))?
    };
    ($($arg:tt)*) => {
        $crate::cli::stdout::write_fmt(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// `print!` that returns a [`StdoutError`] through `?` instead of
/// panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::stdout::write_fmt(format_args!($($arg)*))?
    };
}

/// Whether `path` names standard output itself (`-`, `/dev/stdout`,
/// `/dev/fd/1`, `/proc/self/fd/1`): a command writing a file there keeps
/// its result lines off standard output, on standard error.
#[must_use]
pub(crate) fn is_stdout(path: &std::path::Path) -> bool {
    ["-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"]
        .iter()
        .any(|s| path == std::path::Path::new(s))
}

/// A command's result: its `lines`, then `wrote: a, b` naming the files
/// written, on standard output — or on standard error where one of the
/// files is standard output, so the data stream stays clean.
///
/// # Errors
/// [`StdoutError`] when standard output cannot be written.
pub(crate) fn result(lines: &[String], written: &[std::path::PathBuf]) -> Result<(), StdoutError> {
    let mut all: Vec<String> = lines.to_vec();
    if !written.is_empty() {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        all.push(format!("wrote: {}", names.join(", ")));
    }
    if written.iter().any(|p| is_stdout(p)) {
        for l in &all {
            eprintln!("{l}");
        }
        return Ok(());
    }
    for l in &all {
        write_fmt(format_args!("{l}\n"))?;
    }
    Ok(())
}
