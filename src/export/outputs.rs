//! A run's output files, all or nothing: every path is checked before any
//! work starts, every file is written to a temporary name beside its
//! target, and only when all are written are they renamed into place. A
//! failed run leaves no new file, no new folder and every old file intact.
//!
//! The renames of one commit happen under an advisory lock on each target
//! folder, so concurrent runs writing the same files never leave a mix of
//! two runs' outputs: each folder holds one run's complete set.

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;

/// An output path that cannot be used: bad input, found before any work.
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

/// The temporary files a run has written, renamed into place on
/// [`OutputSet::commit`] and removed if the set is dropped uncommitted.
#[derive(Debug, Default)]
pub struct OutputSet {
    planned: Vec<(PathBuf, &'static str)>,
    keys: HashSet<PathBuf>,
    staged: Vec<(PathBuf, PathBuf)>,
    /// Folders this set created, outermost first; removed again (when
    /// empty) if the set is dropped uncommitted.
    created: Vec<PathBuf>,
    /// Folders whose stale temporary files are being removed, each by a
    /// thread started when its first output was planned (the work is off
    /// the run's critical path; a large folder takes milliseconds to list);
    /// joined at commit.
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
        .take_while(|a| !a.exists())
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
struct FolderLock(std::fs::File);

impl FolderLock {
    fn acquire(dir: &Path) -> std::io::Result<Self> {
        let file = match std::fs::File::open(dir) {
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
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = self.0.unlock();
    }
}

/// Puts the written file `tmp` in place at `path`, atomically: a reader
/// sees the old file or the new one, never neither. Returns `true` when an
/// old file was swapped out and now sits at `tmp`, for the caller to
/// remove.
///
/// On Linux an existing target is exchanged with the new file
/// (`renameat2(RENAME_EXCHANGE)`) rather than renamed over: ext4 flushes a
/// file renamed over another one before the rename returns (its
/// `auto_da_alloc` heuristic), 1.3–1.5 ms for a 1.5 MB CSV here, on every
/// rerun of a command. Neither way promises the data is on disk after a
/// power loss (there is no fsync); ext4's flush only narrowed that window.
/// Where the exchange is not supported, or there is no target yet, it is a
/// plain rename.
fn replace(tmp: &Path, path: &Path) -> std::io::Result<bool> {
    #[cfg(target_os = "linux")]
    {
        use std::ffi::CString;
        use std::os::unix::ffi::OsStrExt;
        // A folder at the target is an error of the rename below, never
        // swapped out of the way.
        let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
        if let (false, Ok(from), Ok(to)) = (
            is_dir,
            CString::new(tmp.as_os_str().as_bytes()),
            CString::new(path.as_os_str().as_bytes()),
        ) {
            // SAFETY: both are NUL-terminated paths that outlive the call;
            // renameat2 reads them and keeps no pointer.
            let rc = unsafe {
                libc::renameat2(
                    libc::AT_FDCWD,
                    from.as_ptr(),
                    libc::AT_FDCWD,
                    to.as_ptr(),
                    libc::RENAME_EXCHANGE,
                )
            };
            if rc == 0 {
                return Ok(true);
            }
        }
    }
    std::fs::rename(tmp, path).map(|()| false)
}

/// The prefix of every temporary file; [`remove_stale_temps`] recognises it.
const TEMP_PREFIX: &str = ".snakephase-";

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A short temporary name in the target's folder, so that a target name of
/// up to the file-system limit still gets a temporary name.
fn temp_path(path: &Path) -> PathBuf {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!("{TEMP_PREFIX}{}-{n}.tmp", std::process::id()))
}

/// Removes temporary files left in `dir` by snakephase runs that were
/// killed (their process no longer exists). Best effort: errors are
/// ignored, and where processes cannot be looked up nothing is removed.
pub fn remove_stale_temps(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(TEMP_PREFIX)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(entry.path());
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

/// A key that two spellings of one file share (`a/../x.csv`, `./x.csv`).
fn identity(path: &Path) -> PathBuf {
    let dir = folder_of(path);
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    dir.join(path.file_name().unwrap_or_default())
}

impl OutputSet {
    /// An empty set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares an output before any work: the path must be a file name
    /// whose folder exists or can be created, with the required extension,
    /// and no other output of the run may name the same file.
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
        if let Some(blocker) = blocking_file(folder_of(path)) {
            return Err(OutputError::ParentNotAFolder {
                what: kind.what.into(),
                path: shown,
                blocker: blocker.display().to_string(),
            });
        }
        let key = identity(path);
        if !self.keys.insert(key) {
            let first = self
                .planned
                .iter()
                .find(|(p, _)| identity(p) == identity(path))
                .map_or("another output", |(_, w)| *w);
            return Err(OutputError::Duplicate {
                path: shown,
                first: first.into(),
                second: kind.what.into(),
            });
        }
        self.planned.push((path.to_path_buf(), kind.what));
        let dir = folder_of(path);
        if dir.is_dir() && !self.sweeps.iter().any(|(d, _)| d == dir) {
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

    /// Whether `path` was planned.
    #[must_use]
    pub fn is_planned(&self, path: &Path) -> bool {
        self.planned.iter().any(|(p, _)| p == path)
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
        anyhow::ensure!(
            self.is_planned(path),
            "internal: output {} was not planned",
            path.display()
        );
        let what = self
            .planned
            .iter()
            .find(|(p, _)| p == path)
            .map_or("", |(_, w)| *w);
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
    /// An unplanned path or any I/O failure, with the path in the message.
    pub fn stage_streamed(
        &mut self,
        path: &Path,
        write: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        use anyhow::Context as _;
        let mut file = self.stage_file(path)?;
        if let Err(e) = write(&mut file) {
            drop(file);
            if let Some((tmp, _)) = self.staged.pop() {
                let _ = std::fs::remove_file(tmp);
            }
            return Err(e).with_context(|| format!("cannot write {}", path.display()));
        }
        Ok(())
    }

    /// The temporary file of the planned output `path`, staged (renamed
    /// into place by [`Self::commit`], removed if the set is dropped), for
    /// the caller to write, from any thread, before the commit. The caller
    /// checks what it writes (see [`Self::stage`]).
    ///
    /// # Errors
    /// An unplanned path, or a folder or file that cannot be created.
    pub fn stage_file(&mut self, path: &Path) -> anyhow::Result<std::fs::File> {
        use anyhow::Context as _;
        anyhow::ensure!(
            self.is_planned(path),
            "internal: output {} was not planned",
            path.display()
        );
        let dir = folder_of(path);
        let created = create_folders(dir)
            .with_context(|| format!("cannot create folder {}", dir.display()))?;
        self.created.extend(created);
        if !self.sweeps.iter().any(|(d, _)| d == dir) {
            remove_stale_temps(dir);
        }
        let tmp = temp_path(path);
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.staged.push((tmp, path.to_path_buf()));
        Ok(file)
    }

    /// Whether `path` has been staged.
    #[must_use]
    pub fn is_staged(&self, path: &Path) -> bool {
        self.staged.iter().any(|(_, p)| p == path)
    }

    /// Renames every staged file into place and returns the paths written.
    /// The renames happen under an exclusive advisory lock on every target
    /// folder (taken in sorted order), so two runs committing the same
    /// files one after the other never interleave.
    ///
    /// # Errors
    /// A failed lock or rename; the files not yet renamed are removed.
    pub fn commit(mut self) -> anyhow::Result<Vec<PathBuf>> {
        for (_, sweep) in std::mem::take(&mut self.sweeps) {
            // Best effort: a panicked sweep removed less, nothing else.
            let _ = sweep.join();
        }
        let mut folders: Vec<PathBuf> = self
            .staged
            .iter()
            .map(|(_, p)| {
                let dir = folder_of(p);
                std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf())
            })
            .collect();
        folders.sort();
        folders.dedup();
        let mut locks = Vec::with_capacity(folders.len());
        for dir in &folders {
            let lock = FolderLock::acquire(dir).map_err(|e| {
                anyhow::Error::new(e).context(format!("cannot lock folder {}", dir.display()))
            })?;
            locks.push(lock);
        }
        let staged = std::mem::take(&mut self.staged);
        let mut written = Vec::with_capacity(staged.len());
        let mut replaced = Vec::new();
        let mut iter = staged.into_iter();
        while let Some((tmp, path)) = iter.next() {
            match replace(&tmp, &path) {
                Ok(true) => replaced.push(tmp),
                Ok(false) => {}
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp);
                    for (t, _) in iter {
                        let _ = std::fs::remove_file(t);
                    }
                    for old in replaced {
                        let _ = std::fs::remove_file(old);
                    }
                    return Err(
                        anyhow::Error::new(e).context(format!("cannot write {}", path.display()))
                    );
                }
            }
            written.push(path);
        }
        drop(locks);
        // The replaced files, now under their temporary names.
        for old in replaced {
            let _ = std::fs::remove_file(old);
        }
        let created = std::mem::take(&mut self.created);
        if let Ok(mut v) = CREATED_FOLDERS.lock() {
            v.extend(created);
        }
        Ok(written)
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
        // An uncommitted set leaves no folder behind either (innermost
        // first; a folder something else wrote into stays).
        for dir in self.created.iter().rev() {
            let _ = std::fs::remove_dir(dir);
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
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left.len(), 1, "{left:?}");
        let mut set = OutputSet::new();
        set.plan(&a, CSV).unwrap();
        set.plan(&b, JSON).unwrap();
        set.stage(&a, b"new").unwrap();
        set.stage(&b, b"{}").unwrap();
        assert_eq!(set.commit().unwrap().len(), 2);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
        assert!(b.exists());
    }

    /// Replacing files leaves the new file under the name and nothing else
    /// in the folder, as a rename over it would: another name of the old
    /// file keeps its contents, a link at the name is replaced, not
    /// followed. A file staged for writing elsewhere commits the same way.
    #[test]
    fn replacing_leaves_only_the_new_file() {
        let d = scratch("replace");
        let (a, other) = (d.join("a.csv"), d.join("other.txt"));
        std::fs::write(&a, "old").unwrap();
        std::fs::hard_link(&a, d.join("a-link")).unwrap();
        std::fs::write(&other, "elsewhere").unwrap();
        let link = d.join("l.csv");
        #[cfg(unix)]
        std::os::unix::fs::symlink(&other, &link).unwrap();
        for round in 0..3 {
            let mut set = OutputSet::new();
            set.plan(&a, CSV).unwrap();
            set.plan(&link, OutputKind::new("--table", "csv")).unwrap();
            set.stage(&a, format!("new {round}").as_bytes()).unwrap();
            let mut f = set.stage_file(&link).unwrap();
            assert!(set.is_staged(&link));
            f.write_all(b"t\n1\n").unwrap();
            drop(f);
            assert_eq!(set.commit().unwrap().len(), 2);
            assert_eq!(std::fs::read_to_string(&a).unwrap(), format!("new {round}"));
            assert_eq!(std::fs::read_to_string(&link).unwrap(), "t\n1\n");
            assert!(!std::fs::symlink_metadata(&link).unwrap().is_symlink());
        }
        assert_eq!(std::fs::read_to_string(d.join("a-link")).unwrap(), "old");
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "elsewhere");
        let mut left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["a-link", "a.csv", "l.csv", "other.txt"]);
        // A folder that appears at a target after planning fails the
        // commit and stays where it is.
        let target = d.join("late.csv");
        let mut set = OutputSet::new();
        set.plan(&target, CSV).unwrap();
        set.stage(&target, b"x").unwrap();
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("inside"), "kept").unwrap();
        assert!(set.commit().is_err());
        assert_eq!(
            std::fs::read_to_string(target.join("inside")).unwrap(),
            "kept"
        );
        let temps = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(TEMP_PREFIX))
            .count();
        assert_eq!(temps, 0);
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
        set.plan(&d.join("same"), OutputKind::any("--csv")).unwrap();
        assert!(matches!(
            set.plan(&d.join("./same"), OutputKind::any("--summary")),
            Err(OutputError::Duplicate { .. })
        ));
    }

    #[test]
    fn long_names_and_stale_temps() {
        let d = scratch("names");
        let long = d.join(format!("{}.csv", "x".repeat(250)));
        let mut set = OutputSet::new();
        set.plan(&long, CSV).unwrap();
        set.stage(&long, b"1").unwrap();
        set.commit().unwrap();
        assert!(long.exists());
        // A temp of a process that no longer exists is removed.
        let stale = d.join(format!("{TEMP_PREFIX}4294967294-0.tmp"));
        std::fs::write(&stale, "junk").unwrap();
        remove_stale_temps(&d);
        assert!(!stale.exists());
    }
}
