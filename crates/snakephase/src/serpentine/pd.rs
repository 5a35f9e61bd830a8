//! The PD-driven joint of Sec. II (the derivation of the main paper's eq 9).
//!
//! I φ̈ = k_p α sin(ωt + ε) + k_d α ω cos(ωt + ε) − b φ − c φ̇, b = k_p, c = k_d,
//! I = mL²/12: a damped oscillator driven by the PD law tracking
//! φ_ref = α sin(ωt + ε). Its steady state is φ_s = α|H| sin(ωt + ε + arg H)
//! with H(iω) = (k_p + i k_d ω)/(k_p − Iω² + i k_d ω); the transient solves
//! the homogeneous equation, with eigenvalues λ = (−c ± √(c² − 4bI))/(2I).

use std::f64::consts::TAU;

use super::{within, SerpentineError};
use crate::numerics::rk4;

/// One link's joint under PD control (Sec. II). SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdJoint {
    /// Link mass m, kg.
    pub mass_kg: f64,
    /// Link length L, m.
    pub length_m: f64,
    /// Proportional gain k_p (= b), N·m/rad.
    pub kp: f64,
    /// Derivative gain k_d (= c), N·m·s/rad.
    pub kd: f64,
    /// Commanded amplitude α, rad.
    pub alpha_rad: f64,
    /// Commanded frequency ω, rad/s.
    pub omega_rad_s: f64,
    /// Phase offset ε, rad.
    pub epsilon_rad: f64,
}

/// The steady-state response φ_s(t) = amplitude · sin(ωt + ε + phase)
/// = sin_coeff · sin(ωt) + cos_coeff · cos(ωt).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyState {
    /// α|H(iω)|, rad.
    pub amplitude_rad: f64,
    /// arg H(iω), rad (the lead of φ over φ_ref; negative is a lag).
    pub phase_rad: f64,
    /// Coefficient of sin(ωt), rad.
    pub sin_coeff: f64,
    /// Coefficient of cos(ωt), rad.
    pub cos_coeff: f64,
}

/// Which kind of transient the homogeneous joint equation has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Damping {
    /// c² < 4bI: oscillating transient, envelope e^{−ct/(2I)}.
    Under,
    /// c² = 4bI (to 1e-12 relative).
    Critical,
    /// c² > 4bI: two real exponentials.
    Over,
}

/// The most RK4 steps (and CSV rows) of one PD joint run: a few seconds
/// and ~150 MB of CSV (the default joint takes about 5e4).
pub const MAX_PD_STEPS: f64 = 2e6;

impl PdJoint {
    /// A checked joint, each value in its physically meaningful range: mass
    /// in [1e-9, 1e6] kg, length in [1e-6, 1e3] m, kp in [1e-9, 1e9] N·m/rad,
    /// kd in [1e-12, 1e9] N·m·s/rad, |α| ≤ 2π rad, ω in [1e-6, 1e6] rad/s,
    /// |ε| ≤ 1e3 rad.
    ///
    /// # Errors
    /// [`SerpentineError::OutsideRange`] naming the first bad value.
    pub fn new(
        mass_kg: f64,
        length_m: f64,
        kp: f64,
        kd: f64,
        alpha_rad: f64,
        omega_rad_s: f64,
        epsilon_rad: f64,
    ) -> Result<Self, SerpentineError> {
        Ok(Self {
            mass_kg: within("mass", mass_kg, 1e-9, 1e6)?,
            length_m: within("length", length_m, 1e-6, 1e3)?,
            kp: within("kp", kp, 1e-9, 1e9)?,
            kd: within("kd", kd, 1e-12, 1e9)?,
            alpha_rad: within("alpha", alpha_rad, -TAU, TAU)?,
            omega_rad_s: within("omega", omega_rad_s, 1e-6, 1e6)?,
            epsilon_rad: within("epsilon", epsilon_rad, -1e3, 1e3)?,
        })
    }

