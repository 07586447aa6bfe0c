//! Running draws: one ([`run_draw`]), a sweep's ([`sweep`], [`sweep_range`]) on the rayon
//! pool in scope, or any list of seeds ([`run_seeds`]). Results do not depend on the thread
//! count or on how the draws are split (each run is a pure function of its draw, scenario,
//! controller and options); only the wall time (kept apart, [`RunRecord::wall_s`]) does.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Draw, RangeError, Ranges, draw_seed};
use crate::bars::{BarError, Bars, Failure};
use crate::metrics::{Metrics, WINDOW_S};
use crate::plant::{PlantConfig, PlantLayout};
use crate::presets::{Preset, Scheme};
use crate::runner::{RunError, RunOptions, Simulation};
use crate::scenario::ScenarioId;

/// What every draw is run with.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepOptions {
    /// The law's preset (default: the default law, [`Preset::FullWrench`]).
    pub gains: Preset,
    /// The controllers (default: AHPF and CHPF).
    pub controllers: Vec<Scheme>,
    /// The scenarios (default: S1, S2, S3).
    pub scenarios: Vec<ScenarioId>,
    /// Run length, s (default the scenario's 10 s). The metric window is `[5, 10]` s, so it
    /// must exceed 5 s; shorter runs than 10 s judge a shorter window (tests use 6 s).
    pub duration_s: f64,
    /// Physics substeps per control period (default `None`: the layout's,
    /// [`PlantLayout::default_resolution`]).
    pub substeps: Option<usize>,
    /// The plant's joint layout (default: the plant's, layout A), at its own default
    /// resolution.
    pub layout: PlantLayout,
    /// The bars each run is judged against (default: [`Bars::baseline`]).
    pub bars: Bars,
    /// Whether the controller is told the drawn vision latency
    /// ([`ahpf_core::ConfigBuilder::vision_latency`]; default `true`, as a deployed controller
    /// knows its camera's; `false` measures what the prediction buys).
    pub controller_knows_latency: bool,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            gains: Preset::default(),
            controllers: vec![Scheme::Ahpf, Scheme::Chpf],
            scenarios: ScenarioId::ALL.to_vec(),
            duration_s: 10.0,
            substeps: None,
            layout: PlantConfig::default().layout,
            bars: Bars::baseline(),
            controller_knows_latency: true,
        }
    }
}

/// Longest run a sweep accepts, s.
pub const MAX_DURATION_S: f64 = 600.0;

/// Why a sweep could not start.
#[derive(Clone, Debug, PartialEq)]
pub enum McError {
    /// A range is invalid.
    Range(RangeError),
    /// A bar is invalid.
    Bars(BarError),
    /// An option is out of range; the text says which.
    Options(String),
    /// The progress callback asked to stop (the runs under way finished, no new one began).
    Cancelled,
}

impl std::fmt::Display for McError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            McError::Range(e) => write!(f, "{e}"),
            McError::Bars(e) => write!(f, "{e}"),
            McError::Options(s) => write!(f, "sweep option {s}"),
            McError::Cancelled => write!(f, "sweep cancelled"),
        }
    }
}

impl std::error::Error for McError {}

impl SweepOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`McError::Options`] or [`McError::Bars`] naming what is wrong.
    pub fn validate(&self) -> Result<(), McError> {
        let bad = |s: String| Err(McError::Options(s));
        if !(self.duration_s > WINDOW_S.0 && self.duration_s <= MAX_DURATION_S) {
            return bad(format!(
                "duration_s {} must lie in ({}, {MAX_DURATION_S}] s (the metric window starts at {} s)",
                self.duration_s, WINDOW_S.0, WINDOW_S.0
            ));
        }
        if let Some(n) = self.substeps.filter(|&n| n == 0 || n > 64) {
            return bad(format!("substeps {n} must lie in 1..=64"));
        }
        if self.controllers.is_empty() || self.scenarios.is_empty() {
            return bad("controllers and scenarios must not be empty".into());
        }
        self.bars.validate().map_err(McError::Bars)
    }
}

