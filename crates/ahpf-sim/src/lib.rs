//! `ahpf-sim`: the two-arm closed chain of the paper in rapier2d-f64, its sensors, the
//! paper's three scenarios closed-loop with AHPF or CHPF, metrics and MCAP traces.
pub mod mcap_trace;
pub mod metrics;
pub mod plant;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod trace;

pub use metrics::Metrics;
pub use runner::{ControllerKind, GainSet, RunOptions, RunResult, Simulation, run_scenario};
pub use scenario::{Scenario, ScenarioId};
pub use trace::{Sample, Trace};
