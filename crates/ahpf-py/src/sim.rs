//! `Simulation`: one closed-loop run, step by step or to the end; the MCAP reader and the
//! metrics helpers.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use ahpf_sim::mcap;
use ahpf_sim::metrics;
use ahpf_sim::{Simulation as SimSimulation, Trace};
use numpy::IntoPyArray;
use numpy::PyArray1;
use numpy::ndarray::Array2;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::args;
use crate::convert;
use crate::errors;
use crate::introspect::struct_fields;
use crate::run::{RunSpec, fault_py, info_py, outcome_py, run_to_end};
use crate::scenario::Scenario;
use crate::settings::{self, run::RunSettings};

fn path_arg(p: &Bound<'_, PyAny>, name: &str) -> PyResult<PathBuf> {
    p.extract::<PathBuf>().map_err(|_| {
        PyTypeError::new_err(format!(
            "argument `{name}` must be a path (str or os.PathLike), got {}",
            args::type_name(p)
        ))
    })
}

/// The Foxglove WebSocket server of a `Simulation(..., live=ADDR)` and how `run()` uses it.
#[cfg(feature = "live")]
struct Live {
    sink: ahpf_sim::mcap::live::LiveSink,
    /// How long `run()` waits for a client to subscribe (`None`: until one does).
    wait: Option<std::time::Duration>,
}

#[cfg(not(feature = "live"))]
struct Live;

/// Starts the live server (`live`: `host:port`, port 0 for any free one).
#[cfg(feature = "live")]
fn start_live(live: &str, realtime: bool, wait_s: Option<f64>) -> PyResult<Live> {
    use ahpf_sim::mcap::live::{LiveOptions, LiveSink};
    let addr: std::net::SocketAddr = live.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "argument `live` must be an address `host:port` (port 0: any free port), got {live:?}"
        ))
    })?;
    let wait = match wait_s {
        None => None,
        Some(s) if s.is_finite() && s >= 0.0 => Some(std::time::Duration::from_secs_f64(s)),
        Some(s) => {
            return Err(PyValueError::new_err(format!(
                "argument `live_wait_s` must be finite and >= 0 (or None: until a client \
                 subscribes), got {s}"
            )));
        }
    };
    let sink = LiveSink::start(LiveOptions {
        addr,
        realtime,
        ..LiveOptions::default()
    })
    .map_err(|e| PyRuntimeError::new_err(format!("cannot start the live server at {addr}: {e}")))?;
    Ok(Live { sink, wait })
}

#[cfg(not(feature = "live"))]
fn start_live(_: &str, _: bool, _: Option<f64>) -> PyResult<Live> {
    Err(PyRuntimeError::new_err(
        "this build of ahpf has no live server (`ahpf.HAS_LIVE` is False): install with \
         MATURIN_PEP517_ARGS=\"--features live\" pip install .",
    ))
}

/// Whether this build serves `Simulation(..., live=...)`.
pub const HAS_LIVE: bool = cfg!(feature = "live");

/// A closed-loop simulation of one scenario: plant, sensors and controller.
#[pyclass(module = "ahpf._ahpf")]
pub struct Simulation {
    spec: RunSpec,
    sim: Option<SimSimulation>,
    live: Option<Live>,
    fault: Option<(f64, ahpf_core::StepError)>,
    finished: bool,
}

impl Simulation {
    fn live(&mut self) -> PyResult<&mut SimSimulation> {
        if self.finished {
            return Err(PyRuntimeError::new_err(
                "the simulation has finished (run() was called, or it failed); build a new one",
            ));
        }
        self.sim.as_mut().ok_or_else(|| {
            PyRuntimeError::new_err("the simulation is no longer usable after an internal error")
        })
    }

    /// The samples of the `step()` calls so far (none once `run()` took the simulation).
    fn recorded(&self) -> &Trace {
        static EMPTY: std::sync::OnceLock<Trace> = std::sync::OnceLock::new();
        self.sim
            .as_ref()
            .map_or_else(|| EMPTY.get_or_init(Trace::default), |s| s.trace())
    }

