//! The law's ablation and robustness tables (issue "The law, made sound").
//!
//! `cargo run --release --example ablation` prints, for S1–S3 on the rapier plant:
//! - the ablation: the paper's law, each departure of the `full-wrench` preset alone, all of
//!   them, the mass source, and CHPF for both;
//! - `-- --plants`: the `full-wrench` preset (AHPF) on plants it was not tuned on (object mass,
//!   inertia, COM, link masses, contact stiffness), every scenario.
//!
//! Every figure is against the simulator's ground truth, window [5, 10] s.

use ahpf::core::config::{
    ConfigBuilder, ContactDetection, ContactHysteresis, ContactMass, InternalControl, ObjectFrame,
    PositionError, Preset, Sliding,
};
use ahpf::core::{Config, Gains, Scheme};
use ahpf::sim::plant::SystemParams;
use ahpf::sim::plants::off_design;
use ahpf::sim::runner::{RunOptions, RunResult, Simulation};
use ahpf::sim::scenario::ScenarioId;
use rayon::prelude::*;

/// One row of the ablation: a name and the configuration change it makes.
struct Variant {
    name: &'static str,
    kind: Scheme,
    make: fn(Scheme) -> ConfigBuilder<f64>,
}

fn paper(s: Scheme) -> ConfigBuilder<f64> {
    ConfigBuilder::paper(s)
}

fn variants() -> Vec<Variant> {
    use Scheme::{Ahpf, Chpf};
    let v = |name, kind, make| Variant { name, kind, make };
    vec![
        v("paper", Ahpf, paper),
        v("paper + full internal", Ahpf, |s| {
            paper(s).internal(InternalControl::Full {
                length_scale_m: 1.0,
            })
        }),
        v("paper + tangent error", Ahpf, |s| {
            paper(s).position_error(PositionError::TangentInContact)
        }),
        v("paper + gated contact", Ahpf, |s| {
            paper(s).detection(ContactDetection::Gated(ContactHysteresis::standard()))
        }),
        v("paper + identified COM", Ahpf, |s| {
            paper(s).object_frame(ObjectFrame::Identified)
        }),
        v("paper + s projected", Ahpf, |s| {
            paper(s).sliding(Sliding::ChainProjected)
        }),
        v("paper + tuned force gains", Ahpf, |s| {
            paper(s).gains(Gains::tuned())
        }),
        v("paper, adaptive mass", Ahpf, |s| {
            paper(s).contact_mass(ContactMass::Adaptive)
        }),
        v("full-wrench (all)", Ahpf, |s| {
            ConfigBuilder::preset(Preset::FullWrench, s)
        }),
        v("full-wrench without σ_d", Ahpf, |s| {
            let b = ConfigBuilder::preset(Preset::FullWrench, s);
            let g = Gains {
                sigma_d: 0.0,
                ..*b.config.gains()
            };
            b.gains(g)
        }),
        v("full-wrench, paper gains", Ahpf, |s| {
            ConfigBuilder::preset(Preset::FullWrench, s).gains(Gains::paper())
        }),
        v("full-wrench, adaptive mass", Ahpf, |s| {
            ConfigBuilder::preset(Preset::FullWrench, s).contact_mass(ContactMass::Adaptive)
        }),
        v("CHPF paper", Chpf, paper),
        v("CHPF full-wrench (fair)", Chpf, |s| {
            ConfigBuilder::preset(Preset::FullWrench, s)
        }),
        v("CHPF full-wrench + RLS payload", Chpf, |s| {
            ConfigBuilder::preset(Preset::FullWrench, s).identified_payload()
        }),
    ]
}

fn run(id: ScenarioId, kind: Scheme, config: Config<f64>, params: SystemParams) -> RunResult {
    let mut o = RunOptions::new(id, kind).expect("options");
    o.config = config;
    o.plant.params = params;
    Simulation::new(o)
        .expect("simulation")
        .run(None)
        .expect("run")
}

fn f(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(x) if x != 0.0 && x.abs() < 1e-3 => format!("{x:.1e}"),
        Some(x) => format!("{x:.4}"),
    }
}

