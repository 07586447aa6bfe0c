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
