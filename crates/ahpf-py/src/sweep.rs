//! `sweep`: many runs on a rayon pool with the GIL released. The calling thread keeps the
//! GIL-side work (progress callbacks, Ctrl-C) while the pool runs.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use rayon::prelude::*;

use crate::errors;
use crate::progress;
use crate::run::{Outcome, outcome_py, run_spec};
use crate::settings::{self, run::RunSettings};

/// One run's result: the outcome, or its error message (`Rust panic: …` for a panic).
type Slot = Result<Outcome, String>;

fn run_guarded(spec: &crate::run::RunSpec) -> Slot {
    match catch_unwind(AssertUnwindSafe(|| run_spec(spec))) {
        Ok(Ok(o)) => Ok(o),
        Ok(Err(e)) => Err(e.to_string()),
        Err(p) => Err(format!("Rust panic: {}", errors::panic_text(p.as_ref()))),
    }
}

/// Runs many simulations in parallel on a rayon pool with the GIL released; the results
/// equal those of running each `Simulation(**spec).run()` in turn.
#[pyfunction]
#[pyo3(signature = (specs, threads=None, *, keep_traces=true, progress=None, on_error="raise"))]
pub fn sweep<'py>(
    py: Python<'py>,
    specs: &Bound<'py, PyAny>,
    threads: Option<&Bound<'py, PyAny>>,
    keep_traces: bool,
    progress: Option<Bound<'py, PyAny>>,
    on_error: &str,
) -> PyResult<Bound<'py, PyList>> {
    let raise = match on_error {
        "raise" => true,
        "return" => false,
        other => {
            return Err(PyValueError::new_err(format!(
                "argument `on_error`: unknown value `{other}` (expected raise or return)"
            )));
        }
    };
    let iter = specs.try_iter().map_err(|_| {
        PyTypeError::new_err("argument `specs` must be an iterable of dicts of Simulation options")
    })?;
    let mut runs = Vec::new();
    for (i, s) in iter.enumerate() {
        let s = s?;
        let name = format!("specs[{i}]");
        if !s.is_instance_of::<pyo3::types::PyDict>() {
            return Err(PyTypeError::new_err(format!(
                "argument `{name}` must be a dict of Simulation options, got {}",
                crate::args::type_name(&s)
            )));
        }
        runs.push(settings::from_py::<RunSettings>(&s, &name)?.spec()?);
    }
    let n_threads = match threads.filter(|t| !t.is_none()) {
        Some(t) => {
            let n = settings::from_py::<settings::values::Count>(t, "threads")?.0;
            if n == 0 {
                return Err(PyValueError::new_err("argument `threads` must be >= 1"));
            }
            usize::try_from(n).unwrap_or(usize::MAX)
        }
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
    .min(runs.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n_threads)
        .build()
        .map_err(|e| errors::InternalError::new_err(format!("sweep: thread pool: {e}")))?;
    let total = runs.len();
    let slots = progress::run_with_progress(py, total, progress, |ticker| {
        pool.install(|| {
            runs.par_iter()
                .map(|spec| {
                    if ticker.cancelled() {
                        return None;
                    }
                    let r = run_guarded(spec);
                    ticker.tick();
                    Some(r)
                })
                .collect::<Vec<Option<Slot>>>()
        })
    })?
    .map_err(|text| errors::InternalError::new_err(format!("sweep: Rust panic: {text}")))?;
    let out = PyList::empty(py);
    for (i, slot) in slots.iter().enumerate() {
        match slot {
            Some(Ok(o)) => out.append(outcome_py(py, o, keep_traces)?)?,
            Some(Err(msg)) => {
                let err = if msg.starts_with("Rust panic") {
                    errors::InternalError::new_err(format!("sweep run {i}: {msg}"))
                } else {
                    errors::SimulationError::new_err(format!("sweep run {i}: {msg}"))
                };
                if raise {
                    return Err(err);
                }
                out.append(err.value(py))?;
            }
            None => {
                return Err(errors::InternalError::new_err(format!(
                    "sweep run {i} did not run"
                )));
            }
        }
    }
    Ok(out)
}