/// The RLS's reported uncertainty against its true error at the end of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Identified minus true mass, kg.
    pub mass_error_kg: f64,
    /// Reported 1σ of the mass, kg.
    pub mass_sigma_kg: f64,
    /// Identified minus true tip→COM vector, object frame, m.
    pub com_error_obj_m: [f64; 2],
    /// Reported 1σ of each component, m.
    pub com_sigma_obj_m: [f64; 2],
    /// `|mass error| ≤ 2σ`.
    pub mass_within_2sigma: bool,
    /// Both COM components within their 2σ.
    pub com_within_2sigma: bool,
}

/// One run of one draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The draw's seed.
    pub seed: u64,
    /// The scenario.
    pub scenario: ScenarioId,
    /// The controller.
    pub controller: Scheme,
    /// Metrics against the ground truth (`wall_s` left empty: see [`Self::wall_s`]); `None`
    /// if the run could not go (then [`Self::error`] says why).
    pub metrics: Option<Metrics>,
    /// The simulator's error, if it stopped the run.
    pub error: Option<String>,
    /// The bars missed (empty: all met). A controller fault and a simulator error count.
    pub failures: Vec<Failure>,
    /// The RLS's reported 2σ against its true error (when the run identifies).
    pub coverage: Option<Coverage>,
    /// Wall-clock time of the run, s (the only field that differs between repeated runs).
    pub wall_s: f64,
}

impl RunRecord {
    /// Whether every bar was met.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// One draw and its runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DrawOutcome {
    /// Position in its sweep (`None` for a replayed seed).
    pub index: Option<u64>,
    /// The draw.
    pub draw: Draw,
    /// One record per scenario × controller, scenarios outer.
    pub runs: Vec<RunRecord>,
}

fn coverage(sim: &Simulation, draw: &Draw) -> Option<Coverage> {
    let o = sim.options();
    if !(o.controller == Scheme::Ahpf || o.config.runs_rls()) {
        return None;
    }
    let rls = sim.controller_state().rls();
    let (est, sd) = (rls.estimate(), rls.std_devs());
    // The plant's tip→COM vector in the object frame is −(COM→tip) ([`crate::plants`]).
    let c_true = {
        let p = draw.params();
        [-p.tip_m[0], -p.tip_m[1]]
    };
    let ce = [
        est.tip_to_com_obj.x - c_true[0],
        est.tip_to_com_obj.y - c_true[1],
    ];
    let cs = [sd.tip_to_com_obj_m.x, sd.tip_to_com_obj_m.y];
    let me = est.mass_kg - draw.object_mass_kg;
    Some(Coverage {
        mass_error_kg: me,
        mass_sigma_kg: sd.mass_kg,
        com_error_obj_m: ce,
        com_sigma_obj_m: cs,
        mass_within_2sigma: me.abs() <= 2.0 * sd.mass_kg,
        com_within_2sigma: ce[0].abs() <= 2.0 * cs[0] && ce[1].abs() <= 2.0 * cs[1],
    })
}

fn try_run(
    draw: &Draw,
    id: ScenarioId,
    c: Scheme,
    opts: &SweepOptions,
) -> Result<(Metrics, Vec<Failure>, Option<Coverage>), RunError> {
    let mut o = RunOptions::new(id, c)?.with_gains(opts.gains)?;
    o.plant.params = draw.params();
    o.plant.set_layout(opts.layout);
    if let Some(n) = opts.substeps {
        o.plant.substeps = n;
    }
    o.sensors = draw.sensors();
    o.scenario.duration_s = opts.duration_s;
    if opts.controller_knows_latency {
        // The controller is told its camera's latency (a fixed, calibrated dead time), as
        // a deployed one would be.
        let latency_s = o.sensors.vision_latency_steps as f64 * o.plant.dt_s;
        o.config = ahpf_core::ConfigBuilder { config: o.config }
            .vision_latency(latency_s)
            .build()
            .map_err(RunError::Config)?;
    }
    let mut sim = Simulation::new(o)?;
    let mut r = sim.run_to_end(None)?;
    r.metrics.wall_s = None;
    let failures = opts.bars.judge_run(&r);
    Ok((r.metrics, failures, coverage(&sim, draw)))
}

