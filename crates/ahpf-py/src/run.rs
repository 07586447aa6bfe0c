//! One run from its resolved options to a Python `Trace`: the MCAP sink, the metrics, the
//! conversion. Used by `Simulation.run` and `sweep`.

use std::path::{Path, PathBuf};

use ahpf_sim::mcap::{McapOptions, McapSink, RunInfo};
use ahpf_sim::plant::SimError;
use ahpf_sim::runner::{RunError, RunResult, SampleSink};
use ahpf_sim::scenario::OffsetStart;
use ahpf_sim::{RunOptions, Sample, Simulation as SimSimulation, Trace};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use serde_json::json;

use crate::convert;
use crate::errors;

/// Everything one run needs, resolved from the Python options.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// The simulator's options.
    pub opts: RunOptions,
    /// The gain preset's name, or `custom`.
    pub gains_name: String,
    /// Gains changed from the preset's.
    pub overrides: Vec<(&'static str, f64)>,
    /// Where to write the MCAP trace.
    pub mcap: Option<PathBuf>,
}

impl RunSpec {
    /// The run description stored in MCAP traces and in `Trace.info`.
    pub fn info(&self) -> RunInfo {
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
                        .map(|(k, v)| ((*k).to_string(), json!(v)))
                        .collect(),
                ),
            )
            .with_option("object_mass_kg", json!(p.object_mass_kg))
            .with_option("link_lengths_m", json!(p.link_lengths_m))
            .with_option("writer_frontend", json!("ahpf (Python)"))
    }
}

/// The outcome of one run, before conversion to Python.
pub struct Outcome {
    /// Trace, metrics, fault.
    pub result: RunResult,
    /// The run description.
    pub info: RunInfo,
}

fn mcap_err(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Sim(SimError::Internal(format!("{}: {e}", path.display())))
}

/// Every sample to the MCAP file and to a second sink (the live server), if any.
struct Tee<'a, 'b> {
    mcap: Option<&'a mut McapSink>,
    other: Option<&'b mut (dyn SampleSink + 'b)>,
}

impl SampleSink for Tee<'_, '_> {
    fn write(&mut self, sample: &Sample) -> std::io::Result<()> {
        if let Some(s) = self.other.as_deref_mut() {
            s.write(sample)?;
        }
        if let Some(s) = self.mcap.as_deref_mut() {
            s.write(sample)?;
        }
        Ok(())
    }
}

/// Runs `sim` (built from `spec.opts`, possibly advanced by `step()` calls) to the
/// scenario's end with `Simulation::run_to_end`, writing the MCAP trace if asked (exactly
/// the path of `ahpf-sim run --out`) and every sample to `other` too (the live server).
pub fn run_to_end<'o>(
    spec: &RunSpec,
    sim: &mut SimSimulation,
    other: Option<&'o mut (dyn SampleSink + 'o)>,
) -> Result<Outcome, RunError> {
    let info = spec.info();
    let mut sink = match &spec.mcap {
        Some(path) => Some(
            McapSink::create(path, &info, McapOptions::default()).map_err(|e| mcap_err(path, e))?,
        ),
        None => None,
    };
    let result = if sink.is_none() && other.is_none() {
        sim.run_to_end(None)?
    } else {
        let mut tee = Tee {
            mcap: sink.as_mut(),
            other,
        };
        sim.run_to_end(Some(&mut tee))?
    };
    if let (Some(mut s), Some(path)) = (sink, &spec.mcap) {
        s.write_metrics(&result.metrics)
            .map_err(|e| mcap_err(path, e))?;
        s.finish().map_err(|e| mcap_err(path, e))?;
    }
    Ok(Outcome { result, info })
}

/// Builds and runs `spec` from the start.
pub fn run_spec(spec: &RunSpec) -> Result<Outcome, RunError> {
    run_to_end(spec, &mut SimSimulation::new(spec.opts.clone())?, None)
}

/// The run description as a dict (`controller` as `ahpf`/`chpf`, as in the MCAP record).
pub fn info_py<'py>(py: Python<'py>, info: &RunInfo) -> PyResult<Bound<'py, PyAny>> {
    let mut v = serde_json::to_value(info).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    if let serde_json::Value::Object(m) = &mut v {
        m.insert("controller".into(), json!(info.controller.name()));
    }
    convert::json_to_py(py, &v)
}

/// `(t_s, message)` or None.
pub fn fault_py<'py>(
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

/// The outcome as an `ahpf.Trace` (empty columns unless `keep_trace`).
pub fn outcome_py<'py>(
    py: Python<'py>,
    o: &Outcome,
    keep_trace: bool,
) -> PyResult<Bound<'py, PyAny>> {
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
