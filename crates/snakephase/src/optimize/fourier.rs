//! The Fourier gait family: α(t) = a₀ + Σₙ₌₁..N (aₙ cos nωt + bₙ sin nωt),
//! period 2π/ω, with closed-form rate and acceleration.

use super::OptimizeError;
use crate::gait::{JointInput, JointSample};

/// Most harmonics a [`FourierGait`] may carry.
pub const MAX_HARMONICS: usize = 8;

/// Samples per period on which the bound |α(t)| ≤ B is checked.
pub const BOUND_SAMPLES: usize = 512;

/// A truncated Fourier series joint trajectory
/// α(t) = a₀ + Σₙ (aₙ cos nωt + bₙ sin nωt) (rad), ω in rad/s.
#[derive(Clone, Debug, PartialEq)]
pub struct FourierGait {
    /// Offset a₀ (rad).
    pub offset: f64,
    /// Cosine coefficients a₁ … a_N (rad).
    pub cos: Vec<f64>,
    /// Sine coefficients b₁ … b_N (rad).
    pub sin: Vec<f64>,
    /// Fundamental angular frequency ω (rad/s); 1 for the kinematic model.
    pub omega: f64,
}

impl FourierGait {
    /// A gait from its coefficients.
    ///
    /// # Errors
    /// [`OptimizeError::Harmonics`] for N = 0 or N > [`MAX_HARMONICS`],
    /// [`OptimizeError::Parameter`] for unequal lengths, a non-finite
    /// coefficient or a non-positive ω.
    pub fn new(
        offset: f64,
        cos: Vec<f64>,
        sin: Vec<f64>,
        omega: f64,
    ) -> Result<Self, OptimizeError> {
        check_harmonics(cos.len())?;
        if cos.len() != sin.len() {
            return Err(OptimizeError::Parameter(format!(
                "{} cosine and {} sine coefficients",
                cos.len(),
                sin.len()
            )));
        }
        if !(omega.is_finite() && omega > 0.0) {
            return Err(OptimizeError::Parameter(format!(
                "frequency must be positive, got {omega}"
            )));
        }
        if !offset.is_finite() || cos.iter().chain(&sin).any(|v| !v.is_finite()) {
            return Err(OptimizeError::Parameter(
                "coefficients must be finite".into(),
            ));
        }
        Ok(Self {
            offset,
            cos,
            sin,
            omega,
        })
    }

    /// The gait from a parameter slice (a₀, a₁ … a_N, b₁ … b_N), length 2N + 1.
    #[must_use]
    pub(crate) fn from_params(params: &[f64], omega: f64) -> Self {
        let n = params.len().saturating_sub(1) / 2;
        Self {
            offset: params.first().copied().unwrap_or(0.0),
            cos: params[1..=n].to_vec(),
            sin: params[1 + n..1 + 2 * n].to_vec(),
            omega,
        }
    }

    /// The parameters (a₀, a₁ … a_N, b₁ … b_N).
    #[must_use]
    pub fn params(&self) -> Vec<f64> {
        let mut p = Vec::with_capacity(1 + 2 * self.cos.len());
        p.push(self.offset);
        p.extend_from_slice(&self.cos);
        p.extend_from_slice(&self.sin);
        p
    }

    /// Number of harmonics N.
    #[must_use]
    pub(crate) fn harmonics(&self) -> usize {
        self.cos.len()
    }

    /// Period 2π/ω (s).
    #[must_use]
    pub fn period_secs(&self) -> f64 {
        std::f64::consts::TAU / self.omega
    }

    /// max |α(t)| over [`BOUND_SAMPLES`] evenly spaced times of one period (rad).
    #[must_use]
    pub(crate) fn max_abs(&self) -> f64 {
        let p = self.period_secs();
        (0..BOUND_SAMPLES)
            .map(|k| self.angle(p * k as f64 / BOUND_SAMPLES as f64).abs())
            .fold(0.0, f64::max)
    }

    /// Every coefficient multiplied by `factor`.
    #[must_use]
    pub(crate) fn scaled(&self, factor: f64) -> Self {
        Self {
            offset: self.offset * factor,
            cos: self.cos.iter().map(|v| v * factor).collect(),
            sin: self.sin.iter().map(|v| v * factor).collect(),
            omega: self.omega,
        }
    }

    /// α(t) (rad).
    #[must_use]
    pub(crate) fn angle(&self, t_secs: f64) -> f64 {
        let mut v = self.offset;
        for (n, (a, b)) in self.cos.iter().zip(&self.sin).enumerate() {
            let k = (n + 1) as f64 * self.omega;
            let (s, c) = (k * t_secs).sin_cos();
            v += a * c;
            v += b * s;
        }
        v
    }

    /// The series as a gait expression of `t` in the syntax of
    /// `simulate --gait aK=EXPR`, e.g. `0.1+0.3*cos(1*t)-0.05*sin(2*t)`.
    /// Coefficients and frequencies are written with Rust's shortest
    /// round-trip decimal formatting, so re-parsing gives the same f64s and
    /// the same sum order as [`JointInput::at`].
    #[must_use]
    pub fn to_expression(&self) -> String {
        let mut s = format!("{}", self.offset + 0.0);
        let mut term = |coef: f64, f: &str, k: f64| {
            let sign = if coef.is_sign_negative() { '-' } else { '+' };
            s.push_str(&format!("{sign}{}*{f}({k}*t)", coef.abs()));
        };
        for (n, (a, b)) in self.cos.iter().zip(&self.sin).enumerate() {
            let k = (n + 1) as f64 * self.omega;
            term(*a, "cos", k);
            term(*b, "sin", k);
        }
        s
    }
}

impl JointInput for FourierGait {
    fn at(&self, t_secs: f64) -> JointSample {
        let mut out = JointSample {
            angle_rad: self.offset,
            rate: 0.0,
            accel: 0.0,
        };
        for (n, (a, b)) in self.cos.iter().zip(&self.sin).enumerate() {
            let k = (n + 1) as f64 * self.omega;
            let (s, c) = (k * t_secs).sin_cos();
            out.angle_rad += a * c;
            out.angle_rad += b * s;
            out.rate += k * (b * c - a * s);
            out.accel -= k * k * (a * c + b * s);
        }
        out
    }
}

/// Checks 1 ≤ N ≤ [`MAX_HARMONICS`].
pub(crate) fn check_harmonics(n: usize) -> Result<(), OptimizeError> {
    if n == 0 || n > MAX_HARMONICS {
        Err(OptimizeError::Harmonics(n))
    } else {
        Ok(())
    }
}
