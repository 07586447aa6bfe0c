//! Rust data to Python: JSON values, metrics, controller estimates (trace columns: `columns`).

pub use crate::columns::{make_trace, sample_dict, trace_columns};

use ahpf_core::{Diagnostics, State};
use ahpf_sim::metrics::{ExtraMetrics, Metrics};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// A JSON value as plain Python objects (`null` → `None`).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

static JSON_LOADS: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();

/// Metrics as a dict: `json.loads` of the line `ahpf-sim run --json` prints for them (same
/// keys in the same order, same values; `null`, i.e. not applicable, is `None`).
pub fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyAny>> {
    let loads = JSON_LOADS.get_or_try_init(py, || {
        py.import("json")?.getattr("loads").map(Bound::unbind)
    })?;
    loads.bind(py).call1((metrics_json(m)?,))
}

/// The metrics' JSON line, exactly as `ahpf-sim run --json` prints it.
pub fn metrics_json(m: &Metrics) -> PyResult<String> {
    serde_json::to_string(m).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
}

/// The extra metrics as a dict.
pub fn extra_dict<'py>(py: Python<'py>, e: &ExtraMetrics) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    d.set_item("com_to_centroid_mm", e.com_to_centroid_mm)?;
    d.set_item("all_finite", e.all_finite)?;
    Ok(d.into_any())
}

fn vec_py<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.collect()).into_any()
}

/// One estimate or diagnostic signal of a controller state by name (see [`STATE_KEYS`]).
pub fn state_item<'py>(
    py: Python<'py>,
    st: &State<f64>,
    g: &Diagnostics<f64>,
    name: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let e = st.estimates();
    let f = |x: f64| -> PyResult<Bound<'py, PyAny>> { Ok(x.into_pyobject(py)?.into_any()) };
    Ok(match name {
        "theta_k" => vec_py(py, e.theta_k.iter().copied()),
        "theta_d" => Array2::from_shape_fn((2, 9), |(i, j)| e.theta_d[i][j])
            .into_pyarray(py)
            .into_any(),
        "theta_jod" => vec_py(py, e.theta_jod.iter().copied()),
        "theta_ft" => vec_py(py, e.theta_ft.iter().copied()),
        "theta_fi" => vec_py(py, e.theta_fi.iter().copied()),
        "com_eq19" => vec_py(py, g.com_eq19.iter().copied()),
        "com_rls" => vec_py(py, g.com_rls.iter().copied()),
        "mass_rls" => f(g.mass_rls_kg)?,
        "inertia_rls" => f(g.inertia_rls_kgm2)?,
        "mass_contact" => f(g.mass_contact_kg)?,
        "lambda_t_hat" => f(g.lambda_t_hat)?,
        "lambda_i" => f(g.lambda_i)?,
        "in_contact" => pyo3::types::PyBool::new(py, g.in_contact)
            .to_owned()
            .into_any(),
        "dl_ft" => f(g.dl_ft)?,
        "dl_fi" => f(g.dl_fi)?,
        "s" => vec_py(py, g.s.iter().copied()),
        "qd_r" => vec_py(py, g.qd_r.iter().copied()),
        "xd_t_hat" => vec_py(py, g.xd_t_hat.iter().copied()),
        "rt_jt" => vec_py(py, g.rt_jt.iter().copied()),
        "com_f_hat" => Array2::from_shape_fn((3, 2), |(i, j)| st.com_estimator().f_hat[i][j])
            .into_pyarray(py)
            .into_any(),
        "steps" => st.steps().into_pyobject(py)?.into_any(),
        _ => {
            return Err(pyo3::exceptions::PyKeyError::new_err(format!(
                "no estimate named `{name}`"
            )));
        }
    })
}

/// Every estimate and diagnostic signal as a dict keyed by [`STATE_KEYS`].
pub fn state_dict<'py>(
    py: Python<'py>,
    st: &State<f64>,
    g: &Diagnostics<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for k in STATE_KEYS {
        d.set_item(k, state_item(py, st, g, k)?)?;
    }
    Ok(d)
}

/// The names accepted by [`state_item`], in order.
pub const STATE_KEYS: [&str; 21] = [
    "theta_k",
    "theta_d",
    "theta_jod",
    "theta_ft",
    "theta_fi",
    "com_eq19",
    "com_rls",
    "mass_rls",
    "inertia_rls",
    "mass_contact",
    "lambda_t_hat",
    "lambda_i",
    "in_contact",
    "dl_ft",
    "dl_fi",
    "s",
    "qd_r",
    "xd_t_hat",
    "rt_jt",
    "com_f_hat",
    "steps",
];
