//! A run's output files, all or nothing: every path is checked before any
//! work starts (names, lengths, what stands there, duplicates, inputs),
//! every file is written to a temporary file of its own beside its target,
//! and only when all are written are they renamed into place. A failed run
//! leaves no new file, no new folder and every old file intact: the old
//! files are kept under temporary names until every new one is in place,
//! and put back if a later rename fails.
//!
//! Temporary files are created exclusively (`create_new`: `O_CREAT |
//! O_EXCL`, which never follows a link and never opens a file someone
//! else put there) under unpredictable names, and each is locked by its
//! writer while it lives; a leftover is removed only once its lock is free
//! (its writer ended, in whatever PID namespace or host it ran).
//!
//! A target that is a character device or a FIFO (`/dev/null`, a named
//! pipe, `/dev/stdout` on a pipe or terminal) is written through at the
//! commit, never renamed over; a symbolic link to a regular file is
//! refused (bad input): following it could replace a file the link's
//! owner chose, and replacing it would silently break the link.
//!
//! The renames of one commit happen under an advisory lock on each target
//! folder, so concurrent runs writing the same files never leave a mix of
//! two runs' outputs: each folder holds one run's complete set.

use std::fs::File;
use std::io::{Seek as _, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use thiserror::Error;

use super::live::{self, Live};

/// An output path that cannot be used: bad input, found before any work
/// (or, for a non-finite result, before the file is written).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OutputError {
    /// Two outputs of one run name the same file.
    #[error("{first} and {second} both write {path}: give each output its own file")]
    Duplicate {
        /// The file.
        path: String,
        /// The first output's name.
        first: String,
        /// The second output's name.
        second: String,
    },
    /// The path names a folder, or has no file name.
    #[error("{what} {path} is not a file name")]
    NotAFile {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
    },
    /// The path's folder cannot exist: a file stands where a folder would.
    #[error("{what} {path}: {blocker} is a file, not a folder")]
    ParentNotAFolder {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
        /// The file in the way.
        blocker: String,
    },
    /// The extension does not match the format written.
    #[error("{what} {path} must end in .{ext} (the format written)")]
    Extension {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
        /// The expected extension.
        ext: String,
    },
    /// A name in the path, or the whole path, is longer than file systems
    /// allow (255 bytes a name, 4095 a path).
    #[error("{what} {path}: {detail}")]
    TooLong {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
        /// Which part is too long.
        detail: String,
    },
    /// The path is a symbolic link to a regular file (or to nothing).
    #[error(
        "{what} {path} is a symbolic link (to {points_to}): name the file itself, or remove the link"
    )]
    Link {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
        /// Where the link points.
        points_to: String,
    },
    /// A block device or socket stands at the path.
    #[error("{what} {path} is a {kind}: not written")]
    NotWritable {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
        /// What stands there.
        kind: String,
    },
    /// The path is one of the run's inputs.
    #[error("{what} {path} is the {input} input of this run: write the output to another file")]
    OverwritesInput {
        /// The output's name.
        what: String,
        /// The path.
        path: String,
        /// The input's name (`--config`, `--data`, …).
        input: String,
    },
    /// A table holds a NaN or infinite number: the run went wrong, and the
    /// file is not written.
    #[error("{path}: row {row}, column `{column}` is {value}: a non-finite result is not written")]
    NonFinite {
        /// The file.
        path: String,
        /// The 1-based data row (after the header).
        row: usize,
        /// The column's header name.
        column: String,
        /// The cell as text (`NaN`, `inf`, `-inf`).
        value: String,
    },
    /// A JSON summary holds a NaN or infinite number (which JSON cannot
    /// represent: serde_json writes it as `null`), so it is not written.
    #[error("{path}: `{at}` is not a finite number: a non-finite result is not written")]
    NonFiniteJson {
        /// The file.
        path: String,
        /// Where in the document, e.g. `orbits[0].residual`.
        at: String,
    },
}

impl OutputError {
    /// Whether the user named a path that cannot be used (exit 2), rather
    /// than the run producing a non-finite result (exit 1).
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Self::NonFinite { .. } | Self::NonFiniteJson { .. })
    }
}

/// How an output is named in messages and which extension it must have.
#[derive(Clone, Copy, Debug)]
pub struct OutputKind {
    /// The flag or file role, e.g. `--csv`.
    pub what: &'static str,
    /// The required extension (lower case, no dot), if any.
    pub ext: Option<&'static str>,
}

impl OutputKind {
    /// An output with a required extension.
    #[must_use]
    pub const fn new(what: &'static str, ext: &'static str) -> Self {
        Self {
            what,
            ext: Some(ext),
        }
    }

    /// An output with any extension.
    #[must_use]
    pub const fn any(what: &'static str) -> Self {
        Self { what, ext: None }
    }
}

/// What stands at an output's path when it is planned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    /// A regular file or nothing: replaced atomically by a rename.
    File,
    /// A character device or FIFO: written through at the commit.
    Stream,
}

