//! The F/T biases fused from the joint torques and the wrist-wrench RLS
//! (`ahpf_core::estimators::grasp_bias`), in closed loop on the rapier plant (whose arm
//! dynamics are rapier's multibodies, not the core's regressor), against the plant's truth.
//!
//! The RLS cannot see a bias pair along the grasp line (it is a squeeze to every object
//! equation), so without the joint torques the internal-force loop regulates the biased
//! squeeze: 2 N opposed biases leave ~3.2 N RMS of true squeeze error in every scenario.
//!
//! `cargo test --release -p ahpf-sim --test grasp_bias -- --nocapture` prints every run.

mod common;

use ahpf_core::config::{ConfigBuilder, Preset};
use ahpf_sim::runner::{RunOptions, Scheme, Simulation};
use ahpf_sim::scenario::ScenarioId;
use ahpf_sim::sensors::SensorConfig;
use common::run_all;
use nalgebra::{Vector2, Vector6};

/// 2 N / 0.2 N·m on each wrist, opposed: all of it in the wrist-to-wrist difference.
const OPPOSED: [[f64; 3]; 2] = [[2.0, -2.0, 0.2], [-2.0, 2.0, -0.2]];
const SCENARIOS: [ScenarioId; 3] = [ScenarioId::S1, ScenarioId::S2, ScenarioId::S3];

#[derive(Debug)]
struct Outcome {
    squeeze_rms: f64,
    other_rms: f64,
    contact_rms: Option<f64>,
    /// Fused bias along the squeeze direction at the end minus the plant's, N.
    squeeze_bias_err: f64,
    /// Largest link-length error of the vision fit, m.
    length_err_m: f64,
    faulted: bool,
}

/// The default law (`full-wrench` AHPF, which runs the tare) with or without the estimator.
fn run(id: ScenarioId, sensors: SensorConfig, with_estimator: bool) -> Outcome {
    let bias = sensors.ft_bias;
    let mut opts = RunOptions::new(id, Scheme::Ahpf).expect("options");
    assert!(
        opts.config.grasp_bias().is_some(),
        "the default law runs it"
    );
    if !with_estimator {
        opts.config = ConfigBuilder::preset(Preset::FullWrench, Scheme::Ahpf)
            .rls(*opts.config.rls())
            .grasp_bias(None)
            .build()
            .expect("config");
    }
    opts.sensors = sensors;
    let lengths = opts.plant.params.link_lengths_m;
    let mut sim = Simulation::new(opts).expect("simulation");
    let r = sim.run_to_end(None).expect("run");
    let truth = sim.plant_state();
    let p1 = Vector2::new(truth.x_e[0][0], truth.x_e[0][1]);
    let p2 = Vector2::new(truth.x_e[1][0], truth.x_e[1][1]);
    let f = ahpf_core::grasp::squeeze_direction(&p1, &p2).expect("grasp");
    let b6 = Vector6::new(
        bias[0][0], bias[0][1], bias[0][2], bias[1][0], bias[1][1], bias[1][2],
    );
    let gb = sim.controller_state().grasp_bias();
    let phi = [truth.x_e[0][2], truth.x_e[1][2]];
    let l = gb.lengths();
    let length_err_m = (0..6)
        .map(|i| (l[i] - lengths[i % 3]).abs())
        .fold(0.0, f64::max);
    let squeeze_bias_err = gb.squeeze_bias(&phi, &p1, &p2) - f.dot(&b6);
    let faulted = r.fault.is_some();
    Outcome {
        squeeze_rms: r.metrics.internal_force_rms_n.unwrap_or(f64::NAN),
        other_rms: r.metrics.internal_other_rms.unwrap_or(f64::NAN),
        contact_rms: r.metrics.contact_force_rms_n,
        squeeze_bias_err,
        length_err_m,
        faulted,
    }
}

fn readme(bias: [[f64; 3]; 2], seed: u64) -> SensorConfig {
    SensorConfig {
        ft_bias: bias,
        ..SensorConfig::readme_noise(seed)
    }
}

/// A bias pair on the grasp line, with the README's noise: the true squeeze within
/// the baseline 0.5 N bar in every scenario (measured 0.089–0.133 N with the default law's wrench
/// fusion; 0.23–0.24 N with this estimator alone), the other internal components within 0.5
/// (0.20–0.40); without the estimator both are ~3.1–3.2 and ~2.4. The fused squeeze-direction bias is within 0.1 N of the plant's (0.014–0.036 N),
/// and the vision length fit within 0.05 mm (0.4–6 µm).
#[test]
fn opposed_biases_on_the_grasp_line_are_removed_from_the_squeeze_in_every_scenario() {
    let jobs: Vec<(ScenarioId, bool)> = SCENARIOS
        .iter()
        .flat_map(|&id| [(id, true), (id, false)])
        .collect();
    let out = run_all(&jobs, |&(id, on)| run(id, readme(OPPOSED, 1), on));
    for ((id, on), o) in jobs.iter().zip(out.iter()) {
        eprintln!("{id:?} estimator {on}: {o:?}");
        assert!(!o.faulted, "{id:?} {on}: fault");
        if *on {
            assert!(o.squeeze_rms <= 0.2, "{id:?}: squeeze {}", o.squeeze_rms);
            assert!(o.other_rms <= 0.5, "{id:?}: other internal {}", o.other_rms);
            assert!(
                o.squeeze_bias_err.abs() <= 0.1,
                "{id:?}: {}",
                o.squeeze_bias_err
            );
            assert!(o.length_err_m <= 5e-5, "{id:?}: length {}", o.length_err_m);
        } else {
            assert!(
                o.squeeze_rms >= 2.5,
                "{id:?} ablation: squeeze {}",
                o.squeeze_rms
            );
            assert!(o.other_rms >= 1.5, "{id:?} ablation: other {}", o.other_rms);
        }
    }
    // The contact force is the RLS's and does not move.
    for k in [1, 2] {
        let (a, b) = (out[2 * k].contact_rms, out[2 * k + 1].contact_rms);
        let (a, b) = (a.expect("contact"), b.expect("contact"));
        assert!((a - b).abs() <= 0.01, "contact {a} vs {b}");
    }
}

/// Exact sensors, no bias: no internal direction's fused bias is significant at 2σ, so the
/// correction is zero and the default law keeps its estimator-free numbers (S1–S3 squeeze
/// ≤ 0.012 N, other internal ≤ 0.008; without the 2σ threshold 0.016–0.019 and 0.07–0.11).
#[test]
fn exact_sensors_without_bias_keep_the_internal_wrench_small() {
    let out = run_all(&SCENARIOS, |&id| run(id, SensorConfig::default(), true));
    for (id, o) in SCENARIOS.iter().zip(out.iter()) {
        eprintln!("{id:?} exact: {o:?}");
        assert!(!o.faulted);
        assert!(o.squeeze_rms <= 0.015, "{id:?}: squeeze {}", o.squeeze_rms);
        assert!(o.other_rms <= 0.01, "{id:?}: other {}", o.other_rms);
        assert!(o.length_err_m <= 1e-6, "{id:?}: length {}", o.length_err_m);
    }
}
