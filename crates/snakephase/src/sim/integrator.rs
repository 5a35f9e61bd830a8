//! Adaptive Dormand–Prince 5(4) (Dormand & Prince 1980; the `DOPRI5` of
//! Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5) with:
//! - the standard 4th-order continuous extension (dense output, Hairer's
//!   `CONTD5` coefficients) for output sampling and event location;
//! - PI step-size control (Gustafsson; Hairer's β = 0.04, safety 0.9, step
//!   ratio limited to [0.2, 10]);
//! - terminal events: a sign change of any event function between two
//!   accepted steps is located by Illinois-method root finding on the dense
//!   output, to about 1e-13 s.
//!
//! A stage that fails (for example the constraint solve at a singular
//! configuration) rejects the step and retries with a quarter of it; the
//! error is returned only when the step would fall below the minimum.

use super::SimError;

/// An ODE system y' = f(t, y) with optional terminal event functions.
pub trait System {
    /// Number of state variables.
    fn dim(&self) -> usize;

    /// Writes f(t, y) into `dydt`.
    ///
    /// # Errors
    /// Any failure of the model at (t, y); the integrator retries a smaller
    /// step before giving up.
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), SimError>;

    /// Number of event functions (default none).
    fn n_events(&self) -> usize {
        0
    }

    /// Writes the event functions g_i(t, y) into `g`; a sign change of any
    /// of them between accepted steps stops the run at the located root.
    ///
    /// # Errors
    /// Any failure of the model at (t, y).
    fn events(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) -> Result<(), SimError> {
        Ok(())
    }

    /// Called after every accepted step with the new state; a system may
    /// project it back onto a constraint manifold and return `true` if it
    /// changed `y` (the integrator then re-evaluates f there).
    ///
    /// # Errors
    /// Any failure of the projection.
    fn project(&mut self, _t: f64, _y: &mut [f64]) -> Result<bool, SimError> {
        Ok(false)
    }
}

/// Integrator options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Relative tolerance per component (default 1e-8).
    pub rtol: f64,
    /// Absolute tolerance per component (default 1e-10).
    pub atol: f64,
    /// Largest step, s (default ∞).
    pub h_max: f64,
    /// First step, s; `None` picks one by Hairer's `HINIT` (default).
    pub h_init: Option<f64>,
    /// Most accepted + rejected steps before [`SimError::MaxSteps`]
    /// (default 1 000 000).
    pub max_steps: usize,
    /// Output spacing, s (default 0.01).
    pub dt_out: f64,
    /// Fixed step size, s, without error control (for order tests and
    /// benchmarks); `None` is adaptive (default).
    pub fixed_step: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            h_max: f64::INFINITY,
            h_init: None,
            max_steps: 1_000_000,
            dt_out: 0.01,
            fixed_step: None,
        }
    }
}

impl Options {
    /// Checks that every option is finite and positive.
    ///
    /// # Errors
    /// [`SimError::Setup`] naming the bad option.
    pub fn validate(&self) -> Result<(), SimError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let bad = if !pos(self.rtol) {
            Some(format!("rtol must be positive, got {}", self.rtol))
        } else if !pos(self.atol) {
            Some(format!("atol must be positive, got {}", self.atol))
        } else if self.h_max.is_nan() || self.h_max <= 0.0 {
            Some(format!("h_max must be positive, got {}", self.h_max))
        } else if !pos(self.dt_out) {
            Some(format!("dt_out must be positive, got {}", self.dt_out))
        } else if self.h_init.is_some_and(|h| !pos(h)) {
            Some("h_init must be positive".to_string())
        } else if self.fixed_step.is_some_and(|h| !pos(h)) {
            Some("fixed_step must be positive".to_string())
        } else if self.max_steps == 0 {
            Some("max_steps must be at least 1".to_string())
        } else {
            None
        };
        bad.map_or(Ok(()), |m| Err(SimError::Setup(m)))
    }
}

/// Work done by one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error too large or a failed stage).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
}

