//! Input validation of [`super::Controller::step`]: every check runs before any state is
//! touched, so a rejected input leaves the controller state bit-identical.

use nalgebra::RealField;

use crate::error::{Input, StepError};
use crate::surface::Surface;
use crate::types::{Measurement, Reference};

use super::{Controller, finite, xy};

impl<T: RealField + Copy> Controller<T> {
    /// Checks every input against the configured limits.
    pub fn validate(&self, m: &Measurement<T>, r: &Reference<T>, dt: T) -> Result<(), StepError> {
        let lim = &self.config.limits;
        if !dt.is_finite() {
            return Err(StepError::NonFinite(Input::TimeStep));
        }
        if !(dt > T::zero() && dt <= lim.dt_max_s) {
            return Err(StepError::InvalidTimeStep);
        }
        // Fast path: one sum over every input is finite only when all are
        // (`crate::parts_finite`); only when it is not are the inputs tested one by one, to
        // name the first non-finite one.
        let scalars = [r.lambda_id, r.lambda_td];
        let (s0, s1): (&[T], &[T]) = match &r.surface {
            Surface::None => (&[], &[]),
            Surface::Flat { point, normal } => (point.as_slice(), normal.as_slice()),
            Surface::Disc { centre, radius } => (centre.as_slice(), core::slice::from_ref(radius)),
        };
        let inputs: [&[T]; 16] = [
            m.q.as_slice(),
            m.qd.as_slice(),
            m.x_e[0].as_slice(),
            m.x_e[1].as_slice(),
            m.xd_e[0].as_slice(),
            m.xd_e[1].as_slice(),
            m.x_t.as_slice(),
            m.xd_t.as_slice(),
            m.f_e[0].as_slice(),
            m.f_e[1].as_slice(),
            r.x_td.as_slice(),
            r.xd_td.as_slice(),
            r.xdd_td.as_slice(),
            &scalars,
            s0,
            s1,
        ];
        if !crate::sum_parts(&inputs).is_finite() {
            Self::name_non_finite(m, r)?;
        }
        if !r.surface.is_valid() {
            return Err(StepError::SurfaceUndefined);
        }
        self.check_ranges(m)
    }

    /// The first non-finite input, as an error (the slow path of [`Self::validate`]).
    #[cold]
    #[inline(never)]
    fn name_non_finite(m: &Measurement<T>, r: &Reference<T>) -> Result<(), StepError> {
        let checks: [(bool, Input); 11] = [
            (finite(&m.q), Input::JointAngles),
            (finite(&m.qd), Input::JointRates),
            (finite(&m.x_e[0]), Input::EndEffectorPose(0)),
            (finite(&m.x_e[1]), Input::EndEffectorPose(1)),
            (finite(&m.xd_e[0]), Input::EndEffectorTwist(0)),
            (finite(&m.xd_e[1]), Input::EndEffectorTwist(1)),
            (finite(&m.x_t), Input::TipPose),
            (finite(&m.xd_t), Input::TipTwist),
            (finite(&m.f_e[0]), Input::WristWrench(0)),
            (finite(&m.f_e[1]), Input::WristWrench(1)),
            (
                finite(&r.x_td)
                    && finite(&r.xd_td)
                    && finite(&r.xdd_td)
                    && r.lambda_id.is_finite()
                    && r.lambda_td.is_finite(),
                Input::Reference,
            ),
        ];
        for (ok, input) in checks {
            if !ok {
                return Err(StepError::NonFinite(input));
            }
        }
        let surface_finite = match r.surface {
            Surface::None => true,
            Surface::Flat { point, normal } => finite(&point) && finite(&normal),
            Surface::Disc { centre, radius } => finite(&centre) && radius.is_finite(),
        };
        if !surface_finite {
            return Err(StepError::NonFinite(Input::Surface));
        }
        Ok(())
    }

    /// The configured limits on angles, rates, wrenches and the grasp and tip geometry.
    fn check_ranges(&self, m: &Measurement<T>) -> Result<(), StepError> {
        let lim = &self.config.limits;
        for (j, ((q, lo), hi)) in
            m.q.as_slice()
                .iter()
                .zip(lim.joint_lo.as_slice())
                .zip(lim.joint_hi.as_slice())
                .enumerate()
        {
            if q < lo || q > hi {
                return Err(StepError::JointOutOfRange(j as u8));
            }
        }
        if m.qd
            .as_slice()
            .iter()
            .any(|v| v.abs() > lim.max_joint_rate_rad_s)
        {
            return Err(StepError::RateTooLarge(Input::JointRates));
        }
        let twists = [
            (&m.xd_e[0], Input::EndEffectorTwist(0)),
            (&m.xd_e[1], Input::EndEffectorTwist(1)),
            (&m.xd_t, Input::TipTwist),
        ];
        for (v, input) in twists {
            if xy(v).norm() > lim.max_vision_speed_m_s || v.z.abs() > lim.max_vision_rate_rad_s {
                return Err(StepError::RateTooLarge(input));
            }
        }
        for (a, f) in m.f_e.iter().enumerate() {
            if xy(f).norm() > lim.max_wrist_force_n || f.z.abs() > lim.max_wrist_torque_nm {
                return Err(StepError::WrenchTooLarge(a as u8));
            }
        }
        let d = (xy(&m.x_e[0]) - xy(&m.x_e[1])).norm();
        let off = match lim.grasp_distance_m {
            Some((nominal, tol)) => (d - nominal).abs() > tol,
            None => false,
        };
        if d < lim.min_grasp_distance_m || off {
            let distance_m = d.to_subset().unwrap_or(f64::NAN);
            return Err(StepError::GraspInconsistent { distance_m });
        }
        if let Some((nominal, tol)) = lim.tip_distance_m {
            let mid = (xy(&m.x_e[0]) + xy(&m.x_e[1])) * T::from_subset(&0.5);
            let dt_m = (xy(&m.x_t) - mid).norm();
            if (dt_m - nominal).abs() > tol {
                let distance_m = dt_m.to_subset().unwrap_or(f64::NAN);
                return Err(StepError::TipInconsistent { distance_m });
            }
        }
        Ok(())
    }
}
