//! Criterion benchmarks of the simulator: `sim_step/S2`, one control period of the
//! closed loop (sensors, AHPF step, rapier physics with its substeps), and `scenario/S2_ahpf`,
//! a whole S2 run of the default law (its 10 s tare maneuver, then the 10 s task: 20 000
//! periods, trace and metrics included), both at the plant's default (layout A, 1 substep × 24
//! iterations); `scenario/S2_ahpf_paper`, the paper law without the default law's tare maneuver
//! (10 s simulated). For comparison, the same on the other settings of `docs/performance.md`: `*_multibody_2x8` (layout C at its
//! default), `sim_step/S2_multibody_4x8` (layout C at 4 substeps) and `*_impulse_1x8`
//! (layout A at 8 iterations, which misses the static-hold bar).
//!
//! Full run (report these numbers, never assert them):
//! `cargo bench --bench simulation -- --warm-up-time 1 --measurement-time 3`.
//! CI smoke test: `cargo bench -- --test`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use ahpf::sim::plant::PlantLayout;
use ahpf::sim::{Preset, RunOptions, ScenarioId, Scheme, Simulation, run_scenario};
use criterion::{Criterion, criterion_group, criterion_main};

/// `sim_step/S2` walks t ∈ [2, 10) s of S2 (in contact after the approach) and rebuilds the
/// simulation, outside the timed region, when it reaches the end.
const FROM_STEP: usize = 2000;
const TO_STEP: usize = 10_000;

/// The plant's solver setting: `None` for the default, `Some((substeps, iterations, layout))`
/// otherwise.
type Setting = Option<(usize, usize, PlantLayout)>;

/// `setting` on `opts.plant` (nothing for `None`, the default).
fn apply(setting: Setting, opts: &mut RunOptions) {
    if let Some((substeps, iterations, layout)) = setting {
        opts.plant.substeps = substeps;
        opts.plant.solver_iterations = iterations;
        opts.plant.layout = layout;
    }
}

fn s2_at(step: usize, setting: Setting) -> Simulation {
    let mut opts = RunOptions::new(ScenarioId::S2, Scheme::Ahpf).expect("S2 options");
    apply(setting, &mut opts);
    let mut sim = Simulation::new(opts).expect("S2 simulation builds");
    // The bench steps by hand, far past the scenario's samples: keep no trace.
    sim.set_recording(false);
    for _ in 0..step {
        sim.step()
            .expect("plant steps")
            .expect("controller accepts the S2 approach");
    }
    sim
}

/// One 10 s S2 run of the paper law (no tare maneuver) at the plant setting `setting`.
fn s2_paper(setting: Setting) -> ahpf::sim::Metrics {
    let mut o = RunOptions::new(ScenarioId::S2, Scheme::Ahpf)
        .and_then(|o| o.with_gains(Preset::Paper))
        .expect("S2 options");
    apply(setting, &mut o);
    let r = Simulation::new(o)
        .and_then(|s| s.run(None))
        .expect("S2 runs");
    assert!(r.fault.is_none(), "S2 with AHPF faulted: {:?}", r.fault);
    r.metrics
}

fn sim_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_step");
    let (a, c) = (PlantLayout::ImpulseJoints, PlantLayout::MultibodyLoop);
    for (id, setting) in [
        ("S2", None),
        ("S2_multibody_2x8", Some((2, 8, c))),
        ("S2_multibody_4x8", Some((4, 8, c))),
        ("S2_impulse_1x8", Some((1, 8, a))),
    ] {
        bench_steps(&mut g, id, setting);
    }
    g.finish();
}

fn bench_steps(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: &str,
    setting: Setting,
) {
    let mut sim = s2_at(FROM_STEP, setting);
    let mut k = FROM_STEP;
    g.bench_function(id, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                if k >= TO_STEP {
                    sim = s2_at(FROM_STEP, setting);
                    k = FROM_STEP;
                }
                let chunk = left.min((TO_STEP - k) as u64);
                let t0 = Instant::now();
                for _ in 0..chunk {
                    let s = sim.step().expect("plant steps").expect("controller steps");
                    black_box(s);
                }
                total += t0.elapsed();
                k += chunk as usize;
                left -= chunk;
            }
            total
        })
    });
}

fn scenario(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario");
    // One iteration is a whole 10 s run (~0.1–0.3 s): the fewest samples criterion allows.
    g.sample_size(10);
    g.bench_function("S2_ahpf", |b| {
        b.iter(|| {
            let r = run_scenario(ScenarioId::S2, Scheme::Ahpf).expect("S2 runs");
            assert!(r.fault.is_none(), "S2 with AHPF faulted: {:?}", r.fault);
            r.metrics
        })
    });
    // The paper law (no tare maneuver: 10 s simulated) at the default solver setting.
    g.bench_function("S2_ahpf_paper", |b| b.iter(|| s2_paper(None)));
    // The same on layout C at its default 2 × 8, and on layout A at 1 × 8.
    g.bench_function("S2_ahpf_paper_multibody_2x8", |b| {
        b.iter(|| s2_paper(Some((2, 8, PlantLayout::MultibodyLoop))))
    });
    g.bench_function("S2_ahpf_paper_impulse_1x8", |b| {
        b.iter(|| s2_paper(Some((1, 8, PlantLayout::ImpulseJoints))))
    });
    g.finish();
}

criterion_group!(benches, sim_step, scenario);
criterion_main!(benches);