/// A located terminal event.
#[derive(Clone, Debug, PartialEq)]
pub struct EventHit {
    /// Index of the event function that changed sign.
    pub index: usize,
    /// Event time, s.
    pub t_secs: f64,
    /// State at the event time (dense output).
    pub y: Vec<f64>,
}

/// The sampled solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Output times: t0, t0 + dt_out, …, t_end exactly; or up to and
    /// including the event time when an event stopped the run.
    pub t_secs: Vec<f64>,
    /// State per output time.
    pub y: Vec<Vec<f64>>,
    /// The event that stopped the run, if any.
    pub event: Option<EventHit>,
    /// Work done.
    pub stats: Stats,
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimate: 5th minus 4th order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Dense-output polynomial of one accepted step [t, t + h].
struct Dense {
    t: f64,
    h: f64,
    r: [Vec<f64>; 5],
}

impl Dense {
    fn new(n: usize) -> Self {
        Self {
            t: 0.0,
            h: 0.0,
            r: std::array::from_fn(|_| vec![0.0; n]),
        }
    }

    fn eval(&self, t: f64, out: &mut [f64]) {
        let th = (t - self.t) / self.h;
        let th1 = 1.0 - th;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.r[0][i]
                + th * (self.r[1][i]
                    + th1 * (self.r[2][i] + th * (self.r[3][i] + th1 * self.r[4][i])));
        }
    }
}

struct Stepper<'a, S: System + ?Sized> {
    sys: &'a mut S,
    n: usize,
    k: [Vec<f64>; 7],
    ytmp: Vec<f64>,
    stats: Stats,
}

impl<S: System + ?Sized> Stepper<'_, S> {
    fn f(&mut self, idx: usize, t: f64) -> Result<(), SimError> {
        self.stats.rhs_evals += 1;
        let (ytmp, k) = (&self.ytmp, &mut self.k);
        self.sys.rhs(t, ytmp, &mut k[idx])?;
        if k[idx].iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                t_secs: t,
                what: "right-hand side".into(),
            });
        }
        Ok(())
    }

    /// One trial step from (t, y) with k[0] = f(t, y); writes y1 into
    /// `y1` and k[6] = f(t + h, y1); returns the scaled error norm.
    fn step(
        &mut self,
        t: f64,
        y: &[f64],
        h: f64,
        y1: &mut [f64],
        rtol: f64,
        atol: f64,
    ) -> Result<f64, SimError> {
        let n = self.n;
        macro_rules! stage {
            ($idx:expr, $c:expr, $($a:expr => $j:expr),+) => {{
                for i in 0..n {
                    self.ytmp[i] = y[i] + h * (0.0 $(+ $a * self.k[$j][i])+);
                }
                self.f($idx, t + $c * h)?;
            }};
        }
        stage!(1, C2, A21 => 0);
        stage!(2, C3, A31 => 0, A32 => 1);
        stage!(3, C4, A41 => 0, A42 => 1, A43 => 2);
        stage!(4, C5, A51 => 0, A52 => 1, A53 => 2, A54 => 3);
        stage!(5, 1.0, A61 => 0, A62 => 1, A63 => 2, A64 => 3, A65 => 4);
        for i in 0..n {
            y1[i] = y[i]
                + h * (A71 * self.k[0][i]
                    + A73 * self.k[2][i]
                    + A74 * self.k[3][i]
                    + A75 * self.k[4][i]
                    + A76 * self.k[5][i]);
        }
        self.ytmp.copy_from_slice(y1);
        self.f(6, t + h)?;
        let mut err = 0.0;
        for i in 0..n {
            let e = h
                * (E1 * self.k[0][i]
                    + E3 * self.k[2][i]
                    + E4 * self.k[3][i]
                    + E5 * self.k[4][i]
                    + E6 * self.k[5][i]
                    + E7 * self.k[6][i]);
            let sk = atol + rtol * y[i].abs().max(y1[i].abs());
            err += (e / sk).powi(2);
        }
        Ok((err / n as f64).sqrt())
    }

    fn fill_dense(&self, d: &mut Dense, t: f64, h: f64, y: &[f64], y1: &[f64]) {
        d.t = t;
        d.h = h;
        let k = &self.k;
        for i in 0..self.n {
            let ydiff = y1[i] - y[i];
            let bspl = h * k[0][i] - ydiff;
            d.r[0][i] = y[i];
            d.r[1][i] = ydiff;
            d.r[2][i] = bspl;
            d.r[3][i] = ydiff - h * k[6][i] - bspl;
            d.r[4][i] = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }
}