    /// Link moment of inertia about its centre, I = mL²/12, kg·m².
    #[must_use]
    pub fn inertia(&self) -> f64 {
        self.mass_kg * self.length_m * self.length_m / 12.0
    }

    /// The closed-form steady state from H(iω).
    #[must_use]
    pub fn steady_state(&self) -> SteadyState {
        let (i, b, c, w) = (self.inertia(), self.kp, self.kd, self.omega_rad_s);
        let den = (b - i * w * w).powi(2) + (c * w).powi(2);
        // H = (b + icω)(b − Iω² − icω)/den.
        let re = (b * (b - i * w * w) + c * c * w * w) / den;
        let im = (c * w * (b - i * w * w) - b * c * w) / den;
        let amplitude_rad = self.alpha_rad * re.hypot(im);
        let phase_rad = im.atan2(re);
        let e = self.epsilon_rad;
        let a = self.alpha_rad;
        // α Im(H e^{i(ωt+ε)}) = α[(Re H cos ε − Im H sin ε) sin ωt
        //                        + (Re H sin ε + Im H cos ε) cos ωt].
        SteadyState {
            amplitude_rad,
            phase_rad,
            sin_coeff: a * (re * e.cos() - im * e.sin()),
            cos_coeff: a * (re * e.sin() + im * e.cos()),
        }
    }

    /// φ_s(t), rad.
    #[must_use]
    pub fn steady_phi(&self, t_secs: f64) -> f64 {
        let s = self.steady_state();
        let wt = self.omega_rad_s * t_secs;
        s.sin_coeff * wt.sin() + s.cos_coeff * wt.cos()
    }

    /// The supplement's steady-state term, the coefficient of cos(ωt):
    /// −αω(k_d Iω² − b k_d + b c)/((Iω² − b)² + c²ω²). It is derived for
    /// ε = 0 and is the cos(ωt) (quadrature) part of φ_s only; the in-phase
    /// sin(ωt) part α Re H is not in it.
    #[must_use]
    pub fn supplement_cos_coefficient(&self) -> f64 {
        let (i, b, c, w, kd) = (self.inertia(), self.kp, self.kd, self.omega_rad_s, self.kd);
        -self.alpha_rad * w * (kd * i * w * w - b * kd + b * c)
            / ((i * w * w - b).powi(2) + c * c * w * w)
    }

    /// The damping kind of the homogeneous equation.
    #[must_use]
    pub fn damping(&self) -> Damping {
        let disc = self.kd * self.kd - 4.0 * self.kp * self.inertia();
        if disc.abs() <= 1e-12 * self.kd * self.kd {
            Damping::Critical
        } else if disc < 0.0 {
            Damping::Under
        } else {
            Damping::Over
        }
    }

    /// The true decay rate of the transient, 1/s: −max Re λ, i.e.
    /// (c − √(c² − 4bI))/(2I) when overdamped, c/(2I) otherwise.
    #[must_use]
    pub fn decay_rate(&self) -> f64 {
        let (i, b, c) = (self.inertia(), self.kp, self.kd);
        let disc = c * c - 4.0 * b * i;
        if disc > 0.0 {
            // Stable form of (c − √disc)/(2I) = 2b/(c + √disc).
            2.0 * b / (c + disc.sqrt())
        } else {
            c / (2.0 * i)
        }
    }

    /// The decay rates of the two exponentials of the supplement's φ_t:
    /// Re[(c + √(c² − 4bI))/(2I)] and c/(2I), 1/s.
    #[must_use]
    pub fn supplement_decay_rates(&self) -> [f64; 2] {
        let (i, b, c) = (self.inertia(), self.kp, self.kd);
        let disc = c * c - 4.0 * b * i;
        let re_sqrt = if disc > 0.0 { disc.sqrt() } else { 0.0 };
        [(c + re_sqrt) / (2.0 * i), c / (2.0 * i)]
    }

