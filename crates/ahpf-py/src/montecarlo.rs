//! The Monte-Carlo sweep (`ahpf_sim::montecarlo`) from Python: draws of a sweep or given
//! seeds, run on a rayon pool with the GIL released; the calling thread keeps the GIL-side
//! work (progress callbacks, Ctrl-C) while the pool runs. Results are plain dicts and lists
//! (serde → `pythonize`), identical whatever the thread count or split.

use ahpf_sim::bars::{Bars, NAMES};
use ahpf_sim::montecarlo::{self, McError, Ranges, SweepOptions};
use ahpf_sim::plant::PlantLayout;
use ahpf_sim::presets::{Preset, Scheme};
use ahpf_sim::scenario::ScenarioId;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Deserialize;

use crate::errors;
use crate::progress;
use crate::settings::{self, values::Count};

/// A bar set by name (`baseline`, `full-wrench`, `robustness`) or given in full.
#[derive(Deserialize)]
#[serde(untagged)]
enum BarsSpec {
    Name(String),
    Full(Bars),
}

/// The sweep's options as Python passes them (a dict; every key optional).
#[derive(Deserialize)]
#[serde(default, deny_unknown_fields)]
struct McSettings {
    ranges: Ranges,
    gains: String,
    controllers: Vec<String>,
    scenarios: Vec<String>,
    duration_s: f64,
    substeps: Option<usize>,
    layout: Option<String>,
    bars: BarsSpec,
    controller_knows_latency: bool,
}

impl Default for McSettings {
    fn default() -> Self {
        let o = SweepOptions::default();
        McSettings {
            ranges: Ranges::default(),
            gains: o.gains.name().into(),
            controllers: o.controllers.iter().map(|c| c.name().into()).collect(),
            scenarios: o.scenarios.iter().map(|s| s.name().into()).collect(),
            duration_s: o.duration_s,
            substeps: None,
            layout: None,
            bars: BarsSpec::Name(o.bars.name),
            controller_knows_latency: o.controller_knows_latency,
        }
    }
}

fn mc_error(e: McError) -> PyErr {
    match e {
        McError::Cancelled => pyo3::exceptions::PyKeyboardInterrupt::new_err("sweep cancelled"),
        e => PyValueError::new_err(e.to_string()),
    }
}

impl McSettings {
    fn options(self) -> PyResult<(Ranges, SweepOptions)> {
        let bad = |what: &str, v: &str, known: String| {
            PyValueError::new_err(format!(
                "argument `options.{what}`: unknown value `{v}` (expected {known})"
            ))
        };
        let gains = Preset::parse(&self.gains).ok_or_else(|| {
            let names: Vec<&str> = Preset::ALL.iter().map(|g| g.name()).collect();
            bad("gains", &self.gains, names.join(", "))
        })?;
        let controllers = self
            .controllers
            .iter()
            .map(|c| Scheme::parse(c).ok_or_else(|| bad("controllers", c, "ahpf, chpf".into())))
            .collect::<PyResult<Vec<_>>>()?;
        let scenarios = self
            .scenarios
            .iter()
            .map(|s| ScenarioId::parse(s).ok_or_else(|| bad("scenarios", s, "S1, S2, S3".into())))
            .collect::<PyResult<Vec<_>>>()?;
        let bars = match self.bars {
            BarsSpec::Full(b) => b,
            BarsSpec::Name(n) => {
                Bars::named(&n).ok_or_else(|| bad("bars", &n, NAMES.join(", ")))?
            }
        };
        let d = SweepOptions::default();
        let layout = match &self.layout {
            None => d.layout,
            Some(l) => PlantLayout::from_name(l)
                .ok_or_else(|| bad("layout", l, "multibody, impulse".into()))?,
        };
        let opts = SweepOptions {
            gains,
            controllers,
            scenarios,
            duration_s: self.duration_s,
            substeps: self.substeps,
            layout,
            bars,
            controller_knows_latency: self.controller_knows_latency,
        };
        self.ranges
            .validate()
            .map_err(|e| mc_error(McError::Range(e)))?;
        opts.validate().map_err(mc_error)?;
        Ok((self.ranges, opts))
    }
}

fn parse_options(options: Option<&Bound<'_, PyAny>>) -> PyResult<(Ranges, SweepOptions)> {
    match options.filter(|o| !o.is_none()) {
        Some(o) => settings::from_py::<McSettings>(o, "options")?.options(),
        None => McSettings::default().options(),
    }
}

