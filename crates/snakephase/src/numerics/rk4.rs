//! The fixed-step classical Runge–Kutta method (RK4) for y' = f(t, y),
//! with the right-hand side shaped `FnMut(t, &y, &mut dy)` (t in s).

/// Scratch space for [`rk4_step`], sized once per state dimension.
#[derive(Clone, Debug)]
pub struct Rk4Work {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Rk4Work {
    /// Work space for a state of `dim` components.
    #[must_use]
    pub fn new(dim: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
        }
    }
}

/// One RK4 step of size `dt_secs` from (t, y), in place.
pub(crate) fn rk4_step<F: FnMut(f64, &[f64], &mut [f64])>(
    f: &mut F,
    t: f64,
    y: &mut [f64],
    dt_secs: f64,
    w: &mut Rk4Work,
) {
    let n = y.len();
    let h = dt_secs;
    f(t, y, &mut w.k[0]);
    for i in 0..n {
        w.tmp[i] = y[i] + 0.5 * h * w.k[0][i];
    }
    f(t + 0.5 * h, &w.tmp, &mut w.k[1]);
    for i in 0..n {
        w.tmp[i] = y[i] + 0.5 * h * w.k[1][i];
    }
    f(t + 0.5 * h, &w.tmp, &mut w.k[2]);
    for i in 0..n {
        w.tmp[i] = y[i] + h * w.k[2][i];
    }
    f(t + h, &w.tmp, &mut w.k[3]);
    for i in 0..n {
        y[i] += h / 6.0 * (w.k[0][i] + 2.0 * w.k[1][i] + 2.0 * w.k[2][i] + w.k[3][i]);
    }
}

/// Integrates `steps` RK4 steps of `dt_secs` from `t0_secs`, updating `y` in
/// place and calling `observe(t, y)` at the start and after every step.
pub(crate) fn integrate<F, O>(
    mut f: F,
    t0_secs: f64,
    y: &mut [f64],
    dt_secs: f64,
    steps: usize,
    mut observe: O,
) where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]),
{
    let mut w = Rk4Work::new(y.len());
    observe(t0_secs, y);
    for s in 0..steps {
        let t = t0_secs + s as f64 * dt_secs;
        rk4_step(&mut f, t, y, dt_secs, &mut w);
        observe(t + dt_secs, y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator: RK4's global error is O(dt⁴), so halving dt cuts
    /// the error by about 16.
    #[test]
    fn fourth_order_on_oscillator() {
        let err = |steps: usize| {
            let mut y = [1.0, 0.0];
            let dt = 10.0 / steps as f64;
            integrate(
                |_, y, dy| {
                    dy[0] = y[1];
                    dy[1] = -y[0];
                },
                0.0,
                &mut y,
                dt,
                steps,
                |_, _| {},
            );
            (y[0] - 10f64.cos()).abs()
        };
        let ratio = err(200) / err(400);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}