fn bound_names(r: &RunResult) -> String {
    let b = &r.at_bound_after_1s;
    let items = [
        ("θk", b.theta_k),
        ("θd1", b.theta_d[0]),
        ("θd2", b.theta_d[1]),
        ("θJod", b.theta_jod),
        ("θft", b.theta_ft),
        ("θfI", b.theta_fi),
        ("m", b.mass),
        ("COM", b.com),
    ];
    let v: Vec<String> = items
        .iter()
        .filter(|(_, t)| *t > 0.0)
        .map(|(n, t)| format!("{n} {t:.2}"))
        .collect();
    if v.is_empty() {
        "—".into()
    } else {
        v.join(", ")
    }
}

/// Runs `run(i, id)` for every row `i < rows` and every scenario, in parallel, in order.
fn grid(
    rows: usize,
    run: impl Fn(usize, ScenarioId) -> RunResult + Sync,
) -> Vec<(usize, ScenarioId, RunResult)> {
    let jobs: Vec<(usize, ScenarioId)> = (0..rows)
        .flat_map(|i| ScenarioId::ALL.into_iter().map(move |id| (i, id)))
        .collect();
    jobs.par_iter()
        .map(|&(i, id)| (i, id, run(i, id)))
        .collect()
}

/// The fault column: when and why a run stopped early.
fn fault(r: &RunResult) -> String {
    r.fault
        .map_or("—".to_string(), |(t, e)| format!("{t:.3} s {e:?}"))
}

fn ablation() {
    let vs = variants();
    let results = grid(vs.len(), |i, id| {
        let v = &vs[i];
        let cfg = (v.make)(v.kind).build().expect("config");
        run(id, v.kind, cfg, SystemParams::default())
    });
    println!("## Ablation (rapier plant, window [5, 10] s)\n");
    println!(
        "| variant | run | tip RMS mm | tan RMS mm | λ_I RMS N | other int. | λ_t RMS N | no-contact s | fault | at bound after 1 s (s) |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---|---|");
    for (i, id, r) in &results {
        let m = &r.metrics;
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            vs[*i].name,
            id.name(),
            f(m.tip_rms_mm),
            f(m.tip_tan_rms_mm),
            f(m.internal_force_rms_n),
            f(m.internal_other_rms),
            f(m.contact_force_rms_n),
            f(m.time_out_of_contact_s),
            fault(r),
            bound_names(r),
        );
    }
}

fn robustness() {
    let cases = off_design();
    let jobs: Vec<(usize, ScenarioId)> = (0..cases.len())
        .flat_map(|i| ScenarioId::ALL.into_iter().map(move |id| (i, id)))
        .collect();
    let results: Vec<(usize, ScenarioId, RunResult)> = jobs
        .par_iter()
        .map(|&(i, id)| {
            let cfg = ConfigBuilder::preset(Preset::FullWrench, Scheme::Ahpf)
                .build()
                .expect("config");
            (i, id, run(id, Scheme::Ahpf, cfg, cases[i].params.clone()))
        })
        .collect();
    println!("\n## full-wrench on plants it was not tuned on (AHPF, window [5, 10] s)\n");
    println!(
        "| plant | run | tip RMS mm | tan RMS mm | λ_I RMS N | other int. | λ_t RMS N | COM RLS mm | mass % | no-contact s | fault | at bound (s) |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|");
    for (i, id, r) in &results {
        let m = &r.metrics;
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cases[*i].name,
            id.name(),
            f(m.tip_rms_mm),
            f(m.tip_tan_rms_mm),
            f(m.internal_force_rms_n),
            f(m.internal_other_rms),
            f(m.contact_force_rms_n),
            f(m.com_rls_error_mm),
            f(m.mass_rls_error_pct),
            f(m.time_out_of_contact_s),
            fault(r),
            bound_names(r),
        );
    }
}

/// The law's ablation and robustness tables.
#[derive(clap::Parser)]
struct Cli {
    /// Only the ablation table.
    #[arg(long, conflicts_with = "plants")]
    ablation: bool,
    /// Only the robustness table.
    #[arg(long)]
    plants: bool,
}

fn main() {
    let cli = <Cli as clap::Parser>::parse();
    if !cli.plants {
        ablation();
    }
    if !cli.ablation {
        robustness();
    }
}