/// One planned output.
#[derive(Debug)]
struct Planned {
    path: PathBuf,
    what: &'static str,
    keys: Keys,
    target: Target,
}

/// One staged output.
#[derive(Debug)]
struct Staged {
    path: PathBuf,
    /// The temporary file's name beside the target; `None` for a stream
    /// target, whose bytes wait in an unnamed file.
    tmp: Option<PathBuf>,
    /// The temporary file, open (holding its lock) until the commit.
    file: File,
    target: Target,
}

/// The temporary files a run has written, renamed into place on
/// [`OutputSet::commit`] and removed if the set is dropped uncommitted
/// (or the process is ended by SIGINT or SIGTERM, see
/// [`super::remove_uncommitted`]).
///
/// A command plans every output before its work, stages each file's
/// bytes, and commits:
///
/// ```no_run
/// # fn main() -> anyhow::Result<()> {
/// use snakephase::export::{OutputKind, OutputSet};
/// let (json, csv) = (std::path::Path::new("o.json"), std::path::Path::new("o.csv"));
/// let mut set = OutputSet::new();
/// set.plan(json, OutputKind::new("--json", "json"))?;
/// set.plan(csv, OutputKind::new("--csv", "csv"))?;
/// // ... the work ...
/// set.stage(json, b"{}")?;
/// set.stage(csv, b"t,x\n0,1\n")?;
/// set.commit()?;
/// # Ok(()) }
/// ```
#[derive(Debug, Default)]
pub struct OutputSet {
    planned: Vec<Planned>,
    staged: Vec<Staged>,
    /// Folders this set created, outermost first; removed again (when
    /// empty) if the set is dropped uncommitted.
    created: Vec<PathBuf>,
    /// Folders whose stale temporary files are being removed, each by a
    /// thread started when its first output was planned (the work is off
    /// the run's critical path: listing a large folder, such as a busy
    /// `/tmp`, is slow next to a short run); joined at commit.
    sweeps: Vec<(PathBuf, std::thread::JoinHandle<()>)>,
}

/// Folders created for outputs by committed sets of this process, in
/// order, for the command line to report ([`take_created_folders`]).
static CREATED_FOLDERS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The folders that committed output sets created since the last call, in
/// creation order (outermost first), and forgets them.
#[must_use]
pub fn take_created_folders() -> Vec<PathBuf> {
    CREATED_FOLDERS
        .lock()
        .map(|mut v| std::mem::take(&mut *v))
        .unwrap_or_default()
}

/// Creates `dir` and its missing ancestors; returns those it created,
/// outermost first.
fn create_folders(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing: Vec<PathBuf> = dir
        .ancestors()
        .filter(|a| !a.as_os_str().is_empty())
        .take_while(|a| std::fs::symlink_metadata(a).is_err())
        .map(Path::to_path_buf)
        .collect();
    missing.reverse();
    std::fs::create_dir_all(dir)?;
    Ok(missing)
}

/// An advisory exclusive lock on a folder, held while a set's files are
/// renamed into it; released when dropped. On systems where a folder
/// cannot be opened as a file, a `.snakephase.lock` file in it is locked
/// instead (and left there).
struct FolderLock(File);

impl FolderLock {
    fn acquire(dir: &Path) -> std::io::Result<Self> {
        let file = match File::open(dir) {
            Ok(f) => f,
            Err(_) => std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(dir.join(".snakephase.lock"))?,
        };
        file.lock()?;
        Ok(Self(file))
    }

    /// The lock if no commit holds it now.
    fn try_acquire(dir: &Path) -> Option<Self> {
        let file = File::open(dir).ok()?;
        file.try_lock().ok()?;
        Some(Self(file))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        self.0.unlock().ok();
    }
}

/// The prefix of every temporary file; [`remove_stale_temps`] recognises it.
const TEMP_PREFIX: &str = ".snakephase-";
/// The suffix of every temporary file.
const TEMP_SUFFIX: &str = ".tmp";

/// Longest file name (bytes) that file systems take (Linux `NAME_MAX`).
const NAME_MAX: usize = 255;
/// Longest path (bytes) that system calls take (Linux `PATH_MAX` less its
/// terminating NUL).
const PATH_MAX: usize = 4095;

/// A temporary file younger than this is never removed by a sweep: its
/// writer may not have locked it yet.
const STALE_AFTER: Duration = Duration::from_secs(60);

/// 64 unpredictable bits for a temporary name: std's `RandomState` keys
/// SipHash with 128 bits from the operating system's generator, so the
/// hash of a counter and the time cannot be guessed by another user (a
/// planted file at the name would only fail the exclusive create, which
/// then draws another).
fn random_u64() -> u64 {
    use std::hash::{BuildHasher as _, Hasher as _};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    h.write_u128(nanos);
    h.finish()
}

