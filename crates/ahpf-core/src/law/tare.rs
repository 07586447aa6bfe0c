//! The tare phase: the controller runs the tare maneuver of its RLS settings
//! ([`crate::estimators::RlsConfig::tare`], a [`TarePlan`]) itself, so every loop that drives
//! it (the simulator, Python, firmware, an MCU) gets the same excitation from one
//! implementation.
//!
//! [`Controller::begin_tare`] enters the phase with a start pose (given, or the first tare
//! step's task pose). While it lasts, [`Controller::step`] replaces the task reference's tip
//! pose, twist and acceleration by `start + offset(t)` ([`TarePlan::offset`], `t` the time
//! since the phase began, the sum of the successful steps' `dt`); the force set points and the
//! surface stay the task's. The phase advances only with a successful step, so a rejected step
//! leaves it where it was, and it ends after the plan's duration, at rest at the start pose.

use nalgebra::{RealField, Vector3};

use crate::error::TareError;
use crate::estimators::rls::TarePlan;
use crate::types::Reference;

use super::{Controller, State};

/// The tare phase in progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TarePhase<T: RealField + Copy> {
    /// The pose the maneuver oscillates about, `(x m, y m, θ rad)`; `None` until the first
    /// tare step latches the task reference's pose.
    pub start: Option<Vector3<T>>,
    /// Time since the phase began, s.
    pub elapsed_s: T,
}

/// The tare as a step reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TareStatus<T> {
    /// The step ran the tare maneuver (its reference pose was the maneuver's).
    pub active: bool,
    /// Time left of the maneuver after this step, s (0 when it ended or none ran).
    pub remaining_s: T,
}

impl<T: RealField + Copy> Controller<T> {
    /// Enters the tare phase: the next steps run the tare maneuver about `start` (the task's
    /// start pose or the measured tip pose, m, m, rad; `None`: the first tare step's task
    /// reference pose), then the task resumes. Restarts a tare in progress. An error, with the
    /// state unchanged, where the configuration has no tare plan or does not identify the
    /// payload, or `start` is not finite.
    pub fn begin_tare(
        &self,
        state: &mut State<T>,
        start: Option<&Vector3<T>>,
    ) -> Result<(), TareError> {
        self.tare_plan().ok_or(TareError::NotConfigured)?;
        if let Some(s) = start
            && !super::finite(s)
        {
            return Err(TareError::NonFiniteStart);
        }
        state.tare = Some(TarePhase {
            start: start.copied(),
            elapsed_s: T::zero(),
        });
        Ok(())
    }

    /// Leaves the tare phase at once (the task reference acts from the next step).
    pub fn end_tare(&self, state: &mut State<T>) {
        state.tare = None;
    }

    /// The tare plan the controller runs, if it has one and identifies the payload.
    pub fn tare_plan(&self) -> Option<&TarePlan<T>> {
        let cfg = &self.config;
        cfg.rls.tare.as_ref().filter(|_| cfg.runs_rls())
    }

    /// The reference this step tracks: `r` itself, or during the tare its force set points
    /// and surface with the maneuver's pose (module doc).
    #[inline(always)]
    pub(super) fn tare_reference(
        &self,
        phase: Option<&TarePhase<T>>,
        r: &Reference<T>,
    ) -> Option<Reference<T>> {
        let (phase, plan) = (phase?, self.tare_plan()?);
        let start = phase.start.unwrap_or(r.x_td);
        let off = plan.offset(phase.elapsed_s);
        Some(Reference {
            x_td: start + off.x,
            xd_td: off.xd,
            xdd_td: off.xdd,
            ..*r
        })
    }
}

impl<T: RealField + Copy> TareStatus<T> {
    /// No tare this step.
    pub fn none() -> Self {
        Self {
            active: false,
            remaining_s: T::zero(),
        }
    }
}

/// The tare phase after a step and the status the step reports.
pub(super) type Advanced<T> = (Option<TarePhase<T>>, TareStatus<T>);

