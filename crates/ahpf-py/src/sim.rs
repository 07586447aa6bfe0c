//! `Scenario`, `Simulation`, `sweep` and the MCAP reader.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ahpf_core::Scheme;
use ahpf_sim::mcap_trace::{self, McapOptions, McapSink, RunInfo};
use ahpf_sim::metrics;
use ahpf_sim::plant::SimError;
use ahpf_sim::runner::{Retraction, RunError, RunResult, SampleSink};
use ahpf_sim::scenario::OffsetStart;
use ahpf_sim::sensors::{SensorConfig, Sensors};
use ahpf_sim::{
    ControllerKind, RunOptions, Scenario as SimScenario, ScenarioId, Simulation as SimSimulation,
    Trace,
};
use numpy::IntoPyArray;
use numpy::PyArray1;
use numpy::ndarray::Array2;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::json;

use crate::args;
use crate::config::{self, ConfigArgs};
use crate::controller::Surface;
use crate::convert;
use crate::errors;

fn scenario_id(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<ScenarioId> {
    let s = args::string(obj, name)?;
    ScenarioId::parse(&s).ok_or_else(|| {
        PyValueError::new_err(format!(
            "argument `{name}`: unknown scenario `{s}` (expected S1, S2 or S3)"
        ))
    })
}

fn offset_start(obj: Option<&Bound<'_, PyAny>>) -> PyResult<OffsetStart> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(OffsetStart::Blend(1.0));
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Ok(if args::boolean(obj, "blend")? {
            OffsetStart::Blend(1.0)
        } else {
            OffsetStart::Step
        });
    }
    let s = args::real(obj, "blend")?;
    if !(s.is_finite() && s > 0.0) {
        return Err(PyValueError::new_err(format!(
            "argument `blend`: a blend length must be finite and > 0 s, got {s} (use \
             blend=False for the raw step)"
        )));
    }
    Ok(OffsetStart::Blend(s))
}

fn positive(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let v = args::real(obj, name)?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "argument `{name}` must be finite and > 0, got {v}"
        )))
    }
}

fn build_scenario(
    id: ScenarioId,
    blend: Option<&Bound<'_, PyAny>>,
    duration_s: Option<&Bound<'_, PyAny>>,
    hold_heading_after_s: Option<&Bound<'_, PyAny>>,
    lambda_id: Option<&Bound<'_, PyAny>>,
    lambda_td: Option<&Bound<'_, PyAny>>,
) -> PyResult<SimScenario> {
    let mut sc = SimScenario::paper(id);
    sc.offset_start = offset_start(blend)?;
    if let Some(d) = duration_s.filter(|o| !o.is_none()) {
        let v = positive(d, "duration_s")?;
        if v > 3600.0 {
            return Err(PyValueError::new_err(format!(
                "argument `duration_s`: {v} s is out of range (at most 3600 s)"
            )));
        }
        sc.duration_s = v;
    }
    if let Some(h) = hold_heading_after_s.filter(|o| !o.is_none()) {
        sc.hold_heading_after_s = Some(args::finite_real(h, "hold_heading_after_s")?);
    }
    if let Some(l) = lambda_id.filter(|o| !o.is_none()) {
        sc.lambda_id_n = args::finite_real(l, "lambda_id")?;
    }
    if let Some(l) = lambda_td.filter(|o| !o.is_none()) {
        sc.lambda_td_n = args::finite_real(l, "lambda_td")?;
    }
    Ok(sc)
}

/// One of the paper's scenarios: desired tip motion, surface and force set points.
#[pyclass(module = "ahpf._ahpf", frozen)]
pub struct Scenario {
    inner: SimScenario,
}

#[pymethods]
impl Scenario {
    #[new]
    #[pyo3(signature = (id="S1", *, blend=None, duration_s=None, hold_heading_after_s=None, lambda_id=None, lambda_td=None))]
    fn new(
        py: Python<'_>,
        id: &str,
        blend: Option<&Bound<'_, PyAny>>,
        duration_s: Option<&Bound<'_, PyAny>>,
        hold_heading_after_s: Option<&Bound<'_, PyAny>>,
        lambda_id: Option<&Bound<'_, PyAny>>,
        lambda_td: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let sid = scenario_id(&pyo3::types::PyString::new(py, id).into_any(), "id")?;
        Ok(Self {
            inner: build_scenario(
                sid,
                blend,
                duration_s,
                hold_heading_after_s,
                lambda_id,
                lambda_td,
            )?,
        })
    }