/// Creates a new temporary file in `dir` exclusively (no file, link or
/// other entry of that name may exist: `create_new` never follows a link),
/// locks it (so a sweep knows its writer lives) and registers it for
/// removal on a signal. Its mode is the default one less the umask, as a
/// plain create gives, since it becomes the output.
fn create_temp(dir: &Path, live: &mut Live) -> std::io::Result<(PathBuf, File)> {
    if live.closed() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "the run is ending",
        ));
    }
    for _ in 0..16 {
        let tmp = dir.join(format!("{TEMP_PREFIX}{:016x}{TEMP_SUFFIX}", random_u64()));
        match std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(file) => {
                // Where locks are not supported a sweep cannot tell a live
                // file from a stale one and leaves it.
                file.try_lock().ok();
                live.add_temp(tmp.clone());
                return Ok((tmp, file));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!("no free temporary name in {}", dir.display()),
    ))
}

/// Removes temporary files left in `dir` by snakephase runs that ended
/// without cleaning up (killed): a file older than a minute whose writer's
/// lock is free. Files of live runs, in this PID namespace or another, on
/// this host or another sharing the folder, stay (their lock is held); so
/// do all files while a commit holds the folder, and all files where locks
/// are not supported. Best effort: errors are ignored.
pub(crate) fn remove_stale_temps(dir: &Path) {
    let Some(_folder) = FolderLock::try_acquire(dir) else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let ours = name
            .to_str()
            .is_some_and(|n| n.starts_with(TEMP_PREFIX) && n.ends_with(TEMP_SUFFIX));
        if !ours {
            continue;
        }
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let old = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age >= STALE_AFTER);
        if !meta.is_file() || !old {
            continue;
        }
        let Ok(file) = File::open(&path) else {
            continue;
        };
        if file.try_lock().is_ok() {
            std::fs::remove_file(&path).ok();
        }
    }
}

/// The folder of `path` ("." for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The first existing ancestor of `dir` that is not a folder, if any.
fn blocking_file(dir: &Path) -> Option<PathBuf> {
    dir.ancestors()
        .find(|a| !a.as_os_str().is_empty() && a.exists())
        .filter(|a| !a.is_dir())
        .map(Path::to_path_buf)
}

/// `path` made absolute and normalised lexically: `.` dropped, `..`
/// taking off the name before it (`x/../a.csv` is `a.csv` whether or not
/// `x` exists).
fn lexical(path: &Path) -> PathBuf {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().map_or_else(|_| path.to_path_buf(), |cwd| cwd.join(path))
    };
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The names one file goes by, to tell whether two paths are one file:
/// the lexical path, the path through its existing folder's real name,
/// and (when it exists) its device and inode.
#[derive(Debug, Clone, Default)]
pub(super) struct Keys {
    lexical: PathBuf,
    physical: Option<PathBuf>,
    file: Option<(u64, u64)>,
}

impl Keys {
    pub(super) fn of(path: &Path) -> Self {
        let physical = path.file_name().and_then(|name| {
            std::fs::canonicalize(folder_of(path))
                .ok()
                .map(|d| d.join(name))
        });
        #[cfg(unix)]
        let file = {
            use std::os::unix::fs::MetadataExt as _;
            std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
        };
        #[cfg(not(unix))]
        let file = None;
        Self {
            lexical: lexical(path),
            physical,
            file,
        }
    }

    /// Whether the two are one file by any of its names.
    pub(super) fn same(&self, other: &Self) -> bool {
        fn both<T: PartialEq>(a: &Option<T>, b: &Option<T>) -> bool {
            a.is_some() && a == b
        }
        self.lexical == other.lexical
            || both(&self.physical, &other.physical)
            || both(&self.file, &other.file)
    }
}

/// Every name in `path` within [`NAME_MAX`] and the whole path within
/// [`PATH_MAX`] (as the system will be given it, made absolute).
fn check_lengths(path: &Path) -> Result<(), String> {
    for c in path.components() {
        if let Component::Normal(name) = c {
            let n = name.as_encoded_bytes().len();
            if n > NAME_MAX {
                return Err(format!(
                    "a name in the path is {n} bytes long, over the {NAME_MAX} a file system takes"
                ));
            }
        }
    }
    // The temporary file beside the target must fit as well.
    let name = path.file_name().map_or(0, |n| n.as_encoded_bytes().len());
    let temp = TEMP_PREFIX.len() + 16 + TEMP_SUFFIX.len();
    let n = lexical(path)
        .as_os_str()
        .as_encoded_bytes()
        .len()
        .saturating_sub(name)
        + name.max(temp);
    if n > PATH_MAX {
        return Err(format!(
            "the path, made absolute, with room for its temporary file, is {n} bytes long, over the {PATH_MAX} the system takes"
        ));
    }
    Ok(())
}

