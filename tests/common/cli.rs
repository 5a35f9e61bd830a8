//! Shared code of the command-line tests: the binary and the assertion
//! that bad input is answered by one error line, exit code 2.

#![allow(dead_code)]

use std::process::{Command, Output};

/// The `snakephase` binary, with a runtime folder for the GPU drivers.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_snakephase"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

/// [`bin`] on the lavapipe (software Vulkan) driver.
pub fn bin_lavapipe() -> Command {
    let mut c = bin();
    c.env(
        "VK_ICD_FILENAMES",
        "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json",
    );
    c
}

/// Asserts that `out` is a usage error: exit code 2 and one stderr line
/// starting `error:` that contains `needle`; `what` names the case.
pub fn assert_usage_error(out: &Output, needle: &str, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{what}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{what}: not one line: {err}"
    );
    assert!(err.starts_with("error"), "{what}: {err}");
    assert!(err.contains(needle), "{what}: {err}");
}

/// Runs `cmd`, asserts that it succeeded (its stderr in the message) and
/// returns its output.
pub fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("the snakephase binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `snakephase <args> --csv <csv>` and asserts a usage error whose
/// line contains `needle` and that `csv` was not written.
pub fn assert_rejected(args: &[&str], needle: &str, csv: &std::path::Path) {
    let out = bin()
        .args(args)
        .arg("--csv")
        .arg(csv)
        .output()
        .expect("the snakephase binary runs");
    assert_usage_error(&out, needle, &format!("{args:?}"));
    assert!(!csv.exists(), "{args:?} wrote {}", csv.display());
}
