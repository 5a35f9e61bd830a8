//! The Dormand–Prince integrator against analytic solutions: global error
//! against tolerance, fifth order under step halving, event location.

use crate::sim::integrator::{integrate, Options, System};
use crate::sim::SimError;

/// y' = λ y.
struct Exp(f64);
impl System for Exp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), SimError> {
        d[0] = self.0 * y[0];
        Ok(())
    }
}

/// Harmonic oscillator x'' = −ω² x, with an event at x = 0 (downward).
struct Osc {
    omega: f64,
    events: bool,
}
impl System for Osc {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), SimError> {
        d[0] = y[1];
        d[1] = -self.omega * self.omega * y[0];
        Ok(())
    }
    fn n_events(&self) -> usize {
        usize::from(self.events)
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> Result<(), SimError> {
        g[0] = y[0];
        Ok(())
    }
}

fn opts(rtol: f64, atol: f64) -> Options {
    Options {
        rtol,
        atol,
        dt_out: 0.1,
        ..Options::default()
    }
}

#[test]
fn exponential_global_error_follows_tolerance() {
    for &tol in &[1e-6, 1e-8, 1e-10] {
        let sol = integrate(&mut Exp(-1.3), 0.0, &[1.0], 5.0, &opts(tol, tol * 1e-2)).unwrap();
        let mut worst: f64 = 0.0;
        for (t, y) in sol.t_secs.iter().zip(&sol.y) {
            // Dense-output samples included.
            worst = worst.max((y[0] - (-1.3 * t).exp()).abs());
        }
        // Global error of a tolerance-controlled run stays within a small
        // multiple of the tolerance (DOPRI5 is usually well below it).
        assert!(worst < 10.0 * tol, "tol {tol}: error {worst:e}");
        assert_eq!(*sol.t_secs.last().unwrap(), 5.0);
        assert_eq!(sol.t_secs.len(), 51);
    }
}

#[test]
fn oscillator_global_error_and_proportionality() {
    let mut errs = Vec::new();
    for &tol in &[1e-6, 1e-9] {
        let mut sys = Osc {
            omega: 2.0,
            events: false,
        };
        let sol = integrate(&mut sys, 0.0, &[1.0, 0.0], 20.0, &opts(tol, tol)).unwrap();
        let worst = sol
            .t_secs
            .iter()
            .zip(&sol.y)
            .map(|(t, y)| {
                (y[0] - (2.0 * t).cos())
                    .abs()
                    .max((y[1] + 2.0 * (2.0 * t).sin()).abs())
            })
            .fold(0.0, f64::max);
        // Local errors of ~tol accumulate over ~6 periods: measured 21·tol
        // at 1e-6; the bound allows 50·tol.
        assert!(worst < 50.0 * tol, "tol {tol}: {worst:e}");
        errs.push(worst);
    }
    // Three decades of tolerance give at least two decades of error: the
    // error is controlled, not fixed by something else.
    assert!(errs[0] / errs[1] > 100.0, "{errs:?}");
}

#[test]
fn fixed_step_order_is_five() {
    // Error at t = 2 of x'' = −x for h and h/2: ratio 2^5 = 32 for a
    // 5th-order method (measured ≈ 31–33 in the asymptotic range).
    let err = |h: f64| {
        let mut sys = Osc {
            omega: 1.0,
            events: false,
        };
        let o = Options {
            fixed_step: Some(h),
            dt_out: 2.0,
            ..Options::default()
        };
        let sol = integrate(&mut sys, 0.0, &[1.0, 0.0], 2.0, &o).unwrap();
        let y = sol.y.last().unwrap();
        ((y[0] - 2f64.cos()).powi(2) + (y[1] + 2f64.sin()).powi(2)).sqrt()
    };
    let (e1, e2, e3) = (err(0.2), err(0.1), err(0.05));
    let (r1, r2) = (e1 / e2, e2 / e3);
    assert!((26.0..40.0).contains(&r1), "ratio {r1}");
    assert!((26.0..40.0).contains(&r2), "ratio {r2}");
}

#[test]
fn dense_output_is_fourth_order_accurate_between_steps() {
    // A loose tolerance gives long steps; dense samples still follow the
    // solution to about the tolerance.
    let mut sys = Osc {
        omega: 1.0,
        events: false,
    };
    let o = Options {
        rtol: 1e-7,
        atol: 1e-9,
        dt_out: 0.013,
        ..Options::default()
    };
    let sol = integrate(&mut sys, 0.0, &[1.0, 0.0], 10.0, &o).unwrap();
    assert!(
        sol.stats.steps < sol.t_secs.len() / 5,
        "steps {}",
        sol.stats.steps
    );
    for (t, y) in sol.t_secs.iter().zip(&sol.y) {
        assert!((y[0] - t.cos()).abs() < 1e-6, "t={t}");
    }
}

