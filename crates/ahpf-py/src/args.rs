//! Argument conversion of the controller's per-call inputs: numpy arrays (or anything
//! `numpy.asarray` turns into a real array) to fixed-size Rust arrays, with errors that name
//! the argument. (Keyword options go through serde: `settings`.)

use numpy::prelude::*;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyString};

static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

/// The `numpy` module (imported once).
pub fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    Ok(NUMPY
        .get_or_try_init(py, || py.import("numpy").map(Bound::unbind))?
        .bind(py))
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// Turns a non-`float64` input into a `float64` array, accepting only real (integer or float)
/// dtypes: booleans, complex numbers, strings and objects raise `TypeError`.
fn coerce<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let arr: Bound<'py, PyAny> = if obj.cast::<PyUntypedArray>().is_ok() {
        obj.clone()
    } else {
        match numpy(py)?.call_method1("asarray", (obj,)) {
            Ok(a) => a,
            Err(e) => {
                let msg = format!(
                    "argument `{name}`: cannot be converted to a float array ({})",
                    e.value(py)
                );
                return Err(if e.is_instance_of::<PyValueError>(py) {
                    PyValueError::new_err(msg)
                } else {
                    PyTypeError::new_err(msg)
                });
            }
        }
    };
    let untyped = arr.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!("argument `{name}` must be a numpy array of floats"))
    })?;
    let dtype = untyped.dtype();
    match dtype.kind() {
        b'f' | b'i' | b'u' => {}
        _ => {
            let dname = dtype
                .str()
                .map(|s| s.to_string())
                .unwrap_or_else(|_| "?".into());
            return Err(PyTypeError::new_err(format!(
                "argument `{name}` must hold real numbers (float64), got dtype {dname}"
            )));
        }
    }
    let f = arr.call_method1("astype", ("float64",))?;
    f.cast_into::<PyArrayDyn<f64>>().map_err(|_| {
        PyTypeError::new_err(format!("argument `{name}` must be a numpy array of floats"))
    })
}

fn copy_view<const N: usize>(
    view: numpy::ndarray::ArrayViewD<'_, f64>,
    name: &str,
    shape: &[usize],
    finite: bool,
) -> PyResult<[f64; N]> {
    if view.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "argument `{name}` must have shape {}, got {}",
            shape_str(shape),
            shape_str(view.shape())
        )));
    }
    let mut out = [0.0; N];
    for (k, (o, v)) in out.iter_mut().zip(view.iter()).enumerate() {
        if finite && !v.is_finite() {
            return Err(PyValueError::new_err(format!(
                "argument `{name}` holds a non-finite value ({v}) at flat index {k}"
            )));
        }
        *o = *v;
    }
    Ok(out)
}

fn copy_checked<const N: usize>(
    a: &PyReadonlyArrayDyn<'_, f64>,
    name: &str,
    shape: &[usize],
    finite: bool,
) -> PyResult<[f64; N]> {
    copy_view(a.as_array(), name, shape, finite)
}

/// A real array of exactly `shape` (`N` elements, C order), every entry finite.
pub fn floats<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    shape: &[usize],
) -> PyResult<[f64; N]> {
    floats_opt::<N>(obj, name, shape, true)
}

/// Like [`floats`], optionally allowing non-finite entries.
pub fn floats_opt<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    shape: &[usize],
    finite: bool,
) -> PyResult<[f64; N]> {
    debug_assert_eq!(shape.iter().product::<usize>(), N);
    // Fast path: already a float64 array (no Python-level conversion call).
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        let ro = a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("argument `{name}` cannot be read: {e}")))?;
        return copy_checked(&ro, name, shape, finite);
    }
    let a = coerce(obj, name)?;
    let ro = a
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("argument `{name}` cannot be read: {e}")))?;
    copy_checked(&ro, name, shape, finite)
}

/// A real number (int or float, not bool); non-finite values are accepted (the caller validates).
pub fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "argument `{name}` must be a real number, got bool"
        )));
    }
    obj.extract::<f64>().map_err(|_| {
        PyTypeError::new_err(format!(
            "argument `{name}` must be a real number, got {}",
            type_name(obj)
        ))
    })
}

/// A finite real number.
pub fn finite_real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let v = real(obj, name)?;
    check_finite(v, name)
}

/// `v` if finite, else a `ValueError` naming `name`.
pub fn check_finite(v: f64, name: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "argument `{name}` must be finite, got {v}"
        )))
    }
}

/// A string (for option names).
pub fn string(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    if !obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "argument `{name}` must be a str, got {}",
            type_name(obj)
        )));
    }
    obj.extract::<String>()
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// One of `choices` (case-insensitive), else a `ValueError` naming `name`.
pub fn choice(obj: &Bound<'_, PyAny>, name: &str, choices: &[&str]) -> PyResult<String> {
    let s = string(obj, name)?;
    let lower = s.to_ascii_lowercase();
    if choices.contains(&lower.as_str()) {
        Ok(lower)
    } else {
        Err(PyValueError::new_err(format!(
            "argument `{name}`: unknown value `{s}` (expected one of: {})",
            choices.join(", ")
        )))
    }
}
