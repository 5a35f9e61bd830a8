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
pub fn with_default(text: &str, value: impl fmt::Display) -> String {
    format!("{text} [default: {value}]")
}

/// `--precision` of GPU field passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PrecisionArg {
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
pub enum BackendArg {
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
pub struct JointPair(pub Joint, pub Joint);

impl JointPair {
    /// The 1-based joint numbers.
    pub fn numbers(self) -> (usize, usize) {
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
            Pair([JointItem; 2]),
            Text(String),
        }
        let pair = match Raw::deserialize(d)? {
            Raw::Pair([a, b]) => Ok(Self(
                a.joint().map_err(serde::de::Error::custom)?,
                b.joint().map_err(serde::de::Error::custom)?,
            )),
            Raw::Text(t) => t.parse(),
        };
        pair.map_err(serde::de::Error::custom)
    }
}

/// One value for every joint or one per joint (`1` or `1,0.5,2`); in a
/// config file a number or an array.
#[derive(Debug, Clone, PartialEq)]
pub struct PerJoint(pub Vec<f64>);

impl PerJoint {
    /// The `joints` values: the single value repeated, or the list as given.
    ///
    /// # Errors
    /// A usage error naming `--name` when the count is neither 1 nor `joints`.
    pub fn values(&self, name: &str, joints: usize) -> anyhow::Result<Vec<f64>> {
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
        }
        Ok(match Raw::deserialize(d)? {
            Raw::One(v) => Self(vec![v]),
            Raw::Many(v) => Self(v),
        })
    }
}

/// Parses `aK=VALUE` (a constant expression, `pi` allowed) as given to
/// `--init`; `example` shows the form in the error message.
pub fn parse_init(text: &str, example: &str) -> anyhow::Result<(usize, f64)> {
    let bad = || {
        usage(format!(
            "--init '{text}' is not of the form aK=VALUE (e.g. {example})"
        ))
    };
    let (lhs, rhs) = text.split_once('=').ok_or_else(bad)?;
    let k: usize = lhs
        .trim()
        .strip_prefix('a')
        .and_then(|n| n.parse().ok())
        .ok_or_else(bad)?;
    let e = snakephase::expr::Expr::parse(rhs.trim(), &[]).map_err(usage)?;
    let v = e.eval(|_| f64::NAN);
    if !v.is_finite() {
        return Err(usage(format!("--init '{text}' is not a finite number")));
    }
    Ok((k, v))
}

/// `v` if it is positive and finite, else a usage error naming `--name`.
pub fn positive(name: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(usage(format!(
            "--{name} must be a positive number, got {v}"
        )))
    }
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
        assert!(toml::from_str::<T>("c = [1]").is_err());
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
}
