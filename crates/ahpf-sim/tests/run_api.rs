//! The one run API: `Simulation` owns its trace, `run_to_end` continues from any step and
//! gives the same run as a fresh one, and a sink receives every sample of the run.

use ahpf_sim::runner::{RunError, SampleSink};
use ahpf_sim::{RunOptions, Sample, ScenarioId, Scheme, Simulation};

fn opts() -> RunOptions {
    let mut o = RunOptions::new(ScenarioId::S2, Scheme::Ahpf).expect("options");
    o.scenario.duration_s = 0.5;
    o
}

#[derive(Default)]
struct Collect(Vec<Sample>);

impl SampleSink for Collect {
    fn write(&mut self, sample: &Sample) -> std::io::Result<()> {
        self.0.push(*sample);
        Ok(())
    }
}

#[test]
fn run_to_end_after_steps_equals_a_fresh_run_and_the_sink_gets_every_sample() {
    let fresh = Simulation::new(opts())
        .expect("sim")
        .run(None)
        .expect("run");
    let mut sim = Simulation::new(opts()).expect("sim");
    for _ in 0..123 {
        sim.step().expect("plant").expect("controller");
    }
    assert_eq!(sim.trace().len(), 123);
    let mut sink = Collect::default();
    let r = sim.run_to_end(Some(&mut sink)).expect("run");
    assert_eq!(r.trace, fresh.trace);
    let mut a = r.metrics.clone();
    let mut b = fresh.metrics.clone();
    a.wall_s = None;
    b.wall_s = None;
    assert_eq!(a, b);
    assert_eq!(sink.0.len(), 500);
    assert_eq!(sink.0[0].t_s, 0.0);
    assert!(sink.0.iter().zip(r.trace.samples()).all(|(x, y)| *x == y));
    // Done: a second call has nothing left to run and no samples.
    let again = sim.run_to_end(None).expect("run");
    assert_eq!(again.trace.len(), 0);
}

#[test]
fn run_to_end_refuses_after_unrecorded_steps() {
    let mut sim = Simulation::new(opts()).expect("sim");
    sim.set_recording(false);
    for _ in 0..7 {
        sim.step().expect("plant").expect("controller");
    }
    assert_eq!(sim.trace().len(), 0);
    match sim.run_to_end(None) {
        Err(RunError::Unrecorded(7)) => {}
        other => panic!("expected Unrecorded(7), got {other:?}"),
    }
}

struct Failing;

impl SampleSink for Failing {
    fn write(&mut self, _: &Sample) -> std::io::Result<()> {
        Err(std::io::Error::other("disk full"))
    }
}

#[test]
fn a_failing_sink_ends_the_run_with_a_typed_error() {
    let sim = Simulation::new(opts()).expect("sim");
    match sim.run(Some(&mut Failing)) {
        Err(RunError::Sink(e)) => assert!(e.contains("disk full"), "{e}"),
        other => panic!("expected a sink error, got {other:?}"),
    }
}

/// Regression: the RLS's wrench delay (half a substep) was fixed from the default plant when
/// the options were made, so `--substeps`, `--layout` or `opts.plant.substeps = …` afterwards
/// left the controller compensating the wrong delay (layout A at 1 substep with options made
/// for 2: the S1 mass identified 0.016 % off instead of 4.6e-6 %). The simulation now sets it
/// from the plant it runs.
#[test]
fn wrench_delay_follows_the_plant_the_run_uses() {
    use ahpf_sim::plant::PlantLayout;
    use ahpf_sim::runner::{Preset, WrenchTiming};
    let delay = |o: RunOptions| {
        Simulation::new(o)
            .expect("sim")
            .options()
            .config
            .rls()
            .wrench_delay_s
    };
    let dt = opts().plant.dt_s;
    assert_eq!(delay(opts()), dt / (2.0 * opts().plant.substeps as f64));
    let mut c = opts();
    c.plant.set_layout(PlantLayout::MultibodyLoop);
    assert_eq!(delay(c.clone()), dt / 4.0);
    c.plant.substeps = 8;
    assert_eq!(delay(c.clone()), dt / 16.0);
    // As configured: the options' own value, whatever the plant.
    let configured = c.config.rls().wrench_delay_s;
    c.wrench_timing = WrenchTiming::AsConfigured;
    assert_eq!(delay(c), configured);
    // A configuration without the tare maneuver (the paper's) is left as the core builds it.
    let paper = opts().with_gains(Preset::Paper).expect("paper");
    let core = paper.config.rls().wrench_delay_s;
    let mut p8 = paper;
    p8.plant.substeps = 8;
    assert_eq!(delay(p8), core);
}