fn n_threads(threads: Option<&Bound<'_, PyAny>>, jobs: usize) -> PyResult<usize> {
    let n = match threads.filter(|t| !t.is_none()) {
        Some(t) => {
            let n = settings::from_py::<Count>(t, "threads")?.0;
            if n == 0 {
                return Err(PyValueError::new_err("argument `threads` must be >= 1"));
            }
            usize::try_from(n).unwrap_or(usize::MAX)
        }
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    Ok(n.min(jobs.max(1)))
}

/// Runs `seeds` with the GIL released; `progress(done, total)` is called from this thread.
fn run(
    py: Python<'_>,
    seeds: Vec<(Option<u64>, u64)>,
    options: Option<&Bound<'_, PyAny>>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let (ranges, opts) = parse_options(options)?;
    let total = seeds.len() * opts.scenarios.len() * opts.controllers.len();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n_threads(threads, total)?)
        .build()
        .map_err(|e| errors::InternalError::new_err(format!("montecarlo: thread pool: {e}")))?;
    let outcomes = progress::run_with_progress(py, total, progress, |ticker| {
        pool.install(|| montecarlo::run_seeds(&ranges, &seeds, &opts, &|| ticker.tick()))
    })?
    .map_err(|text| errors::InternalError::new_err(format!("montecarlo: Rust panic: {text}")))?
    .map_err(mc_error)?;
    Ok(pythonize::pythonize(py, &outcomes)
        .map_err(|e| errors::InternalError::new_err(format!("montecarlo: {e}")))?
        .unbind())
}

/// Draws `first .. first + count` of the sweep with master seed `seed`, every scenario ×
/// controller of `options`: a list of `{"index", "draw", "runs"}` dicts.
#[pyfunction]
#[pyo3(signature = (seed, first, count, options=None, *, threads=None, progress=None))]
pub fn mc_sweep<'py>(
    py: Python<'py>,
    seed: &Bound<'py, PyAny>,
    first: &Bound<'py, PyAny>,
    count: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let seed = settings::from_py::<Count>(seed, "seed")?.0;
    let first = settings::from_py::<Count>(first, "first")?.0;
    let count = settings::from_py::<Count>(count, "count")?.0;
    let seeds = (first..first.saturating_add(count))
        .map(|i| (Some(i), montecarlo::draw_seed(seed, i)))
        .collect();
    run(py, seeds, options, threads, progress)
}

/// The draws of the given draw seeds (as a sweep prints them), alone: the same list of
/// dicts as [`mc_sweep`], with `"index": None`.
#[pyfunction]
#[pyo3(signature = (seeds, options=None, *, threads=None, progress=None))]
pub fn mc_replay<'py>(
    py: Python<'py>,
    seeds: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let seeds: Vec<u64> = settings::from_py::<Vec<Count>>(seeds, "seeds")?
        .into_iter()
        .map(|c| c.0)
        .collect();
    run(
        py,
        seeds.into_iter().map(|s| (None, s)).collect(),
        options,
        threads,
        progress,
    )
}

/// The draw seed of draw `index` of the sweep with master seed `seed`, and the draw (a dict)
/// that seed makes with the `ranges` of `options`.
#[pyfunction]
#[pyo3(signature = (seed, index=None, options=None))]
pub fn mc_draw<'py>(
    py: Python<'py>,
    seed: &Bound<'py, PyAny>,
    index: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let seed = settings::from_py::<Count>(seed, "seed")?.0;
    let (ranges, _) = parse_options(options)?;
    let draw_seed = match index.filter(|i| !i.is_none()) {
        Some(i) => montecarlo::draw_seed(seed, settings::from_py::<Count>(i, "index")?.0),
        None => seed,
    };
    let d = montecarlo::Draw::from_seed(&ranges, draw_seed);
    let mut v = serde_json::to_value(&d)
        .map_err(|e| errors::InternalError::new_err(format!("mc_draw: {e}")))?;
    if let Some(o) = v.as_object_mut() {
        o.insert("describe".into(), d.describe().into());
    }
    Ok(pythonize::pythonize(py, &v)
        .map_err(|e| errors::InternalError::new_err(format!("mc_draw: {e}")))?
        .unbind())
}

/// The bar set `name` as a dict (`{"name", "bars": [{"metric", "max", "applies"}]}`).
#[pyfunction]
pub fn mc_bars(py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
    let b = Bars::named(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "argument `name`: unknown bar set `{name}` (expected {})",
            NAMES.join(", ")
        ))
    })?;
    Ok(pythonize::pythonize(py, &b)
        .map_err(|e| errors::InternalError::new_err(format!("mc_bars: {e}")))?
        .unbind())
}

/// The default ranges and bar names, for `ahpf.montecarlo`.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let ranges = pythonize::pythonize(py, &Ranges::default())
        .map_err(|e| errors::InternalError::new_err(format!("montecarlo: {e}")))?;
    m.add("MC_RANGES", ranges)?;
    m.add("MC_BAR_NAMES", NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(mc_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(mc_replay, m)?)?;
    m.add_function(wrap_pyfunction!(mc_draw, m)?)?;
    m.add_function(wrap_pyfunction!(mc_bars, m)?)?;
    Ok(())
}
