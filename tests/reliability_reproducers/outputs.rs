//! The promises of the output layer, each replayed through the binary:
//! no planted link followed, no device or FIFO replaced, a failed commit
//! changes nothing, outputs never overwrite inputs, standard output errors
//! end cleanly, inputs are bounded, and signals clean up.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::cli::{assert_usage_error, bin_lavapipe};
use crate::common::run::scratch;

/// A short kinematic run's arguments followed by `extra`.
fn kin(extra: &[&str]) -> Vec<String> {
    [
        "simulate",
        "kinematic",
        "--t-end",
        "1",
        "--gait",
        "a1=0.1",
        "--gait",
        "a2=0.2",
    ]
    .iter()
    .chain(extra)
    .map(|s| (*s).to_string())
    .collect()
}

/// Runs the binary in `dir` with `args` (stdin empty, output captured).
fn run_in(dir: &Path, args: &[String]) -> Output {
    bin_lavapipe()
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the snakephase binary runs")
}

/// [`run_in`], killed and failed if it has not ended after `limit` (a
/// hang, not a slow run).
fn run_guarded(dir: &Path, args: &[String], limit: Duration) -> Output {
    let (tx, rx) = std::sync::mpsc::channel();
    let (dir, args) = (dir.to_path_buf(), args.to_vec());
    let shown = args.join(" ");
    std::thread::spawn(move || tx.send(run_in(&dir, &args)));
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| panic!("{shown}: still running after {limit:?} (blocked on its input)"))
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Whether a temporary output file is in `dir`.
fn has_temp(dir: &Path) -> bool {
    names(dir)
        .iter()
        .any(|n| n.starts_with(".snakephase-") && n.ends_with(".tmp"))
}