    fn live_ref(&self) -> PyResult<&SimSimulation> {
        self.sim.as_ref().ok_or_else(|| {
            PyRuntimeError::new_err("the simulation is no longer usable after an internal error")
        })
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (
        scenario="S1",
        controller="ahpf",
        *,
        live=None,
        live_realtime=false,
        live_wait_s=None,
        **options
    ))]
    fn new<'py>(
        py: Python<'py>,
        scenario: &str,
        controller: &str,
        live: Option<&str>,
        live_realtime: bool,
        live_wait_s: Option<f64>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Self> {
        let kw = settings::kwargs_dict(
            py,
            &[
                ("scenario", PyString::new(py, scenario).into_any()),
                ("controller", PyString::new(py, controller).into_any()),
            ],
            options,
            "Simulation",
        )?;
        if kw.contains("mcap")? {
            return Err(PyTypeError::new_err(
                "Simulation() takes no `mcap` option: pass it to run(mcap=...)",
            ));
        }
        let spec = settings::from_py::<RunSettings>(kw.as_any(), "")?.spec()?;
        let sim = errors::guard("Simulation()", || {
            SimSimulation::new(spec.opts.clone()).map_err(|e| errors::run_error(&e))
        })?;
        let live = live
            .map(|a| start_live(a, live_realtime, live_wait_s))
            .transpose()?;
        Ok(Self {
            spec,
            sim: Some(sim),
            live,
            fault: None,
            finished: false,
        })
    }

    /// One control period: sensors → controller → plant. Returns the period's sample as a
    /// dict (the `Trace` column names; floats, a bool and numpy arrays). Raises `StepError`
    /// if the controller rejects its input (the plant is then not advanced) and
    /// `SimulationError` if the plant fails.
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.live()?;
        let r = catch_unwind(AssertUnwindSafe(|| sim.step()));
        match r {
            Err(p) => {
                self.sim = None;
                Err(errors::InternalError::new_err(format!(
                    "Simulation.step: Rust panic: {}",
                    errors::panic_text(p.as_ref())
                )))
            }
            Ok(Err(e)) => {
                self.finished = true;
                Err(errors::run_error(&e))
            }
            Ok(Ok(Err(e))) => {
                let t = sim_time(self.sim.as_ref());
                self.fault = Some((t, e));
                Err(errors::step_error(py, &e))
            }
            Ok(Ok(Ok(s))) => convert::sample_dict(py, &s),
        }
    }

    /// Advances the plant one period under the joint torques ``tau`` (6, N·m, arm 1 first)
    /// without the simulation's own controller: close your own controller (``Controller``)
    /// around this plant, reading ``plant_state()``. Raises ``SimulationError`` if the plant
    /// fails, ``ValueError`` for a torque that is not 6 finite numbers.
    fn apply_torque(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        let tau = crate::args::floats::<6>(tau, "tau", &[6])?;
        let sim = self.live()?;
        match catch_unwind(AssertUnwindSafe(|| sim.apply_torque(&tau))) {
            Err(p) => {
                self.sim = None;
                Err(errors::InternalError::new_err(format!(
                    "Simulation.apply_torque: Rust panic: {}",
                    errors::panic_text(p.as_ref())
                )))
            }
            Ok(r) => r.map_err(|e| errors::run_error(&e)),
        }
    }

    /// Runs to the scenario's end (continuing after any `step()` calls) with the GIL
    /// released, writing an MCAP trace to `mcap` if given. Returns the whole run as a
    /// `Trace` with `.metrics`; a controller fault ends the run early and is reported in
    /// `.fault` as `(t_s, message)`.
    #[pyo3(signature = (mcap=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        mcap: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut spec = self.spec.clone();
        if let Some(m) = mcap.filter(|m| !m.is_none()) {
            spec.mcap = Some(path_arg(&m, "mcap")?);
        }
        self.live()?;
        let mut sim = self
            .sim
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("no simulation"))?;
        self.finished = true;
        let live = self.live.take();
        let outcome = py.detach(move || {
            catch_unwind(AssertUnwindSafe(move || run_live(&spec, &mut sim, live)))
        });
        let outcome = match outcome {
            Err(p) => {
                return Err(errors::InternalError::new_err(format!(
                    "Simulation.run: Rust panic: {}",
                    errors::panic_text(p.as_ref())
                )));
            }
            Ok(Err(e)) => return Err(errors::run_error(&e)),
            Ok(Ok(o)) => o,
        };
        let mut outcome = outcome;
        if outcome.result.fault.is_none() {
            outcome.result.fault = self.fault.take();
        }
        outcome_py(py, &outcome, true)
    }

    /// The samples of the `step()` calls so far as a `Trace` (no metrics).
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::make_trace(
            py,
            convert::trace_columns(py, self.recorded())?,
            py.None().into_bound(py),
            py.None().into_bound(py),
            fault_py(py, &self.fault)?,
            info_py(py, &self.spec.info())?,
            true,
        )
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(&self) -> PyResult<f64> {
        Ok(self.live_ref()?.time_s())
    }

    /// Control periods taken so far.
    #[getter]
    fn steps(&self) -> usize {
        self.recorded().len()
    }

    /// Control periods in the whole scenario.
    #[getter]
    fn total_steps(&self) -> PyResult<usize> {
        Ok(self.live_ref()?.total_steps())
    }

    /// Control period, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        self.spec.opts.plant.dt_s
    }

    /// The live server's address to give Foxglove (`ws://host:port`), or `None` without
    /// `live=` or once `run()` has ended it.
    #[getter]
    fn live_url(&self) -> Option<String> {
        #[cfg(feature = "live")]
        return self.live.as_ref().map(|l| l.sink.url());
        #[cfg(not(feature = "live"))]
        return None;
    }

    /// The scenario.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.spec.opts.scenario,
        }
    }

    /// `"ahpf"` or `"chpf"`.
    #[getter]
    fn controller(&self) -> &'static str {
        self.spec.opts.controller.name()
    }

    /// The run description stored in MCAP traces (scenario, controller, options).
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        info_py(py, &self.spec.info())
    }

    /// The controller's estimates and diagnostics now (see `Controller.estimates()`).
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.live_ref()?;
        convert::state_dict(py, sim.controller_state(), sim.last_diagnostics())
    }

    /// The plant's exact state now: a dict of `t_s`, `q`, `qd`, `x_e` (2, 3), `xd_e` (2, 3),
    /// `x_t`, `xd_t`, `f_e` (2, 3), `com`, `object_angle`, `contact_force`, `penetration_m`,
    /// `chain_violation_m`, `chain_violation_rad`.
    fn plant_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.live_ref()?.plant_state();
        let d = PyDict::new(py);
        let m23 =
            |a: [[f64; 3]; 2]| Array2::from_shape_fn((2, 3), |(i, j)| a[i][j]).into_pyarray(py);
        d.set_item("t_s", s.t_s)?;
        d.set_item("q", PyArray1::from_slice(py, &s.q))?;
        d.set_item("qd", PyArray1::from_slice(py, &s.qd))?;
        d.set_item("x_e", m23(s.x_e))?;
        d.set_item("xd_e", m23(s.xd_e))?;
        d.set_item("x_t", PyArray1::from_slice(py, &s.x_t))?;
        d.set_item("xd_t", PyArray1::from_slice(py, &s.xd_t))?;
        d.set_item("f_e", m23(s.f_e))?;
        d.set_item("com", PyArray1::from_slice(py, &s.com))?;
        d.set_item("object_angle", s.object_angle)?;
        d.set_item("contact_force", PyArray1::from_slice(py, &s.contact_force))?;
        d.set_item("penetration_m", s.penetration_m)?;
        d.set_item("chain_violation_m", s.chain_violation_m)?;
        d.set_item("chain_violation_rad", s.chain_violation_rad)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, {:?}, gains={:?}, steps={})",
            self.spec.opts.scenario.id.name(),
            self.spec.opts.controller.name(),
            self.spec.gains_name,
            self.recorded().len()
        )
    }
}

