//! Stage 5: the estimated kinematics. The Jacobians `Ĵ_D` from the estimated link lengths
//! (eq. 16), their damped pseudoinverses (eq. 27) and the estimated tip velocity (eq. 17).

use nalgebra::{Matrix3, RealField, Vector3};

use crate::config::Config;
use crate::error::StepError;
use crate::grasp::GraspGeometry;
use crate::kinematics::DualTrig;
use crate::law::state::Previous;
use crate::law::{Estimates, join, split};
use crate::pinv::damped_pinv3_warm;
use crate::types::Measurement;

/// The estimated kinematics of both arms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct EstimatedKinematics<T: RealField + Copy> {
    /// `Ĵ_D` per arm (eq. 16).
    pub jhat: [Matrix3<T>; 2],
    /// `Ĵ_D†` per arm, damped (eq. 27).
    pub jpinv: [Matrix3<T>; 2],
    /// `σ₃²` of each pseudoinverse, Newton's warm start next step.
    pub pinv_mu3: [T; 2],
    /// `ẋ̂_t = W Ĵ_D q̇` (eq. 17), m/s, rad/s.
    pub xd_t_hat: Vector3<T>,
}

/// Eqs. 16–17 and 27 from the pre-step link lengths `est.theta_k`; Newton for `σ₃²` is
/// warm-started from the previous step's (`prev`; [`damped_pinv3_warm`]).
#[inline(always)]
pub(in crate::law) fn estimated_kinematics<T: RealField + Copy>(
    cfg: &Config<T>,
    est: &Estimates<T>,
    prev: Option<&Previous<T>>,
    trig: &DualTrig<T>,
    m: &Measurement<T>,
    geom: &GraspGeometry<T>,
) -> Result<EstimatedKinematics<T>, StepError> {
    let damping = &cfg.gains.damping;
    let jhat = cfg.arm.jacobian_with(trig, &est.theta_k);
    let [h0, h1] = prev.map_or([T::zero(); 2], |p| p.pinv_mu3);
    let (jp0, mu0) =
        damped_pinv3_warm(&jhat[0], damping, h0).map_err(|_| StepError::PseudoinverseFailed(0))?;
    let (jp1, mu1) =
        damped_pinv3_warm(&jhat[1], damping, h1).map_err(|_| StepError::PseudoinverseFailed(1))?;
    let qds = split(&m.qd);
    let xe_hat_dot = join(&(jhat[0] * qds[0]), &(jhat[1] * qds[1]));
    Ok(EstimatedKinematics {
        jhat,
        jpinv: [jp0, jp1],
        pinv_mu3: [mu0, mu1],
        xd_t_hat: geom.w * xe_hat_dot,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn with_the_true_lengths_the_tip_velocity_is_the_measured_one() {
        let f = Fixture::paper();
        let cfg = f.ctrl.config();
        let mut est = *f.ctrl.initial_state().estimates();
        est.theta_k = f.true_lengths();
        let trig = cfg.arm.trig(&f.m.q);
        let poses = f.poses();
        let geom = GraspGeometry::new(&poses.p1, &poses.p2, &poses.pt, &poses.pt).unwrap();
        let k = estimated_kinematics(cfg, &est, None, &trig, &f.m, &geom).unwrap();
        assert!(
            (k.xd_t_hat - f.m.xd_t).norm() < 1e-9,
            "{} vs {}",
            k.xd_t_hat,
            f.m.xd_t
        );
        // Away from a singularity the damped pseudoinverse inverts the Jacobian.
        for (j, jp) in k.jhat.iter().zip(&k.jpinv) {
            assert!((jp * j - Matrix3::identity()).norm() < 1e-3);
        }
    }
}