/// Sample times: t0 + k·dt_out while before t_end, then t_end exactly.
fn output_times(t0: f64, t_end: f64, dt_out: f64) -> Vec<f64> {
    let span = t_end - t0;
    let n = (span / dt_out * (1.0 + 1e-12)).floor() as usize;
    let mut out: Vec<f64> = (0..=n).map(|k| t0 + k as f64 * dt_out).collect();
    // A last regular sample within rounding of t_end becomes t_end itself
    // (rounding of the span too: a `dt_out` far over the span must not
    // relabel the t0 sample as t_end).
    let tol = 1e-9 * dt_out.min(span);
    match out.last_mut() {
        Some(last) if (t_end - *last).abs() <= tol => *last = t_end,
        _ => out.push(t_end),
    }
    if out.len() >= 2 && out[out.len() - 1] <= out[out.len() - 2] {
        out.pop();
    }
    out
}

/// Checks the options, the state length, the time span and the initial
/// state of a run.
fn check_start(n: usize, t0: f64, y0: &[f64], t_end: f64, opts: &Options) -> Result<(), SimError> {
    opts.validate()?;
    if y0.len() != n {
        return Err(SimError::Setup(format!(
            "initial state has {} entries, the system {n}",
            y0.len()
        )));
    }
    if !(t0.is_finite() && t_end.is_finite() && t_end > t0) {
        return Err(SimError::Setup(format!(
            "need finite t0 < t_end, got {t0} and {t_end}"
        )));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite {
            t_secs: t0,
            what: "initial state".into(),
        });
    }
    let samples = (t_end - t0) / opts.dt_out;
    if samples.is_nan() || samples > MAX_OUTPUT_SAMPLES {
        return Err(SimError::Setup(format!(
            "{samples:.3e} output samples (span / dt_out) is over the limit of \
             {MAX_OUTPUT_SAMPLES:.0e}: raise dt_out or shorten the run"
        )));
    }
    Ok(())
}

/// The most output samples one run may ask for (span / `dt_out`): beyond
/// it the trajectory alone needs gigabytes.
pub const MAX_OUTPUT_SAMPLES: f64 = 5e7;

/// Takes a run's output samples as the integrator produces them, in time
/// order: every `dt_out` from t0, t_end exactly, or the event time last.
pub trait SampleSink {
    /// The number of regular samples to come (an event may end the run
    /// sooner, or add one), before the first.
    fn expect(&mut self, _samples: usize) {}

    /// One output sample: its time and state.
    ///
    /// # Errors
    /// Any failure of the sink; the run stops with it.
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError>;
}

/// The samples of [`integrate`], collected.
#[derive(Default)]
#[cfg(test)]
struct Collect {
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
}

#[cfg(test)]
impl SampleSink for Collect {
    fn expect(&mut self, samples: usize) {
        self.t.reserve(samples);
        self.y.reserve(samples);
    }

    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        self.t.push(t);
        self.y.push(y.to_vec());
        Ok(())
    }
}

/// How a run of `integrate_into` ended; its samples went to the sink.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The event that stopped the run, if any.
    pub event: Option<EventHit>,
    /// Work done.
    pub stats: Stats,
}

/// The output times still to come, and the sink that takes the samples.
struct Samples<'a, K: SampleSink + ?Sized> {
    times: Vec<f64>,
    next: usize,
    last: f64,
    sink: &'a mut K,
}

