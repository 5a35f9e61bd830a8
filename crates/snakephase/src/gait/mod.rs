//! Joint input trajectories (gaits) and feedback laws.
//!
//! Owns the [`JointInput`] trait (an angle with exact first and second time
//! derivatives, what both simulators consume), the open-loop inputs
//! ([`Sinusoid`], [`ExprInput`] from a typed expression, [`Piecewise`]
//! segments stitched smoothly as in Fig 24), the [`FeedbackLaw`] trait for
//! commanded joints driven from the state (eq 14, [`shaping`]), and the one
//! parser of `a1=0.3*cos(t)+0.4` gait specifications ([`parse_gaits`]) that
//! every command taking gaits uses.
//!
//! A commanded joint is a physical joint: its angle cannot jump. Functions
//! whose value jumps ([`JUMPING_FUNCTIONS`]: `signum`, `floor`, …) are
//! refused when a gait is parsed, since their jets carry a zero rate and the
//! simulated robot would not see the jump at all. Functions with a kink
//! ([`KINKED_FUNCTIONS`]: `abs`, `min`, `max`) keep the angle continuous but
//! make the rate jump. The kinematic model is first order (ξ = −A(b) ḃ_c,
//! eq 4): a rate jump makes the body velocity jump and leaves every position
//! continuous, so it accepts kinks ([`Smoothness::Continuous`]). The dynamic
//! model is driven by the commanded joint's acceleration (§4), which at a
//! kink is an impulse that the jet (zero on either side) drops, so it
//! refuses them ([`Smoothness::ContinuousRate`]). Whatever the functions,
//! [`ExprInput::check_run`] also checks numerically, along the whole run,
//! that the angle (and for the dynamic model the rate) does not jump: at a
//! pole (`tan`, `1/(t-1)`) or a branch cut (`atan2`).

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
    /// The expression applies a function whose value jumps.
    #[error(
        "gait '{text}' uses {function}, whose value jumps: a commanded joint's angle cannot jump \
         (its jet has zero rate, so the robot would not feel the jump); write a smooth gait, \
         e.g. tanh(10*sin(t)) for a rounded step"
    )]
    Jumps {
        /// The expression as typed.
        text: String,
        /// The function.
        function: String,
    },
    /// The expression applies a function with a kink where a continuous
    /// rate is needed.
    #[error(
        "gait '{text}' uses {function}, whose rate jumps at a kink: the dynamic model needs a \
         continuous joint rate (at a kink the commanded acceleration is an impulse); write a \
         smooth gait, e.g. sqrt(x^2+0.01) for a rounded abs(x)"
    )]
    Kinked {
        /// The expression as typed.
        text: String,
        /// The function.
        function: String,
    },
    /// The value (or the rate, where it must be continuous) jumps along the
    /// checked interval although every function is smooth: a pole or a
    /// branch cut.
    #[error("gait '{text}' {what} jumps by {jump:.3e} at t = {t_secs:.6} s: a commanded joint's {what} cannot jump")]
    Discontinuous {
        /// The expression as typed.
        text: String,
        /// Where (s), to within the last halved sample interval.
        t_secs: f64,
        /// "angle" or "rate".
        what: &'static str,
        /// The size of the jump (rad or rad/s).
        jump: f64,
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

/// Functions whose value jumps (piecewise constant, or `fract`'s saw
/// tooth): refused in every gait.
pub const JUMPING_FUNCTIONS: [&str; 6] = ["signum", "floor", "round", "ceil", "trunc", "fract"];

/// Continuous functions whose derivative jumps where the argument crosses
/// 0 (`abs`) or the two arguments cross (`min`, `max`): refused where the
/// rate must be continuous.
pub const KINKED_FUNCTIONS: [&str; 3] = ["abs", "min", "max"];

/// How smooth a commanded joint's input must be for a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Smoothness {
    /// A continuous angle; the rate may jump at a kink (the kinematic model
    /// and the gait loops drawn over a field).
    Continuous,
    /// A continuous angle and rate (the dynamic model).
    ContinuousRate,
}

