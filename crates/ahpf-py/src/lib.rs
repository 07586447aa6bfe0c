//! Python bindings of the `ahpf` controller and simulator: the native module `ahpf._ahpf`.
//!
//! The Python package `ahpf` (in `python/ahpf`) re-exports everything here and adds the
//! `Trace` class, the figures and the `ahpf` command. Every entry point validates its
//! arguments (shapes, dtypes, finiteness, option names) and raises `ValueError`/`TypeError`
//! naming the argument; a Rust panic becomes `ahpf.InternalError`, never an abort. Keyword
//! options go through serde (`settings`); the data Python needs (trace columns and their
//! meaning, the paper system, the defaults) are exported from here (`data`), not copied.

use pyo3::prelude::*;

mod args;
mod columns;
mod controller;
mod convert;
mod data;
mod errors;
mod introspect;
mod montecarlo;
mod packed;
mod progress;
mod run;
mod scenario;
mod settings;
mod sim;
mod surface;
mod sweep;

/// Panics inside the panic guard (`where_ = "guard"`) or in a worker thread with the GIL
/// released (`"thread"`), to test that a panic reaches Python as `InternalError`.
#[pyfunction]
fn _test_panic(py: Python<'_>, where_: &str) -> PyResult<()> {
    match where_ {
        "guard" => errors::guard("_test_panic", || -> PyResult<()> { panic!("test panic") }),
        _ => py
            .detach(|| {
                std::panic::catch_unwind(|| {
                    std::thread::scope(|s| {
                        let h = s.spawn(|| -> () { panic!("test panic in a thread") });
                        if let Err(p) = h.join() {
                            std::panic::resume_unwind(p);
                        }
                    })
                })
            })
            .map_err(|p| {
                errors::InternalError::new_err(format!(
                    "_test_panic: Rust panic: {}",
                    errors::panic_text(p.as_ref())
                ))
            }),
    }
}

/// The native part of the `ahpf` package.
#[pymodule]
fn _ahpf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HAS_LIVE", sim::HAS_LIVE)?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<surface::Surface>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<sim::Simulation>()?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sim::read_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(sim::markdown_table, m)?)?;
    m.add_function(wrap_pyfunction!(sim::metrics_keys, m)?)?;
    m.add_function(wrap_pyfunction!(sim::trace_fields, m)?)?;
    m.add_function(wrap_pyfunction!(data::tip_error, m)?)?;
    m.add_function(wrap_pyfunction!(data::in_window, m)?)?;
    m.add_function(wrap_pyfunction!(data::tip_error_normal_tangential, m)?)?;
    m.add_function(wrap_pyfunction!(_test_panic, m)?)?;
    m.add("StepError", py.get_type::<errors::StepError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add("InternalError", py.get_type::<errors::InternalError>())?;
    data::add(m)?;
    montecarlo::add(m)?;
    Ok(())
}