    /// `"S1"`, `"S2"` or `"S3"`.
    #[getter]
    fn id(&self) -> &'static str {
        self.inner.id.name()
    }

    /// Run length, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s
    }

    /// Desired squeeze force λ_Id, N.
    #[getter]
    fn lambda_id(&self) -> f64 {
        self.inner.lambda_id_n
    }

    /// Desired contact force λ_td, N (0 in S1).
    #[getter]
    fn lambda_td(&self) -> f64 {
        self.inner.lambda_td_n
    }

    /// Whether the tip works on a surface (S2, S3).
    #[getter]
    fn has_contact(&self) -> bool {
        self.inner.id.has_contact()
    }

    /// Length of the smoothstep blend of the start offsets, s, or None for the raw step.
    #[getter]
    fn blend_s(&self) -> Option<f64> {
        match self.inner.offset_start {
            OffsetStart::Blend(s) => Some(s),
            OffsetStart::Step => None,
        }
    }

    /// The surface the controller knows (the plant's environment).
    #[getter]
    fn surface(&self) -> Surface {
        Surface {
            inner: self.inner.surface(),
        }
    }

    /// Desired tip pose, twist and acceleration at `t` (s): three (3,) arrays
    /// `(x m, y m, θ rad)`, `(m/s, m/s, rad/s)`, `(m/s², m/s², rad/s²)`.
    #[allow(clippy::type_complexity)]
    fn desired<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let t = args::check_finite(t, "t")?;
        let d = self.inner.desired(t);
        Ok((
            PyArray1::from_slice(py, &d.x),
            PyArray1::from_slice(py, &d.xd),
            PyArray1::from_slice(py, &d.xdd),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, duration_s={}, blend_s={:?})",
            self.id(),
            self.inner.duration_s,
            self.blend_s()
        )
    }
}

/// Everything one run needs, resolved from the Python options.
#[derive(Clone, Debug)]
pub struct RunSpec {
    opts: RunOptions,
    gains_name: String,
    overrides: Vec<(String, f64)>,
    mcap: Option<PathBuf>,
}

impl RunSpec {
    fn info(&self) -> RunInfo {
        let p = &self.opts.plant.params;
        RunInfo::from_options(&self.opts)
            .with_option("gains", json!(self.gains_name))
            .with_option(
                "raw_step",
                json!(self.opts.scenario.offset_start == OffsetStart::Step),
            )
            .with_option(
                "gain_overrides",
                serde_json::Value::Object(
                    self.overrides
                        .iter()
                        .map(|(k, v)| (k.clone(), json!(v)))
                        .collect(),
                ),
            )
            .with_option("object_mass_kg", json!(p.object_mass_kg))
            .with_option("link_lengths_m", json!(p.link_lengths_m))
            .with_option("writer_frontend", json!("ahpf (Python)"))
    }
}

/// The keys a run spec (a `Simulation`'s keyword arguments, or one entry of `sweep`) takes.
pub const SPEC_KEYS: [&str; 21] = [
    "scenario",
    "controller",
    "gains",
    "rt",
    "sliding",
    "feedforward",
    "contact_mass",
    "limits",
    "vision_filter",
    "substeps",
    "solver_iterations",
    "dt_s",
    "blend",
    "duration_s",
    "hold_heading_after_s",
    "lambda_id",
    "lambda_td",
    "noise",
    "plant",
    "retraction",
    "mcap",
];

const NOISE_KEYS: [&str; 11] = [
    "vision_pos_noise_m",
    "vision_angle_noise_rad",
    "vision_vel_noise",
    "ft_force_noise_n",
    "ft_torque_noise_nm",
    "ft_bias",
    "vision_latency_steps",
    "vision_dropouts",
    "encoder_noise_rad",
    "encoder_rate_noise_rad_s",
    "seed",
];

