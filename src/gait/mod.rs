//! Joint input trajectories (gaits) and feedback laws.
//!
//! Owns the [`JointInput`] trait (an angle with exact first and second time
//! derivatives, what both simulators consume), the open-loop inputs
//! ([`Sinusoid`], [`ExprInput`] from a typed expression, [`Piecewise`]
//! segments stitched smoothly as in Fig 24), the [`FeedbackLaw`] trait for
//! commanded joints driven from the state (eq 14, [`shaping`]), and the
//! parsing of `a1=0.3*cos(t)+0.4` gait specifications.

pub mod shaping;
pub mod stabilizing;

use std::sync::Arc;

use thiserror::Error;

use crate::expr::{ExprError, TimeExpr};

/// Errors of gait specifications.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GaitError {
    /// The expression did not parse or used a variable other than `t`.
    #[error(transparent)]
    Expr(#[from] ExprError),
    /// The text is not of the form `aK=EXPR`.
    #[error("gait '{0}' is not of the form aK=EXPR (e.g. a1=0.3*cos(t)+0.4)")]
    Form(String),
    /// The expression, or one of its derivatives, is not finite somewhere on
    /// the checked interval.
    #[error("gait '{text}' is not finite at t = {t_secs} s ({what})")]
    NotFinite {
        /// The expression as typed.
        text: String,
        /// First time where it fails.
        t_secs: f64,
        /// "value", "rate" or "acceleration".
        what: &'static str,
    },
    /// A parameter of an input (amplitude, frequency, transition width…) is
    /// not finite or out of range.
    #[error("invalid gait parameter: {0}")]
    Parameter(String),
}

/// One sample of a joint trajectory: angle (rad), rate (rad/s) and
/// acceleration (rad/s²), all exact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointSample {
    /// α (rad).
    pub angle_rad: f64,
    /// α̇ (rad/s).
    pub rate: f64,
    /// α̈ (rad/s²).
    pub accel: f64,
}

/// An open-loop joint trajectory α(t) with exact derivatives.
pub trait JointInput: Send + Sync + std::fmt::Debug {
    /// The angle, rate and acceleration at time `t_secs`.
    fn at(&self, t_secs: f64) -> JointSample;

    /// The angle (rad) and rate (rad/s) only, for first-order models; an
    /// input may skip computing the acceleration.
    fn angle_rate(&self, t_secs: f64) -> (f64, f64) {
        let s = self.at(t_secs);
        (s.angle_rad, s.rate)
    }
}

/// A commanded joint's angle given by a law of time and the current joint
/// angles (state feedback, e.g. the shaping controller of eq 14).
///
/// The kinematic simulator integrates such a joint as a state and obtains
/// its rate by differentiating the law along the trajectory:
/// α̇_c = ∂L/∂t + Σ_k ∂L/∂α_k · α̇_k, solved together with the constraint
/// Jacobian (the passive rates depend on α̇_c in turn).
pub trait FeedbackLaw: Send + Sync + std::fmt::Debug {
    /// L(t, b): returns (value in rad, ∂L/∂t in rad/s) and writes ∂L/∂α_k
    /// into `grad` (length m − 1, 0-based joint index).
    fn eval(&self, t_secs: f64, b_rad: &[f64], grad: &mut [f64]) -> (f64, f64);
}

/// α(t) = offset + amplitude·cos(ω t + φ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Offset (rad).
    pub offset: f64,
    /// Amplitude (rad).
    pub amplitude: f64,
    /// Angular frequency ω (rad/s).
    pub omega: f64,
    /// Phase φ (rad).
    pub phase: f64,
}

impl JointInput for Sinusoid {
    fn at(&self, t_secs: f64) -> JointSample {
        let (s, c) = (self.omega * t_secs + self.phase).sin_cos();
        let w = self.omega;
        JointSample {
            angle_rad: self.offset + self.amplitude * c,
            rate: -self.amplitude * w * s,
            accel: -self.amplitude * w * w * c,
        }
    }
}

/// A joint trajectory typed by the user as an expression of `t` (seconds),
/// with `pi`; its rate and acceleration are exact, evaluated with the value
/// in one pass (forward mode, [`crate::expr::Jet`]).
#[derive(Clone, Debug)]
pub struct ExprInput {
    expr: TimeExpr,
}

impl ExprInput {
    /// Parses an expression of `t`.
    ///
    /// # Errors
    /// [`GaitError::Expr`] when it does not parse, names another variable,
    /// or exceeds the expression bounds.
    pub fn parse(text: &str) -> Result<Self, GaitError> {
        let expr = TimeExpr::parse(text, "t")?;
        Ok(Self { expr })
    }

    /// The text as typed.
    #[must_use]
    pub fn text(&self) -> &str {
        self.expr.text()
    }