fn err(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[cfg(unix)]
#[test]
fn planted_temp_links_are_not_followed() {
    let dir = scratch("planted");
    let victim = dir.join("victim");
    std::fs::write(&victim, "precious").unwrap();
    let bin = env!("CARGO_BIN_EXE_snakephase");
    // The old predictable name, planted by the run's own shell (same pid),
    // as a symbolic and as a hard link.
    for (i, ln) in ["ln -s", "ln"].iter().enumerate() {
        let script = format!(
            "{ln} victim .snakephase-$$-0.tmp; exec {bin} simulate kinematic --t-end 1 \
             --gait a1=0.1 --gait a2=0.2 --csv out{i}.csv"
        );
        let out = Command::new("bash")
            .current_dir(&dir)
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .args(["-c", &script])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", err(&out));
        let csv = dir.join(format!("out{i}.csv"));
        assert!(!std::fs::symlink_metadata(&csv)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(std::fs::read_to_string(&csv).unwrap().starts_with("t,"));
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        for n in names(&dir).iter().filter(|n| n.starts_with(".snakephase-")) {
            std::fs::remove_file(dir.join(n)).unwrap();
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn links_fifos_and_standard_output_as_targets() {
    let dir = scratch("targets");
    // A link to a regular file: refused, the link and its file kept.
    std::fs::write(dir.join("real.csv"), "old").unwrap();
    std::os::unix::fs::symlink("real.csv", dir.join("l.csv")).unwrap();
    let out = run_in(&dir, &kin(&["--csv", "l.csv"]));
    assert_usage_error(&out, "symbolic link", "link target");
    assert_eq!(
        std::fs::read_to_string(dir.join("real.csv")).unwrap(),
        "old"
    );
    assert!(std::fs::symlink_metadata(dir.join("l.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
    // /dev/stdout on a pipe: written through, the link untouched.
    let out = run_in(&dir, &kin(&["--csv", "/dev/stdout"]));
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("t,x,y"));
    assert!(std::fs::symlink_metadata("/dev/stdout")
        .unwrap()
        .file_type()
        .is_symlink());
    // A FIFO: written through, still a FIFO.
    let fifo = dir.join("p.csv");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = fifo.clone();
    std::thread::spawn(move || tx.send(std::fs::read_to_string(reader).unwrap_or_default()));
    let out = run_in(&dir, &kin(&["--csv", "p.csv"]));
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    let got = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("the FIFO was written");
    assert!(got.starts_with("t,x,y"), "{got}");
    use std::os::unix::fs::FileTypeExt as _;
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(!has_temp(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

/// A character device named as the output: written through, never
/// replaced. Run only as root, in a private mount namespace with its own
/// null device, so that a failure cannot harm the real /dev/null.
#[cfg(target_os = "linux")]
#[test]
fn a_device_is_written_through() {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let dir = scratch("device");
    let private = root
        && Command::new("unshare")
            .args(["-m", "true"])
            .status()
            .is_ok_and(|s| s.success());
    if !private {
        eprintln!("skipped: needs root and a private mount namespace (unshare -m)");
        return;
    }
    let bin = env!("CARGO_BIN_EXE_snakephase");
    let script = format!(
        "mount -t tmpfs none dev && mknod dev/null c 1 3 && chmod 666 dev/null && \
         {bin} simulate kinematic --t-end 1 --gait a1=0.1 --gait a2=0.2 --csv dev/null; \
         echo rc=$?; stat -c %F dev/null; ls -a dev"
    );
    std::fs::create_dir(dir.join("dev")).unwrap();
    let out = Command::new("unshare")
        .current_dir(&dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(["-m", "sh", "-c", &script])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    if text.is_empty() || !text.contains("rc=") {
        eprintln!("skipped: cannot mount in the namespace: {}", err(&out));
        return;
    }
    assert!(text.contains("rc=0"), "{text} {}", err(&out));
    assert!(text.contains("character special file"), "{text}");
    assert!(!text.contains(".snakephase-"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_bad_name_fails_before_work_and_keeps_old_files() {
    let dir = scratch("longname");
    std::fs::write(dir.join("a.csv"), "OLD\n").unwrap();
    let long = format!("{}.json", "n".repeat(251));
    let runs: Vec<Vec<String>> = vec![
        kin(&["--csv", "a.csv", "--summary", &long]),
        [
            "field",
            "--res",
            "16",
            "--cpu",
            "--png",
            "a.png",
            "--summary",
            &long,
        ]
        .map(String::from)
        .to_vec(),
        ["balance", "--json", &long].map(String::from).to_vec(),
        [
            "serpentine",
            "friction-sweep",
            "--csv",
            &format!("{}.csv", "n".repeat(252)),
        ]
        .map(String::from)
        .to_vec(),
    ];
    for args in &runs {
        let out = run_in(&dir, args);
        assert_usage_error(&out, "255", &args[0]);
        assert_eq!(names(&dir), ["a.csv"], "{}", args[0]);
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "OLD\n");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn duplicates_through_missing_folders_are_found() {
    let dir = scratch("dupes");
    let out = run_in(
        &dir,
        &kin(&["--csv", "same.csv", "--summary", "./x/../same.csv"]),
    );
    assert_usage_error(&out, "both write", "x/../same.csv");
    assert!(names(&dir).is_empty(), "{:?}", names(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn outputs_never_overwrite_inputs() {
    let dir = scratch("inputs");
    std::fs::write(dir.join("run.toml"), "t_end = 1.0\n").unwrap();
    let out = run_in(
        &dir,
        &[
            "simulate",
            "kinematic",
            "--config",
            "run.toml",
            "--gait",
            "a1=0.1",
            "--gait",
            "a2=0.2",
            "--csv",
            "./run.toml",
        ]
        .map(String::from),
    );
    assert_usage_error(&out, "input", "--config");
    assert_eq!(
        std::fs::read_to_string(dir.join("run.toml")).unwrap(),
        "t_end = 1.0\n"
    );
    let out = run_in(
        &dir,
        &[
            "simulate",
            "kinematic",
            "--t-end",
            "6.3",
            "--gait",
            "a1=1+0.5*cos(t)",
            "--gait",
            "a2=-1+0.5*sin(t)",
            "--csv",
            "t.csv",
            "--png",
            "r.png",
        ]
        .map(String::from),
    );
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    let (csv, png) = (
        std::fs::read(dir.join("t.csv")).unwrap(),
        std::fs::read(dir.join("r.png")).unwrap(),
    );
    let out = run_in(
        &dir,
        &["compare", "r.png", "r.png", "--diff", "r.png"].map(String::from),
    );
    assert_usage_error(&out, "input", "compare --diff");
    let out = run_in(
        &dir,
        &[
            "field",
            "--res",
            "16",
            "--cpu",
            "--trajectory",
            "t.csv",
            "--summary",
            "t.csv",
        ]
        .map(String::from),
    );
    assert_usage_error(&out, "input", "field --trajectory");
    assert_eq!(std::fs::read(dir.join("t.csv")).unwrap(), csv);
    assert_eq!(std::fs::read(dir.join("r.png")).unwrap(), png);
    assert!(!has_temp(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(target_os = "linux")]
#[test]
fn standard_output_errors_end_cleanly() {
    let dir = scratch("stdout");
    for args in [&["figures", "--list"][..], &["info"][..]] {
        let full = std::fs::File::create("/dev/full").unwrap();
        let out = bin_lavapipe()
            .current_dir(&dir)
            .args(args)
            .stdout(full)
            .output()
            .unwrap();
        let e = err(&out);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
        assert!(e.contains("No space left"), "{args:?}: {e}");
    }
    // A reader that stops after one byte: a quiet end, exit 0.
    let mut child = bin_lavapipe()
        .current_dir(&dir)
        .args(["serpentine", "delta"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut one = [0u8; 1];
    child.stdout.take().unwrap().read_exact(&mut one).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    assert!(!err(&out).contains("panicked"), "{}", err(&out));
    std::fs::remove_dir_all(&dir).ok();
}

/// A PNG header declaring `w` × `h` pixels and almost no data.
fn tiny_png(path: &Path, w: u32, h: u32) {
    let mut enc = png::Encoder::new(std::fs::File::create(path).unwrap(), 1, 1);
    enc.set_color(png::ColorType::Rgba);
    let mut writer = enc.write_header().unwrap();
    writer.write_image_data(&[0, 0, 0, 255]).unwrap();
    drop(writer);
    // Width and height are bytes 16..24 (after the signature and the
    // IHDR chunk's length and type), the chunk's CRC at 29..33.
    let mut bytes = std::fs::read(path).unwrap();
    bytes[16..20].copy_from_slice(&w.to_be_bytes());
    bytes[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = crc32(&bytes[12..29]);
    bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    std::fs::write(path, bytes).unwrap();
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[cfg(unix)]
#[test]
fn inputs_are_bounded_and_regular() {
    let dir = scratch("bounded");
    tiny_png(&dir.join("huge.png"), 32_000, 32_000);
    assert!(Command::new("mkfifo")
        .arg(dir.join("fifo"))
        .status()
        .unwrap()
        .success());
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            ["compare", "huge.png", "huge.png"]
                .map(String::from)
                .to_vec(),
            "32000x32000",
        ),
        (
            ["compare", "/dev/zero", "huge.png"]
                .map(String::from)
                .to_vec(),
            "not a regular file",
        ),
        (
            ["compare", "fifo", "huge.png"].map(String::from).to_vec(),
            "FIFO",
        ),
        (
            ["fit", "--data", "/dev/zero"].map(String::from).to_vec(),
            "not a regular file",
        ),
        (["fit", "--data", "fifo"].map(String::from).to_vec(), "FIFO"),
        (
            ["field", "--res", "16", "--cpu", "--trajectory", "/dev/zero"]
                .map(String::from)
                .to_vec(),
            "not a regular file",
        ),
        (
            ["field", "--res", "16", "--cpu", "--trajectory", "fifo"]
                .map(String::from)
                .to_vec(),
            "FIFO",
        ),
    ];
    for (args, needle) in &cases {
        // A reader that blocked on a FIFO would never end: the guard
        // fails the test instead of hanging the suite.
        let out = run_guarded(&dir, args, Duration::from_secs(120));
        assert_usage_error(&out, needle, &args.join(" "));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A run written at a fine `--dt-out` draws its figure from a thinned
/// copy, and leaves no temporary file.
#[test]
fn a_figure_of_many_samples() {
    let dir = scratch("manysamples");
    let out = run_in(
        &dir,
        &[
            "simulate",
            "kinematic",
            "--t-end",
            "6.3",
            "--dt-out",
            "1e-5",
            "--gait",
            "a1=1+0.5*cos(t)",
            "--gait",
            "a2=-1+0.5*sin(t)",
            "--png",
            "o.png",
            "--csv",
            "o.csv",
        ]
        .map(String::from),
    );
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    assert_eq!(names(&dir), ["o.csv", "o.png"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// The sweep of temporary files leaves one whose writer holds its lock
/// (another process, whatever its PID namespace) and removes an unlocked
/// one, both old.
#[cfg(target_os = "linux")]
#[test]
fn the_sweep_spares_live_temporaries() {
    let dir = scratch("sweep");
    let live = dir.join(".snakephase-00000000000000aa.tmp");
    let dead = dir.join(".snakephase-00000000000000bb.tmp");
    std::fs::write(&live, "live").unwrap();
    std::fs::write(&dead, "dead").unwrap();
    for p in [&live, &dead] {
        assert!(Command::new("touch")
            .args(["-d", "2 hours ago"])
            .arg(p)
            .status()
            .unwrap()
            .success());
    }
    let mut holder = Command::new("flock")
        .arg(&live)
        .args(["sleep", "30"])
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let out = run_in(&dir, &kin(&["--csv", "o.csv"]));
    holder.kill().ok();
    holder.wait().ok();
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    assert!(live.exists());
    assert!(!dead.exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Waits until `dir` (recursively, two levels) holds a temporary file.
fn wait_for_temp(dir: &Path, limit: Duration) -> bool {
    let t = Instant::now();
    while t.elapsed() < limit {
        let found = walk(dir).iter().any(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(".snakephase-"))
        });
        if found {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        }
        out.push(p);
    }
    out
}

#[cfg(unix)]
#[test]
fn signals_remove_the_run_outputs() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = scratch(&format!("signal-{signal}"));
        let mut child = bin_lavapipe()
            .current_dir(&dir)
            .args(kin(&[]).iter().take(2))
            .args(["--t-end", "20000", "--dt-out", "1e-3"])
            .args(["--gait", "a1=0.1", "--gait", "a2=0.2"])
            .args(["--csv", "new/sub/big.csv"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        assert!(
            wait_for_temp(&dir, Duration::from_secs(30)),
            "no temporary file appeared"
        );
        assert!(Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap()
            .success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "SIG{signal}");
        assert!(names(&dir).is_empty(), "{:?}", walk(&dir));
        std::fs::remove_dir_all(&dir).ok();
    }
    // Past the file-size limit: the write fails, the run ends with an
    // error and leaves nothing.
    let dir = scratch("fsize");
    let bin = env!("CARGO_BIN_EXE_snakephase");
    let script = format!(
        "ulimit -f 64; exec {bin} simulate kinematic --t-end 100 --dt-out 1e-3 \
         --gait a1=0.1 --gait a2=0.2 --csv big.csv"
    );
    let out = Command::new("bash")
        .current_dir(&dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(["-c", &script])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", err(&out));
    assert!(names(&dir).is_empty(), "{:?}", names(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unclear_messages_mended() {
    let dir = scratch("messages");
    std::fs::write(dir.join("c.toml"), "spring = true\n").unwrap();
    let out = run_in(
        &dir,
        &["simulate", "dynamic", "--config", "c.toml"].map(String::from),
    );
    assert_usage_error(&out, "one number per joint", "spring");
    let out = run_in(
        &dir,
        &[
            "sweep",
            "amplitude",
            "--amplitudes-deg",
            "1:2:20000",
            "--csv",
            "s.csv",
        ]
        .map(String::from),
    );
    assert_usage_error(&out, "--amplitudes-deg", "sweep count");
    let out = run_in(
        &dir,
        &[
            "sweep",
            "amplitude",
            "--amplitudes-deg",
            "1:2:99999999999999999999999",
            "--csv",
            "s.csv",
        ]
        .map(String::from),
    );
    assert_usage_error(&out, "at most 10000", "sweep count overflow");
    let out = run_in(&dir, &kin(&["--links", "4", "--init", "a3=nan"]));
    assert_usage_error(
        &out,
        "unknown variable 'nan': VALUE must be a constant",
        "--init nan",
    );
    assert!(!err(&out).contains("allowed: )"));
    let out = run_in(&dir, &kin(&["--links", "4", "--commanded", "a0,a1"]));
    assert_usage_error(&out, "numbered from a1", "a0");
    let out = run_in(&dir, &["fit", "--data", "nowhere.csv"].map(String::from));
    assert_usage_error(&out, "No such file", "--data cause");
    assert_eq!(names(&dir), ["c.toml"]);
    std::fs::remove_dir_all(&dir).ok();
}