fn parse_noise(obj: &Bound<'_, PyAny>) -> PyResult<SensorConfig> {
    let d = args::dict(obj, "noise")?;
    let mut c = SensorConfig::default();
    for (k, v) in args::entries(&d, "noise", &NOISE_KEYS)? {
        let name = format!("noise['{k}']");
        match k.as_str() {
            "ft_bias" => {
                let b = args::floats_opt::<6>(&v, &name, &[2, 3], false)?;
                c.ft_bias = [[b[0], b[1], b[2]], [b[3], b[4], b[5]]];
            }
            "vision_latency_steps" => c.vision_latency_steps = args::count(&v, &name)?,
            "seed" => {
                c.seed = v.extract::<u64>().map_err(|_| {
                    PyTypeError::new_err(format!("argument `{name}` must be an int in [0, 2⁶⁴)"))
                })?
            }
            "vision_dropouts" => {
                let list = v.try_iter().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "argument `{name}` must be a list of (t0, t1) windows"
                    ))
                })?;
                c.vision_dropouts.clear();
                for (i, w) in list.enumerate() {
                    let w = w?;
                    let [t0, t1] = args::floats_opt::<2>(&w, &format!("{name}[{i}]"), &[2], false)?;
                    c.vision_dropouts.push((t0, t1));
                }
            }
            _ => {
                let x = args::real(&v, &name)?;
                let slot = match k.as_str() {
                    "vision_pos_noise_m" => &mut c.vision_pos_noise_m,
                    "vision_angle_noise_rad" => &mut c.vision_angle_noise_rad,
                    "vision_vel_noise" => &mut c.vision_vel_noise,
                    "ft_force_noise_n" => &mut c.ft_force_noise_n,
                    "ft_torque_noise_nm" => &mut c.ft_torque_noise_nm,
                    "encoder_noise_rad" => &mut c.encoder_noise_rad,
                    _ => &mut c.encoder_rate_noise_rad_s,
                };
                *slot = x;
            }
        }
    }
    Sensors::try_new(c.clone())
        .map_err(|e| PyValueError::new_err(format!("argument `noise`: {e}")))?;
    Ok(c)
}

const PLANT_KEYS: [&str; 7] = [
    "object_mass_kg",
    "object_inertia_kgm2",
    "link_masses_kg",
    "link_inertias_kgm2",
    "link_com_m",
    "contact_stiffness_n_per_m",
    "gravity_mps2",
];

fn parse_plant(obj: &Bound<'_, PyAny>, opts: &mut RunOptions) -> PyResult<()> {
    let d = args::dict(obj, "plant")?;
    let p = &mut opts.plant.params;
    let pos = |v: f64, name: &str| -> PyResult<f64> {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(PyValueError::new_err(format!(
                "argument `{name}` must be > 0, got {v}"
            )))
        }
    };
    let non_neg = |v: f64, name: &str| -> PyResult<f64> {
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(PyValueError::new_err(format!(
                "argument `{name}` must be >= 0, got {v}"
            )))
        }
    };
    for (k, v) in args::entries(&d, "plant", &PLANT_KEYS)? {
        let name = format!("plant['{k}']");
        match k.as_str() {
            "link_masses_kg" | "link_inertias_kgm2" => {
                let a = args::floats::<3>(&v, &name, &[3])?;
                for x in a {
                    pos(x, &name)?;
                }
                if k == "link_masses_kg" {
                    p.link_masses_kg = a;
                } else {
                    p.link_inertias_kgm2 = a;
                }
            }
            "link_com_m" => p.link_com_m = args::floats::<3>(&v, &name, &[3])?,
            "object_mass_kg" => p.object_mass_kg = pos(args::finite_real(&v, &name)?, &name)?,
            "object_inertia_kgm2" => {
                p.object_inertia_kgm2 = pos(args::finite_real(&v, &name)?, &name)?
            }
            "contact_stiffness_n_per_m" => {
                p.contact_stiffness_n_per_m = non_neg(args::finite_real(&v, &name)?, &name)?
            }
            _ => p.gravity_mps2 = non_neg(args::finite_real(&v, &name)?, &name)?,
        }
    }
    Ok(())
}

