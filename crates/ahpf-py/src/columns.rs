//! The trace columns, from the Rust sample schema (`ahpf_sim::trace::FIELDS`, the one list
//! of every field of `Sample`/`Trace` with its meaning, units and shape): the numpy conversion
//! of a trace, a sample's dict and the exported `TRACE_COLUMNS`/`TRACE_DESCRIPTIONS` are all
//! made from it, nothing is listed here.

use ahpf_sim::trace::{Column, FIELDS};
use ahpf_sim::{Sample, Trace};
use numpy::IntoPyArray;
use numpy::ndarray::{ArrayD, IxDyn};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One column: name, shape of one sample, meaning with units.
pub struct ColumnInfo {
    /// Field name (as in `ahpf_sim::Sample`).
    pub name: &'static str,
    /// Shape of one sample (`[]` for a scalar).
    pub shape: &'static [usize],
    /// Meaning and units (the field's doc comment).
    pub description: &'static str,
}

/// Every column, in the order of `Trace`.
pub fn columns() -> Vec<ColumnInfo> {
    FIELDS
        .iter()
        .map(|f| ColumnInfo {
            name: f.name,
            shape: f.shape,
            description: f.description(),
        })
        .collect()
}

fn array<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    dims: &[usize],
    v: &[T],
) -> PyResult<Bound<'py, PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(dims), v.to_vec())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// Every column of `t` as a numpy array (samples along axis 0, then the field's shape), keyed
/// by its name.
pub fn trace_columns<'py>(py: Python<'py>, t: &Trace) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (f, c) in t.columns() {
        let dims: Vec<usize> = std::iter::once(t.len())
            .chain(f.shape.iter().copied())
            .collect();
        let a = match c {
            Column::F64(v) => array(py, &dims, v)?,
            Column::Bool(v) => array(py, &dims, v)?,
        };
        d.set_item(f.name, a)?;
    }
    Ok(d)
}

/// One sample as a dict: floats, a bool, and numpy arrays for the vector fields.
pub fn sample_dict<'py>(py: Python<'py>, s: &Sample) -> PyResult<Bound<'py, PyDict>> {
    let mut t = Trace::default();
    t.push(s);
    let cols = trace_columns(py, &t)?;
    let out = PyDict::new(py);
    for c in columns() {
        let first = cols.as_any().get_item(c.name)?.get_item(0)?;
        if c.shape.is_empty() {
            // A Python float or bool, not a numpy scalar.
            out.set_item(c.name, first.call_method0("item")?)?;
        } else {
            out.set_item(c.name, first)?;
        }
    }
    Ok(out)
}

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
