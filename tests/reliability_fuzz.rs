//! A small seeded fuzz campaign through the binary: random gait
//! expressions and random flag values (finite, huge, tiny, negative, NaN,
//! infinite), each run asserted to end in seconds with exit 0, 1 or 2,
//! write no non-finite number, and write nothing when it fails. Bounded to
//! a few seconds in all; `SNAKEPHASE_FUZZ_CASES` runs a longer campaign.

#[path = "common/cli.rs"]
mod cli;
#[path = "common/run.rs"]
mod run;

use std::time::Duration;

use cli::bin_lavapipe;
use run::{check_reliable, run_bounded, scratch, Broken};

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
        for f in run::files_in(&dir) {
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
