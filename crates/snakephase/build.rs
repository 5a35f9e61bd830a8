//! Records the git commit the binary is built from, when built from a git
//! checkout, as `SNAKEPHASE_GIT_COMMIT` (read by `export::Provenance`).
//! Without git, or outside a checkout, nothing is set and the build goes on.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SNAKEPHASE_GIT_COMMIT");
    if let Ok(given) = std::env::var("SNAKEPHASE_GIT_COMMIT") {
        println!("cargo:rustc-env=SNAKEPHASE_GIT_COMMIT={given}");
        return;
    }
    let Some(commit) = git(&["rev-parse", "HEAD"]) else {
        return;
    };
    // A new commit or checkout moves HEAD and appends to its log.
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        for f in ["HEAD", "logs/HEAD"] {
            let p = std::path::Path::new(&dir).join(f);
            if p.exists() {
                println!("cargo:rerun-if-changed={}", p.display());
            }
        }
    }
    println!("cargo:rustc-env=SNAKEPHASE_GIT_COMMIT={commit}");
}
