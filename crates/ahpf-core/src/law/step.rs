//! [`Controller::step_with_internal`]: one control period of the law, from the measurement
//! to the torque, as the sequence of [`super::stages`]: [`Controller::measure`] (stages 1–4:
//! what the step measures and identifies), [`Controller::control`] (stages 5–10: the law
//! proper, eqs. 16–49), and [`super::commit`], which ends it.

use nalgebra::{RealField, Vector3, Vector6};

use crate::error::StepError;
use crate::estimators::latency::WrenchDelay;
use crate::kinematics::DualTrig;
use crate::types::{Command, Measurement, Reference};

use super::commit::Outcome;
use super::internal::InternalBasis;
use super::stages::grasp::InternalMeasurement;
use super::stages::payload::{ObjectPoint, Payload};
use super::stages::sensing::{Poses, SurfaceAtTip};
use super::stages::{adapt, command, forces, grasp, kinematics, payload, rates};
use super::stages::{regressors, sensing, tip_error};
use super::{Controller, State, finite};
use crate::grasp::GraspGeometry;

/// Where the step keeps the measurement it reads: the camera predicted over its latency and
/// the preprocessed measurement (each `None` where unused).
struct Slots<T: RealField + Copy> {
    ahead: Option<Measurement<T>>,
    sensed: Option<Measurement<T>>,
}

/// Stages 1–4 of one step, by reference into [`Controller::run_step`]'s frame (moving the
/// grasp geometry and the internal basis into an aggregate cost a copy of each every step).
pub(super) struct Measured<'a, T: RealField + Copy> {
    /// The measurement as the law reads it (aided rates, fused wrenches).
    pub(super) m: &'a Measurement<T>,
    /// The link trigonometry of `m.q`, shared by every kinematic and dynamic map.
    trig: &'a DualTrig<T>,
    poses: &'a Poses<T>,
    pub(super) surf: &'a SurfaceAtTip<T>,
    /// The wrench ring after this sample (delayed camera only).
    pub(super) wrench_delay: Option<&'a WrenchDelay<T>>,
    pub(super) pay: &'a Payload<T>,
    pub(super) obj: &'a ObjectPoint<T>,
    /// The grasp geometry about the object's reference point.
    geom: &'a GraspGeometry<T>,
    /// The internal basis where every internal direction is controlled.
    basis: Option<&'a InternalBasis<T>>,
    pub(super) internal: &'a InternalMeasurement<T>,
    pub(super) forces: &'a forces::ForceErrors<T>,
}

impl<T: RealField + Copy> Controller<T> {
    /// [`Self::step_with_internal`] without clearing the step's scratch on failure (the RLS,
    /// the vision filter and the estimates are written into spares committed on success).
    /// Stages 1–4: the measurement as the law reads it, the identified payload and the
    /// object's reference point, the grasp and its internal wrench, the force errors; then
    /// [`Self::control`]. Every check that can fail before the law proper runs first, so the
    /// stages' large results are returned by value, never through a `Result`.
    #[inline(always)]
    pub(super) fn run_step(
        &self,
        state: &mut State<T>,
        m_given: &Measurement<T>,
        r: &Reference<T>,
        lambda_id: &Vector3<T>,
        dt: T,
    ) -> Result<Command<T>, StepError> {
        let cfg = &self.config;
        self.validate(m_given, r, dt)?;
        if !finite(lambda_id) {
            return Err(StepError::NonFinite(crate::error::Input::Reference));
        }
        // During the tare the maneuver's pose replaces the task's (`super::tare`).
        let tare_r = self.tare_reference(state.tare.as_ref(), r);
        let tare = super::tare::advanced(self.tare_plan(), state.tare, &r.x_td, dt);
        let r = tare_r.as_ref().unwrap_or(r);
        // 1. The camera predicted over its latency, the filtered poses (`m` with aided rates
        //    and fused wrenches; the identification keeps `m_raw`), the surface at the tip,
        //    the grasp chord.
        let mut slots = Slots {
            ahead: None,
            sensed: None,
        };
        let m_raw = sensing::latency_predicted(cfg, m_given, &mut slots.ahead);
        let trig = cfg.arm.trig(&m_raw.q);
        let poses = sensing::sensed_poses(cfg, state, m_raw, &trig, dt, &mut slots.sensed);
        let m = slots.sensed.as_ref().unwrap_or(m_raw);
        let surf = sensing::surface_at_tip(&r.surface, &poses.pt)?;
        let chord = grasp::grasp_chord(cfg, &poses)?;
        // 2. The RLS updated into its spare, the payload, eq. 19, the reference point.
        // (The wrench ring only with a delayed camera: copying it costs ~1 500 instructions.)
        let wrench_delay =
            (cfg.vision_latency_s > T::zero()).then(|| state.wrench_delay.pushed(&m_raw.f_e));
        self.identify(state, m_raw, wrench_delay.as_ref(), &poses, surf.point, dt);
        let rls_next = state.rls.spare();
        let pay = payload::identified_payload(cfg, rls_next, state.est.get(), &poses);
        let obj = payload::object_point(cfg, &state.com, &poses, &pay, dt);
        // 3. The grasp and its internal wrench (eqs. 3–4, 12–13).
        let geom = grasp::grasp_geometry(&poses, &chord, &obj.x_o);
        let f_e6 = grasp::internal_wrench_reading(cfg, &state.grasp_bias, m, &poses);
        let basis = grasp::internal_basis(&chord);
        let internal = grasp::internal_measurement(&chord, &geom, basis.as_ref(), &f_e6, lambda_id);
        // 4. The contact estimate, detection, force errors (eqs. 15, 21–24).
        let forces = forces::force_errors(cfg, state, m, r, rls_next, &pay, &surf, &internal, dt);
        let measured = Measured {
            m,
            trig: &trig,
            poses: &poses,
            surf: &surf,
            wrench_delay: wrench_delay.as_ref(),
            pay: &pay,
            obj: &obj,
            geom: &geom,
            basis: basis.as_ref(),
            internal: &internal,
            forces: &forces,
        };
        self.control(state, &measured, r, dt, (m_given, tare))
    }

