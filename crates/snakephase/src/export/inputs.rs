//! The files a run reads (a config, images, measured tables, trajectory
//! CSVs): each opened through one bounded reader that accepts only a
//! regular file and stops at a byte limit, and remembered, so that no
//! output of the run names an input ([`super::OutputSet::plan`] refuses
//! one with [`super::OutputError::OverwritesInput`]).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use thiserror::Error;

use super::outputs::Keys;

/// An input file that cannot be read: bad input.
#[derive(Debug, Error)]
pub enum InputFileError {
    /// The file cannot be opened or read.
    #[error("cannot read {what} {path}: {source}")]
    Io {
        /// The input's name (a flag, `config`).
        what: String,
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A folder, device, FIFO or socket: never read (a device or FIFO
    /// would never end or would wait for a writer).
    #[error("cannot read {what} {path}: it is a {kind}, not a regular file")]
    NotRegular {
        /// The input's name.
        what: String,
        /// The path.
        path: String,
        /// What it is instead.
        kind: &'static str,
    },
    /// Larger than the reader's limit.
    #[error("{what} {path} is over {limit}: not read")]
    TooLarge {
        /// The input's name.
        what: String,
        /// The path.
        path: String,
        /// The limit, in words (`16 MiB`).
        limit: String,
    },
}

/// The inputs read so far by this process. Their identities are looked
/// up when compared, not kept: a removed input's inode may be reused.
static INPUTS: Mutex<Vec<(PathBuf, &'static str)>> = Mutex::new(Vec::new());

/// Remembers `path` as an input of this run (the bounded readers below do
/// it themselves): an output planned or staged afterwards at the same file
/// is refused.
pub fn note_input(path: &Path, what: &'static str) {
    let mut inputs = INPUTS.lock().unwrap_or_else(PoisonError::into_inner);
    if !inputs.iter().any(|(p, _)| p == path) {
        inputs.push((path.to_path_buf(), what));
    }
}

/// The input (its name and path) that `keys` name, if any.
pub(super) fn input_at(keys: &Keys) -> Option<(&'static str, PathBuf)> {
    let inputs = INPUTS.lock().unwrap_or_else(PoisonError::into_inner);
    inputs
        .iter()
        .find(|(p, _)| Keys::of(p).same(keys))
        .map(|(p, w)| (*w, p.clone()))
}

/// A byte limit in words: `512 KiB`, `16 MiB`, `2 GiB`.
fn in_words(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 && b % (1 << 30) == 0 => format!("{} GiB", b >> 30),
        b if b >= 1 << 20 => format!("{} MiB", b >> 20),
        b if b >= 1 << 10 => format!("{} KiB", b >> 10),
        b => format!("{b} bytes"),
    }
}

/// What a file that is not regular is, for messages.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_char_device() {
            return "character device";
        }
        if t.is_block_device() {
            return "block device";
        }
        if t.is_fifo() {
            return "FIFO (named pipe)";
        }
        if t.is_socket() {
            return "socket";
        }
    }
    "special file"
}

/// A reader of one input file that fails, rather than ending early, once
/// more than its limit has been read.
#[derive(Debug)]
pub struct BoundedInput {
    file: std::fs::File,
    left: u64,
    what: &'static str,
    path: PathBuf,
    limit: u64,
}

impl BoundedInput {
    /// The error of reading past the limit.
    #[must_use]
    pub(crate) fn too_large(&self) -> InputFileError {
        InputFileError::TooLarge {
            what: self.what.into(),
            path: self.path.display().to_string(),
            limit: in_words(self.limit),
        }
    }
}

impl Read for BoundedInput {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // One byte past the limit is read to tell "exactly the limit" from
        // "more".
        let room = usize::try_from(self.left.saturating_add(1)).unwrap_or(usize::MAX);
        let len = buf.len().min(room);
        let n = self.file.read(&mut buf[..len])?;
        if n as u64 > self.left {
            return Err(std::io::Error::new(
                std::io::ErrorKind::FileTooLarge,
                self.too_large(),
            ));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

/// Opens the input `path` (named `what` in messages, e.g. `--data`) for
/// reading at most `max_bytes`, and notes it as an input
/// ([`note_input`]). Only a regular file (or a link to one) is opened:
/// the type is checked before the open, so a FIFO is never waited on and
/// a device never read, and once more on the open file.
///
/// # Errors
/// [`InputFileError`] (bad input).
pub fn open_input(
    path: &Path,
    what: &'static str,
    max_bytes: u64,
) -> Result<BoundedInput, InputFileError> {
    let shown = || path.display().to_string();
    let io = |source| InputFileError::Io {
        what: what.into(),
        path: shown(),
        source,
    };
    let check = |meta: &std::fs::Metadata| {
        if !meta.is_file() {
            return Err(InputFileError::NotRegular {
                what: what.into(),
                path: shown(),
                kind: kind_of(meta),
            });
        }
        if meta.len() > max_bytes {
            return Err(InputFileError::TooLarge {
                what: what.into(),
                path: shown(),
                limit: in_words(max_bytes),
            });
        }
        Ok(())
    };
    check(&std::fs::metadata(path).map_err(io)?)?;
    let file = std::fs::File::open(path).map_err(io)?;
    check(&file.metadata().map_err(io)?)?;
    note_input(path, what);
    Ok(BoundedInput {
        file,
        left: max_bytes,
        what,
        path: path.to_path_buf(),
        limit: max_bytes,
    })
}

/// The bytes of the input `path`, at most `max_bytes` ([`open_input`]).
///
/// # Errors
/// [`InputFileError`] (bad input).
pub fn read_input(
    path: &Path,
    what: &'static str,
    max_bytes: u64,
) -> Result<Vec<u8>, InputFileError> {
    let mut input = open_input(path, what, max_bytes)?;
    let mut bytes = Vec::new();
    input
        .read_to_end(&mut bytes)
        .map_err(|e| input_error(&input, e))?;
    Ok(bytes)
}

/// The error of a failed read from `input`: over its limit, or the cause.
#[must_use]
pub fn input_error(input: &BoundedInput, e: std::io::Error) -> InputFileError {
    if e.kind() == std::io::ErrorKind::FileTooLarge {
        input.too_large()
    } else {
        InputFileError::Io {
            what: input.what.into(),
            path: input.path.display().to_string(),
            source: e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_within_the_limit() {
        let d = std::env::temp_dir().join(format!("snakephase-inputs-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("ten.txt");
        std::fs::write(&f, b"0123456789").unwrap();
        assert_eq!(read_input(&f, "--data", 10).unwrap().len(), 10);
        assert!(matches!(
            read_input(&f, "--data", 9),
            Err(InputFileError::TooLarge { .. })
        ));
        assert!(matches!(
            read_input(&d, "--data", 9),
            Err(InputFileError::NotRegular { kind: "folder", .. })
        ));
        #[cfg(unix)]
        assert!(matches!(
            read_input(Path::new("/dev/zero"), "--data", 9),
            Err(InputFileError::NotRegular { .. })
        ));
        assert_eq!(in_words(16 << 20), "16 MiB");
        assert_eq!(in_words(2 << 30), "2 GiB");
        std::fs::remove_dir_all(&d).ok();
    }
}
