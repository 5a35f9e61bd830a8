//! Fourier tools: the first harmonic of a sampled signal, the value and
//! derivatives of a truncated series, and the angle wrap to (−π, π].

use std::f64::consts::PI;

/// Wraps an angle (rad) to (−π, π]: the one wrap used throughout the crate.
#[must_use]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * PI;
    let mut x = a.rem_euclid(two_pi);
    if x > PI {
        x -= two_pi;
    }
    x
}

/// The mean and first harmonic of a signal over one period:
/// v(t) ≈ offset + cos·cos ωt + sin·sin ωt = offset + magnitude·cos(ωt − phase).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstHarmonic {
    /// Mean value A over the period (the signal's unit).
    pub offset: f64,
    /// Cosine coefficient B_1 (the signal's unit).
    pub cos: f64,
    /// Sine coefficient C_1 (the signal's unit).
    pub sin: f64,
    /// Magnitude √(B_1² + C_1²) (the signal's unit).
    pub magnitude: f64,
    /// Phase φ = atan2(C_1, B_1) (rad, wrapped to (−π, π]): a LAG behind a
    /// cosine of the same ω, so φ > 0 means the signal peaks φ/ω seconds
    /// after cos ωt does.
    pub phase: f64,
}

impl FirstHarmonic {
    /// Every field NaN: the value for a signal that spans no time.
    const NAN: Self = Self {
        offset: f64::NAN,
        cos: f64::NAN,
        sin: f64::NAN,
        magnitude: f64::NAN,
        phase: f64::NAN,
    };
}

/// Fourier coefficients of a sampled signal `v` at times `t_secs` (s,
/// ascending) over the last whole period [t_end − 2π/ω, t_end] at angular
/// frequency `omega` (rad/s), by the trapezoidal rule on the samples (those
/// that start before the period are skipped). Every field is NaN when fewer
/// than two samples fall in the period.
#[must_use]
pub fn first_harmonic(t_secs: &[f64], v: &[f64], omega: f64) -> FirstHarmonic {
    let period = 2.0 * PI / omega;
    let t_end = t_secs.last().copied().unwrap_or(0.0);
    let t0 = t_end - period;
    let (mut a, mut b, mut c, mut span) = (0.0, 0.0, 0.0, 0.0);
    for k in 1..t_secs.len() {
        let (ta, tb) = (t_secs[k - 1], t_secs[k]);
        if ta < t0 - 1e-12 {
            continue;
        }
        let h = tb - ta;
        let f = |t: f64, x: f64| (x, x * (omega * t).cos(), x * (omega * t).sin());
        let (a0, b0, c0) = f(ta, v[k - 1]);
        let (a1, b1, c1) = f(tb, v[k]);
        a += 0.5 * h * (a0 + a1);
        b += 0.5 * h * (b0 + b1);
        c += 0.5 * h * (c0 + c1);
        span += h;
    }
    if span <= 0.0 {
        return FirstHarmonic::NAN;
    }
    let (a, b, c) = (a / span, 2.0 * b / span, 2.0 * c / span);
    FirstHarmonic {
        offset: a,
        cos: b,
        sin: c,
        magnitude: b.hypot(c),
        phase: wrap_angle(c.atan2(b)),
    }
}

/// Value, first and second time derivative at `t_secs` (s) of the truncated
/// Fourier series c_0 + Σ_{k=1}^{N} (c_k cos kωt + c_{N+k} sin kωt), with
/// coefficients `c` = (A, B_1 … B_N, C_1 … C_N), N = (len − 1)/2, and
/// angular frequency `omega` (rad/s).
#[must_use]
pub fn series_at(c: &[f64], omega: f64, t_secs: f64) -> (f64, f64, f64) {
    let nh = (c.len() - 1) / 2;
    let (mut v, mut dv, mut ddv) = (c[0], 0.0, 0.0);
    for k in 1..=nh {
        let kw = k as f64 * omega;
        let (s, co) = (kw * t_secs).sin_cos();
        let (bk, ck) = (c[k], c[nh + k]);
        v += bk * co + ck * s;
        dv += kw * (-bk * s + ck * co);
        ddv -= kw * kw * (bk * co + ck * s);
    }
    (v, dv, ddv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert_eq!(wrap_angle(0.25), 0.25);
    }

    #[test]
    fn first_harmonic_of_shifted_cosine() {
        let omega = 2.0;
        let period = 2.0 * PI / omega;
        let t: Vec<f64> = (0..=4000)
            .map(|k| 2.0 * period * k as f64 / 4000.0)
            .collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&t| 0.3 + 0.5 * (omega * t - 0.7).cos())
            .collect();
        let h = first_harmonic(&t, &v, omega);
        assert!((h.offset - 0.3).abs() < 1e-6, "{h:?}");
        assert!((h.magnitude - 0.5).abs() < 1e-6, "{h:?}");
        assert!((h.phase - 0.7).abs() < 1e-6, "{h:?}");
        assert!(first_harmonic(&[1.0], &[1.0], omega).offset.is_nan());
    }

    #[test]
    fn series_derivatives() {
        let c = [0.1, 0.3, -0.2, 0.05, 0.4];
        let (w, t, h) = (1.3, 0.7, 1e-5);
        let (v, dv, ddv) = series_at(&c, w, t);
        let (vp, dvp, _) = series_at(&c, w, t + h);
        let (vm, dvm, _) = series_at(&c, w, t - h);
        assert!(
            (v - (0.1 + 0.3 * (w * t).cos() - 0.2 * (2.0 * w * t).cos()
                + 0.05 * (w * t).sin()
                + 0.4 * (2.0 * w * t).sin()))
            .abs()
                < 1e-15
        );
        assert!(((vp - vm) / (2.0 * h) - dv).abs() < 1e-8);
        assert!(((dvp - dvm) / (2.0 * h) - ddv).abs() < 1e-8);
    }
}
