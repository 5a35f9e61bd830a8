//! The temporary files and new folders of this process's uncommitted
//! output sets, so that a run ended by a signal (SIGINT, SIGTERM) removes
//! them before it exits ([`remove_uncommitted`]). Every temporary file is
//! created, and every commit renames, under this registry's lock: once
//! [`remove_uncommitted`] has run, no new temporary file appears and no
//! commit starts.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// The live temporary files and created folders.
#[derive(Debug)]
pub(super) struct Live {
    temps: Vec<PathBuf>,
    /// In creation order (outermost first).
    folders: Vec<PathBuf>,
    /// Set by [`remove_uncommitted`]: the process is ending.
    closed: bool,
}

static LIVE: Mutex<Live> = Mutex::new(Live {
    temps: Vec::new(),
    folders: Vec::new(),
    closed: false,
});

/// The registry, locked. A panic while it was held left it consistent
/// (every change is one push or one removal), so a poisoned lock is used.
pub(super) fn lock() -> MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Live {
    /// Whether the process is ending: nothing new may be staged or renamed.
    pub(super) fn closed(&self) -> bool {
        self.closed
    }

    pub(super) fn add_temp(&mut self, path: PathBuf) {
        self.temps.push(path);
    }

    pub(super) fn forget_temp(&mut self, path: &Path) {
        if let Some(i) = self.temps.iter().position(|p| p == path) {
            self.temps.swap_remove(i);
        }
    }

    pub(super) fn add_folders(&mut self, folders: &[PathBuf]) {
        self.folders.extend_from_slice(folders);
    }

    pub(super) fn forget_folder(&mut self, path: &Path) {
        if let Some(i) = self.folders.iter().position(|p| p == path) {
            self.folders.remove(i);
        }
    }
}

/// Removes every temporary file of this process's uncommitted output sets
/// and the folders they created (those still empty), and refuses any new
/// temporary file or commit from then on; for a signal handler that exits
/// the process next. A commit under way finishes first (it holds the
/// registry), so the files a run committed stay whole.
pub fn remove_uncommitted() {
    let mut live = lock();
    live.closed = true;
    for tmp in std::mem::take(&mut live.temps) {
        std::fs::remove_file(tmp).ok();
    }
    for dir in std::mem::take(&mut live.folders).iter().rev() {
        std::fs::remove_dir(dir).ok();
    }
}