impl<'a, K: SampleSink + ?Sized> Samples<'a, K> {
    /// Output times of [`output_times`]; the first sample, `y0`, is taken.
    fn new(
        t0: f64,
        t_end: f64,
        dt_out: f64,
        y0: &[f64],
        sink: &'a mut K,
    ) -> Result<Self, SimError> {
        let times = output_times(t0, t_end, dt_out);
        sink.expect(times.len());
        sink.sample(times[0], y0)?;
        Ok(Self {
            last: times[0],
            times,
            next: 1,
            sink,
        })
    }

    /// Takes every output time up to `t_stop` inside the accepted step that
    /// ends at `t_new` with state `y1` (dense output elsewhere).
    fn take_until(
        &mut self,
        t_stop: f64,
        t_new: f64,
        y1: &[f64],
        dense: &Dense,
        buf: &mut [f64],
    ) -> Result<(), SimError> {
        while self.next < self.times.len() && self.times[self.next] <= t_stop {
            let ts = self.times[self.next];
            if ts == t_new {
                self.sink.sample(ts, y1)?;
            } else {
                dense.eval(ts, buf);
                self.sink.sample(ts, buf)?;
            }
            self.last = ts;
            self.next += 1;
        }
        Ok(())
    }
}

/// The earliest event whose function changed sign over the accepted step
/// [t, t_new] (g_old at t, g_new at t_new, already evaluated), located on
/// the dense output: (event index, time).
fn first_event<S: System + ?Sized>(
    sys: &mut S,
    dense: &Dense,
    t: f64,
    t_new: f64,
    g_old: &[f64],
    g_new: &[f64],
) -> Result<Option<(usize, f64)>, SimError> {
    let n_ev = g_old.len();
    let mut hit: Option<(usize, f64)> = None;
    for i in 0..n_ev {
        let crossed = (g_old[i] > 0.0 && g_new[i] <= 0.0) || (g_old[i] < 0.0 && g_new[i] >= 0.0);
        if crossed {
            let tr = locate(&mut *sys, dense, i, t, t_new, g_old[i], g_new[i], n_ev)?;
            if hit.is_none_or(|(_, th)| tr < th) {
                hit = Some((i, tr));
            }
        }
    }
    Ok(hit)
}

/// The first step: the fixed step, the given one, or Hairer's `HINIT`,
/// limited by `h_max` and the span.
fn first_step<S: System + ?Sized>(
    st: &mut Stepper<'_, S>,
    t: f64,
    y: &[f64],
    span: f64,
    opts: &Options,
) -> Result<f64, SimError> {
    let h = match (opts.fixed_step, opts.h_init) {
        (Some(hf), _) => hf,
        (None, Some(h0)) => h0,
        (None, None) => initial_step(st, t, y, opts)?,
    };
    Ok(h.min(opts.h_max).min(span))
}

/// Integrates `sys` from (t0, y0) to `t_end`, sampling every `dt_out`.
///
/// # Errors
/// [`SimError::Setup`] for bad options or a wrong state length,
/// [`SimError::MaxSteps`], [`SimError::StepTooSmall`], or the system's own
/// error when a stage keeps failing.
#[cfg(test)]
pub(crate) fn integrate<S: System + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    opts: &Options,
) -> Result<Solution, SimError> {
    let mut samples = Collect::default();
    let out = integrate_into(sys, t0, y0, t_end, opts, &mut samples)?;
    Ok(Solution {
        t_secs: samples.t,
        y: samples.y,
        event: out.event,
        stats: out.stats,
    })
}

