//! The `full-wrench` preset on fourteen plants it was not tuned on
//! ([`ahpf::sim::plants::off_design`]: object mass 0.5–3 kg, inertia ×0.5–3, COM up to 40 mm
//! off, link masses ×0.6–1.5, K_t 10–100 kN/m, and all heavy extremes at once), every
//! scenario, against the simulator's ground truth over [5, 10] s.

use ahpf::core::Scheme;
use ahpf::core::config::{ConfigBuilder, Preset};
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

fn m(v: Option<f64>, what: &str) -> f64 {
    v.unwrap_or_else(|| panic!("metric {what} missing"))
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
    let mut failures = Vec::new();
    for (name, id, r) in results {
        let a = &r.metrics;
        let mut bad = Vec::new();
        if r.fault.is_some() {
            bad.push(format!("fault {:?}", r.fault));
        }
        if m(a.internal_force_rms_n, "squeeze") > 0.2 {
            bad.push(format!("squeeze {:?}", a.internal_force_rms_n));
        }
        if m(a.internal_other_rms, "other") > 0.2 {
            bad.push(format!("other {:?}", a.internal_other_rms));
        }
        if id.has_contact() {
            if m(a.tip_tan_rms_mm, "tan") > 0.3 {
                bad.push(format!("tangential {:?}", a.tip_tan_rms_mm));
            }
            if m(a.contact_force_rms_n, "contact") > 0.2 {
                bad.push(format!("contact {:?}", a.contact_force_rms_n));
            }
        }
        if !bad.is_empty() {
            failures.push(format!("{name} {id:?}: {}", bad.join(", ")));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
