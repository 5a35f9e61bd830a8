//! Value parsers shared by the commands: joint pairs, per-joint lists,
//! `aK=VALUE` initial angles, and the one place a default is shown in help.

use std::fmt;
use std::str::FromStr;

use serde::Deserialize;
use snakephase::field::Precision;
use snakephase::gpu::Backend;
use snakephase::model::Joint;

use super::usage;

/// Help text `text` followed by `[default: value]`: the default is stated
/// once, by the constant passed here, and shown once.
pub(crate) fn with_default(text: &str, value: impl fmt::Display) -> String {
    format!("{text} [default: {value}]")
}

/// `--precision` of GPU field passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum PrecisionArg {
    /// 32-bit floats (every adapter).
    F32,
    /// 64-bit floats (adapters with SHADER_F64).
    F64,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Self {
        match p {
            PrecisionArg::F32 => Self::F32,
            PrecisionArg::F64 => Self::F64,
        }
    }
}

/// `--backend` of the GPU context.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum BackendArg {
    /// Vulkan (lavapipe on a machine without a GPU).
    #[value(alias = "vk")]
    Vulkan,
    /// OpenGL through EGL (llvmpipe on a machine without a GPU).
    #[value(alias = "gles", alias = "opengl")]
    Gl,
    /// Whatever wgpu finds.
    Auto,
}

impl From<BackendArg> for Backend {
    fn from(b: BackendArg) -> Self {
        match b {
            BackendArg::Vulkan => Self::Vulkan,
            BackendArg::Gl => Self::Gl,
            BackendArg::Auto => Self::Auto,
        }
    }
}

/// Two joints `i,j`, each `a3` or `3` (the form of [`Joint`]'s `FromStr`),
/// as `--commanded` takes them on every command. In a config file it is a
/// two-element array (`[1, 2]` or `["a1", "a2"]`) or the same text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct JointPair(pub Joint, pub Joint);

impl JointPair {
    /// The 1-based joint numbers.
    pub(crate) fn numbers(self) -> (usize, usize) {
        (self.0.number(), self.1.number())
    }
}

impl fmt::Display for JointPair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{}", self.0.number(), self.1.number())
    }
}

impl FromStr for JointPair {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' must be two joints i,j such as 1,2 or a1,a2");
        let (a, b) = s.split_once(',').ok_or_else(bad)?;
        let joint = |t: &str| t.parse::<Joint>().map_err(|e| format!("'{s}': {e}"));
        if b.contains(',') {
            return Err(bad());
        }
        Ok(Self(joint(a)?, joint(b)?))
    }
}

/// A joint in a config file: a number or a name.
#[derive(Deserialize)]
#[serde(untagged)]
enum JointItem {
    Number(usize),
    Name(String),
}

impl JointItem {
    fn joint(self) -> Result<Joint, String> {
        match self {
            Self::Number(n) => Joint::new(n).map_err(|e| e.to_string()),
            Self::Name(t) => t
                .parse()
                .map_err(|e: snakephase::model::ModelError| e.to_string()),
        }
    }
}

impl<'de> Deserialize<'de> for JointPair {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            // A list, its length checked here: a fixed-size array would
            // accept and drop extra items.
            Pair(Vec<JointItem>),
            Text(String),
            // Anything else, for a message saying what is expected.
            Other(serde::de::IgnoredAny),
        }
        let pair = match Raw::deserialize(d)? {
            Raw::Pair(items) if items.len() == 2 => {
                let mut joints = items.into_iter().map(JointItem::joint);
                let mut next = || joints.next().unwrap_or_else(|| Err("two joints".into()));
                let a = next().map_err(serde::de::Error::custom)?;
                let b = next().map_err(serde::de::Error::custom)?;
                Ok(Self(a, b))
            }
            Raw::Pair(items) => Err(format!(
                "needs exactly two joints such as [1, 2], got {} items",
                items.len()
            )),
            Raw::Text(t) => t.parse(),
            Raw::Other(_) => Err("needs two joints, such as [1, 2] or \"a1,a2\"".into()),
        };
        pair.map_err(serde::de::Error::custom)
    }
}