/// [`integrate`], handing each output sample to `sink` as soon as the step
/// that contains it is accepted.
///
/// # Errors
/// As [`integrate`], and the sink's own errors.
pub(crate) fn integrate_into<S: System + ?Sized, K: SampleSink + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    opts: &Options,
    sink: &mut K,
) -> Result<Outcome, SimError> {
    let n = sys.dim();
    check_start(n, t0, y0, t_end, opts)?;
    let (rtol, atol) = (opts.rtol, opts.atol);
    let n_ev = sys.n_events();
    let mut st = Stepper {
        sys,
        n,
        k: std::array::from_fn(|_| vec![0.0; n]),
        ytmp: y0.to_vec(),
        stats: Stats::default(),
    };
    let mut t = t0;
    let mut y = y0.to_vec();
    let mut y1 = vec![0.0; n];
    st.f(0, t)?;
    let mut g_old = vec![0.0; n_ev];
    let mut g_new = vec![0.0; n_ev];
    if n_ev > 0 {
        st.sys.events(t, &y, &mut g_old)?;
    }
    let mut out = Samples::new(t0, t_end, opts.dt_out, &y, sink)?;

    let span = t_end - t0;
    let h_min = |t: f64| 1e-14 * t.abs().max(span).max(1.0);
    let mut h = first_step(&mut st, t, &y, span, opts)?;
    let mut facold: f64 = 1e-4;
    let mut last_rejected = false;
    let mut dense = Dense::new(n);
    let mut ybuf = vec![0.0; n];

    loop {
        if st.stats.steps + st.stats.rejected >= opts.max_steps {
            return Err(SimError::MaxSteps {
                t_secs: t,
                max_steps: opts.max_steps,
            });
        }
        let last = t + h >= t_end - h_min(t);
        if last {
            h = t_end - t;
        }
        let err = match st.step(t, &y, h, &mut y1, rtol, atol) {
            Ok(e) if opts.fixed_step.is_some() => e.min(1.0),
            Ok(e) => e,
            Err(e) => {
                st.stats.rejected += 1;
                let hn = 0.25 * h;
                if hn < h_min(t) || opts.fixed_step.is_some() {
                    return Err(e);
                }
                h = hn;
                last_rejected = true;
                continue;
            }
        };
        // PI controller (Hairer's DOPRI5, β = 0.04).
        const BETA: f64 = 0.04;
        let expo1 = 0.2 - BETA * 0.75;
        let fac11 = err.max(1e-300).powf(expo1);
        if err <= 1.0 {
            st.stats.steps += 1;
            let t_new = if last { t_end } else { t + h };
            st.fill_dense(&mut dense, t, h, &y, &y1);
            let hit = if n_ev > 0 {
                st.sys.events(t_new, &y1, &mut g_new)?;
                first_event(&mut *st.sys, &dense, t, t_new, &g_old, &g_new)?
            } else {
                None
            };
            let t_stop = hit.map_or(t_new, |(_, th)| th);
            out.take_until(t_stop, t_new, &y1, &dense, &mut ybuf)?;
            if let Some((index, te)) = hit {
                dense.eval(te, &mut ybuf);
                if out.last != te {
                    out.sink.sample(te, &ybuf)?;
                }
                return Ok(Outcome {
                    event: Some(EventHit {
                        index,
                        t_secs: te,
                        y: ybuf,
                    }),
                    stats: st.stats,
                });
            }
            t = t_new;
            std::mem::swap(&mut y, &mut y1);
            if st.sys.project(t, &mut y)? {
                st.ytmp.copy_from_slice(&y);
                st.f(0, t)?;
                if n_ev > 0 {
                    st.sys.events(t, &y, &mut g_new)?;
                }
            } else {
                let (k0, rest) = st.k.split_at_mut(1);
                k0[0].copy_from_slice(&rest[5]);
            }
            std::mem::swap(&mut g_old, &mut g_new);
            if last {
                break;
            }
            if let Some(hf) = opts.fixed_step {
                h = hf;
                continue;
            }
            let mut fac = fac11 / facold.powf(BETA);
            fac = (fac / 0.9).clamp(0.1, 5.0);
            let mut hnew = (h / fac).min(opts.h_max);
            if last_rejected {
                hnew = hnew.min(h);
            }
            facold = err.max(1e-4);
            last_rejected = false;
            h = hnew;
        } else {
            st.stats.rejected += 1;
            h /= (fac11 / 0.9).min(5.0);
            last_rejected = true;
        }
        if h < h_min(t) {
            return Err(SimError::StepTooSmall { t_secs: t, h });
        }
    }
    Ok(Outcome {
        event: None,
        stats: st.stats,
    })
}