    /// Stages 5–10: the estimated kinematics, the tip errors, the reference motion, the
    /// regressors, the saturated torque from the pre-step estimates and the adaptation into
    /// the spares; then the commit (`given`: the measurement as given and the tare phase after
    /// this step).
    #[inline(always)]
    fn control(
        &self,
        state: &mut State<T>,
        ms: &Measured<'_, T>,
        r: &Reference<T>,
        dt: T,
        given: (&Measurement<T>, super::tare::Advanced<T>),
    ) -> Result<Command<T>, StepError> {
        let cfg = &self.config;
        let (m, f, geom, basis) = (ms.m, ms.forces, ms.geom, ms.basis);
        // 5. The estimated kinematics (eqs. 16–17, 27).
        if cfg.grasp_bias.is_some() {
            state.step_trig = Some(*ms.trig);
        }
        let prev = state.prev.as_ref();
        let est = state.est.get();
        let kin = kinematics::estimated_kinematics(cfg, est, prev, ms.trig, m, geom)?;
        // 6. The tip errors and eq. 25.
        let point = ms.surf.point.as_ref();
        let appr = tip_error::approach(cfg, point, f.in_contact, state.approach_m, dt);
        let tip = tip_error::tip_errors(cfg, r, &ms.poses.x_t, &kin.xd_t_hat, ms.surf, f, appr);
        // 7. The reference joint motion and the sliding variable (eqs. 26, 28, 29).
        let motion = rates::reference_motion(
            cfg,
            &rates::MotionInput {
                r,
                m,
                geom,
                basis,
                forces: f,
                jpinv: &kin.jpinv,
                tip: &tip,
                n3: &ms.surf.n3,
                prev,
                prev_approach_m: state.approach_m,
                omega: ms.poses.omega,
                dt,
            },
        );
        // 8. The regressors (eqs. 35–40).
        let reg = regressors::regressors(
            cfg,
            &regressors::RegressorInput {
                trig: ms.trig,
                m,
                geom,
                basis,
                internal: ms.internal,
                forces: f,
                motion: &motion,
                surf: ms.surf,
                xd_tr: &tip.xd_tr,
                omega: ms.poses.omega,
            },
        );
        // 9. The torque (eq. 44) from the pre-step estimates, saturated.
        let terms = command::torque_terms(
            cfg,
            est,
            &command::TorqueInput {
                s: &motion.s,
                reg: &reg,
                jhat: &kin.jhat,
                geom,
                internal_e: &rates::internal_directions(basis, geom),
                columns: ms.internal.columns,
                forces: f,
                e_p: &tip.e_p,
                c: &tip.c,
            },
        );
        let (tau, saturated) =
            command::saturated(super::torque::torque(&terms), &cfg.limits.tau_max)?;
        // 10. The adaptation (eqs. 45–49) into the spare estimates.
        let adapt_in = adapt::AdaptInput {
            trig: ms.trig,
            m,
            geom,
            tip: &tip,
            motion: &motion,
            reg: &reg,
            payload: ms.pay,
            rls_next: state.rls.spare(),
            grasp_bias: &state.grasp_bias,
            dt,
        };
        let at_bound = adapt::adapted(cfg, &mut state.est, &adapt_in);
        self.outputs_finite(state, ms.obj, &motion.qdd_r)?;
        let outcome = Outcome {
            ms,
            kin: &kin,
            tip: &tip,
            motion: &motion,
            tau,
            saturated,
            at_bound,
            dt,
        };
        Ok(outcome.commit(state, cfg, given))
    }

    /// Every estimate the step leaves (the spares) and `q̈_r` finite: one sum
    /// (`crate::parts_finite`).
    #[inline(always)]
    fn outputs_finite(
        &self,
        state: &State<T>,
        obj: &ObjectPoint<T>,
        qdd_r: &Vector6<T>,
    ) -> Result<(), StepError> {
        let est_next = if self.config.scheme == crate::config::Scheme::Ahpf {
            state.est.spare()
        } else {
            state.est.get()
        };
        let [f0, f1, f2] = &obj.com_next.f_hat;
        let [v0, v1, v2] = &state.vision.spare().pose;
        let outputs: [&[T]; 14] = [
            est_next.theta_k.as_slice(),
            est_next.theta_d[0].as_slice(),
            est_next.theta_d[1].as_slice(),
            est_next.theta_jod.as_slice(),
            est_next.theta_ft.as_slice(),
            est_next.theta_fi.as_slice(),
            state.rls.spare().theta().as_slice(),
            f0.as_slice(),
            f1.as_slice(),
            f2.as_slice(),
            v0.as_slice(),
            v1.as_slice(),
            v2.as_slice(),
            qdd_r.as_slice(),
        ];
        if crate::parts_finite(&outputs) {
            Ok(())
        } else {
            Err(StepError::NonFiniteOutput)
        }
    }
}
