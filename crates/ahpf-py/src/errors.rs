//! Exceptions: the controller's step errors, simulator errors and caught panics.

use std::panic::{AssertUnwindSafe, catch_unwind};

use ahpf_core::StepError as CoreStepError;
use ahpf_core::error::Input;
use ahpf_sim::plant::SimError;
use ahpf_sim::runner::RunError;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    ahpf,
    StepError,
    PyValueError,
    "A control step rejected its input (or broke down numerically); the controller state is \
     unchanged. `argument` names the offending argument (or None), `kind` the core error."
);

create_exception!(
    ahpf,
    SimulationError,
    PyRuntimeError,
    "The simulated plant failed (diverged, or an internal error)."
);

create_exception!(
    ahpf,
    InternalError,
    PyRuntimeError,
    "A bug: the Rust code panicked. The message says where; the object that raised it is no \
     longer usable."
);

fn input_arg(i: Input) -> String {
    match i {
        Input::JointAngles => "q".into(),
        Input::JointRates => "qd".into(),
        Input::EndEffectorPose(k) => format!("x_e[{k}]"),
        Input::EndEffectorTwist(k) => format!("xd_e[{k}]"),
        Input::TipPose => "x_t".into(),
        Input::TipTwist => "xd_t".into(),
        Input::WristWrench(k) => format!("f_e[{k}]"),
        Input::Reference => "x_td/xd_td/xdd_td/lambda_id/lambda_td".into(),
        Input::Surface => "surface".into(),
        Input::TimeStep => "dt".into(),
    }
}

/// `(argument, kind)` of a step error.
pub fn step_error_parts(e: &CoreStepError) -> (Option<String>, &'static str) {
    match *e {
        CoreStepError::NonFinite(i) => (Some(input_arg(i)), "NonFinite"),
        CoreStepError::InvalidTimeStep => (Some("dt".into()), "InvalidTimeStep"),
        CoreStepError::JointOutOfRange(j) => (Some(format!("q[{j}]")), "JointOutOfRange"),
        CoreStepError::GraspInconsistent { .. } => (Some("x_e".into()), "GraspInconsistent"),
        CoreStepError::TipInconsistent { .. } => (Some("x_t".into()), "TipInconsistent"),
        CoreStepError::WrenchTooLarge(a) => (Some(format!("f_e[{a}]")), "WrenchTooLarge"),
        CoreStepError::RateTooLarge(i) => (Some(input_arg(i)), "RateTooLarge"),
        CoreStepError::SurfaceUndefined => (Some("surface".into()), "SurfaceUndefined"),
        CoreStepError::PseudoinverseFailed(_) => (Some("q".into()), "PseudoinverseFailed"),
        CoreStepError::NonFiniteOutput => (None, "NonFiniteOutput"),
    }
}

/// The message of a step error: the core's text plus the argument it names.
pub fn step_error_message(e: &CoreStepError) -> String {
    match step_error_parts(e) {
        (Some(arg), _) => format!("{e} (argument `{arg}`)"),
        (None, _) => e.to_string(),
    }
}

/// A `StepError` with `argument` and `kind` attributes.
pub fn step_error(py: Python<'_>, e: &CoreStepError) -> PyErr {
    let err = StepError::new_err(step_error_message(e));
    let (arg, kind) = step_error_parts(e);
    let value = err.value(py);
    // Attributes are a convenience; a failure to set them must not hide the error itself.
    let _ = value.setattr("argument", arg);
    let _ = value.setattr("kind", kind);
    err
}

/// A simulator error as a Python exception: configuration errors are `ValueError`.
pub fn run_error(e: &RunError) -> PyErr {
    match e {
        RunError::Config(c) => {
            PyValueError::new_err(format!("invalid controller configuration: {c}"))
        }
        RunError::Sim(s) => sim_error(s),
        RunError::Unrecorded(_) | RunError::Sink(_) | RunError::Tare(_) => {
            SimulationError::new_err(e.to_string())
        }
    }
}

/// A plant error as a Python exception.
pub fn sim_error(e: &SimError) -> PyErr {
    match e {
        SimError::InvalidConfig(_) | SimError::NonFiniteInput(_) => {
            PyValueError::new_err(e.to_string())
        }
        _ => SimulationError::new_err(e.to_string()),
    }
}

/// The text of a panic payload.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// Runs `f`, turning a panic into an `InternalError` naming `what`.
pub fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(InternalError::new_err(format!(
            "{what}: Rust panic: {}",
            panic_text(p.as_ref())
        ))),
    }
}