/// Hairer's `HINIT` starting step.
fn initial_step<S: System + ?Sized>(
    st: &mut Stepper<'_, S>,
    t: f64,
    y: &[f64],
    opts: &Options,
) -> Result<f64, SimError> {
    let n = st.n;
    let sk = |i: usize| opts.atol + opts.rtol * y[i].abs();
    let norm = |v: &dyn Fn(usize) -> f64| {
        ((0..n).map(|i| (v(i) / sk(i)).powi(2)).sum::<f64>() / n as f64).sqrt()
    };
    let f0 = st.k[0].clone();
    let d0 = norm(&|i| y[i]);
    let d1 = norm(&|i| f0[i]);
    let mut h0 = if d0 < 1e-10 || d1 < 1e-10 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(opts.h_max);
    for i in 0..n {
        st.ytmp[i] = y[i] + h0 * f0[i];
    }
    st.f(1, t + h0)?;
    let f1 = st.k[1].clone();
    let d2 = norm(&|i| f1[i] - f0[i]) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(0.2)
    };
    Ok((100.0 * h0).min(h1).min(opts.h_max))
}

/// Locates the root of event `i` in [ta, tb] on the dense output by the
/// Illinois method (regula falsi with halving of the stale end's value).
#[allow(clippy::too_many_arguments)]
fn locate<S: System + ?Sized>(
    sys: &mut S,
    dense: &Dense,
    i: usize,
    ta: f64,
    tb: f64,
    ga: f64,
    gb: f64,
    n_ev: usize,
) -> Result<f64, SimError> {
    if gb == 0.0 {
        return Ok(tb);
    }
    let mut y = vec![0.0; dense.r[0].len()];
    let mut g = vec![0.0; n_ev];
    let (mut a, mut b, mut fa, mut fb) = (ta, tb, ga, gb);
    let mut side = 0i8;
    for _ in 0..200 {
        let tol = 4.0 * f64::EPSILON * a.abs().max(b.abs()) + 1e-15;
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = b - fb * (b - a) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        dense.eval(c, &mut y);
        sys.events(c, &y, &mut g)?;
        let fc = g[i];
        if fc == 0.0 {
            return Ok(c);
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    // The end on the far side of the root: the event has happened there.
    Ok(if (fb > 0.0) == (gb > 0.0) { b } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Fall;
    impl System for Fall {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), SimError> {
            d[0] = y[1];
            d[1] = -9.81;
            Ok(())
        }
        fn n_events(&self) -> usize {
            1
        }
        fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> Result<(), SimError> {
            g[0] = y[0];
            Ok(())
        }
    }

    #[test]
    fn output_times_end_exactly() {
        let t = output_times(0.0, 1.0, 0.1);
        assert_eq!(t.len(), 11);
        assert_eq!(*t.last().unwrap(), 1.0);
        let t = output_times(0.0, 1.05, 0.1);
        assert_eq!(t.len(), 12);
        assert_eq!(*t.last().unwrap(), 1.05);
        let t = output_times(0.0, 40.0, 0.01);
        assert_eq!(t.len(), 4001);
        assert_eq!(*t.last().unwrap(), 40.0);
        // A sample interval far over the span: t0 and t_end.
        assert_eq!(output_times(0.0, 1.0, 1e10), vec![0.0, 1.0]);
        assert_eq!(output_times(2.0, 3.0, 1e300), vec![2.0, 3.0]);
    }

    #[test]
    fn falling_body_event() {
        let sol = integrate(&mut Fall, 0.0, &[10.0, 0.0], 5.0, &Options::default()).unwrap();
        let ev = sol.event.unwrap();
        let want = (2.0 * 10.0 / 9.81f64).sqrt();
        assert!((ev.t_secs - want).abs() < 1e-9, "{}", ev.t_secs - want);
        assert_eq!(*sol.t_secs.last().unwrap(), ev.t_secs);
    }
}
