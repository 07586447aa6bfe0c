//! `ahpf-sim`: the two-arm closed chain of the paper in rapier2d-f64, its sensors, the
//! paper's three scenarios closed-loop with AHPF or CHPF, metrics and MCAP traces.
pub mod bars;
pub mod environment;
pub mod limits;
pub mod mcap;
pub mod metrics;
pub mod montecarlo;
pub mod plant;
pub mod plants;
pub mod presets;
mod rng;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod trace;

pub use metrics::Metrics;
pub use runner::{Preset, RunOptions, RunResult, Scheme, Simulation, run_scenario};
pub use scenario::{Scenario, ScenarioId};
pub use trace::{Sample, Trace};