/// One value for every joint or one per joint (`1` or `1,0.5,2`); in a
/// config file a number or an array.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PerJoint(pub Vec<f64>);

impl PerJoint {
    /// The `joints` values: the single value repeated, or the list as given.
    ///
    /// # Errors
    /// A usage error naming `--name` when the count is neither 1 nor `joints`.
    pub(crate) fn values(&self, name: &str, joints: usize) -> anyhow::Result<Vec<f64>> {
        match self.0.len() {
            1 => Ok(vec![self.0[0]; joints]),
            n if n == joints => Ok(self.0.clone()),
            n => Err(usage(format!(
                "--{name} needs 1 or {joints} values (one per joint), got {n}"
            ))),
        }
    }
}

impl fmt::Display for PerJoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(f64::to_string).collect();
        f.write_str(&parts.join(","))
    }
}

impl FromStr for PerJoint {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        s.split(',')
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map(Self)
            .map_err(|_| format!("'{s}' is not a comma-separated list of numbers"))
    }
}

impl<'de> Deserialize<'de> for PerJoint {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            One(f64),
            Many(Vec<f64>),
            // The command line's form, `"1,0.5,2"`.
            Text(String),
            // Anything else, for a message saying what is expected.
            Other(serde::de::IgnoredAny),
        }
        match Raw::deserialize(d)? {
            Raw::One(v) => Ok(Self(vec![v])),
            Raw::Many(v) => Ok(Self(v)),
            Raw::Text(t) => t.parse().map_err(serde::de::Error::custom),
            Raw::Other(_) => Err(serde::de::Error::custom(
                "needs a number or one number per joint, such as 1 or [1, 0.5, 2]",
            )),
        }
    }
}

/// `--init aK=VALUE`: [`parse_joint_value`] for the initial angles.
///
/// # Errors
/// As [`parse_joint_value`].
pub(crate) fn parse_init(text: &str, example: &str) -> anyhow::Result<(usize, f64)> {
    parse_joint_value("--init", text, example)
}

/// Parses `aK=VALUE` (a constant expression, `pi` allowed) as given to
/// `flag` (`--init`, `--init-rate`); `example` shows the form in the
/// error message.
///
/// # Errors
/// A usage error naming `flag` for text of another form, a VALUE that is
/// not a constant or not finite.
pub(crate) fn parse_joint_value(
    flag: &str,
    text: &str,
    example: &str,
) -> anyhow::Result<(usize, f64)> {
    let bad = || {
        usage(format!(
            "{flag} '{text}' is not of the form aK=VALUE (e.g. {example})"
        ))
    };
    let (lhs, rhs) = text.split_once('=').ok_or_else(bad)?;
    let k: usize = lhs
        .trim()
        .strip_prefix('a')
        .and_then(|n| n.parse().ok())
        .ok_or_else(bad)?;
    let e = snakephase::expr::Expr::parse(rhs.trim(), &[]).map_err(|e| match e {
        snakephase::expr::ExprError::UnknownVariable { var, .. } => usage(format!(
            "{flag} '{text}': unknown variable '{var}': VALUE must be a constant (numbers, pi, arithmetic)"
        )),
        e => usage(format!("{flag} '{text}': {e}")),
    })?;
    let v = e.eval(|_| f64::NAN);
    if !v.is_finite() {
        return Err(usage(format!("{flag} '{text}' is not a finite number")));
    }
    Ok((k, v))
}

/// The initial angles of the passive joints (0-based, ascending) from
/// `--init aK=VALUE` texts; joints not named start at 0.
///
/// # Errors
/// A usage error for a malformed text, a joint the robot lacks, or a
/// commanded joint.
pub(crate) fn passive_inits(
    snake: &snakephase::model::Snake,
    passive: &[usize],
    texts: &[String],
    example: &str,
) -> anyhow::Result<Vec<f64>> {
    let mut out = vec![0.0; passive.len()];
    for t in texts {
        let (k, v) = parse_init(t, example)?;
        let joint = snake.joint(k).map_err(usage)?;
        let Some(pos) = passive.iter().position(|&p| p == joint.index()) else {
            return Err(usage(format!(
                "--init {joint}: the joint is commanded; its gait sets it"
            )));
        };
        out[pos] = v;
    }
    Ok(out)
}