/// Builds a run from keyword options (`SPEC_KEYS`).
pub fn parse_spec(kw: &[(String, Bound<'_, PyAny>)]) -> PyResult<RunSpec> {
    let get = |k: &str| {
        kw.iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v)
            .filter(|v| !v.is_none())
    };
    let id = match get("scenario") {
        Some(s) => scenario_id(s, "scenario")?,
        None => ScenarioId::S1,
    };
    let scheme = match get("controller") {
        Some(c) => config::scheme(c, "controller")?,
        None => Scheme::Ahpf,
    };
    let kind = match scheme {
        Scheme::Ahpf => ControllerKind::Ahpf,
        Scheme::Chpf => ControllerKind::Chpf,
    };
    let spec = config::build(
        scheme,
        &ConfigArgs {
            gains: get("gains"),
            rt: get("rt"),
            sliding: get("sliding"),
            feedforward: get("feedforward"),
            contact_mass: get("contact_mass"),
            limits: get("limits"),
            vision_filter: get("vision_filter"),
        },
        ahpf_sim::GainSet::Paper,
    )?;
    let mut opts = RunOptions::new(id, kind).map_err(|e| errors::run_error(&e))?;
    opts.config = spec.config;
    opts.scenario = build_scenario(
        id,
        get("blend"),
        get("duration_s"),
        get("hold_heading_after_s"),
        get("lambda_id"),
        get("lambda_td"),
    )?;
    if let Some(n) = get("substeps") {
        let n = args::count(n, "substeps")?;
        if n == 0 || n > 1000 {
            return Err(PyValueError::new_err(format!(
                "argument `substeps`: {n} is out of range (1 to 1000)"
            )));
        }
        opts.plant.substeps = n;
    }
    if let Some(n) = get("solver_iterations") {
        let n = args::count(n, "solver_iterations")?;
        if n == 0 || n > 100 {
            return Err(PyValueError::new_err(format!(
                "argument `solver_iterations`: {n} is out of range (1 to 100)"
            )));
        }
        opts.plant.solver_iterations = n;
    }
    if let Some(dt) = get("dt_s") {
        let dt = positive(dt, "dt_s")?;
        if dt > 0.1 {
            return Err(PyValueError::new_err(format!(
                "argument `dt_s`: {dt} s is out of range (at most 0.1 s)"
            )));
        }
        opts.plant.dt_s = dt;
    }
    if let Some(n) = get("noise") {
        opts.sensors = parse_noise(n)?;
    }
    if let Some(p) = get("plant") {
        parse_plant(p, &mut opts)?;
    }
    if let Some(r) = get("retraction") {
        let [t0, t1, distance_m] = args::floats::<3>(r, "retraction", &[3])?;
        opts.retraction = Some(Retraction {
            t0_s: t0,
            t1_s: t1,
            distance_m,
        });
    }
    let mcap = match get("mcap") {
        Some(p) => Some(path_arg(p, "mcap")?),
        None => None,
    };
    Ok(RunSpec {
        opts,
        gains_name: spec.gains_name(),
        overrides: spec.overrides,
        mcap,
    })
}

fn spec_from_dict(d: &Bound<'_, PyAny>, name: &str) -> PyResult<RunSpec> {
    let d = args::dict(d, name)?;
    let kw = args::entries(&d, name, &SPEC_KEYS)?;
    parse_spec(&kw)
}

/// The outcome of one run, before conversion to Python.
struct Outcome {
    result: RunResult,
    info: RunInfo,
}

fn mcap_err(path: &std::path::Path, e: impl std::fmt::Display) -> RunError {
    RunError::Sim(SimError::Internal(format!("{}: {e}", path.display())))
}

/// Runs a spec to the end, writing its MCAP if asked (as `ahpf-sim run --out` does).
fn run_spec(spec: &RunSpec) -> Result<Outcome, RunError> {
    run_built(spec, SimSimulation::new(spec.opts.clone())?)
}

/// [`run_spec`] with the simulation already built from `spec.opts`.
fn run_built(spec: &RunSpec, sim: SimSimulation) -> Result<Outcome, RunError> {
    let info = spec.info();
    let result = match &spec.mcap {
        Some(path) => {
            let mut sink = McapSink::create(path, &info, McapOptions::default())
                .map_err(|e| mcap_err(path, e))?;
            let result = sim.run(Some(&mut sink))?;
            sink.write_metrics(&result.metrics)
                .map_err(|e| mcap_err(path, e))?;
            sink.finish().map_err(|e| mcap_err(path, e))?;
            result
        }
        None => sim.run(None)?,
    };
    Ok(Outcome { result, info })
}

fn path_arg(p: &Bound<'_, PyAny>, name: &str) -> PyResult<PathBuf> {
    p.extract::<PathBuf>().map_err(|_| {
        PyTypeError::new_err(format!(
            "argument `{name}` must be a path (str or os.PathLike), got {}",
            args::type_name(p)
        ))
    })
}

fn info_py<'py>(py: Python<'py>, info: &RunInfo) -> PyResult<Bound<'py, PyAny>> {
    let mut v = serde_json::to_value(info).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    if let serde_json::Value::Object(m) = &mut v {
        // As in the MCAP metadata record: `ahpf`/`chpf`, not the Rust variant name.
        m.insert("controller".into(), json!(info.controller.name()));
    }
    convert::json_to_py(py, &v)
}