/// What stands at `path`: nothing or a regular file, a device or FIFO to
/// write through, or something refused.
fn target_at(path: &Path, kind: OutputKind) -> Result<Target, OutputError> {
    let shown = || path.display().to_string();
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(Target::File);
    };
    let ty = meta.file_type();
    if ty.is_file() {
        return Ok(Target::File);
    }
    if ty.is_symlink() {
        let points_to =
            std::fs::read_link(path).map_or_else(|_| "?".into(), |p| p.display().to_string());
        return match std::fs::metadata(path) {
            Ok(m) if stream_kind(&m.file_type()).is_some() => Ok(Target::Stream),
            Ok(m) if m.is_dir() => Err(OutputError::NotAFile {
                what: kind.what.into(),
                path: shown(),
            }),
            _ => Err(OutputError::Link {
                what: kind.what.into(),
                path: shown(),
                points_to,
            }),
        };
    }
    if stream_kind(&ty).is_some() {
        return Ok(Target::Stream);
    }
    Err(OutputError::NotWritable {
        what: kind.what.into(),
        path: shown(),
        kind: special_kind(&ty).into(),
    })
}

/// `Some` for a character device or FIFO, written through.
fn stream_kind(ty: &std::fs::FileType) -> Option<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        (ty.is_char_device() || ty.is_fifo()).then_some(())
    }
    #[cfg(not(unix))]
    {
        let _ = ty;
        None
    }
}

/// A special file's kind in words.
fn special_kind(ty: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if ty.is_block_device() {
            return "block device";
        }
        if ty.is_socket() {
            return "socket";
        }
    }
    if ty.is_dir() {
        "folder"
    } else {
        "special file"
    }
}

