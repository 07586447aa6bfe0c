//! The `full-wrench` preset on fourteen plants it was not tuned on
//! ([`ahpf::sim::plants::off_design`]: object mass 0.5–3 kg, inertia ×0.5–3, COM up to 40 mm
//! off, link masses ×0.6–1.5, K_t 10–100 kN/m, and all heavy extremes at once), every
//! scenario, against the simulator's ground truth over [5, 10] s.

use ahpf::core::Scheme;
use ahpf::core::config::{ConfigBuilder, Preset};
use ahpf::sim::bars::Bars;
use ahpf::sim::plants::off_design;
use ahpf::sim::runner::{RunOptions, RunResult, Simulation};
use ahpf::sim::scenario::ScenarioId;
use rayon::prelude::*;

fn run(id: ScenarioId, params: ahpf::sim::plant::SystemParams) -> RunResult {
    let mut o = RunOptions::new(id, Scheme::Ahpf).expect("options");
    o.config = ConfigBuilder::preset(Preset::FullWrench, Scheme::Ahpf)
        .build()
        .expect("config");
    o.plant.params = params;
    Simulation::new(o)
        .expect("simulation")
        .run(None)
        .expect("run")
}

#[test]
fn full_wrench_keeps_its_bars_on_plants_it_was_not_tuned_on() {
    let cases = off_design();
    assert!(cases.len() >= 12);
    let jobs: Vec<_> = cases
        .iter()
        .flat_map(|c| ScenarioId::ALL.into_iter().map(move |id| (c, id)))
        .collect();
    let results: Vec<(String, ScenarioId, RunResult)> = jobs
        .par_iter()
        .map(|(c, id)| (c.name.clone(), *id, run(*id, c.params.clone())))
        .collect();
    let bars = Bars::robustness();
    let mut failures = Vec::new();
    for (name, id, r) in results {
        let bad = bars.judge_run(&r);
        if !bad.is_empty() {
            let text: Vec<&str> = bad.iter().map(|f| f.text.as_str()).collect();
            failures.push(format!("{name} {id:?}: {}", text.join(", ")));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
