//! What a run needs and what it returns: [`RunOptions`], [`RunError`], [`RunResult`] and the
//! [`SampleSink`] a front end streams samples into.

use ahpf_core::law::BoundTimes;
use ahpf_core::{Config, StepError};

use super::{Preset, Scheme, WrenchTiming, default_controller_config};
use crate::metrics::{ExtraMetrics, Metrics};
use crate::plant::{PlantConfig, SimError};
use crate::scenario::{Scenario, ScenarioId};
use crate::sensors::SensorConfig;
use crate::trace::{Sample, Trace};

/// A surface retraction (contact-loss test): between `t0_s` and `t1_s` the plant's environment
/// moves `distance_m` away from the tip along its normal; the controller is not told.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Retraction {
    /// Start, s.
    pub t0_s: f64,
    /// End, s.
    pub t1_s: f64,
    /// How far, m.
    pub distance_m: f64,
}

/// Everything a run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// The scenario.
    pub scenario: Scenario,
    /// AHPF or CHPF.
    pub controller: Scheme,
    /// The controller configuration (default: [`default_controller_config`] with
    /// [`Preset::default`]).
    pub config: Config<f64>,
    /// The plant (environment is taken from the scenario).
    pub plant: PlantConfig,
    /// Sensor model (default: exact).
    pub sensors: SensorConfig,
    /// Optional surface retraction.
    pub retraction: Option<Retraction>,
    /// How [`Simulation::new`](super::Simulation::new) sets the controller's wrist-wrench
    /// delay against [`Self::plant`] (default [`WrenchTiming::HalfSubstep`]: the plant's own).
    pub wrench_timing: WrenchTiming,
}

impl RunOptions {
    /// The paper scenario with the given controller, the default law
    /// ([`Preset::FullWrench`]; [`Self::with_gains`] picks another, e.g. the paper's), exact
    /// sensors.
    pub fn new(id: ScenarioId, controller: Scheme) -> Result<Self, RunError> {
        let config =
            default_controller_config(controller, Preset::default()).map_err(RunError::Config)?;
        Ok(Self {
            scenario: Scenario::paper(id),
            controller,
            config,
            plant: PlantConfig::default(),
            sensors: SensorConfig::default(),
            retraction: None,
            wrench_timing: WrenchTiming::default(),
        })
    }

    /// The same with another preset.
    pub fn with_gains(mut self, gains: Preset) -> Result<Self, RunError> {
        self.config =
            default_controller_config(self.controller, gains).map_err(RunError::Config)?;
        Ok(self)
    }
}

/// Why a run could not start or continue.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// The plant failed.
    Sim(SimError),
    /// The controller configuration is invalid.
    Config(ahpf_core::ConfigError),
    /// [`Simulation::run_to_end`](super::Simulation::run_to_end) after this many steps taken with recording off
    /// ([`Simulation::set_recording`](super::Simulation::set_recording)): the metrics need every sample.
    Unrecorded(usize),
    /// The sample sink failed.
    Sink(String),
    /// The controller refused its tare phase.
    Tare(ahpf_core::TareError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Sim(e) => write!(f, "{e}"),
            RunError::Config(e) => write!(f, "{e}"),
            RunError::Unrecorded(n) => write!(
                f,
                "cannot run to the end: {n} steps were taken with recording off, and the \
                 metrics need every sample"
            ),
            RunError::Sink(e) => write!(f, "trace sink: {e}"),
            RunError::Tare(e) => write!(f, "tare: {e}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(e)
    }
}

/// Receives samples while a run goes (e.g. an MCAP writer).
pub trait SampleSink {
    /// Called once per control period.
    fn write(&mut self, sample: &Sample) -> std::io::Result<()>;
}

/// The result of a whole run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// Every sample.
    pub trace: Trace,
    /// The metrics.
    pub metrics: Metrics,
    /// Metrics outside the JSON line.
    pub extra: ExtraMetrics,
    /// If the controller faulted out: when and why (the run stops there).
    pub fault: Option<(f64, StepError)>,
    /// Per estimate, the time it sat at a projection bound after t = 1 s, s.
    pub at_bound_after_1s: BoundTimes<f64>,
}