fn fault_py<'py>(
    py: Python<'py>,
    fault: &Option<(f64, ahpf_core::StepError)>,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(match fault {
        Some((t, e)) => (*t, errors::step_error_message(e))
            .into_pyobject(py)?
            .into_any(),
        None => py.None().into_bound(py),
    })
}

fn outcome_py<'py>(py: Python<'py>, o: &Outcome, keep_trace: bool) -> PyResult<Bound<'py, PyAny>> {
    let empty = Trace::default();
    let trace = if keep_trace { &o.result.trace } else { &empty };
    convert::make_trace(
        py,
        convert::trace_columns(py, trace)?,
        convert::metrics_dict(py, &o.result.metrics)?,
        convert::extra_dict(py, &o.result.extra)?,
        fault_py(py, &o.result.fault)?,
        info_py(py, &o.info)?,
        true,
    )
}

/// The sink of a run continued after `step()` calls: replays the earlier samples first.
struct Forward<'a> {
    sink: &'a mut McapSink,
}

impl SampleSink for Forward<'_> {
    fn write(&mut self, s: &ahpf_sim::Sample) -> std::io::Result<()> {
        self.sink.write_sample(s).map_err(std::io::Error::from)
    }
}

/// A closed-loop simulation of one scenario: plant, sensors and controller.
#[pyclass(module = "ahpf._ahpf")]
pub struct Simulation {
    spec: RunSpec,
    sim: Option<SimSimulation>,
    trace: Trace,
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

    fn live_ref(&self) -> PyResult<&SimSimulation> {
        self.sim.as_ref().ok_or_else(|| {
            PyRuntimeError::new_err("the simulation is no longer usable after an internal error")
        })
    }
}