    /// Checks that value, rate and acceleration are finite at `samples`
    /// evenly spaced times over [t0, t1] (both ends included).
    ///
    /// # Errors
    /// [`GaitError::NotFinite`] with the first failing time.
    pub fn check_finite(
        &self,
        t0_secs: f64,
        t1_secs: f64,
        samples: usize,
    ) -> Result<(), GaitError> {
        let n = samples.max(2);
        for k in 0..n {
            let t = t0_secs + (t1_secs - t0_secs) * k as f64 / (n - 1) as f64;
            let s = self.at(t);
            let bad = if !s.angle_rad.is_finite() {
                Some("value")
            } else if !s.rate.is_finite() {
                Some("rate")
            } else if !s.accel.is_finite() {
                Some("acceleration")
            } else {
                None
            };
            if let Some(what) = bad {
                return Err(GaitError::NotFinite {
                    text: self.text().to_string(),
                    t_secs: t,
                    what,
                });
            }
        }
        Ok(())
    }
}

impl JointInput for ExprInput {
    fn at(&self, t_secs: f64) -> JointSample {
        let j = self.expr.eval(t_secs);
        JointSample {
            angle_rad: j.v,
            rate: j.d1,
            accel: j.d2,
        }
    }
}

/// Segments of joint inputs, each active from its start time, stitched by
/// C² transitions: around each boundary t_k the output blends the previous
/// and next segment with the quintic smoothstep s(u) = 6u⁵ − 15u⁴ + 10u³,
/// u = (t − t_k + w/2)/w, over a window of width w (Fig 24 changes the gait
/// offset in segments).
#[derive(Clone, Debug)]
pub struct Piecewise {
    starts: Vec<f64>,
    inputs: Vec<Arc<dyn JointInput>>,
    width_secs: f64,
}

impl Piecewise {
    /// Segments `(start time, input)` in increasing start order (the first
    /// segment also covers earlier times), joined over `width_secs`.
    ///
    /// # Errors
    /// [`GaitError::Parameter`] when there are no segments, the starts are
    /// not finite and strictly increasing with gaps of at least `width_secs`,
    /// or the width is not positive.
    pub fn new(
        segments: Vec<(f64, Arc<dyn JointInput>)>,
        width_secs: f64,
    ) -> Result<Self, GaitError> {
        if segments.is_empty() {
            return Err(GaitError::Parameter(
                "piecewise gait needs a segment".into(),
            ));
        }
        if !(width_secs.is_finite() && width_secs > 0.0) {
            return Err(GaitError::Parameter(format!(
                "transition width must be positive, got {width_secs}"
            )));
        }
        let (starts, inputs): (Vec<f64>, Vec<_>) = segments.into_iter().unzip();
        if starts.iter().any(|t| !t.is_finite())
            || starts.windows(2).any(|w| w[1] - w[0] < width_secs)
        {
            return Err(GaitError::Parameter(format!(
                "segment starts must increase by at least the transition width {width_secs} s"
            )));
        }
        Ok(Self {
            starts,
            inputs,
            width_secs,
        })
    }
}

/// Quintic smoothstep and its first two derivatives in u.
fn smoothstep(u: f64) -> (f64, f64, f64) {
    if u <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if u >= 1.0 {
        (1.0, 0.0, 0.0)
    } else {
        let u2 = u * u;
        (
            u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
            30.0 * u2 * (1.0 - u) * (1.0 - u),
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
        )
    }
}

impl JointInput for Piecewise {
    fn at(&self, t_secs: f64) -> JointSample {
        let w = self.width_secs;
        // Boundaries are starts[1..]; the first segment also covers t < starts[0].
        let k = self.starts.partition_point(|&s| s - 0.5 * w <= t_secs);
        if k <= 1 {
            return self.inputs[0].at(t_secs);
        }
        let cur = k - 1;
        let tk = self.starts[cur];
        let u = (t_secs - tk + 0.5 * w) / w;
        if u >= 1.0 {
            return self.inputs[cur].at(t_secs);
        }
        let (s, ds, dds) = smoothstep(u);
        let (ds, dds) = (ds / w, dds / (w * w));
        let a = self.inputs[cur - 1].at(t_secs);
        let b = self.inputs[cur].at(t_secs);
        let d = |x: f64, y: f64| y - x;
        JointSample {
            angle_rad: a.angle_rad + s * d(a.angle_rad, b.angle_rad),
            rate: a.rate + s * d(a.rate, b.rate) + ds * d(a.angle_rad, b.angle_rad),
            accel: a.accel
                + s * d(a.accel, b.accel)
                + 2.0 * ds * d(a.rate, b.rate)
                + dds * d(a.angle_rad, b.angle_rad),
        }
    }
}

