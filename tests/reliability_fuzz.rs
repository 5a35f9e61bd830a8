//! A small seeded fuzz campaign through the binary: random gait
//! expressions and random flag values (finite, huge, tiny, negative, NaN,
//! infinite), each run asserted to end in seconds with exit 0, 1 or 2,
//! write no non-finite number, and write nothing when it fails. Bounded to
//! a few seconds in all; `SNAKEPHASE_FUZZ_CASES` runs a longer campaign.
//! The same over the output-writing commands (figures, balance, sweep), and
//! concurrent runs writing one set of files.

use std::time::Duration;

use crate::common::cli::{bin, bin_lavapipe};
use crate::common::run::{check_reliable, run_bounded, scratch, Broken};

/// xorshift64*: a seeded generator, so a failing case is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[(self.next() % items.len() as u64) as usize]
    }
}

/// Values any numeric flag may be given.
const NUMBERS: &[&str] = &[
    "0", "-1", "1", "0.5", "2", "nan", "inf", "-inf", "1e-300", "5e-324", "1e-9", "1e308",
    "-1e308", "3.7", "1e9",
];

/// A random gait expression of `t`, at most `depth` levels deep.
fn expression(r: &mut Rng, depth: u32) -> String {
    let leaf = ["t", "pi", "0.3", "1e-3", "2", "1e300", "0", "-t"];
    if depth == 0 || r.next().is_multiple_of(3) {
        return r.pick(&leaf).to_string();
    }
    let a = expression(r, depth - 1);
    let b = expression(r, depth - 1);
    match r.next() % 8 {
        0 => format!("{a}+{b}"),
        1 => format!("{a}*{b}"),
        2 => format!("{a}/{b}"),
        3 => format!("{a}^{b}"),
        4 => format!("-({a})"),
        5 => format!(
            "{}({a})",
            r.pick(&["sin", "cos", "exp", "log", "sqrt", "tan", "abs"])
        ),
        6 => format!("({a})-{b}"),
        _ => format!("0.3*cos({a})+0.4"),
    }
}

/// One random command line.
fn command(r: &mut Rng) -> Vec<String> {
    let s = |v: &[&str]| v.iter().map(|x| (*x).to_string()).collect::<Vec<_>>();
    match r.next() % 4 {
        0 | 1 => {
            let mut v = s(&["simulate", "kinematic", "--csv", "o.csv"]);
            v.push(format!("--gait=a1={}", expression(r, 4)));
            v.push(format!("--gait=a2={}", expression(r, 3)));
            v.push(format!(
                "--t-end={}",
                r.pick(&["0.5", "2", "1", "-1", "nan", "1e-300", "1e308"])
            ));
            v.push(format!(
                "--dt-out={}",
                r.pick(&["0.01", "0.1", "1e10", "1e-300", "0", "1e300"])
            ));
            v
        }
        2 => {
            let mut v = s(&["serpentine", "pd", "--csv", "o.csv"]);
            for flag in ["alpha", "omega", "kd", "epsilon", "mass"] {
                if r.next().is_multiple_of(2) {
                    v.push(format!("--{flag}={}", r.pick(NUMBERS)));
                }
            }
            v
        }
        _ => {
            let mut v = s(&[
                "serpentine",
                "friction-sweep",
                "--links",
                "3",
                "--grid",
                "4",
                "--steps",
                "16",
                "--periods",
                "1",
                "--settle",
                "0",
                "--csv",
                "o.csv",
            ]);
            for flag in ["alpha", "omega", "mass", "ct", "cn", "length"] {
                if r.next().is_multiple_of(3) {
                    v.push(format!("--{flag}={}", r.pick(NUMBERS)));
                }
            }
            v
        }
    }
}