#[test]
fn event_of_oscillator_located_to_1e9() {
    let mut sys = Osc {
        omega: 3.0,
        events: true,
    };
    // x = cos 3t first crosses zero at t = π/6.
    let sol = integrate(&mut sys, 0.0, &[1.0, 0.0], 10.0, &opts(1e-10, 1e-12)).unwrap();
    let ev = sol.event.unwrap();
    assert_eq!(ev.index, 0);
    assert!((ev.t_secs - std::f64::consts::PI / 6.0).abs() < 1e-9);
    assert!(ev.y[0].abs() < 1e-9);
    assert_eq!(*sol.t_secs.last().unwrap(), ev.t_secs);
}

#[test]
fn bad_options_are_rejected() {
    for o in [
        Options {
            rtol: 0.0,
            ..Options::default()
        },
        Options {
            dt_out: f64::NAN,
            ..Options::default()
        },
        Options {
            max_steps: 0,
            ..Options::default()
        },
    ] {
        assert!(matches!(
            integrate(&mut Exp(1.0), 0.0, &[1.0], 1.0, &o),
            Err(SimError::Setup(_))
        ));
    }
    assert!(integrate(&mut Exp(1.0), 0.0, &[1.0], 0.0, &Options::default()).is_err());
    let o = Options {
        max_steps: 3,
        ..Options::default()
    };
    assert!(matches!(
        integrate(&mut Exp(1.0), 0.0, &[1.0], 100.0, &o),
        Err(SimError::MaxSteps { .. })
    ));
}

/// Collects the samples a sink is given.
#[derive(Default)]
struct Taken {
    expected: usize,
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
    fail_at: Option<usize>,
}
impl crate::sim::integrator::SampleSink for Taken {
    fn expect(&mut self, samples: usize) {
        self.expected = samples;
    }
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        if self.fail_at == Some(self.t.len()) {
            return Err(SimError::Output("full".into()));
        }
        self.t.push(t);
        self.y.push(y.to_vec());
        Ok(())
    }
}

/// The samples of `integrate`, of `integrate_into` and of the pipelined run
/// (on a second thread) are the same, bit for bit, through an event too;
/// a sink's error stops either run and is its error.
#[test]
fn sinks_see_the_solution() {
    use crate::sim::integrator::integrate_into;
    use crate::sim::pipeline::integrate_pipelined;
    for events in [false, true] {
        let mk = || Osc { omega: 2.0, events };
        let (y0, o) = ([1.0, 0.3], opts(1e-9, 1e-12));
        let sol = integrate(&mut mk(), 0.0, &y0, 20.0, &o).unwrap();
        let mut one = Taken::default();
        let out1 = integrate_into(&mut mk(), 0.0, &y0, 20.0, &o, &mut one).unwrap();
        let mut two = Taken::default();
        let out2 = integrate_pipelined(&mut mk(), 0.0, &y0, 20.0, &o, &mut two).unwrap();
        assert_eq!(one.expected, 201);
        assert_eq!(two.expected, 201);
        for taken in [&one, &two] {
            assert_eq!(taken.t, sol.t_secs);
            assert_eq!(taken.y, sol.y);
        }
        assert_eq!(out1.event, sol.event);
        assert_eq!(out2.event, sol.event);
        assert_eq!(out1.stats, sol.stats);
        assert_eq!(out2.stats, sol.stats);
        assert_eq!(sol.event.is_some(), events);
        let mut bad = Taken {
            fail_at: Some(40),
            ..Taken::default()
        };
        let o_long = Options { dt_out: 0.01, ..o };
        let err = integrate_pipelined(&mut mk(), 0.0, &y0, 20.0, &o_long, &mut bad).unwrap_err();
        assert_eq!(err, SimError::Output("full".into()));
        assert_eq!(bad.t.len(), 40);
        let mut bad = Taken {
            fail_at: Some(3),
            ..Taken::default()
        };
        let err = integrate_into(&mut mk(), 0.0, &y0, 20.0, &o, &mut bad).unwrap_err();
        assert_eq!(err, SimError::Output("full".into()));
    }
}