    /// Right side of the joint ODE with y = (φ, φ̇), in the integrator's shape.
    pub(crate) fn rhs(&self, t_secs: f64, y: &[f64], dy: &mut [f64]) {
        let (i, a, w, e) = (
            self.inertia(),
            self.alpha_rad,
            self.omega_rad_s,
            self.epsilon_rad,
        );
        let arg = w * t_secs + e;
        let drive = self.kp * a * arg.sin() + self.kd * a * w * arg.cos();
        dy[0] = y[1];
        dy[1] = (drive - self.kp * y[0] - self.kd * y[1]) / i;
    }

    /// A step that resolves both the forcing and the fastest mode: 1/200 of
    /// the shortest of the drive period, 1/|λ|max and the natural period.
    #[must_use]
    pub fn default_dt_secs(&self) -> f64 {
        let (i, b, c) = (self.inertia(), self.kp, self.kd);
        let fastest = (c + (c * c - 4.0 * b * i).abs().sqrt()) / (2.0 * i);
        let natural = (b / i).sqrt();
        let period = std::f64::consts::TAU / self.omega_rad_s;
        (period / 200.0)
            .min(1.0 / (200.0 * fastest))
            .min(std::f64::consts::TAU / (200.0 * natural))
    }

    /// Integrates from φ(0) = φ̇(0) = 0 with RK4; samples (t, φ, φ̇) at every
    /// step.
    #[must_use]
    pub fn simulate(&self, duration_secs: f64, dt_secs: f64) -> Vec<[f64; 3]> {
        let steps = (duration_secs / dt_secs).ceil().max(1.0) as usize;
        let dt = duration_secs / steps as f64;
        let mut out = Vec::with_capacity(steps + 1);
        let mut y = [0.0, 0.0];
        rk4::integrate(
            |t, y, dy| self.rhs(t, y, dy),
            0.0,
            &mut y,
            dt,
            steps,
            |t, y| out.push([t, y[0], y[1]]),
        );
        out
    }
}

/// Least-squares (sin_coeff, cos_coeff) of φ ≈ a sin ωt + b cos ωt over the
/// samples with t ≥ `t_from_secs`.
#[must_use]
pub fn fit_sinusoid(samples: &[[f64; 3]], omega_rad_s: f64, t_from_secs: f64) -> (f64, f64) {
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for s in samples.iter().filter(|s| s[0] >= t_from_secs) {
        let (si, co) = (omega_rad_s * s[0]).sin_cos();
        ss += si * si;
        sc += si * co;
        cc += co * co;
        ys += s[1] * si;
        yc += s[1] * co;
    }
    let det = ss * cc - sc * sc;
    if det == 0.0 {
        return (0.0, 0.0);
    }
    ((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det)
}

/// The decay rate (1/s) of the simulated transient e(t) = φ(t) − φ_s(t):
/// minus the slope of ln|e| through the local maxima of |e| when it
/// oscillates (at least four peaks), otherwise through the samples of the
/// second half of the run. Samples with |e| below `floor_rad` (numerical
/// noise) are ignored. `None` when too few samples remain.
#[must_use]
pub fn measured_decay_rate(joint: &PdJoint, samples: &[[f64; 3]], floor_rad: f64) -> Option<f64> {
    let e: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (s[0], (s[1] - joint.steady_phi(s[0])).abs()))
        .collect();
    let peaks: Vec<(f64, f64)> = e
        .windows(3)
        .filter(|w| w[1].1 > w[0].1 && w[1].1 >= w[2].1 && w[1].1 > floor_rad)
        .map(|w| (w[1].0, w[1].1.ln()))
        .collect();
    let points = if peaks.len() >= 4 {
        peaks
    } else {
        let t_end = e.last()?.0;
        e.iter()
            .filter(|p| p.0 >= 0.5 * t_end && p.1 > floor_rad)
            .map(|p| (p.0, p.1.ln()))
            .collect()
    };
    super::fit_line(&points).map(|(slope, _)| -slope)
}