/// Relative size below which a mismatch between an interval's change of
/// angle and the change its rates account for counts as rounding.
const ANGLE_JUMP_TOL: f64 = 1e-9;
/// The same for the rate and the accelerations (looser: the trapezoid rule
/// is only O(h³), and a rate jump below 1e-6 rad/s is no impulse worth
/// the name).
const RATE_JUMP_TOL: f64 = 1e-6;
/// Most halvings of one sample interval while looking for a jump.
const JUMP_DEPTH: usize = 40;
/// Most evaluations of one continuity check (a gait that needs more varies
/// faster than any run could resolve).
const JUMP_BUDGET: usize = 1 << 22;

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
    /// or exceeds the expression bounds; [`GaitError::Jumps`] when it
    /// applies one of the [`JUMPING_FUNCTIONS`].
    pub fn parse(text: &str) -> Result<Self, GaitError> {
        let expr = TimeExpr::parse(text, "t")?;
        let input = Self { expr };
        if let Some(f) = input.uses(&JUMPING_FUNCTIONS) {
            return Err(GaitError::Jumps {
                text: text.to_string(),
                function: f,
            });
        }
        Ok(input)
    }

    /// The first function of `names` the expression applies.
    fn uses(&self, names: &[&str]) -> Option<String> {
        self.expr
            .functions()
            .into_iter()
            .find(|f| names.contains(&f.as_str()))
    }

    /// Checks that the expression is as smooth as `needs` by its functions.
    ///
    /// # Errors
    /// [`GaitError::Kinked`] when a continuous rate is needed and it
    /// applies one of the [`KINKED_FUNCTIONS`].
    pub(crate) fn require(&self, needs: Smoothness) -> Result<(), GaitError> {
        match (needs, self.uses(&KINKED_FUNCTIONS)) {
            (Smoothness::ContinuousRate, Some(f)) => Err(GaitError::Kinked {
                text: self.text().to_string(),
                function: f,
            }),
            _ => Ok(()),
        }
    }

    /// Checks a run over [t0, t1]: the functions (`Self::require`),
    /// finite values at `samples` evenly spaced times
    /// (`Self::check_finite`), and no jump of the angle (nor of the rate,
    /// for [`Smoothness::ContinuousRate`]) anywhere in between.
    ///
    /// A jump is found by comparing, on each sample interval [a, b] of
    /// width h, the change of the angle with the change its rates and
    /// accelerations account for (Hermite's rule,
    /// Δα − h(α̇_a + α̇_b)/2 + h²(α̈_b − α̈_a)/12, which is O(h⁵) for a smooth
    /// angle; the trapezoid rule of the accelerations for the rate). An
    /// interval whose mismatch is above rounding is halved, up to
    /// 40 times: for a smooth gait the mismatch falls with h,
    /// across a jump it stays the size of the jump.
    ///
    /// # Errors
    /// [`GaitError::Kinked`], [`GaitError::NotFinite`],
    /// [`GaitError::Discontinuous`] with the time of the jump.
    pub fn check_run(
        &self,
        t0_secs: f64,
        t1_secs: f64,
        samples: usize,
        needs: Smoothness,
    ) -> Result<(), GaitError> {
        self.require(needs)?;
        // Each sample is evaluated once: the finiteness check and both
        // intervals it ends read the same values.
        let points = self.samples(t0_secs, t1_secs, samples);
        self.check_finite_points(&points)?;
        let mut budget = JUMP_BUDGET;
        let mut todo = Vec::new();
        for w in points.windows(2) {
            self.check_interval(w[0], w[1], needs, &mut budget, &mut todo)?;
        }
        Ok(())
    }

    /// Whether the interval [a, b] with these samples shows no jump, and
    /// whether its angle alone does (the rate is only checked for
    /// [`Smoothness::ContinuousRate`]).
    fn interval_ok(
        (a, sa): (f64, JointSample),
        (b, sb): (f64, JointSample),
        needs: Smoothness,
    ) -> (bool, bool) {
        let h = b - a;
        let value_gap = (sb.angle_rad - sa.angle_rad) - 0.5 * h * (sa.rate + sb.rate)
            + h * h / 12.0 * (sb.accel - sa.accel);
        let value_tol = ANGLE_JUMP_TOL * (1.0 + sa.angle_rad.abs() + sb.angle_rad.abs());
        let rate_gap = match needs {
            Smoothness::Continuous => 0.0,
            Smoothness::ContinuousRate => (sb.rate - sa.rate) - 0.5 * h * (sa.accel + sb.accel),
        };
        let rate_tol = RATE_JUMP_TOL * (1.0 + sa.rate.abs() + sb.rate.abs());
        let value_ok = value_gap.abs() <= value_tol;
        let rate_ok = rate_gap.abs() <= rate_tol;
        (value_ok && rate_ok, value_ok)
    }

    /// [`Self::check_run`]'s search for a jump on [a, b], given the samples
    /// at both ends; `todo` is the search's stack (empty between calls,
    /// kept so that its buffer is reused).
    fn check_interval(
        &self,
        a: (f64, JointSample),
        b: (f64, JointSample),
        needs: Smoothness,
        budget: &mut usize,
        todo: &mut Vec<(f64, JointSample, f64, JointSample, usize)>,
    ) -> Result<(), GaitError> {
        // Most intervals pass at once.
        if Self::interval_ok(a, b, needs).0 {
            return Ok(());
        }
        todo.clear();
        todo.push((a.0, a.1, b.0, b.1, 0usize));
        while let Some((a, sa, b, sb, depth)) = todo.pop() {
            let (ok, value_ok) = Self::interval_ok((a, sa), (b, sb), needs);
            if ok {
                continue;
            }
            let mid = 0.5 * (a + b);
            if depth >= JUMP_DEPTH || mid <= a || mid >= b {
                let (what, jump) = if value_ok {
                    ("rate", sb.rate - sa.rate)
                } else {
                    ("angle", sb.angle_rad - sa.angle_rad)
                };
                return Err(GaitError::Discontinuous {
                    text: self.text().to_string(),
                    t_secs: mid,
                    what,
                    jump,
                });
            }
            *budget = budget.saturating_sub(1);
            if *budget == 0 {
                return Err(GaitError::Parameter(format!(
                    "gait '{}' varies faster than its run can resolve near t = {mid:.6} s",
                    self.text()
                )));
            }
            let sm = self.at(mid);
            if !(sm.angle_rad.is_finite() && sm.rate.is_finite() && sm.accel.is_finite()) {
                return Err(GaitError::NotFinite {
                    text: self.text().to_string(),
                    t_secs: mid,
                    what: if sm.angle_rad.is_finite() {
                        "rate or acceleration"
                    } else {
                        "value"
                    },
                });
            }
            todo.push((a, sa, mid, sm, depth + 1));
            todo.push((mid, sm, b, sb, depth + 1));
        }
        Ok(())
    }

    /// The text as typed.
    #[must_use]
    pub(crate) fn text(&self) -> &str {
        self.expr.text()
    }

    /// Checks that value, rate and acceleration are finite at `samples`
    /// evenly spaced times over [t0, t1] (both ends included).
    ///
    /// # Errors
    /// [`GaitError::NotFinite`] with the first failing time.
    #[cfg(test)]
    pub(crate) fn check_finite(
        &self,
        t0_secs: f64,
        t1_secs: f64,
        samples: usize,
    ) -> Result<(), GaitError> {
        self.check_finite_points(&self.samples(t0_secs, t1_secs, samples))
    }

    /// The input at `samples` (at least 2) evenly spaced times over
    /// [t0, t1], both ends included, with the times.
    fn samples(&self, t0_secs: f64, t1_secs: f64, samples: usize) -> Vec<(f64, JointSample)> {
        let n = samples.max(2);
        let times: Vec<f64> = (0..n)
            .map(|k| t0_secs + (t1_secs - t0_secs) * k as f64 / (n - 1) as f64)
            .collect();
        // All at once: the same values as one `at` per time, faster.
        let mut jets = Vec::with_capacity(n);
        self.expr.eval_many(&times, &mut jets);
        times
            .into_iter()
            .zip(jets)
            .map(|(t, j)| {
                let s = JointSample {
                    angle_rad: j.v,
                    rate: j.d1,
                    accel: j.d2,
                };
                (t, s)
            })
            .collect()
    }

    /// The finiteness check of `check_run` on samples already evaluated, in time order.
    fn check_finite_points(&self, points: &[(f64, JointSample)]) -> Result<(), GaitError> {
        for &(t, s) in points {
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
    /// The specification as typed (`aK=EXPR`, trimmed).
    pub text: String,
}

/// Parses gait arguments, the one gait syntax of every command: each
/// argument holds one `aK=EXPR` or several separated by `;`
/// (`a2=0.7*cos(t);a3=0.5*sin(t)`), taken in order; empty pieces (a
/// trailing `;`) are skipped.
///
/// # Errors
/// As [`parse_gait`], for the first bad piece; [`GaitError::Form`] for an
/// argument with no gait at all.
pub fn parse_gaits<S: AsRef<str>>(args: &[S]) -> Result<Vec<GaitSpec>, GaitError> {
    let mut out = Vec::new();
    for arg in args {
        let arg = arg.as_ref();
        let before = out.len();
        for piece in arg.split(';').map(str::trim).filter(|p| !p.is_empty()) {
            out.push(parse_gait(piece)?);
        }
        if out.len() == before {
            return Err(GaitError::Form(arg.to_string()));
        }
    }
    Ok(out)
}

/// Parses one `aK=EXPR` (spaces allowed around `=`), e.g.
/// `a1=0.3*cos(t)+0.4`.
///
/// # Errors
/// [`GaitError::Form`] for a malformed left-hand side or a `;` (use
/// [`parse_gaits`] for several gaits), [`GaitError::Expr`] for an
/// expression that does not parse, [`GaitError::Jumps`] for one whose
/// value jumps.
pub fn parse_gait(text: &str) -> Result<GaitSpec, GaitError> {
    if text.contains(';') {
        return Err(GaitError::Form(text.to_string()));
    }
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
    Ok(GaitSpec {
        joint,
        input,
        text: text.trim().to_string(),
    })
}

/// The period 2π/ω of a gait that is one sinusoid o + a·cos(ωt + φ)
/// (a ≠ 0), found from its own samples: on such a gait α̈ = −ω²(α − o)
/// exactly, so a straight-line fit of α̈ against α over 64 times in
/// [0, 20] s has slope −ω² and no residual. `None` for any other gait.
#[must_use]
pub fn sinusoid_period(input: &dyn JointInput) -> Option<f64> {
    let s: Vec<(f64, f64)> = (0..64)
        .map(|k| {
            let j = input.at(20.0 * f64::from(k) / 63.0 + 0.013);
            (j.angle_rad, j.accel)
        })
        .collect();
    let n = s.len() as f64;
    let (mx, my) = (
        s.iter().map(|p| p.0).sum::<f64>() / n,
        s.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = s.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = s.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if !(sxx.is_finite() && sxx > 1e-12 * n) {
        return None;
    }
    let slope = sxy / sxx;
    let scale = s.iter().map(|p| p.1.abs()).fold(0.0, f64::max).max(1e-12);
    let fits = s
        .iter()
        .all(|p| (p.1 - (my + slope * (p.0 - mx))).abs() <= 1e-7 * scale);
    (fits && slope < 0.0).then(|| std::f64::consts::TAU / (-slope).sqrt())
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
    fn several_gaits_in_one_argument() {
        let g = parse_gaits(&["a2=0.7+0.4*cos(t); a3=-0.7+0.5*cos(t)", "a1=pi;"]).unwrap();
        let joints: Vec<usize> = g.iter().map(|s| s.joint).collect();
        assert_eq!(joints, [2, 3, 1]);
        assert_eq!(g[1].text, "a3=-0.7+0.5*cos(t)");
        assert!(matches!(parse_gaits(&[" ; "]), Err(GaitError::Form(_))));
        assert!(matches!(parse_gait("a2=t;a3=t"), Err(GaitError::Form(_))));
    }

    #[test]
    fn functions_that_jump_are_refused_by_name() {
        for f in JUMPING_FUNCTIONS {
            let text = format!("a2=0.7+0.4*{f}(sin(t))");
            match parse_gait(&text) {
                Err(GaitError::Jumps { function, .. }) => assert_eq!(function, f),
                other => panic!("{text}: {other:?}"),
            }
        }
        // Kinks: accepted by the kinematic model, refused by the dynamic one.
        for text in ["0.4*abs(sin(t))", "min(cos(t), 0.5)", "max(cos(t), 0.5)"] {
            let g = ExprInput::parse(text).unwrap();
            assert!(g.require(Smoothness::Continuous).is_ok());
            assert!(matches!(
                g.require(Smoothness::ContinuousRate),
                Err(GaitError::Kinked { .. })
            ));
            assert!(
                g.check_run(0.0, 10.0, 257, Smoothness::Continuous).is_ok(),
                "{text}"
            );
        }
    }

    #[test]
    fn numeric_guard_finds_poles_branch_cuts_and_kinks() {
        // A pole between samples: tan jumps from +∞ to −∞ at π/2.
        let g = ExprInput::parse("0.1*tan(t)").unwrap();
        assert!(g.check_finite(0.0, 3.0, 1025).is_ok());
        match g.check_run(0.0, 3.0, 1025, Smoothness::Continuous) {
            Err(GaitError::Discontinuous { t_secs, what, .. }) => {
                assert_eq!(what, "angle");
                assert!(
                    (t_secs - std::f64::consts::FRAC_PI_2).abs() < 1e-6,
                    "{t_secs}"
                );
            }
            other => panic!("{other:?}"),
        }
        // atan2's branch cut: the angle jumps by 2π where cos t + 0.5 < 0 and sin t changes sign.
        let g = ExprInput::parse("0.2*atan2(sin(t), cos(t)+0.5)").unwrap();
        match g.check_run(0.0, 7.0, 1025, Smoothness::Continuous) {
            Err(GaitError::Discontinuous { t_secs, jump, .. }) => {
                assert!((t_secs - std::f64::consts::PI).abs() < 1e-6, "{t_secs}");
                assert!(
                    (jump.abs() - 0.4 * std::f64::consts::PI).abs() < 1e-6,
                    "{jump}"
                );
            }
            other => panic!("{other:?}"),
        }
        // A kink no function name shows: (t-1)^2 to the power 1/2 is |t-1|.
        let g = ExprInput::parse("((t-1.3)^2)^0.5").unwrap();
        assert!(g.check_run(0.0, 3.0, 1024, Smoothness::Continuous).is_ok());
        match g.check_run(0.0, 3.0, 1024, Smoothness::ContinuousRate) {
            Err(GaitError::Discontinuous {
                t_secs, what, jump, ..
            }) => {
                assert_eq!(what, "rate");
                assert!(
                    (t_secs - 1.3).abs() < 1e-6 && (jump - 2.0).abs() < 1e-6,
                    "{t_secs} {jump}"
                );
            }
            other => panic!("{other:?}"),
        }
        // Smooth gaits pass, fast ones and long series too.
        for text in [
            "0.7+0.4*cos(t)",
            "0.9599*cos(2*pi*0.8*t)",
            "0.3*sin(40*t)+tanh(10*sin(t))",
            "sqrt((t-1.3)^2+0.01)",
        ] {
            let g = ExprInput::parse(text).unwrap();
            assert!(
                g.check_run(0.0, 60.0, 4097, Smoothness::ContinuousRate)
                    .is_ok(),
                "{text}"
            );
        }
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
