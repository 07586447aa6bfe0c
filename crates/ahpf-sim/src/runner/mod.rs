//! Closing the loop: plant → sensors → controller → plant, at the control rate, recording a
//! [`Sample`] per period.

use std::time::Instant;

use ahpf_core::law::BoundTimes;
use ahpf_core::{Controller, Diagnostics, Reference, State, StepError};
use nalgebra::Vector3;

pub use crate::presets::{Preset, Scheme, WrenchTiming, default_controller_config};

mod options;
mod sample;

pub use options::{Retraction, RunError, RunOptions, RunResult, SampleSink};

use crate::environment;
use crate::metrics;
use crate::plant::{Plant, PlantState};
use crate::scenario::ScenarioId;
use crate::sensors::Sensors;
use crate::trace::{Sample, Trace};

/// A closed-loop simulation that can be stepped or run to the end.
pub struct Simulation {
    opts: RunOptions,
    plant: Plant,
    sensors: Sensors,
    controller: Controller<f64>,
    state: State<f64>,
    /// What the last accepted step returned besides its torque (initially
    /// [`Controller::initial_diagnostics`]).
    diagnostics: Diagnostics<f64>,
    /// Every sample [`Self::step`] produced while recording.
    trace: Trace,
    recording: bool,
    unrecorded: usize,
    steps: usize,
    retracted: bool,
    /// The controller's projection-bound times at `AT_BOUND_FROM_S`.
    bound_at_start: BoundTimes<f64>,
    /// Whether the tare maneuver (if the RLS settings ask for one) has been run.
    tare_done: bool,
    /// Plant time at which the scenario's clock starts: the tare's length, 0 without one.
    t0_s: f64,
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Simulation {
    /// Builds the plant, sensors and controller.
    pub fn new(mut opts: RunOptions) -> Result<Self, RunError> {
        opts.config = opts
            .wrench_timing
            .apply(opts.config, &opts.plant)
            .map_err(RunError::Config)?;
        let mut pc = opts.plant.clone();
        pc.environment = opts.scenario.surface();
        if let Some(r) = opts.retraction {
            environment::validate(&environment::shifted(&pc.environment, r.distance_m))?;
        }
        let plant = Plant::new(pc)?;
        let sensors = Sensors::new(opts.sensors.clone())?;
        let controller = Controller::new(opts.config);
        let state = controller.initial_state();
        let diagnostics = controller.initial_diagnostics();
        Ok(Self {
            opts,
            plant,
            sensors,
            controller,
            state,
            diagnostics,
            trace: Trace::default(),
            recording: true,
            unrecorded: 0,
            steps: 0,
            retracted: false,
            bound_at_start: BoundTimes::zero(),
            tare_done: false,
            t0_s: 0.0,
        })
    }

    /// The run's result from its recorded `trace` (every sample since t = 0), the fault that
    /// ended it early, if any, and its wall time: the metrics against the plant's ground truth
    /// and the projection-bound times since [`AT_BOUND_FROM_S`]. Every way of running
    /// ([`Self::run`], the bindings) ends here.
    pub fn finish(
        &self,
        trace: Trace,
        fault: Option<(f64, StepError)>,
        wall_s: Option<f64>,
    ) -> RunResult {
        let o = &self.opts;
        let identifies = o.controller == Scheme::Ahpf || o.config.runs_rls();
        let (mut metrics, extra) = metrics::compute(
            &trace,
            o.scenario.id,
            o.controller.name(),
            identifies,
            o.plant.params.object_mass_kg,
            wall_s,
        );
        let at_bound = self.state.bound_times_s().since(&self.bound_at_start);
        if identifies {
            metrics.estimates_at_bound_s = Some(at_bound.any);
        }
        RunResult {
            trace,
            metrics,
            extra,
            fault,
            at_bound_after_1s: at_bound,
        }
    }

    /// The options.
    pub fn options(&self) -> &RunOptions {
        &self.opts
    }

    /// The plant's current exact state.
    pub fn plant_state(&self) -> PlantState {
        self.plant.state()
    }

    /// The controller state (estimates, estimator states, integrals).
    pub fn controller_state(&self) -> &State<f64> {
        &self.state
    }

    /// The diagnostics of the last accepted step ([`Controller::initial_diagnostics`] before
    /// the first).
    pub fn last_diagnostics(&self) -> &Diagnostics<f64> {
        &self.diagnostics
    }

    /// The samples recorded so far (every [`Self::step`] while recording, from t = 0).
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// Whether [`Self::step`] records its sample into [`Self::trace`] (on by default). Turn
    /// it off for long hand-stepped loops that keep their own statistics (a 600 s soak
    /// would hold ~10⁶ samples); [`Self::run_to_end`] then fails with
    /// [`RunError::Unrecorded`].
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    /// Simulated time on the scenario's clock, s: the plant's time minus the tare's length
    /// (negative while the tare runs).
    pub fn time_s(&self) -> f64 {
        self.plant.time_s() - self.t0_s
    }

    /// Runs the controller's tare phase ([`Controller::begin_tare`]), once, before the
    /// scenario's first period, about the plant's start pose, with the scenario's force set
    /// points and surface: the controller replaces the reference's pose by its maneuver's.
    /// Its periods are not recorded; the scenario's clock starts when it ends, from rest at
    /// the start pose. A controller error ends it and is returned as the step's error.
    fn run_tare(&mut self) -> Result<Result<(), StepError>, RunError> {
        self.tare_done = true;
        let Some(duration_s) = self.controller.tare_plan().map(|p| p.duration_s) else {
            return Ok(Ok(()));
        };
        let dt = self.opts.plant.dt_s;
        let n = (duration_s / dt).round() as usize;
        self.t0_s = n as f64 * dt;
        let start = v3(&self.plant.state().x_t);
        self.controller
            .begin_tare(&mut self.state, Some(&start))
            .map_err(RunError::Tare)?;
        let reference = self.reference(&self.opts.scenario.desired(0.0));
        // The controller ends its phase after the plan's duration (n periods at this rate).
        for _ in 0..=n {
            if self.state.tare().is_none() {
                break;
            }
            let ps = self.plant.state();
            let meas = self.sensors.read(self.time_s(), &ps);
            let cmd = match self.controller.step(&mut self.state, &meas, &reference, dt) {
                Ok(c) => c,
                Err(e) => return Ok(Err(e)),
            };
            let tau: [f64; 6] = core::array::from_fn(|i| cmd.tau[i]);
            self.plant.step(&tau)?;
        }
        Ok(Ok(()))
    }

    /// The controller's reference for the scenario's desired motion `d`.
    fn reference(&self, d: &crate::scenario::Desired) -> Reference<f64> {
        let sc = &self.opts.scenario;
        Reference {
            x_td: v3(&d.x),
            xd_td: v3(&d.xd),
            xdd_td: v3(&d.xdd),
            lambda_id: sc.lambda_id_n,
            lambda_td: sc.lambda_td_n,
            surface: sc.surface(),
        }
    }

    /// Advances the plant one control period under the joint torques `tau` (N·m, arm 1
    /// first) without the simulation's controller: for a controller of the caller's own
    /// (the Python `Controller`, a C loop) closed around this plant, reading
    /// [`Self::plant_state`]. The scenario's clock and the sensors are not involved; mixing
    /// it with [`Self::step`] on one simulation is the caller's choice.
    pub fn apply_torque(&mut self, tau: &[f64; 6]) -> Result<(), RunError> {
        self.plant.step(tau)?;
        Ok(())
    }

    /// Number of control periods in the scenario.
    pub fn total_steps(&self) -> usize {
        (self.opts.scenario.duration_s / self.opts.plant.dt_s).round() as usize
    }

    /// One control period: read the sensors, run the controller, apply the torque for one
    /// period. Returns the sample of this period (also recorded in [`Self::trace`] unless
    /// recording is off), or the controller's error (the plant is then not advanced).
    pub fn step(&mut self) -> Result<Result<Sample, StepError>, RunError> {
        if !self.tare_done
            && let Err(e) = self.run_tare()?
        {
            return Ok(Err(e));
        }
        let dt = self.opts.plant.dt_s;
        let t = self.time_s();
        if let Some(r) = self.opts.retraction {
            let inside = t >= r.t0_s && t < r.t1_s;
            if inside != self.retracted {
                let env = self.opts.scenario.surface();
                // Valid: checked when the simulation was built.
                self.plant.set_environment(if inside {
                    environment::shifted(&env, r.distance_m)
                } else {
                    env
                })?;
                self.retracted = inside;
            }
        }
        let ps = self.plant.state();
        let meas = self.sensors.read(t, &ps);
        let d = self.opts.scenario.desired(t);
        let reference = self.reference(&d);
        if t <= AT_BOUND_FROM_S + 1e-9 {
            self.bound_at_start = *self.state.bound_times_s();
        }
        let cmd = match self.controller.step(&mut self.state, &meas, &reference, dt) {
            Ok(c) => c,
            Err(e) => return Ok(Err(e)),
        };
        let tau: [f64; 6] = core::array::from_fn(|i| cmd.tau[i]);
        let sample = self.sample(&ps, &d, &meas, &tau, &cmd.diagnostics);
        self.diagnostics = cmd.diagnostics;
        self.plant.step(&tau)?;
        self.steps += 1;
        if self.recording {
            self.trace.push(&sample);
        } else {
            self.unrecorded += 1;
        }
        Ok(Ok(sample))
    }

    /// Runs from wherever the simulation is (after any [`Self::step`] calls) to the
    /// scenario's end or the controller's fault, and returns the whole run from t = 0. The
    /// `sink`, if any, receives every sample of the run in order: first those already
    /// recorded, then each new one as it is produced. The one way every front end runs
    /// (`ahpf-sim run`, the bindings, [`Self::run`]).
    pub fn run_to_end(
        &mut self,
        mut sink: Option<&mut dyn SampleSink>,
    ) -> Result<RunResult, RunError> {
        if self.unrecorded > 0 {
            return Err(RunError::Unrecorded(self.unrecorded));
        }
        self.recording = true;
        let start = Instant::now();
        let sink_err = |e: std::io::Error| RunError::Sink(e.to_string());
        if let Some(sink) = sink.as_deref_mut() {
            for s in self.trace.samples() {
                sink.write(&s).map_err(sink_err)?;
            }
        }
        let n = self.total_steps();
        self.trace.reserve(n.saturating_sub(self.steps));
        let mut fault = None;
        while self.steps < n {
            match self.step()? {
                Ok(s) => {
                    if let Some(sink) = sink.as_deref_mut() {
                        sink.write(&s).map_err(sink_err)?;
                    }
                }
                Err(e) => {
                    fault = Some((self.time_s(), e));
                    break;
                }
            }
        }
        let wall = start.elapsed().as_secs_f64();
        let trace = std::mem::take(&mut self.trace);
        Ok(self.finish(trace, fault, Some(wall)))
    }

    /// [`Self::run_to_end`] of a simulation that is not needed afterwards.
    pub fn run(mut self, sink: Option<&mut dyn SampleSink>) -> Result<RunResult, RunError> {
        self.run_to_end(sink)
    }
}

/// Projection-bound time is reported from this time on, s (the first second is transient).
pub const AT_BOUND_FROM_S: f64 = 1.0;

/// Convenience: run one paper scenario with the default options.
pub fn run_scenario(id: ScenarioId, controller: Scheme) -> Result<RunResult, RunError> {
    Simulation::new(RunOptions::new(id, controller)?)?.run(None)
}
