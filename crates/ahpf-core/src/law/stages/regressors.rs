//! Stage 8: the regressors of eqs. 35–40 at the reference motion: the arms' `Y_d`, the
//! object's `Y_Jod`, the internal force's `Y_fI` and the contact force's `Y_ft`, with the
//! force values their feedforward multiplies.

use nalgebra::{RealField, Vector3};

use crate::config::Config;
use crate::grasp::GraspGeometry;
use crate::kinematics::DualTrig;
use crate::law::internal::InternalBasis;
use crate::regressors::{
    ArmRegressor, LambdaMap, ObjectRegressor, arm_dynamics_regressors, contact_regressor_with,
    internal_regressor_with, object_regressor_with,
};
use crate::types::Measurement;

use super::forces::ForceErrors;
use super::grasp::InternalMeasurement;
use super::rates::ReferenceMotion;
use super::sensing::SurfaceAtTip;

/// The regressors of this step.
#[derive(Clone, Copy, Debug)]
pub(in crate::law) struct Regressors<T: RealField + Copy> {
    /// `Y_d(q, q̇, q̇_r, q̈_r)` per arm (eq. 35).
    pub y_d: [ArmRegressor<T>; 2],
    /// `Y_Jod` at `ẍ_or` (eq. 40).
    pub y_jod: ObjectRegressor<T>,
    /// `Y_fI` and the scalar its product is multiplied by (`λ_I` with the squeeze alone, 1
    /// where `Y_fI` is formed of the whole internal wrench `E λ_I`).
    pub y_fi: LambdaMap<T>,
    pub y_fi_scale: T,
    /// `Y_ft` where the contact terms act.
    pub y_ft: Option<LambdaMap<T>>,
    /// The contact force the feedforward multiplies, N.
    pub lam_t: T,
}

/// The inputs of eqs. 35–40 besides the configuration.
pub(in crate::law) struct RegressorInput<'a, T: RealField + Copy> {
    pub trig: &'a DualTrig<T>,
    pub m: &'a Measurement<T>,
    pub geom: &'a GraspGeometry<T>,
    pub basis: Option<&'a InternalBasis<T>>,
    pub internal: &'a InternalMeasurement<T>,
    pub forces: &'a ForceErrors<T>,
    pub motion: &'a ReferenceMotion<T>,
    pub surf: &'a SurfaceAtTip<T>,
    pub xd_tr: &'a Vector3<T>,
    pub omega: T,
}

/// Eqs. 35–40.
#[inline(always)]
pub(in crate::law) fn regressors<T: RealField + Copy>(
    cfg: &Config<T>,
    i: &RegressorInput<'_, T>,
) -> Regressors<T> {
    let (zero, gravity) = (T::zero(), cfg.gravity);
    let (geom, trig) = (i.geom, i.trig);
    let mo = i.motion;
    let y_d = arm_dynamics_regressors(trig, &i.m.qd, &mo.qd_r, &mo.qdd_r, gravity);
    let xdd_or = geom.tip_map_dot_times(i.omega, i.xd_tr) + geom.tip_map * mo.xdd_tr;
    let y_jod = object_regressor_with(trig, &geom.p, &xdd_or, gravity);
    // The measured forces, the contact estimate clipped at 0: the feedforward compensates
    // the forces that act, as eq. 43 requires.
    let (lam_t, lam_i) = (i.forces.lambda_t_hat.max(zero), i.internal.lambda_i_meas);
    // Y_fI θ̂_fI λ_I: the paper's one column, or Y_fI of the whole internal wrench E λ_I
    // (Y_fI is linear in the wrench, so this is Σ_j Y_fI(E_j) λ_I,j).
    let (y_fi, y_fi_scale) = match i.basis {
        None => (internal_regressor_with(trig, &geom.squeeze), lam_i.x),
        Some(b) => (internal_regressor_with(trig, &(b.apply * lam_i)), T::one()),
    };
    let y_ft = i.forces.force_on.then(|| {
        let rjt = geom.tip_map_inv.transpose() * i.surf.n3;
        contact_regressor_with(trig, &geom.p, &rjt)
    });
    Regressors {
        y_d,
        y_jod,
        y_fi,
        y_fi_scale,
        y_ft,
        lam_t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn free_space_forms_no_contact_regressor_and_the_squeeze_scales_y_fi() {
        let f = Fixture::paper();
        let cfg = f.ctrl.config();
        let r = f.reference();
        let c = f.chain(&r, &Vector3::new(10.0, 0.0, 0.0));
        let trig = cfg.arm.trig(&f.m.q);
        let mut forces = c.forces;
        forces.lambda_t_hat = -3.0;
        let reg = f.regressors(&c, &forces, cfg);
        assert!(reg.y_ft.is_none());
        assert_eq!(
            reg.lam_t, 0.0,
            "a pulling contact estimate feeds nothing forward"
        );
        assert_eq!(reg.y_fi_scale, c.internal.lambda_i_meas.x);
        // Y_d at the reference motion against the arm regressor formed directly.
        let y = crate::regressors::arm_dynamics_regressors(
            &trig,
            &f.m.qd,
            &c.motion.qd_r,
            &c.motion.qdd_r,
            cfg.gravity,
        );
        let th = c.state.estimates().theta_d;
        assert_eq!(reg.y_d[0].mul(&th[0]), y[0].mul(&th[0]));
    }
}
