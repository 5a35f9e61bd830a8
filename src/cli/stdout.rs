//! Standard output that reports its errors instead of panicking (as
//! `println!` does): the commands print through [`outln!`] and [`out!`],
//! which return a [`StdoutError`] to the caller's `?`. The binary ends a
//! closed pipe quietly (exit 0, as ripgrep does: the reader has what it
//! wanted) and any other failure (a full device) with one error line and
//! exit 1; outputs already committed stay.

use std::io::Write as _;

/// Standard output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to standard output: {0}")]
pub struct StdoutError(pub std::io::Error);

impl StdoutError {
    /// Whether the reader closed the pipe (`| head`).
    #[must_use]
    pub fn is_closed_pipe(&self) -> bool {
        self.0.kind() == std::io::ErrorKind::BrokenPipe
    }
}

/// Writes `args` to standard output and flushes it.
///
/// # Errors
/// [`StdoutError`] when the write fails (closed pipe, full device).
pub fn write_fmt(args: std::fmt::Arguments<'_>) -> Result<(), StdoutError> {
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