#[test]
fn random_gaits_and_flags_end_cleanly() {
    let cases: u64 = std::env::var("SNAKEPHASE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24);
    let mut r = Rng(0x005e_ed0f_5a4e);
    let dir = scratch("fuzz");
    let mut codes = [0usize; 3];
    let mut broken: Vec<(Broken, String)> = Vec::new();
    for i in 0..cases {
        let args = command(&mut r);
        for f in crate::common::run::files_in(&dir) {
            let _ = std::fs::remove_file(f);
        }
        let mut cmd = bin_lavapipe();
        cmd.args(&args);
        let e = run_bounded(cmd, &dir, Duration::from_secs(30));
        match check_reliable(&e, &dir, &[]) {
            Ok(()) => {
                if let Some(c @ 0..=2) = e.code {
                    codes[c as usize] += 1;
                }
            }
            Err((kind, msg)) => broken.push((kind, format!("case {i}: {args:?}: {msg}"))),
        }
    }
    let count = |k: Broken| broken.iter().filter(|(b, _)| *b == k).count();
    eprintln!(
        "fuzz: {cases} cases; exit 0/1/2: {codes:?}; hangs {}, crashes {}, non-finite outputs {}, partial outputs {}",
        count(Broken::Hang),
        count(Broken::Crash),
        count(Broken::NonFinite),
        count(Broken::Partial)
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(broken.is_empty(), "{broken:#?}");
}

/// One random command line of `figures`, `balance` or `sweep`: mostly
/// argument-level cases (bad ids, ranges, paths), a few cheap real runs.
fn output_command(r: &mut Rng) -> Vec<String> {
    let s = |v: &[&str]| v.iter().map(|x| (*x).to_string()).collect::<Vec<_>>();
    match r.next() % 3 {
        0 => {
            let mut v = s(&[
                "figures",
                "--quick",
                "--backend",
                "vulkan",
                "--out-dir",
                "figs",
            ]);
            v.push(r.pick(&["fig99", "fig04", "", "supp-fig99"]).to_string());
            v.push(format!(
                "--res={}",
                r.pick(&["3", "nan", "5000", "-1", "16"])
            ));
            v.push(format!(
                "--scale={}",
                r.pick(&["nan", "inf", "0", "0.5", "1e9", "-1"])
            ));
            v.retain(|a| !a.is_empty());
            v
        }
        1 => {
            let mut v = s(&["balance"]);
            v.push(format!(
                "--json={}",
                r.pick(&["b.json", "b.jpg", "sub/b.json", "."])
            ));
            for flag in [
                "amplitude",
                "omega",
                "offset",
                "spring",
                "mass-link",
                "link-length",
            ] {
                if r.next().is_multiple_of(2) {
                    v.push(format!("--{flag}={}", r.pick(NUMBERS)));
                }
            }
            if r.next().is_multiple_of(3) {
                v.push(format!(
                    "--map-amplitudes={}",
                    r.pick(&["0.1:0.5:3", "0:nan:2", "1:1:0"])
                ));
                v.push("--map-omegas=0.2:1:2".into());
                v.push("--map-csv=m.csv".into());
            }
            v
        }
        _ => {
            let mut v = s(&["sweep", "amplitude", "--max-cycles", "6", "--csv", "s.csv"]);
            v.push(format!(
                "--amplitudes-deg={}",
                r.pick(&["10,20", "nan", "0:40:3", "1e308", "-5", "10:20:0"])
            ));
            for flag in ["frequency-hz", "offset-deg", "spring", "inertia", "rtol"] {
                if r.next().is_multiple_of(3) {
                    v.push(format!("--{flag}={}", r.pick(NUMBERS)));
                }
            }
            v
        }
    }
}

/// Every file under `dir`, any depth.
fn all_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for f in crate::common::run::files_in(dir) {
        if f.is_dir() {
            out.extend(all_files(&f));
        } else {
            out.push(f);
        }
    }
    out
}

/// Whether a JSON file holds a `null` (how serde_json writes NaN and
/// infinity; balance and sweep summaries have no optional value).
fn json_has_null(path: &std::path::Path) -> bool {
    fn walk(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Null => true,
            serde_json::Value::Array(a) => a.iter().any(walk),
            serde_json::Value::Object(m) => m.values().any(walk),
            _ => false,
        }
    }
    std::fs::read(path)
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .is_some_and(|v| walk(&v))
}

