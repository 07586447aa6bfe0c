//! Rust data to Python: trace columns as numpy arrays, JSON values, controller estimates.

use ahpf_core::State;
use ahpf_sim::metrics::{ExtraMetrics, Metrics};
use ahpf_sim::{Sample, Trace};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// The trace columns in the order of [`Trace`], as `(name, shape of one sample)`.
pub const COLUMNS: [(&str, &[usize]); 32] = [
    ("t_s", &[]),
    ("q", &[6]),
    ("qd", &[6]),
    ("tau", &[6]),
    ("x_t", &[3]),
    ("x_td", &[3]),
    ("xd_t", &[3]),
    ("xd_td", &[3]),
    ("lambda_id", &[]),
    ("lambda_td", &[]),
    ("lambda_i_true", &[]),
    ("lambda_i_meas", &[]),
    ("internal_other", &[]),
    ("lambda_t_true", &[]),
    ("lambda_t_hat", &[]),
    ("penetration_m", &[]),
    ("normal", &[2]),
    ("in_contact", &[]),
    ("com_true", &[2]),
    ("centroid_true", &[2]),
    ("com_eq19", &[2]),
    ("com_rls", &[2]),
    ("mass_rls_kg", &[]),
    ("theta_k", &[6]),
    ("theta_d", &[18]),
    ("theta_jod", &[14]),
    ("theta_ft", &[7]),
    ("theta_fi", &[7]),
    ("dl_ft", &[]),
    ("dl_fi", &[]),
    ("chain_violation_m", &[]),
    ("joints_xy", &[8, 2]),
];

fn col1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn col2<'py, const N: usize>(py: Python<'py>, v: &[[f64; N]]) -> PyResult<Bound<'py, PyAny>> {
    let flat = v.as_flattened().to_vec();
    let a = Array2::from_shape_vec((v.len(), N), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

fn col3<'py, const N: usize, const M: usize>(
    py: Python<'py>,
    v: &[[[f64; M]; N]],
) -> PyResult<Bound<'py, PyAny>> {
    let flat = v.as_flattened().as_flattened().to_vec();
    let a = Array3::from_shape_vec((v.len(), N, M), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

fn colb<'py>(py: Python<'py>, v: &[bool]) -> Bound<'py, PyAny> {
    Array1::from_vec(v.to_vec()).into_pyarray(py).into_any()
}

/// Every column of `t` as a numpy array, keyed by its name.
pub fn trace_columns<'py>(py: Python<'py>, t: &Trace) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    macro_rules! put {
        ($name:ident, 1) => {
            d.set_item(stringify!($name), col1(py, &t.$name))?
        };
        ($name:ident, 2) => {
            d.set_item(stringify!($name), col2(py, &t.$name)?)?
        };
        ($name:ident, 3) => {
            d.set_item(stringify!($name), col3(py, &t.$name)?)?
        };
        ($name:ident, b) => {
            d.set_item(stringify!($name), colb(py, &t.$name))?
        };
    }
    put!(t_s, 1);
    put!(q, 2);
    put!(qd, 2);
    put!(tau, 2);
    put!(x_t, 2);
    put!(x_td, 2);
    put!(xd_t, 2);
    put!(xd_td, 2);
    put!(lambda_id, 1);
    put!(lambda_td, 1);
    put!(lambda_i_true, 1);
    put!(lambda_i_meas, 1);
    put!(internal_other, 1);
    put!(lambda_t_true, 1);
    put!(lambda_t_hat, 1);
    put!(penetration_m, 1);
    put!(normal, 2);
    put!(in_contact, b);
    put!(com_true, 2);
    put!(centroid_true, 2);
    put!(com_eq19, 2);
    put!(com_rls, 2);
    put!(mass_rls_kg, 1);
    put!(theta_k, 2);
    put!(theta_d, 2);
    put!(theta_jod, 2);
    put!(theta_ft, 2);
    put!(theta_fi, 2);
    put!(dl_ft, 1);
    put!(dl_fi, 1);
    put!(chain_violation_m, 1);
    put!(joints_xy, 3);
    Ok(d)
}

/// One sample as a dict: floats, a bool, and numpy arrays for the vector fields.
pub fn sample_dict<'py>(py: Python<'py>, s: &Sample) -> PyResult<Bound<'py, PyDict>> {
    let mut t = Trace::default();
    t.push(s);
    let cols = trace_columns(py, &t)?;
    let out = PyDict::new(py);
    for (name, shape) in COLUMNS {
        let first = cols.as_any().get_item(name)?.get_item(0)?;
        if shape.is_empty() {
            // A Python float or bool, not a numpy scalar.
            out.set_item(name, first.call_method0("item")?)?;
        } else {
            out.set_item(name, first)?;
        }
    }
    Ok(out)
}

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
    name: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let e = st.estimates();
    let g = st.diagnostics();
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
pub fn state_dict<'py>(py: Python<'py>, st: &State<f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for k in STATE_KEYS {
        d.set_item(k, state_item(py, st, k)?)?;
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

/// Builds an `ahpf.trace.Trace`.
pub fn make_trace<'py>(
    py: Python<'py>,
    columns: Bound<'py, PyDict>,
    metrics: Bound<'py, PyAny>,
    extra: Bound<'py, PyAny>,
    fault: Bound<'py, PyAny>,
    info: Bound<'py, PyAny>,
    complete: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let cls = py.import("ahpf.trace")?.getattr("Trace")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("metrics", metrics)?;
    kwargs.set_item("extra", extra)?;
    kwargs.set_item("fault", fault)?;
    kwargs.set_item("info", info)?;
    kwargs.set_item("complete", complete)?;
    cls.call((columns,), Some(&kwargs))
}