/// Runs `draw` in scenario `id` with controller `c`. A simulator error (e.g. the plant
/// diverged) is recorded as a failure, not returned: it is a result of the draw.
pub fn run_draw(draw: &Draw, id: ScenarioId, c: Scheme, opts: &SweepOptions) -> RunRecord {
    let start = Instant::now();
    let (metrics, error, failures, coverage) = match try_run(draw, id, c, opts) {
        Ok((m, f, cov)) => (Some(m), None, f, cov),
        Err(e) => {
            let text = e.to_string();
            let f = Failure {
                metric: "error".into(),
                value: None,
                max: None,
                text: text.clone(),
            };
            (None, Some(text), vec![f], None)
        }
    };
    RunRecord {
        seed: draw.seed,
        scenario: id,
        controller: c,
        metrics,
        error,
        failures,
        coverage,
        wall_s: start.elapsed().as_secs_f64(),
    }
}

/// Runs every `(index, seed)` draw in every scenario with every controller of `opts`, in
/// parallel on the rayon pool in scope, calling `progress` after each run (it returns whether
/// to go on). Outcomes in the order of `seeds`.
///
/// # Errors
/// Invalid ranges or options (nothing runs then); [`McError::Cancelled`] once `progress`
/// returned false.
pub fn run_seeds(
    ranges: &Ranges,
    seeds: &[(Option<u64>, u64)],
    opts: &SweepOptions,
    progress: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<DrawOutcome>, McError> {
    ranges.validate().map_err(McError::Range)?;
    opts.validate()?;
    let draws: Vec<Draw> = seeds
        .iter()
        .map(|&(_, s)| Draw::from_seed(ranges, s))
        .collect();
    let per_draw: Vec<(ScenarioId, Scheme)> = opts
        .scenarios
        .iter()
        .flat_map(|&id| opts.controllers.iter().map(move |&c| (id, c)))
        .collect();
    let jobs: Vec<(usize, ScenarioId, Scheme)> = (0..draws.len())
        .flat_map(|k| per_draw.iter().map(move |&(id, c)| (k, id, c)))
        .collect();
    let stop = AtomicBool::new(false);
    let records: Vec<Option<RunRecord>> = jobs
        .par_iter()
        .map(|&(k, id, c)| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let r = run_draw(&draws[k], id, c, opts);
            if !progress() {
                stop.store(true, Ordering::Relaxed);
            }
            Some(r)
        })
        .collect();
    if stop.load(Ordering::Relaxed) {
        return Err(McError::Cancelled);
    }
    let mut records: Vec<RunRecord> = records.into_iter().flatten().collect();
    let mut out = Vec::with_capacity(draws.len());
    for (draw, &(index, _)) in draws.into_iter().zip(seeds).rev() {
        let runs = records.split_off(records.len() - per_draw.len());
        out.push(DrawOutcome { index, draw, runs });
    }
    out.reverse();
    Ok(out)
}

/// Draws `first .. first + count` of the sweep with master seed `master` ([`draw_seed`]).
///
/// # Errors
/// As [`run_seeds`].
pub fn sweep_range(
    ranges: &Ranges,
    master: u64,
    first: u64,
    count: u64,
    opts: &SweepOptions,
    progress: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<DrawOutcome>, McError> {
    let seeds: Vec<(Option<u64>, u64)> = (first..first.saturating_add(count))
        .map(|i| (Some(i), draw_seed(master, i)))
        .collect();
    run_seeds(ranges, &seeds, opts, progress)
}

/// The `n` draws of the sweep with master seed `master`.
///
/// # Errors
/// As [`run_seeds`].
pub fn sweep(
    ranges: &Ranges,
    master: u64,
    n: u64,
    opts: &SweepOptions,
) -> Result<Vec<DrawOutcome>, McError> {
    sweep_range(ranges, master, 0, n, opts, &|| true)
}