#[test]
fn figures_balance_and_sweep_flags_end_cleanly() {
    let cases: u64 = std::env::var("SNAKEPHASE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(18);
    let mut r = Rng(0x0b41_a4ce_5eed);
    let dir = scratch("fuzz-outputs");
    let mut codes = [0usize; 3];
    let mut broken: Vec<String> = Vec::new();
    for i in 0..cases {
        let args = output_command(&mut r);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut cmd = bin_lavapipe();
        cmd.args(&args);
        let e = run_bounded(cmd, &dir, Duration::from_secs(60));
        let what = format!("case {i}: {args:?}");
        if let Err((kind, msg)) = check_reliable(&e, &dir, &[]) {
            broken.push(format!("{what}: {kind:?}: {msg}"));
            continue;
        }
        let files = all_files(&dir);
        if e.code != Some(0) && !files.is_empty() {
            broken.push(format!("{what}: failed but wrote {files:?}"));
        }
        for f in &files {
            let json = f.extension().is_some_and(|x| x == "json");
            if crate::common::run::has_non_finite(f) || (json && json_has_null(f)) {
                broken.push(format!("{what}: {} holds a non-finite number", f.display()));
            }
        }
        if let Some(c @ 0..=2) = e.code {
            codes[c as usize] += 1;
        }
    }
    eprintln!("output fuzz: {cases} cases; exit 0/1/2: {codes:?}");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(broken.is_empty(), "{broken:#?}");
}

/// Four `simulate` processes with different gaits write the same CSV and
/// JSON pair at once: afterwards both files come from one run (the
/// summary's final pose and time are the CSV's last row).
#[test]
fn concurrent_runs_never_mix_their_outputs() {
    let dir = scratch("concurrent");
    for round in 0..2 {
        let children: Vec<_> = (0..4)
            .map(|k| {
                let amp = 0.2 + 0.1 * f64::from(k);
                bin()
                    .current_dir(&dir)
                    .args(["simulate", "kinematic", "--t-end", "3", "--dt-out", "0.05"])
                    .arg(format!("--gait=a1={amp}*cos(t)"))
                    .arg(format!("--gait=a2={amp}*sin(t)"))
                    .args(["--csv", "out/o.csv", "--summary", "out/o.json"])
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let csv = std::fs::read_to_string(dir.join("out/o.csv")).unwrap();
        let last: Vec<f64> = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(|c| c.parse().unwrap())
            .collect();
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("out/o.json")).unwrap()).unwrap();
        let g: Vec<f64> = json["g_final"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        // serde_json's parser may differ from the shortest round-trip form
        // in the last bit; the runs' gaits differ by 0.1 rad.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        assert!(
            json["t_last"].as_f64().is_some_and(|t| close(t, last[0])),
            "round {round}: {} vs {}",
            json["t_last"],
            last[0]
        );
        assert!(
            g.iter().zip(&last[1..4]).all(|(a, b)| close(*a, *b)),
            "round {round}: CSV and JSON of different runs: {g:?} vs {:?}",
            &last[1..4]
        );
        let left: Vec<_> = crate::common::run::files_in(&dir.join("out"));
        assert_eq!(left.len(), 2, "round {round}: {left:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Random output paths (spellings of one file, links, folders, long
/// names, an old result, `/dev/null`) and, for some cases, a SIGINT or
/// SIGTERM at a random moment: every run ends with 0, 1, 2, 130 or 143;
/// the file a link points to is never written and the link stays; no
/// temporary file is left; a run that did not succeed leaves the old
/// result and creates nothing.
#[cfg(unix)]
#[test]
fn output_paths_and_signals_keep_their_promises() {
    let cases: u64 = std::env::var("SNAKEPHASE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    let mut r = Rng(0x005e_ed0f_0a75);
    let long = format!("{}.json", "n".repeat(252));
    let paths = [
        "o.csv",
        "./x/../o.csv",
        "sub/o.csv",
        "sub/../o.csv",
        "old.csv",
        "l.csv",
        "d",
        "old.csv/x.csv",
        "/dev/null",
        long.as_str(),
    ];
    let dir = scratch("fuzz-paths");
    let mut broken: Vec<String> = Vec::new();
    for i in 0..cases {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("d")).unwrap();
        std::fs::write(dir.join("victim"), "precious").unwrap();
        std::fs::write(dir.join("old.csv"), "t,x\n0,1\n").unwrap();
        std::os::unix::fs::symlink("victim", dir.join("l.csv")).unwrap();
        let before = crate::common::run::files_in(&dir);
        let (csv, summary) = (r.pick(&paths), r.pick(&paths));
        let signal = r.pick(&["", "", "INT", "TERM"]);
        let t_end = if signal.is_empty() { "1" } else { "2000" };
        let mut cmd = bin_lavapipe();
        cmd.current_dir(&dir)
            .args([
                "simulate",
                "kinematic",
                "--t-end",
                t_end,
                "--dt-out",
                "1e-3",
            ])
            .args(["--gait", "a1=0.3*cos(t)+0.4", "--gait", "a2=0.3*sin(t)-0.4"])
            .args(["--csv", csv, "--summary", summary])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        let mut child = cmd.spawn().unwrap();
        if !signal.is_empty() {
            std::thread::sleep(Duration::from_millis(50 + r.next() % 400));
            std::process::Command::new("kill")
                .args([&format!("-{signal}"), &child.id().to_string()])
                .status()
                .ok();
        }
        let t0 = std::time::Instant::now();
        let code = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s.code();
            }
            if t0.elapsed() > Duration::from_secs(60) {
                child.kill().ok();
                child.wait().ok();
                break None;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let what = format!("case {i}: --csv {csv} --summary {summary} SIG{signal}");
        if !matches!(code, Some(0 | 1 | 2 | 130 | 143)) {
            broken.push(format!("{what}: exit {code:?}"));
        }
        if std::fs::read_to_string(dir.join("victim")).ok().as_deref() != Some("precious") {
            broken.push(format!("{what}: the link's file was written"));
        }
        if !std::fs::symlink_metadata(dir.join("l.csv")).is_ok_and(|m| m.file_type().is_symlink()) {
            broken.push(format!("{what}: the link was replaced"));
        }
        let files = all_files(&dir);
        if let Some(t) = files.iter().find(|f| {
            f.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(".snakephase-"))
        }) {
            broken.push(format!("{what}: left {}", t.display()));
        }
        if code != Some(0) {
            if std::fs::read_to_string(dir.join("old.csv")).ok().as_deref() != Some("t,x\n0,1\n") {
                broken.push(format!("{what}: failed and changed old.csv"));
            }
            if crate::common::run::files_in(&dir) != before || !all_files(&dir.join("d")).is_empty()
            {
                broken.push(format!(
                    "{what}: failed and left {:?}",
                    crate::common::run::files_in(&dir)
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(broken.is_empty(), "{broken:#?}");
}