/// A gait specification `aK=EXPR`: 1-based joint number and its input.
#[derive(Clone, Debug)]
pub struct GaitSpec {
    /// 1-based joint number K.
    pub joint: usize,
    /// The parsed input.
    pub input: ExprInput,
}

/// Parses `aK=EXPR` (spaces allowed around `=`), e.g. `a1=0.3*cos(t)+0.4`.
///
/// # Errors
/// [`GaitError::Form`] for a malformed left-hand side, [`GaitError::Expr`]
/// for an expression that does not parse.
pub fn parse_gait(text: &str) -> Result<GaitSpec, GaitError> {
    let (lhs, rhs) = text
        .split_once('=')
        .ok_or_else(|| GaitError::Form(text.to_string()))?;
    let lhs = lhs.trim();
    let joint: usize = lhs
        .strip_prefix('a')
        .filter(|n| !n.is_empty() && n.bytes().all(|c| c.is_ascii_digit()))
        .and_then(|n| n.parse().ok())
        .filter(|&n| n >= 1)
        .ok_or_else(|| GaitError::Form(text.to_string()))?;
    let input = ExprInput::parse(rhs.trim())?;
    Ok(GaitSpec { joint, input })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_matches_expression_exactly() {
        let s = Sinusoid {
            offset: 0.4,
            amplitude: 0.3,
            omega: 1.0,
            phase: 0.0,
        };
        let g = parse_gait("a1 = 0.3*cos(t)+0.4").unwrap();
        assert_eq!(g.joint, 1);
        for k in 0..50 {
            let t = 0.37 * k as f64;
            let (a, b) = (s.at(t), g.input.at(t));
            assert!((a.angle_rad - b.angle_rad).abs() < 1e-14);
            assert!((a.rate - b.rate).abs() < 1e-14);
            assert!((a.accel - b.accel).abs() < 1e-14);
        }
    }

    #[test]
    fn gait_form_errors() {
        assert!(matches!(parse_gait("0.3*cos(t)"), Err(GaitError::Form(_))));
        assert!(matches!(parse_gait("b1=t"), Err(GaitError::Form(_))));
        assert!(matches!(parse_gait("a0=t"), Err(GaitError::Form(_))));
        assert!(matches!(parse_gait("a+1=t"), Err(GaitError::Form(_))));
        assert!(matches!(parse_gait("a1=cos(x)"), Err(GaitError::Expr(_))));
        let g = parse_gait("a2=1/(t-1)").unwrap();
        assert!(matches!(
            g.input.check_finite(0.0, 2.0, 3),
            Err(GaitError::NotFinite { .. })
        ));
        let g = parse_gait("a2=log(t)").unwrap();
        assert!(g.input.check_finite(0.0, 2.0, 11).is_err());
    }

    #[test]
    fn piecewise_is_c2_and_matches_segments() {
        let seg = |offset: f64| -> Arc<dyn JointInput> {
            Arc::new(Sinusoid {
                offset,
                amplitude: 0.3,
                omega: 1.0,
                phase: 0.0,
            })
        };
        let p = Piecewise::new(
            vec![(0.0, seg(0.0)), (10.0, seg(0.5)), (20.0, seg(-0.2))],
            2.0,
        )
        .unwrap();
        assert_eq!(p.at(5.0), seg(0.0).at(5.0));
        assert_eq!(p.at(-3.0), seg(0.0).at(-3.0));
        assert_eq!(p.at(15.0), seg(0.5).at(15.0));
        assert_eq!(p.at(25.0), seg(-0.2).at(25.0));
        // Derivatives agree with central differences of the value and rate
        // inside a window (h = 1e-5: truncation ~1e-10, rounding ~1e-11).
        for &t in &[9.3, 10.0, 10.6, 19.5, 20.9] {
            let h = 1e-5;
            let (a, b, c) = (p.at(t - h), p.at(t), p.at(t + h));
            assert!(
                ((c.angle_rad - a.angle_rad) / (2.0 * h) - b.rate).abs() < 1e-8,
                "t={t}"
            );
            assert!(
                ((c.rate - a.rate) / (2.0 * h) - b.accel).abs() < 1e-8,
                "t={t}"
            );
        }
        // Continuity of value, rate and acceleration at the window edges.
        for &t in &[9.0, 11.0, 19.0, 21.0] {
            let (a, b) = (p.at(t - 1e-9), p.at(t + 1e-9));
            assert!((a.angle_rad - b.angle_rad).abs() < 1e-8);
            assert!((a.rate - b.rate).abs() < 1e-8);
            assert!((a.accel - b.accel).abs() < 1e-6);
        }
        assert!(Piecewise::new(vec![(0.0, seg(0.0)), (1.0, seg(0.0))], 2.0).is_err());
    }
}