/// `--frame link:K|com`, checked against the robot.
///
/// # Errors
/// A usage error for text that names no frame or a link beyond the robot.
pub(crate) fn frame(
    text: &str,
    snake: &snakephase::model::Snake,
) -> anyhow::Result<snakephase::sim::frame::BodyFrame> {
    text.parse::<snakephase::sim::frame::BodyFrame>()
        .and_then(|f| f.check(snake))
        .map_err(usage)
}

/// `v` if it is positive and finite, else a usage error naming `--name`.
pub(crate) fn positive(name: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(usage(format!(
            "--{name} must be a positive number, got {v}"
        )))
    }
}

/// `v` if it is finite and within `[lo, hi]`, else a usage error naming
/// `--name` and the range (the physically meaningful values of the option).
pub(crate) fn finite_in(name: &str, v: f64, lo: f64, hi: f64) -> anyhow::Result<f64> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        let n = snakephase::export::message_number;
        Err(usage(format!(
            "--{name} must be a finite number in [{}, {}], got {}",
            n(lo),
            n(hi),
            n(v)
        )))
    }
}

/// `n` if it is within `[lo, hi]`, else a usage error naming `--name`:
/// counts (grid points, levels, sweep points, steps) that bound the work.
pub(crate) fn count_in<N>(name: &str, n: N, lo: N, hi: N) -> anyhow::Result<N>
where
    N: PartialOrd + fmt::Display + Copy,
{
    if n >= lo && n <= hi {
        Ok(n)
    } else {
        Err(usage(format!("--{name} must be in {lo}..={hi}, got {n}")))
    }
}

/// The most contour levels a field figure draws (`--contours`).
pub(crate) const MAX_CONTOURS: usize = 1000;

/// The most gait cycles a per-cycle summary covers (`--t-end` / `--period`).
pub(crate) const MAX_CYCLES: f64 = 1e6;

/// Checks a per-cycle summary's `period` (s) against the run's `t_end` (s):
/// a positive, normal period giving at most [`MAX_CYCLES`] cycles.
pub(crate) fn cycles_bound(t_end: f64, period: f64) -> anyhow::Result<f64> {
    let period = positive("period", period)?;
    let cycles = t_end / period;
    if period.is_normal() && cycles.is_finite() && cycles <= MAX_CYCLES {
        Ok(period)
    } else {
        Err(usage(format!(
            "--period {period} s gives {cycles:.3e} cycles over --t-end {t_end} s; \
             at most {MAX_CYCLES:.0e} are summarised"
        )))
    }
}

/// A memory budget in MiB (`--memory-budget-mib`) as bytes, refusing 0 and
/// values whose byte count overflows.
pub(crate) fn budget_bytes(name: &str, mib: u64) -> anyhow::Result<u64> {
    match mib.checked_mul(1 << 20) {
        Some(b) if mib > 0 => Ok(b),
        _ => Err(usage(format!(
            "--{name} must be in 1..={}, got {mib}",
            u64::MAX >> 20
        ))),
    }
}

