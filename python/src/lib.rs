//! `snakephase._native`: the Python extension over the application's
//! embedding facade ([`snakephase_cli::embed`]). Each function takes a
//! command's arguments as strings (the Python layer in
//! `snakephase/__init__.py` turns keyword arguments into them), runs the
//! work on a worker thread (kept for later calls) without the GIL, checks
//! for signals while it waits (so Ctrl-C in a notebook interrupts the
//! call), and hands the results over as NumPy arrays, bytes and JSON
//! text. Bad input raises `ValueError`, a failure while working
//! `RuntimeError`; a panic in the work becomes a `RuntimeError` too and
//! never crosses into Python.

use std::sync::mpsc;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use snakephase_cli::embed;

/// How often a waiting call looks for signals (Ctrl-C).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// The Python exception of a facade error.
fn to_py(e: &embed::Error) -> PyErr {
    if e.is_bad_input() {
        PyValueError::new_err(e.message().to_string())
    } else {
        PyRuntimeError::new_err(e.message().to_string())
    }
}

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_string()))
        .unwrap_or_else(|| "unknown panic".to_string())
}

/// A piece of work handed to a worker thread.
type Job = Box<dyn FnOnce() + Send>;

/// Worker threads waiting for work, each by the sending end of its queue,
/// with the process they belong to (a forked child has none of its
/// parent's threads). Taken and put back with the GIL held.
static IDLE: Mutex<(u32, Vec<mpsc::Sender<Job>>)> = Mutex::new((0, Vec::new()));

/// An idle worker's queue, or a new worker's. A worker runs one job after
/// another while a call holds its queue or it waits in [`IDLE`]; once
/// neither does (its call was interrupted), it ends after its job.
fn worker() -> PyResult<mpsc::Sender<Job>> {
    let pid = std::process::id();
    {
        let mut idle = IDLE.lock().unwrap_or_else(PoisonError::into_inner);
        if idle.0 != pid {
            *idle = (pid, Vec::new());
        }
        if let Some(tx) = idle.1.pop() {
            return Ok(tx);
        }
    }
    spawn_worker()
}

/// A new worker thread's queue.
fn spawn_worker() -> PyResult<mpsc::Sender<Job>> {
    let (tx, rx) = mpsc::channel::<Job>();
    std::thread::Builder::new()
        .name("snakephase".into())
        .spawn(move || {
            while let Ok(job) = rx.recv() {
                job();
            }
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread: {e}")))?;
    Ok(tx)
}

/// Puts a worker whose job is done back among the idle ones.
fn idle_again(tx: mpsc::Sender<Job>) {
    let mut idle = IDLE.lock().unwrap_or_else(PoisonError::into_inner);
    if idle.0 == std::process::id() {
        idle.1.push(tx);
    }
}

/// Runs `work` on a worker thread (one kept from an earlier call where
/// one is free) while this one, without the GIL, waits for it and checks
/// for signals every [`SIGNAL_POLL`]. A signal's exception
/// (`KeyboardInterrupt`) is raised at once; the abandoned work finishes
/// on its thread, its result is dropped and the thread ends.
fn run<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, embed::Error> + Send + 'static,
) -> PyResult<T> {
    let (tx, mut rx) = mpsc::channel();
    let job: Job = Box::new(move || {
        let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
        // The receiver is gone when the call was interrupted.
        let _ = tx.send(done);
    });
    let mut queue = worker()?;
    if let Err(mpsc::SendError(job)) = queue.send(job) {
        // That worker has ended: a new one takes the job.
        queue = spawn_worker()?;
        queue
            .send(job)
            .map_err(|_| PyRuntimeError::new_err("cannot hand the work to a thread"))?;
    }
    loop {
        // The receiver goes into the detached wait and comes back out of it
        // (it is `Send`, not `Sync`).
        let (got, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        let r = match got {
            Ok(Ok(r)) => r.map_err(|e| to_py(&e)),
            Ok(Err(payload)) => Err(PyRuntimeError::new_err(format!(
                "internal error: {}",
                panic_text(payload.as_ref())
            ))),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                py.check_signals()?;
                continue;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the work's thread ended without a result",
                ))
            }
        };
        idle_again(queue);
        return r;
    }
}

/// JSON text of a value (parsed by the Python layer).
fn json_text(v: &serde_json::Value) -> String {
    v.to_string()
}

