//! Running the binary under a deadline and checking what a run left on
//! disk: the shared checks of the reliability tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How a bounded run ended.
#[derive(Debug)]
pub struct Ended {
    /// The exit code; `None` when killed by a signal (a panic abort, an
    /// out-of-memory kill) or by the deadline.
    pub code: Option<i32>,
    /// Whether the deadline killed it.
    pub hung: bool,
    /// Standard error, lossy UTF-8.
    pub stderr: String,
    /// Wall time, s.
    pub secs: f64,
}

/// Runs `cmd` in `dir`, killing it after `limit`.
pub fn run_bounded(mut cmd: Command, dir: &Path, limit: Duration) -> Ended {
    let t0 = Instant::now();
    let mut child = cmd
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn the binary");
    let mut stderr = child.stderr.take().expect("stderr pipe");
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = std::io::Read::read_to_end(&mut stderr, &mut s);
        s
    });
    let mut hung = false;
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed() > limit {
            hung = true;
            let _ = child.kill();
            break child.wait().expect("wait after kill");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let err = reader.join().unwrap_or_default();
    Ended {
        code: status.code(),
        hung,
        stderr: String::from_utf8_lossy(&err).into_owned(),
        secs: t0.elapsed().as_secs_f64(),
    }
}

/// A fresh, empty folder for one case.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snakephase-rel-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// Every file under `dir` (one level), sorted.
pub fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// Whether a text output holds a non-finite number (`NaN`, `inf`).
pub fn has_non_finite(path: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    text.split([',', '\n', ' ', ':', '[', ']'])
        .map(|c| c.trim().trim_start_matches('-').to_ascii_lowercase())
        .any(|c| c == "nan" || c == "inf" || c == "infinity")
}

/// How a run broke the reliability contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Broken {
    /// Still running at its deadline.
    Hang,
    /// A panic, an abort, a kill, or an exit code other than 0, 1, 2.
    Crash,
    /// A success that wrote NaN or inf.
    NonFinite,
    /// A failure that wrote a file or changed one that was there.
    Partial,
}

/// Checks the reliability contract of one run: it ended within its
/// deadline with exit 0, 1 or 2 (no panic, abort or kill); a success wrote
/// no non-finite number; a failure wrote nothing (`keep`, the files there
/// before, are left unchanged).
///
/// # Errors
/// The first breach, with a message.
pub fn check_reliable(
    e: &Ended,
    dir: &Path,
    keep: &[(PathBuf, Vec<u8>)],
) -> Result<(), (Broken, String)> {
    if e.hung {
        return Err((Broken::Hang, format!("still running after {:.1} s", e.secs)));
    }
    if !matches!(e.code, Some(0..=2)) || e.stderr.contains("panicked") {
        let tail: String = e.stderr.chars().take(600).collect();
        return Err((Broken::Crash, format!("exit {:?}: {tail}", e.code)));
    }
    let files = files_in(dir);
    if e.code == Some(0) {
        if let Some(f) = files.iter().find(|f| has_non_finite(f)) {
            return Err((
                Broken::NonFinite,
                format!("{} holds NaN or inf", f.display()),
            ));
        }
        return Ok(());
    }
    let kept: Vec<&PathBuf> = keep.iter().map(|(p, _)| p).collect();
    if let Some(f) = files.iter().find(|f| !kept.contains(f)) {
        return Err((
            Broken::Partial,
            format!("failed (exit {:?}) but wrote {}", e.code, f.display()),
        ));
    }
    for (p, old) in keep {
        if std::fs::read(p).ok().as_deref() != Some(old.as_slice()) {
            return Err((
                Broken::Partial,
                format!("failed but changed {}", p.display()),
            ));
        }
    }
    Ok(())
}

/// [`check_reliable`] as an assertion; `what` names the case.
pub fn assert_reliable(what: &str, e: &Ended, dir: &Path, keep: &[(PathBuf, Vec<u8>)]) {
    if let Err((kind, msg)) = check_reliable(e, dir, keep) {
        panic!("{what}: {kind:?}: {msg}");
    }
}