impl OutputSet {
    /// An empty set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares an output before any work: the path must be a file name
    /// (every name within 255 bytes, the path within 4095) whose folder
    /// exists or can be created, with the required extension; no other
    /// output of the run and no input read so far may name the same file
    /// (compared after normalising the path, through the real folder, and
    /// by file identity). A regular file or nothing at the path is
    /// replaced atomically; a character device or FIFO (or a link to one)
    /// is written through at the commit; a link to anything else, a block
    /// device or a socket is refused.
    ///
    /// # Errors
    /// [`OutputError`] (bad input).
    pub fn plan(&mut self, path: &Path, kind: OutputKind) -> Result<(), OutputError> {
        let shown = path.display().to_string();
        if path.file_name().is_none() || path.is_dir() || shown.ends_with('/') {
            return Err(OutputError::NotAFile {
                what: kind.what.into(),
                path: shown,
            });
        }
        if let Some(ext) = kind.ext {
            let ok = path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case(ext));
            if !ok {
                return Err(OutputError::Extension {
                    what: kind.what.into(),
                    path: shown,
                    ext: ext.into(),
                });
            }
        }
        check_lengths(path).map_err(|detail| OutputError::TooLong {
            what: kind.what.into(),
            path: shown.clone(),
            detail,
        })?;
        if let Some(blocker) = blocking_file(folder_of(path)) {
            return Err(OutputError::ParentNotAFolder {
                what: kind.what.into(),
                path: shown,
                blocker: blocker.display().to_string(),
            });
        }
        let target = target_at(path, kind)?;
        let keys = Keys::of(path);
        if let Some(first) = self.planned.iter().find(|p| p.keys.same(&keys)) {
            return Err(OutputError::Duplicate {
                path: shown,
                first: first.what.into(),
                second: kind.what.into(),
            });
        }
        if let Some((input, _)) = super::inputs::input_at(&keys) {
            return Err(OutputError::OverwritesInput {
                what: kind.what.into(),
                path: shown,
                input: input.into(),
            });
        }
        self.planned.push(Planned {
            path: path.to_path_buf(),
            what: kind.what,
            keys,
            target,
        });
        let dir = folder_of(path);
        if target == Target::File && dir.is_dir() && !self.sweeps.iter().any(|(d, _)| d == dir) {
            let owned = dir.to_path_buf();
            let handle = std::thread::Builder::new()
                .name("stale temps".into())
                .spawn(move || remove_stale_temps(&owned));
            // Without a thread the sweep happens when the file is staged.
            if let Ok(h) = handle {
                self.sweeps.push((dir.to_path_buf(), h));
            }
        }
        Ok(())
    }

    /// Writes `bytes` for the planned output `path` to a temporary file in
    /// its folder (created if needed); nothing is visible until
    /// [`Self::commit`].
    ///
    /// A table (a `.csv` path or an output named `--…csv`) is checked first: a NaN or infinite cell is an
    /// [`OutputError::NonFinite`] and nothing is written.
    ///
    /// # Errors
    /// An unplanned path, a non-finite table cell, or any I/O failure, with
    /// the path in the message.
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
        self.stage_parts(path, &[bytes])
    }

    /// [`Self::stage`] for a file given as consecutive parts (a header and
    /// data borrowed from where they were computed), written in order
    /// without joining them first.
    ///
    /// # Errors
    /// As [`Self::stage`].
    pub fn stage_parts(&mut self, path: &Path, parts: &[&[u8]]) -> anyhow::Result<()> {
        let what = self.planned(path)?.what;
        let has_ext = |x: &str| path.extension().is_some_and(|e| e.eq_ignore_ascii_case(x));
        let csv = what.contains("csv") || has_ext("csv");
        let json = what.contains("json") || what.contains("summary") || has_ext("json");
        if csv || json {
            let bytes: std::borrow::Cow<'_, [u8]> = match parts {
                [one] => std::borrow::Cow::Borrowed(one),
                _ => std::borrow::Cow::Owned(parts.concat()),
            };
            if csv {
                super::check_finite_csv(path, &bytes)?;
            }
            if json {
                super::check_finite_json_bytes(path, &bytes)?;
            }
        }
        self.stage_streamed(path, &mut |f| parts.iter().try_for_each(|p| f.write_all(p)))
    }

    /// [`Self::stage`] for a file that `write` writes straight into its
    /// temporary file (a large table streamed in pieces). Its contents are
    /// not checked here: the caller checks a table's numbers first (e.g.
    /// `export::check_finite_trajectory`).
    ///
    /// # Errors
    /// An unplanned path or any I/O failure, with the path in the message;
    /// the temporary file is removed.
    pub fn stage_streamed(
        &mut self,
        path: &Path,
        write: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        use anyhow::Context as _;
        let mut file = self.stage_file(path)?;
        if let Err(e) = write(&mut file) {
            drop(file);
            if let Some(s) = self.staged.pop() {
                discard(&s);
            }
            return Err(e).with_context(|| format!("cannot write {}", path.display()));
        }
        Ok(())
    }

    /// The planned output `path`, or an internal error.
    fn planned(&self, path: &Path) -> anyhow::Result<&Planned> {
        self.planned
            .iter()
            .find(|p| p.path == path)
            .ok_or_else(|| anyhow::anyhow!("internal: output {} was not planned", path.display()))
    }

    /// The temporary file of the planned output `path`, staged (renamed
    /// into place by [`Self::commit`], removed if the set is dropped), for
    /// the caller to write, from any thread, before the commit. The caller
    /// checks what it writes (see [`Self::stage`]).
    ///
    /// # Errors
    /// An unplanned path, an output that is now an input of the run
    /// ([`OutputError::OverwritesInput`]), or a folder or file that cannot
    /// be created.
    pub fn stage_file(&mut self, path: &Path) -> anyhow::Result<File> {
        use anyhow::Context as _;
        let planned = self.planned(path)?;
        let (what, target) = (planned.what, planned.target);
        // An input read after the outputs were planned.
        if let Some((input, _)) = super::inputs::input_at(&Keys::of(path)) {
            return Err(OutputError::OverwritesInput {
                what: what.into(),
                path: path.display().to_string(),
                input: input.into(),
            }
            .into());
        }
        let cannot = || format!("cannot write {what} {}", path.display());
        let (tmp, file) = match target {
            Target::File => {
                let dir = folder_of(path);
                let created = create_folders(dir)
                    .with_context(|| format!("cannot create folder {}", dir.display()))?;
                if !self.sweeps.iter().any(|(d, _)| d == dir) {
                    remove_stale_temps(dir);
                }
                let mut live = live::lock();
                live.add_folders(&created);
                self.created.extend(created);
                let (tmp, file) = create_temp(dir, &mut live).with_context(cannot)?;
                (Some(tmp), file)
            }
            Target::Stream => {
                // The bytes for a device or FIFO wait in an unnamed file of
                // the temporary folder (never in the device's folder, /dev).
                let mut live = live::lock();
                let spool = std::env::temp_dir();
                let (tmp, file) = create_temp(&spool, &mut live)
                    .with_context(|| format!("{}: in {}", cannot(), spool.display()))?;
                std::fs::remove_file(&tmp).ok();
                live.forget_temp(&tmp);
                (None, file)
            }
        };
        let handle = file.try_clone().with_context(cannot)?;
        self.staged.push(Staged {
            path: path.to_path_buf(),
            tmp,
            file,
            target,
        });
        Ok(handle)
    }

    /// Whether `path` has been staged.
    #[must_use]
    pub fn is_staged(&self, path: &Path) -> bool {
        self.staged.iter().any(|s| s.path == path)
    }

    /// Puts every staged file in place and returns the paths written:
    /// first the devices and FIFOs are written through, then, under an
    /// exclusive advisory lock on every target folder (taken in sorted
    /// order, so two runs committing the same files never interleave),
    /// each file is renamed over its target, the old file kept under a
    /// temporary name until all are in place. If a rename fails, the
    /// files renamed before it are put back as they were.
    ///
    /// # Errors
    /// A failed write-through, lock or rename (the files are then as
    /// before the commit, but for what a device or FIFO was sent).
    pub fn commit(mut self) -> anyhow::Result<Vec<PathBuf>> {
        use anyhow::Context as _;
        for (_, sweep) in std::mem::take(&mut self.sweeps) {
            // Best effort: a panicked sweep removed less, nothing else.
            sweep.join().ok();
        }
        // A FIFO's open waits for its reader: outside the registry's lock,
        // so that a signal still ends the run.
        for s in self.staged.iter().filter(|s| s.target == Target::Stream) {
            write_through(s).with_context(|| format!("cannot write {}", s.path.display()))?;
        }
        let mut folders: Vec<PathBuf> = self
            .staged
            .iter()
            .filter(|s| s.target == Target::File)
            .map(|s| {
                let dir = folder_of(&s.path);
                std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf())
            })
            .collect();
        folders.sort();
        folders.dedup();
        let mut locks = Vec::with_capacity(folders.len());
        for dir in &folders {
            let lock = FolderLock::acquire(dir)
                .with_context(|| format!("cannot lock folder {}", dir.display()))?;
            locks.push(lock);
        }
        let mut live = live::lock();
        anyhow::ensure!(!live.closed(), "the run is ending: nothing written");
        let files: Vec<(&Path, &Path)> = self
            .staged
            .iter()
            .filter_map(|s| s.tmp.as_deref().map(|t| (t, s.path.as_path())))
            .collect();
        // What appeared at a target during the run (a folder, a link)
        // fails the commit before anything moves.
        for (_, path) in &files {
            if let Ok(m) = std::fs::symlink_metadata(path) {
                anyhow::ensure!(
                    m.is_file(),
                    "cannot write {}: a {} now stands there",
                    path.display(),
                    if m.is_dir() {
                        "folder"
                    } else if m.file_type().is_symlink() {
                        "symbolic link"
                    } else {
                        special_kind(&m.file_type())
                    }
                );
            }
        }
        // (target, where its old file is kept) for each file renamed.
        let mut done: Vec<(&Path, Option<PathBuf>)> = Vec::with_capacity(files.len());
        for &(tmp, path) in &files {
            let kept = match keep_old(path, &mut live) {
                Ok(kept) => kept,
                Err(e) => {
                    let undo = roll_back(&done, &mut live);
                    return Err(anyhow::Error::new(e).context(format!(
                        "cannot write {} (its old file could not be kept){undo}",
                        path.display()
                    )));
                }
            };
            if let Err(e) = std::fs::rename(tmp, path) {
                if let Some(k) = &kept {
                    std::fs::remove_file(k).ok();
                    live.forget_temp(k);
                }
                let undo = roll_back(&done, &mut live);
                return Err(
                    anyhow::Error::new(e).context(format!("cannot write {}{undo}", path.display()))
                );
            }
            live.forget_temp(tmp);
            done.push((path, kept));
        }
        for (_, kept) in &done {
            if let Some(k) = kept {
                std::fs::remove_file(k).ok();
                live.forget_temp(k);
            }
        }
        let written = self.staged.drain(..).map(|s| s.path).collect();
        let created = std::mem::take(&mut self.created);
        for dir in &created {
            live.forget_folder(dir);
        }
        drop(live);
        drop(locks);
        if let Ok(mut v) = CREATED_FOLDERS.lock() {
            v.extend(created);
        }
        Ok(written)
    }
}