/// `run_to_end`, streaming to the live server if there is one: the run starts once a client
/// subscribes (or the wait ends), and the server stops after the run, giving the clients a
/// moment to take the last messages.
#[cfg(feature = "live")]
fn run_live(
    spec: &RunSpec,
    sim: &mut SimSimulation,
    live: Option<Live>,
) -> Result<crate::run::Outcome, ahpf_sim::runner::RunError> {
    use ahpf_sim::runner::RunError;
    let Some(mut live) = live else {
        return run_to_end(spec, sim, None);
    };
    live.sink
        .begin_run(&spec.info())
        .map_err(|e| RunError::Sink(e.to_string()))?;
    live.sink.wait_for_subscriber(live.wait);
    let out = run_to_end(spec, sim, Some(&mut live.sink));
    live.sink.stop(std::time::Duration::from_millis(300));
    out
}

#[cfg(not(feature = "live"))]
fn run_live(
    spec: &RunSpec,
    sim: &mut SimSimulation,
    _: Option<Live>,
) -> Result<crate::run::Outcome, ahpf_sim::runner::RunError> {
    run_to_end(spec, sim, None)
}

fn sim_time(sim: Option<&SimSimulation>) -> f64 {
    sim.map_or(f64::NAN, |s| s.time_s())
}

