//! A run's output samples processed on a second thread while this one
//! integrates: a model's samples need work of their own (the full state,
//! the constraint residual, a CSV row), which on a multi-core machine
//! overlaps the integration instead of following it.
//!
//! The integrating thread hands the samples over in batches through a
//! bounded channel; the sink sees exactly the samples, in the order, that
//! `integrate_into` would give it on one thread.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

use super::integrator::{integrate_into, Options, Outcome, SampleSink, System};
use super::SimError;

/// Samples per batch: few enough that the sink starts early and finishes
/// soon after the integration, enough that hand-overs are rare.
const BATCH: usize = 128;

/// Batches in flight before the integrating thread waits for the sink.
const IN_FLIGHT: usize = 64;

/// What the integrating thread hands over.
enum Handover {
    /// [`SampleSink::expect`]'s count.
    Expect(usize),
    /// Samples as flat (t, y…) rows.
    Batch(Vec<f64>),
}

/// The integrating thread's side: samples gathered into batches.
struct Sender {
    tx: SyncSender<Handover>,
    batch: Vec<f64>,
    row: usize,
}

impl Sender {
    fn flush(&mut self) -> Result<(), SimError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let full = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH * self.row));
        self.send(Handover::Batch(full))
    }

    fn send(&self, h: Handover) -> Result<(), SimError> {
        // The sink stopped on an error of its own, which the caller reports
        // in place of this one.
        self.tx
            .send(h)
            .map_err(|_| SimError::Output("the sampling thread stopped".into()))
    }
}

impl SampleSink for Sender {
    fn expect(&mut self, samples: usize) {
        // A sink that has stopped reports why when it is joined.
        let _ = self.send(Handover::Expect(samples));
    }

    fn sample(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        self.batch.push(t);
        self.batch.extend_from_slice(y);
        if self.batch.len() >= BATCH * self.row {
            self.flush()?;
        }
        Ok(())
    }
}

/// The sink's thread: every batch's rows into `sink`, until the sender
/// hangs up or the sink fails.
fn drain<K: SampleSink + ?Sized>(
    rx: &Receiver<Handover>,
    row: usize,
    sink: &mut K,
) -> Result<(), SimError> {
    while let Ok(h) = rx.recv() {
        match h {
            Handover::Expect(n) => sink.expect(n),
            Handover::Batch(batch) => {
                for r in batch.chunks_exact(row) {
                    sink.sample(r[0], &r[1..])?;
                }
            }
        }
    }
    Ok(())
}

/// [`integrate_into`] with `sink` run on a second thread. On a single core,
/// or where no thread can be started, the sink runs on this one.
///
/// # Errors
/// As [`integrate_into`]; a sink's error is reported as itself.
pub(crate) fn integrate_pipelined<S, K>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    opts: &Options,
    sink: &mut K,
) -> Result<Outcome, SimError>
where
    S: System + ?Sized,
    K: SampleSink + Send + ?Sized,
{
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    if cores < 2 {
        return integrate_into(sys, t0, y0, t_end, opts, sink);
    }
    let row = sys.dim() + 1;
    let ran = std::thread::scope(|scope| {
        let (tx, rx) = sync_channel::<Handover>(IN_FLIGHT);
        let sink_ref = &mut *sink;
        let worker = std::thread::Builder::new()
            .name("samples".into())
            .spawn_scoped(scope, move || drain(&rx, row, sink_ref));
        let Ok(worker) = worker else {
            return None;
        };
        let mut sender = Sender {
            tx,
            batch: Vec::with_capacity(BATCH * row),
            row,
        };
        let out = integrate_into(sys, t0, y0, t_end, opts, &mut sender)
            .and_then(|o| sender.flush().map(|()| o));
        // Hanging up ends the sink's loop once it has taken every batch.
        drop(sender);
        let drained = worker
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        Some(match (out, drained) {
            (_, Err(e)) => Err(e),
            (out, Ok(())) => out,
        })
    });
    match ran {
        Some(out) => out,
        None => integrate_into(sys, t0, y0, t_end, opts, sink),
    }
}

/// [`integrate_pipelined`] when `pipelined`, else [`integrate_into`].
///
/// # Errors
/// As [`integrate_into`].
pub(crate) fn integrate_sampled<S, K>(
    sys: &mut S,
    (t0, y0, t_end): (f64, &[f64], f64),
    opts: &Options,
    sink: &mut K,
    pipelined: bool,
) -> Result<Outcome, SimError>
where
    S: System + ?Sized,
    K: SampleSink + Send + ?Sized,
{
    if pipelined {
        integrate_pipelined(sys, t0, y0, t_end, opts, sink)
    } else {
        integrate_into(sys, t0, y0, t_end, opts, sink)
    }
}