/// Copies a stream target's staged bytes into the device or FIFO.
fn write_through(s: &Staged) -> std::io::Result<()> {
    let mut staged = &s.file;
    staged.seek(std::io::SeekFrom::Start(0))?;
    let mut target = std::fs::OpenOptions::new().write(true).open(&s.path)?;
    std::io::copy(&mut staged, &mut target)?;
    target.flush()
}

/// Keeps the old file at `path` (if any) under a new temporary name beside
/// it, a second link to it (a copy where links are not supported), so
/// that a failed commit can put it back; returns that name.
fn keep_old(path: &Path, live: &mut Live) -> std::io::Result<Option<PathBuf>> {
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(None);
    }
    let dir = folder_of(path);
    for _ in 0..16 {
        let kept = dir.join(format!("{TEMP_PREFIX}{:016x}{TEMP_SUFFIX}", random_u64()));
        // A link's new name must not exist: as exclusive as `create_new`.
        match std::fs::hard_link(path, &kept) {
            Ok(()) => {
                live.add_temp(kept.clone());
                return Ok(Some(kept));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(_) => {
                let (kept, mut copy) = create_temp(dir, live)?;
                std::io::copy(&mut File::open(path)?, &mut copy)?;
                return Ok(Some(kept));
            }
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!("no free temporary name in {}", dir.display()),
    ))
}

/// Undoes the renames `done` (latest first): each old file back at its
/// name, each new file without one removed. Returns "" or what could not
/// be undone, for the error message.
fn roll_back(done: &[(&Path, Option<PathBuf>)], live: &mut Live) -> String {
    let mut failed = Vec::new();
    for (path, kept) in done.iter().rev() {
        let undone = match kept {
            Some(k) => std::fs::rename(k, path).inspect(|()| live.forget_temp(k)),
            None => std::fs::remove_file(path),
        };
        if undone.is_err() {
            failed.push(match kept {
                Some(k) => format!("{} (its old file is at {})", path.display(), k.display()),
                None => path.display().to_string(),
            });
        }
    }
    if failed.is_empty() {
        String::new()
    } else {
        format!("; could not undo {}", failed.join(", "))
    }
}