/// Reads an MCAP trace written by `ahpf-sim` (or `Simulation.run(mcap=...)`) into a `Trace`.
/// A truncated file gives every complete sample, with `complete = False`.
#[pyfunction]
pub fn read_mcap<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let p = path.clone();
    let file = py
        .detach(move || catch_unwind(AssertUnwindSafe(|| mcap::read_trace_file(&p))))
        .map_err(|pan| {
            errors::InternalError::new_err(format!(
                "read_mcap: Rust panic: {}",
                errors::panic_text(pan.as_ref())
            ))
        })?;
    let file = file.map_err(|e| match e {
        mcap::McapTraceError::Io(io) => {
            pyo3::exceptions::PyOSError::new_err(format!("{}: {io}", path.display()))
        }
        other => PyValueError::new_err(format!("{}: {other}", path.display())),
    })?;
    let metrics = match &file.metrics {
        Some(m) => convert::metrics_dict(py, m)?,
        None => py.None().into_bound(py),
    };
    let info = match &file.info {
        Some(i) => info_py(py, i)?,
        None => py.None().into_bound(py),
    };
    convert::make_trace(
        py,
        convert::trace_columns(py, &file.trace)?,
        metrics,
        py.None().into_bound(py),
        py.None().into_bound(py),
        info,
        file.complete,
    )
}

/// The Markdown table of several runs' metrics, exactly as `ahpf-sim run --all` prints it.
/// `metrics` is a list of metrics dicts (as in `Trace.metrics`).
#[pyfunction]
pub fn markdown_table(py: Python<'_>, metrics: &Bound<'_, PyAny>) -> PyResult<String> {
    let json = py.import("json")?;
    let mut runs = Vec::new();
    for (i, m) in metrics.try_iter()?.enumerate() {
        let s: String = json.call_method1("dumps", (m?,))?.extract()?;
        let parsed: ahpf_sim::Metrics = serde_json::from_str(&s).map_err(|e| {
            PyValueError::new_err(format!("argument `metrics[{i}]`: not a metrics dict: {e}"))
        })?;
        runs.push(parsed);
    }
    Ok(metrics::markdown_table(&runs))
}

/// The metrics' keys, in the order `ahpf-sim run --json` prints them (the fields of
/// `ahpf_sim::Metrics`).
#[pyfunction]
pub fn metrics_keys() -> Vec<&'static str> {
    struct_fields::<metrics::Metrics>()
}

/// The trace column names as the Rust `Trace` declares them (to check the bindings).
#[pyfunction]
pub fn trace_fields() -> Vec<&'static str> {
    struct_fields::<Trace>()
}