/// `snakephase field ARGS`: a list of dicts, one per component, with
/// `component`, `values` (float64 [ny, nx] or [ny, nx, 2], NaN where
/// masked), `mask` (bool [ny, nx]), `x`, `y` and `meta` (JSON text).
#[pyfunction]
fn field<'py>(py: Python<'py>, args: Vec<String>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let arrays = run(py, move || embed::field(&args))?;
    let mut out = Vec::with_capacity(arrays.len());
    for a in arrays {
        let d = PyDict::new(py);
        let shape: Vec<usize> = if a.channels == 1 {
            vec![a.ny, a.nx]
        } else {
            vec![a.ny, a.nx, a.channels]
        };
        d.set_item("component", &a.component)?;
        d.set_item("values", a.values.into_pyarray(py).reshape(shape)?)?;
        d.set_item("mask", a.mask.into_pyarray(py).reshape([a.ny, a.nx])?)?;
        d.set_item("x", a.x.into_pyarray(py))?;
        d.set_item("y", a.y.into_pyarray(py))?;
        d.set_item("meta", json_text(&a.meta))?;
        out.push(d);
    }
    Ok(out)
}

/// A finished simulation (see `snakephase.Run`).
#[pyclass(frozen, module = "snakephase._native")]
struct NativeRun {
    inner: Arc<embed::Run>,
}

#[pymethods]
impl NativeRun {
    /// The CSV's column names.
    fn columns(&self) -> Vec<String> {
        self.inner.columns().to_vec()
    }

    /// The samples as a float64 array [rows, columns].
    fn data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let cols = self.inner.columns().len();
        let a = self
            .inner
            .data()
            .to_vec()
            .into_pyarray(py)
            .reshape([self.inner.rows(), cols])?;
        Ok(a.into_any())
    }

    /// The ending as JSON text.
    fn ending(&self) -> String {
        json_text(&self.inner.ending())
    }

    /// The summary as JSON text.
    fn summary(&self, py: Python<'_>) -> PyResult<String> {
        let r = self.inner.clone();
        run(py, move || r.summary()).map(|v| json_text(&v))
    }

    /// The run figure as PNG bytes.
    fn png<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let r = self.inner.clone();
        let bytes = run(py, move || r.png())?;
        Ok(PyBytes::new(py, &bytes))
    }
}

/// `snakephase simulate MODEL ARGS`.
#[pyfunction]
fn simulate(py: Python<'_>, model: String, args: Vec<String>) -> PyResult<NativeRun> {
    let r = run(py, move || embed::simulate(&model, &args))?;
    Ok(NativeRun { inner: Arc::new(r) })
}

/// `snakephase orbit MODEL ARGS`: the `--json` document as text.
#[pyfunction]
fn orbit(py: Python<'_>, model: String, args: Vec<String>) -> PyResult<String> {
    run(py, move || embed::orbit(&model, &args)).map(|v| json_text(&v))
}

/// One line of an optimisation's log, as a tuple.
type LogTuple = (usize, usize, f64, f64, usize, &'static str);

/// `snakephase optimize MODEL ARGS`: the best gait (JSON text) and the
/// log's lines (iteration, evaluations, best, mean, feasible, stage).
#[pyfunction]
fn optimize(py: Python<'_>, model: String, args: Vec<String>) -> PyResult<(String, Vec<LogTuple>)> {
    let o = run(py, move || embed::optimize(&model, &args))?;
    let log = o
        .log
        .iter()
        .map(|l| {
            (
                l.iteration,
                l.evaluations,
                l.best,
                l.mean,
                l.feasible,
                l.stage,
            )
        })
        .collect();
    Ok((json_text(&o.best), log))
}

/// The figure catalogue's ids.
#[pyfunction]
fn figure_ids() -> Vec<&'static str> {
    embed::figure_ids()
}

/// `snakephase figures ID ARGS`: the figure's PNG bytes.
#[pyfunction]
fn figure<'py>(py: Python<'py>, id: String, args: Vec<String>) -> PyResult<Bound<'py, PyBytes>> {
    let bytes = run(py, move || embed::figure_png(&id, &args))?;
    Ok(PyBytes::new(py, &bytes))
}

/// `snakephase compare ARGS`: the FLIP statistics as JSON text.
#[pyfunction]
fn compare(py: Python<'_>, args: Vec<String>) -> PyResult<String> {
    run(py, move || embed::compare(&args)).map(|v| json_text(&v))
}

/// The native half of the `snakephase` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeRun>()?;
    m.add_function(wrap_pyfunction!(field, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(orbit, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(figure_ids, m)?)?;
    m.add_function(wrap_pyfunction!(figure, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    Ok(())
}