/// Removes a staged file's temporary name.
fn discard(s: &Staged) {
    if let Some(tmp) = &s.tmp {
        let mut live = live::lock();
        std::fs::remove_file(tmp).ok();
        live.forget_temp(tmp);
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        for s in &self.staged {
            discard(s);
        }
        // An uncommitted set leaves no folder behind either (innermost
        // first; a folder something else wrote into stays).
        let mut live = live::lock();
        for dir in self.created.iter().rev() {
            std::fs::remove_dir(dir).ok();
            live.forget_folder(dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("snakephase-outputs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names_in(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    const CSV: OutputKind = OutputKind::new("--csv", "csv");
    const JSON: OutputKind = OutputKind::new("--summary", "json");

    #[test]
    fn all_or_nothing() {
        let d = scratch("commit");
        let (a, b) = (d.join("a.csv"), d.join("sub/b.json"));
        std::fs::write(&a, "old").unwrap();
        let mut set = OutputSet::new();
        set.plan(&a, CSV).unwrap();
        set.plan(&b, JSON).unwrap();
        set.stage(&a, b"new").unwrap();
        // Dropped before commit: the old file stays, no temp is left.
        drop(set);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        assert_eq!(names_in(&d), ["a.csv"]);
        let mut set = OutputSet::new();
        set.plan(&a, CSV).unwrap();
        set.plan(&b, JSON).unwrap();
        set.stage(&a, b"new").unwrap();
        set.stage(&b, b"{}").unwrap();
        assert_eq!(set.commit().unwrap().len(), 2);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
        assert!(b.exists());
        assert_eq!(names_in(&d), ["a.csv", "sub"]);
    }

    /// A rename failing after others went through puts the earlier files
    /// back: the old contents at their names, no new file, no temp.
    #[test]
    fn a_failed_rename_puts_the_old_files_back() {
        let d = scratch("rollback");
        let (a, fresh, late) = (d.join("a.csv"), d.join("fresh.csv"), d.join("z/late.csv"));
        std::fs::write(&a, "old").unwrap();
        let mut set = OutputSet::new();
        set.plan(&a, CSV).unwrap();
        set.plan(&fresh, CSV).unwrap();
        set.plan(&late, CSV).unwrap();
        set.stage(&a, b"new").unwrap();
        set.stage(&fresh, b"new").unwrap();
        set.stage(&late, b"new").unwrap();
        // The last target's folder goes away: its rename fails.
        let tmp = set.staged[2].tmp.clone().unwrap();
        std::fs::remove_file(&tmp).unwrap();
        let err = set.commit().unwrap_err();
        assert!(format!("{err:#}").contains("late.csv"), "{err:#}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        assert!(!fresh.exists());
        assert_eq!(names_in(&d), ["a.csv"]);
    }

    /// Replacing a file leaves the new file under the name and nothing else
    /// in the folder: another name of the old file keeps its contents.
    #[test]
    fn replacing_leaves_only_the_new_file() {
        let d = scratch("replace");
        let a = d.join("a.csv");
        std::fs::write(&a, "old").unwrap();
        std::fs::hard_link(&a, d.join("a-link")).unwrap();
        for round in 0..3 {
            let mut set = OutputSet::new();
            set.plan(&a, CSV).unwrap();
            let t = d.join("t.csv");
            set.plan(&t, OutputKind::new("--table", "csv")).unwrap();
            set.stage(&a, format!("new {round}").as_bytes()).unwrap();
            let mut f = set.stage_file(&t).unwrap();
            assert!(set.is_staged(&t));
            f.write_all(b"t\n1\n").unwrap();
            drop(f);
            assert_eq!(set.commit().unwrap().len(), 2);
            assert_eq!(std::fs::read_to_string(&a).unwrap(), format!("new {round}"));
            assert_eq!(std::fs::read_to_string(&t).unwrap(), "t\n1\n");
        }
        assert_eq!(std::fs::read_to_string(d.join("a-link")).unwrap(), "old");
        assert_eq!(names_in(&d), ["a-link", "a.csv", "t.csv"]);
        // A folder that appears at a target after planning fails the
        // commit before anything moves, and stays where it is.
        let target = d.join("late.csv");
        let mut set = OutputSet::new();
        set.plan(&a, CSV).unwrap();
        set.plan(&target, CSV).unwrap();
        set.stage(&a, b"newer").unwrap();
        set.stage(&target, b"x").unwrap();
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("inside"), "kept").unwrap();
        assert!(set.commit().is_err());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new 2");
        assert_eq!(
            std::fs::read_to_string(target.join("inside")).unwrap(),
            "kept"
        );
        assert_eq!(names_in(&d), ["a-link", "a.csv", "late.csv", "t.csv"]);
    }

    /// A planted link or file at a temporary name is never written
    /// through: the exclusive create draws another name.
    #[cfg(unix)]
    #[test]
    fn links_are_never_followed() {
        let d = scratch("links");
        let victim = d.join("victim");
        std::fs::write(&victim, "mine").unwrap();
        let link = d.join("l.csv");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let mut set = OutputSet::new();
        assert!(matches!(
            set.plan(&link, CSV),
            Err(OutputError::Link { .. })
        ));
        let dangling = d.join("dangling.csv");
        std::os::unix::fs::symlink(d.join("nowhere"), &dangling).unwrap();
        assert!(matches!(
            set.plan(&dangling, CSV),
            Err(OutputError::Link { .. })
        ));
        // Every temporary name is taken by a planted link: the create
        // fails rather than write through one.
        let mut live = live::lock();
        let (tmp, _f) = create_temp(&d, &mut live).unwrap();
        assert!(tmp
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.len() == TEMP_PREFIX.len() + 16 + TEMP_SUFFIX.len()));
        std::fs::remove_file(&tmp).unwrap();
        std::os::unix::fs::symlink(&victim, &tmp).unwrap();
        assert!(std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .is_err());
        live.forget_temp(&tmp);
        drop(live);
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
    }

    /// A FIFO target is written through, never replaced.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_fifo_is_written_through() {
        let d = scratch("fifo");
        let fifo = d.join("p.csv");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipped: mkfifo is not available");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        let mut set = OutputSet::new();
        set.plan(&fifo, CSV).unwrap();
        set.stage(&fifo, b"t\n1\n").unwrap();
        set.commit().unwrap();
        assert_eq!(reader.join().unwrap(), "t\n1\n");
        use std::os::unix::fs::FileTypeExt as _;
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        assert_eq!(names_in(&d), ["p.csv"]);
    }

    #[test]
    fn bad_paths_are_refused_before_work() {
        let d = scratch("plan");
        let file = d.join("nodir");
        std::fs::write(&file, "x").unwrap();
        let mut set = OutputSet::new();
        assert!(matches!(
            set.plan(&file.join("x.json"), JSON),
            Err(OutputError::ParentNotAFolder { .. })
        ));
        assert!(matches!(
            set.plan(&d, CSV),
            Err(OutputError::NotAFile { .. })
        ));
        assert!(matches!(
            set.plan(&d.join("a.jpg"), OutputKind::new("--png", "png")),
            Err(OutputError::Extension { .. })
        ));
        let long = d.join(format!("{}.json", "n".repeat(251)));
        assert!(matches!(
            set.plan(&long, JSON),
            Err(OutputError::TooLong { .. })
        ));
        let deep = d.join(format!("{}/x.csv", ["d"; 2100].join("/")));
        assert!(matches!(
            set.plan(&deep, CSV),
            Err(OutputError::TooLong { .. })
        ));
        set.plan(&d.join("same"), OutputKind::any("--csv")).unwrap();
        assert!(matches!(
            set.plan(&d.join("./same"), OutputKind::any("--summary")),
            Err(OutputError::Duplicate { .. })
        ));
        // Through a folder that does not exist, normalised lexically.
        assert!(matches!(
            set.plan(&d.join("x/../same"), OutputKind::any("--summary")),
            Err(OutputError::Duplicate { .. })
        ));
        assert!(!d.join("x").exists());
        // An input of the run.
        let input = d.join("run.toml");
        std::fs::write(&input, "").unwrap();
        super::super::note_input(&input, "--config");
        assert!(matches!(
            set.plan(&d.join("./run.toml"), OutputKind::any("--csv")),
            Err(OutputError::OverwritesInput { .. })
        ));
        #[cfg(unix)]
        {
            std::fs::hard_link(&input, d.join("other.toml")).unwrap();
            assert!(matches!(
                set.plan(&d.join("other.toml"), OutputKind::any("--csv")),
                Err(OutputError::OverwritesInput { .. })
            ));
        }
    }

    #[test]
    fn long_names_and_stale_temps() {
        let d = scratch("names");
        let long = d.join(format!("{}.csv", "x".repeat(251)));
        let mut set = OutputSet::new();
        set.plan(&long, CSV).unwrap();
        set.stage(&long, b"1").unwrap();
        set.commit().unwrap();
        assert!(long.exists());
        // A temporary file whose writer ended (its lock is free) and that
        // is old enough is removed; a live one (locked) stays, however old.
        let old = std::time::SystemTime::now() - Duration::from_secs(3600);
        let stale = d.join(format!("{TEMP_PREFIX}0123456789abcdef{TEMP_SUFFIX}"));
        std::fs::write(&stale, "junk").unwrap();
        File::options()
            .write(true)
            .open(&stale)
            .unwrap()
            .set_modified(old)
            .unwrap();
        let mut live = live::lock();
        let (held, f) = create_temp(&d, &mut live).unwrap();
        drop(live);
        f.set_modified(old).unwrap();
        let young = d.join(format!("{TEMP_PREFIX}fedcba9876543210{TEMP_SUFFIX}"));
        std::fs::write(&young, "just made").unwrap();
        remove_stale_temps(&d);
        assert!(!stale.exists());
        assert!(held.exists());
        assert!(young.exists());
        drop(f);
        let mut live = live::lock();
        live.forget_temp(&held);
    }
}