/// The phase after a successful step of `dt` s from `phase` with task pose `x_td`, and its
/// status: it ends when less than half a period of the plan is left.
#[inline(always)]
pub(super) fn advanced<T: RealField + Copy>(
    plan: Option<&TarePlan<T>>,
    phase: Option<TarePhase<T>>,
    x_td: &Vector3<T>,
    dt: T,
) -> Advanced<T> {
    let (Some(plan), Some(p)) = (plan, phase) else {
        return (None, TareStatus::none());
    };
    let elapsed_s = p.elapsed_s + dt;
    let left = plan.duration_s - elapsed_s;
    let half = dt / (T::one() + T::one());
    if left < half {
        let done = TareStatus {
            active: true,
            remaining_s: T::zero(),
        };
        return (None, done);
    }
    let next = TarePhase {
        start: Some(p.start.unwrap_or(*x_td)),
        elapsed_s,
    };
    let status = TareStatus {
        active: true,
        remaining_s: left,
    };
    (Some(next), status)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn a_tare_is_refused_without_a_plan_or_with_a_bad_start_and_the_state_is_unchanged() {
        let paper = Fixture::paper();
        let mut state = paper.ctrl.initial_state();
        let before = state;
        assert_eq!(
            paper.ctrl.begin_tare(&mut state, None),
            Err(TareError::NotConfigured)
        );
        let fw = Fixture::full_wrench();
        let bad = Vector3::new(0.0, f64::NAN, 0.0);
        assert_eq!(
            fw.ctrl.begin_tare(&mut state, Some(&bad)),
            Err(TareError::NonFiniteStart)
        );
        assert_eq!(state, before);
        assert!(state.tare().is_none());
    }

    #[test]
    fn the_phase_latches_the_task_pose_runs_the_plans_duration_then_ends() {
        let f = Fixture::full_wrench();
        let plan = *f.ctrl.tare_plan().expect("the default law tares");
        let dt = 1e-3;
        let x_td = Vector3::new(0.1, 0.6, 0.2);
        let mut phase = Some(TarePhase {
            start: None,
            elapsed_s: 0.0,
        });
        let n = (plan.duration_s / dt).round() as usize;
        let mut last = TareStatus::none();
        for k in 0..n {
            assert!(phase.is_some(), "ended early at step {k}");
            let (next, status) = advanced(Some(&plan), phase, &x_td, dt);
            assert!(status.active);
            assert!(status.remaining_s < last.remaining_s || k == 0);
            (phase, last) = (next, status);
            if let Some(p) = phase {
                assert_eq!(p.start, Some(x_td));
            }
        }
        assert!(phase.is_none(), "still running after {n} steps");
        assert_eq!(last.remaining_s, 0.0);
        let (none, idle) = advanced(Some(&plan), phase, &x_td, dt);
        assert!(none.is_none() && !idle.active);
    }

    #[test]
    fn the_tare_reference_is_the_start_plus_the_plans_offset_with_the_tasks_forces() {
        let f = Fixture::full_wrench();
        let plan = *f.ctrl.tare_plan().expect("the default law tares");
        let mut r = f.reference();
        r.lambda_td = 12.0;
        let start = Vector3::new(0.01, 0.62, -0.1);
        let phase = TarePhase {
            start: Some(start),
            elapsed_s: 3.3,
        };
        let t = f
            .ctrl
            .tare_reference(Some(&phase), &r)
            .expect("in the tare");
        let off = plan.offset(3.3);
        assert_eq!(t.x_td, start + off.x);
        assert_eq!((t.xd_td, t.xdd_td), (off.xd, off.xdd));
        assert_eq!(
            (t.lambda_id, t.lambda_td, t.surface),
            (r.lambda_id, 12.0, r.surface)
        );
        assert!(f.ctrl.tare_reference(None, &r).is_none());
    }

    #[test]
    fn the_controller_runs_the_tare_and_a_rejected_step_does_not_advance_it() {
        let f = Fixture::full_wrench();
        let ctrl = &f.ctrl;
        let mut state = ctrl.initial_state();
        ctrl.begin_tare(&mut state, None).expect("configured");
        let r = f.reference();
        let dt = 1e-3;
        let cmd = ctrl.step(&mut state, &f.m, &r, dt).expect("step");
        assert!(cmd.diagnostics.tare.active);
        let phase = *state.tare().expect("running");
        assert_eq!(phase.start, Some(r.x_td));
        let before = state;
        let mut bad = f.m;
        bad.q.x = f64::NAN;
        assert!(ctrl.step(&mut state, &bad, &r, dt).is_err());
        assert_eq!(
            state, before,
            "a rejected step leaves the tare where it was"
        );
        let mut steps = 1;
        while state.tare().is_some() {
            ctrl.step(&mut state, &f.m, &r, dt).expect("step");
            steps += 1;
            assert!(steps <= 20_000, "the tare does not end");
        }
        let plan = ctrl.tare_plan().expect("configured");
        assert_eq!(steps, (plan.duration_s / dt).round() as usize);
        let cmd = ctrl.step(&mut state, &f.m, &r, dt).expect("step");
        assert!(!cmd.diagnostics.tare.active);
    }
}