/// `Ok` when `bytes` (an estimate of what `what` needs) fits in the memory
/// available now, else a usage error saying how much it needs.
pub(crate) fn fits_in_memory(what: &str, bytes: u64) -> anyhow::Result<()> {
    snakephase::export::check_memory(what, bytes).map_err(usage)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_pair_takes_numbers_and_names() {
        let want = JointPair(Joint::new(1).unwrap(), Joint::new(2).unwrap());
        for text in ["1,2", "a1,a2", " a1 , 2 "] {
            assert_eq!(text.parse::<JointPair>().unwrap(), want, "{text}");
        }
        for bad in ["1", "1,2,3", "x,2", "a0,1", "1,b2", ""] {
            assert!(bad.parse::<JointPair>().is_err(), "{bad}");
        }
    }

    #[test]
    fn joint_pair_from_toml_array_or_text() {
        #[derive(Deserialize)]
        struct T {
            c: JointPair,
        }
        let want = JointPair(Joint::new(1).unwrap(), Joint::new(3).unwrap());
        for text in ["c = [1, 3]", "c = [\"a1\", \"a3\"]", "c = \"1,a3\""] {
            let t: T = toml::from_str(text).unwrap();
            assert_eq!(t.c, want, "{text}");
        }
        for bad in [
            "c = [1]",
            "c = [1, 2, 3]",
            "c = [1, 2, \"x\", [3]]",
            "c = [1, [2]]",
        ] {
            assert!(toml::from_str::<T>(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn per_joint_broadcasts_one_value() {
        let one: PerJoint = "2".parse().unwrap();
        assert_eq!(one.values("spring", 3).unwrap(), vec![2.0; 3]);
        let three: PerJoint = "1, 0,0.5".parse().unwrap();
        assert_eq!(three.values("spring", 3).unwrap(), vec![1.0, 0.0, 0.5]);
        assert!(three.values("spring", 2).is_err());
        assert!("1,x".parse::<PerJoint>().is_err());
    }

    #[test]
    fn init_is_joint_and_constant() {
        let (k, v) = parse_init("a3 = pi/2", "a3=2.8").unwrap();
        assert_eq!(k, 3);
        assert!((v - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        for bad in ["a3", "3=1", "a3=t", "a3=log(-1)", "ax=1"] {
            assert!(parse_init(bad, "a3=2.8").is_err(), "{bad}");
        }
    }

    #[test]
    fn range_and_count_validators() {
        assert_eq!(finite_in("x", 1.5, 0.0, 2.0).unwrap(), 1.5);
        for bad in [f64::NAN, f64::INFINITY, -1.0, 3.0, 1e308] {
            assert!(finite_in("x", bad, 0.0, 2.0).is_err(), "{bad}");
        }
        assert_eq!(count_in("contours", 10, 0, MAX_CONTOURS).unwrap(), 10);
        assert!(count_in("contours", 100_000, 0, MAX_CONTOURS).is_err());
        assert!(cycles_bound(1.0, 1e-320).is_err());
        assert!(cycles_bound(1.0, 1e-9).is_err());
        assert!(cycles_bound(1.0, f64::NAN).is_err());
        assert!(cycles_bound(40.0, 2.0 * std::f64::consts::PI).is_ok());
        assert!(budget_bytes("memory-budget-mib", 17_592_186_044_416).is_err());
        assert!(budget_bytes("memory-budget-mib", 0).is_err());
        assert_eq!(budget_bytes("m", 2).unwrap(), 2 << 20);
        assert!(fits_in_memory("a test", u64::MAX).is_err());
        assert!(fits_in_memory("a test", 1024).is_ok());
    }

    proptest::proptest! {
        #[test]
        fn value_parsers_never_panic(text in "\\PC{0,40}", v in proptest::num::f64::ANY, lo in -1e3f64..0.0, hi in 0.0f64..1e3) {
            let _ = text.parse::<JointPair>();
            let _ = text.parse::<PerJoint>();
            let _ = parse_init(&text, "a1=0");
            let _ = positive("x", v);
            if let Ok(w) = finite_in("x", v, lo, hi) {
                proptest::prop_assert!(w.is_finite() && w >= lo && w <= hi);
            }
            if let Ok(p) = cycles_bound(hi.max(1e-3), v) {
                proptest::prop_assert!(p > 0.0 && hi.max(1e-3) / p <= MAX_CYCLES);
            }
        }

        #[test]
        fn per_joint_round_trips(v in proptest::collection::vec(-1e6f64..1e6, 1..8)) {
            let p = PerJoint(v.clone());
            let back: PerJoint = p.to_string().parse().map_err(proptest::test_runner::TestCaseError::fail)?;
            proptest::prop_assert_eq!(back.0, v);
        }
    }
}