/// Runs `sim` on from its current point to the scenario's end, appending to `trace`.
fn continue_run(
    sim: &mut SimSimulation,
    trace: &mut Trace,
    mut sink: Option<&mut McapSink>,
) -> Result<Option<(f64, ahpf_core::StepError)>, RunError> {
    let n = sim.total_steps();
    while trace.len() < n {
        match sim.step()? {
            Ok(s) => {
                if let Some(sink) = sink.as_deref_mut() {
                    Forward { sink }.write(&s).map_err(|e| {
                        RunError::Sim(SimError::Internal(format!("trace sink: {e}")))
                    })?;
                }
                trace.push(&s);
            }
            Err(e) => return Ok(Some((sim.time_s(), e))),
        }
    }
    Ok(None)
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scenario="S1", controller="ahpf", *, gains=None, rt=None, sliding=None, feedforward=None, contact_mass=None, limits=None, vision_filter=None, substeps=None, solver_iterations=None, dt_s=None, blend=None, duration_s=None, hold_heading_after_s=None, lambda_id=None, lambda_td=None, noise=None, plant=None, retraction=None))]
    #[allow(clippy::too_many_arguments)]
    fn new<'py>(
        py: Python<'py>,
        scenario: &str,
        controller: &str,
        gains: Option<Bound<'py, PyAny>>,
        rt: Option<Bound<'py, PyAny>>,
        sliding: Option<Bound<'py, PyAny>>,
        feedforward: Option<Bound<'py, PyAny>>,
        contact_mass: Option<Bound<'py, PyAny>>,
        limits: Option<Bound<'py, PyAny>>,
        vision_filter: Option<Bound<'py, PyAny>>,
        substeps: Option<Bound<'py, PyAny>>,
        solver_iterations: Option<Bound<'py, PyAny>>,
        dt_s: Option<Bound<'py, PyAny>>,
        blend: Option<Bound<'py, PyAny>>,
        duration_s: Option<Bound<'py, PyAny>>,
        hold_heading_after_s: Option<Bound<'py, PyAny>>,
        lambda_id: Option<Bound<'py, PyAny>>,
        lambda_td: Option<Bound<'py, PyAny>>,
        noise: Option<Bound<'py, PyAny>>,
        plant: Option<Bound<'py, PyAny>>,
        retraction: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Self> {
        let mut kw: Vec<(String, Bound<'py, PyAny>)> = vec![
            (
                "scenario".into(),
                pyo3::types::PyString::new(py, scenario).into_any(),
            ),
            (
                "controller".into(),
                pyo3::types::PyString::new(py, controller).into_any(),
            ),
        ];
        let opt = [
            ("gains", gains),
            ("rt", rt),
            ("sliding", sliding),
            ("feedforward", feedforward),
            ("contact_mass", contact_mass),
            ("limits", limits),
            ("vision_filter", vision_filter),
            ("substeps", substeps),
            ("solver_iterations", solver_iterations),
            ("dt_s", dt_s),
            ("blend", blend),
            ("duration_s", duration_s),
            ("hold_heading_after_s", hold_heading_after_s),
            ("lambda_id", lambda_id),
            ("lambda_td", lambda_td),
            ("noise", noise),
            ("plant", plant),
            ("retraction", retraction),
        ];
        for (k, v) in opt {
            if let Some(v) = v {
                kw.push((k.to_string(), v));
            }
        }
        let spec = parse_spec(&kw)?;
        let sim = errors::guard("Simulation()", || {
            SimSimulation::new(spec.opts.clone()).map_err(|e| errors::run_error(&e))
        })?;
        Ok(Self {
            spec,
            sim: Some(sim),
            trace: Trace::default(),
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
            Ok(Ok(Ok(s))) => {
                self.trace.push(&s);
                convert::sample_dict(py, &s)
            }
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
        let mut trace = std::mem::take(&mut self.trace);
        let fresh = trace.is_empty();
        let outcome = py.detach(move || {
            catch_unwind(AssertUnwindSafe(move || -> Result<Outcome, RunError> {
                if fresh {
                    // Exactly the path `ahpf-sim run` takes.
                    return run_built(&spec, sim);
                }
                let info = spec.info();
                let start = Instant::now();
                let mut sink = match &spec.mcap {
                    Some(path) => {
                        let mut s = McapSink::create(path, &info, McapOptions::default())
                            .map_err(|e| mcap_err(path, e))?;
                        for sample in trace.samples() {
                            s.write_sample(&sample).map_err(|e| mcap_err(path, e))?;
                        }
                        Some(s)
                    }
                    None => None,
                };
                let fault = continue_run(&mut sim, &mut trace, sink.as_mut())?;
                let o = &spec.opts;
                let (m, extra) = metrics::compute(
                    &trace,
                    o.scenario.id,
                    o.controller.name(),
                    o.controller == ControllerKind::Ahpf,
                    o.plant.params.object_mass_kg,
                    Some(start.elapsed().as_secs_f64()),
                );
                if let (Some(mut s), Some(path)) = (sink, &spec.mcap) {
                    s.write_metrics(&m).map_err(|e| mcap_err(path, e))?;
                    s.finish().map_err(|e| mcap_err(path, e))?;
                }
                Ok(Outcome {
                    result: RunResult {
                        trace,
                        metrics: m,
                        extra,
                        fault,
                    },
                    info,
                })
            }))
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
            convert::trace_columns(py, &self.trace)?,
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
        self.trace.len()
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
        convert::state_dict(py, self.live_ref()?.controller_state())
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
            self.trace.len()
        )
    }
}

fn sim_time(sim: Option<&SimSimulation>) -> f64 {
    sim.map_or(f64::NAN, |s| s.time_s())
}

type Slot = Option<Result<Outcome, String>>;

/// Runs many simulations in parallel in Rust threads with the GIL released; the results equal
/// those of running each `Simulation(**spec).run()` in turn.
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
        runs.push(spec_from_dict(&s?, &format!("specs[{i}]"))?);
    }
    let n_threads = match threads.filter(|t| !t.is_none()) {
        Some(t) => {
            let n = args::count(t, "threads")?;
            if n == 0 {
                return Err(PyValueError::new_err("argument `threads` must be >= 1"));
            }
            n
        }
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
    .min(runs.len().max(1));
    let progress: Option<Py<PyAny>> = progress.filter(|p| !p.is_none()).map(Bound::unbind);
    let total = runs.len();

    let (slots, callback_error, interrupted) = py.detach(|| {
        let mut slots: Vec<Slot> = (0..total).map(|_| None).collect();
        let next = AtomicUsize::new(0);
        let cancel = AtomicBool::new(false);
        let mut callback_error: Option<PyErr> = None;
        let mut interrupted: Option<PyErr> = None;
        let (tx, rx) = mpsc::channel::<(usize, Result<Outcome, String>)>();
        std::thread::scope(|scope| {
            for _ in 0..n_threads {
                let tx = tx.clone();
                let (next, cancel, runs) = (&next, &cancel, &runs);
                scope.spawn(move || {
                    loop {
                        if cancel.load(Ordering::Relaxed) {
                            break;
                        }
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(spec) = runs.get(i) else { break };
                        let r = match catch_unwind(AssertUnwindSafe(|| run_spec(spec))) {
                            Ok(Ok(o)) => Ok(o),
                            Ok(Err(e)) => Err(e.to_string()),
                            Err(p) => {
                                Err(format!("Rust panic: {}", errors::panic_text(p.as_ref())))
                            }
                        };
                        if tx.send((i, r)).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(tx);
            let mut done = 0usize;
            loop {
                match rx.recv_timeout(Duration::from_millis(100)) {
                    Ok((i, r)) => {
                        if let Some(slot) = slots.get_mut(i) {
                            *slot = Some(r);
                        }
                        done += 1;
                        if let Some(cb) = &progress {
                            Python::attach(|py| {
                                if callback_error.is_none()
                                    && let Err(e) = cb.call1(py, (done, total))
                                {
                                    callback_error = Some(e);
                                    cancel.store(true, Ordering::Relaxed);
                                }
                            });
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => {}
                    Err(mpsc::RecvTimeoutError::Disconnected) => break,
                }
                Python::attach(|py| {
                    if interrupted.is_none()
                        && let Err(e) = py.check_signals()
                    {
                        interrupted = Some(e);
                        cancel.store(true, Ordering::Relaxed);
                    }
                });
            }
        });
        (slots, callback_error, interrupted)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    if let Some(e) = callback_error {
        return Err(e);
    }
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
                return Err(PyRuntimeError::new_err(format!(
                    "sweep run {i} did not run"
                )));
            }
        }
    }
    Ok(out)
}

/// Reads an MCAP trace written by `ahpf-sim` (or `Simulation.run(mcap=...)`) into a `Trace`.
/// A truncated file gives every complete sample, with `complete = False`.
#[pyfunction]
pub fn read_mcap<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let p = path.clone();
    let file = py
        .detach(move || catch_unwind(AssertUnwindSafe(|| mcap_trace::read_trace_file(&p))))
        .map_err(|pan| {
            errors::InternalError::new_err(format!(
                "read_mcap: Rust panic: {}",
                errors::panic_text(pan.as_ref())
            ))
        })?;
    let file = file.map_err(|e| match e {
        mcap_trace::McapTraceError::Io(io) => {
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

/// The metrics' keys, in the order `ahpf-sim run --json` prints them.
#[pyfunction]
pub fn metrics_keys(py: Python<'_>) -> PyResult<Vec<String>> {
    let (m, _) = metrics::compute(&Trace::default(), ScenarioId::S1, "ahpf", true, 1.0, None);
    let d = convert::metrics_dict(py, &m)?;
    d.try_iter()?.map(|k| k?.extract::<String>()).collect()
}

/// The trace column names as the Rust `Trace` serialises them (to check the bindings).
#[pyfunction]
pub fn trace_fields() -> PyResult<Vec<String>> {
    let v = serde_json::to_value(Trace::default())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(match v {
        serde_json::Value::Object(map) => map.keys().cloned().collect(),
        _ => Vec::new(),
    })
}
