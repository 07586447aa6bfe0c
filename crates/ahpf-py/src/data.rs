//! What Python needs to know about the Rust side, exported rather than copied: trace
//! columns with their shapes and meaning, option and estimate names, the paper system's
//! constants, the defaults of a run, and the derived tip errors (with the core's angle
//! wrap).

use ahpf_core::config::paper_system;
use ahpf_core::grasp::wrap_angle;
use ahpf_sim::metrics::{METRIC_HEADERS, WINDOW_S, Window};
use ahpf_sim::{Preset, RunOptions, ScenarioId, Scheme};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::columns::columns;
use crate::introspect::struct_fields;
use crate::packed::PACKED_INPUTS;
use crate::settings::controller::{GAIN_KEYS, preset_names};
use crate::settings::run::{MAX_DURATION_S, RunSettings};

/// The paper system (`ahpf_core::config::paper_system`) as a dict.
fn paper_system_dict<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("link_lengths_m", paper_system::LINK_LENGTHS_M.to_vec())?;
    d.set_item("link_masses_kg", paper_system::LINK_MASSES_KG.to_vec())?;
    d.set_item("object_mass_kg", paper_system::OBJECT_MASS_KG)?;
    d.set_item("object_inertia_kgm2", paper_system::OBJECT_INERTIA_KGM2)?;
    d.set_item("initial_fraction", paper_system::INITIAL_FRACTION)?;
    d.set_item(
        "tip_to_centroid_m",
        paper_system::TIP_TO_CENTROID_M.to_vec(),
    )?;
    d.set_item("grasp_distance_m", paper_system::GRASP_DISTANCE_M)?;
    d.set_item("tip_distance_m", paper_system::TIP_DISTANCE_M)?;
    d.set_item("gravity_mps2", ahpf_core::GRAVITY_M_PER_S2)?;
    Ok(d)
}

/// The defaults of a run (`RunOptions::new(S1, ahpf)`: what `Simulation()` and
/// `ahpf-sim run` use when an option is not given).
fn defaults_dict<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let o =
        RunOptions::new(ScenarioId::S1, Scheme::Ahpf).map_err(|e| crate::errors::run_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("duration_s", o.scenario.duration_s)?;
    d.set_item("dt_s", o.plant.dt_s)?;
    d.set_item("substeps", o.plant.substeps)?;
    d.set_item("solver_iterations", o.plant.solver_iterations)?;
    d.set_item("layout", o.plant.layout.name())?;
    d.set_item(
        "contact_stiffness_n_per_m",
        o.plant.params.contact_stiffness_n_per_m,
    )?;
    d.set_item("object_mass_kg", o.plant.params.object_mass_kg)?;
    d.set_item("link_lengths_m", o.plant.params.link_lengths_m.to_vec())?;
    d.set_item("blend_s", 1.0)?;
    d.set_item("gains", Preset::default().name())?;
    d.set_item("metric_window_s", (WINDOW_S.0, WINDOW_S.1))?;
    d.set_item("max_duration_s", MAX_DURATION_S)?;
    Ok(d)
}

/// Adds the exported data to the module.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let cols = columns();
    m.add("GAIN_KEYS", GAIN_KEYS.to_vec())?;
    m.add("CHANNELS", ahpf_sim::mcap::CHANNELS.to_vec())?;
    m.add("GAIN_PRESETS", preset_names())?;
    m.add("SPEC_KEYS", struct_fields::<RunSettings>())?;
    m.add("ESTIMATE_KEYS", crate::convert::STATE_KEYS.to_vec())?;
    m.add("METRIC_HEADERS", METRIC_HEADERS.to_vec())?;
    m.add(
        "TRACE_COLUMNS",
        cols.iter()
            .map(|c| (c.name, c.shape.to_vec()))
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "TRACE_DESCRIPTIONS",
        cols.iter()
            .map(|c| (c.name, c.description))
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "PACKED_INPUTS",
        PACKED_INPUTS
            .iter()
            .map(|(n, s)| (*n, s.to_vec()))
            .collect::<Vec<_>>(),
    )?;
    m.add("PAPER_SYSTEM", paper_system_dict(py)?)?;
    m.add("DEFAULTS", defaults_dict(py)?)?;
    Ok(())
}

fn rows<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    name: &str,
    cols: usize,
) -> PyResult<numpy::ndarray::ArrayView2<'a, f64>> {
    let v = a.as_array();
    if v.ncols() != cols {
        return Err(PyValueError::new_err(format!(
            "argument `{name}` must have shape (N, {cols}), got {:?}",
            v.shape()
        )));
    }
    Ok(v)
}

/// Whether each time of `t_s` lies in `[t0, t1]` as the metrics take a window
/// (`ahpf_sim::metrics::Window::contains`: both ends included to 1 ns).
#[pyfunction]
pub fn in_window<'py>(
    py: Python<'py>,
    t_s: PyReadonlyArray1<'py, f64>,
    t0: f64,
    t1: f64,
) -> Bound<'py, PyArray1<bool>> {
    let w = Window::new(t0, t1);
    let t = t_s.as_array();
    t.mapv(|t| w.contains(t)).into_pyarray(py)
}

/// Desired minus true tip pose per sample, `(N, 3)`: x, y in m, the heading wrapped to
/// (−π, π] rad by the core's `wrap_angle`.
#[pyfunction]
pub fn tip_error<'py>(
    py: Python<'py>,
    x_td: PyReadonlyArray2<'py, f64>,
    x_t: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (d, t) = (rows(&x_td, "x_td", 3)?, rows(&x_t, "x_t", 3)?);
    if d.nrows() != t.nrows() {
        return Err(PyValueError::new_err("`x_td` and `x_t` differ in length"));
    }
    let e = Array2::from_shape_fn((d.nrows(), 3), |(k, i)| {
        let v = d[(k, i)] - t[(k, i)];
        if i == 2 { wrap_angle(v) } else { v }
    });
    Ok(e.into_pyarray(py))
}

/// The tip position error `x_td − x_t` along the surface normal and tangent per sample,
/// `(N, 2)` m: `e_n = e·n`, `e_t = e × n` (as the metrics' `tip_tan_rms_mm`,
/// `tip_normal_rms_mm`); zero where the normal is zero (free space).
#[pyfunction]
pub fn tip_error_normal_tangential<'py>(
    py: Python<'py>,
    x_td: PyReadonlyArray2<'py, f64>,
    x_t: PyReadonlyArray2<'py, f64>,
    normal: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (d, t, n) = (
        rows(&x_td, "x_td", 3)?,
        rows(&x_t, "x_t", 3)?,
        rows(&normal, "normal", 2)?,
    );
    if d.nrows() != t.nrows() || d.nrows() != n.nrows() {
        return Err(PyValueError::new_err(
            "`x_td`, `x_t` and `normal` differ in length",
        ));
    }
    let out = Array2::from_shape_fn((d.nrows(), 2), |(k, i)| {
        let e = [d[(k, 0)] - t[(k, 0)], d[(k, 1)] - t[(k, 1)]];
        let (nx, ny) = (n[(k, 0)], n[(k, 1)]);
        if i == 0 {
            e[0] * nx + e[1] * ny
        } else {
            -e[0] * ny + e[1] * nx
        }
    });
    Ok(out.into_pyarray(py))
}
