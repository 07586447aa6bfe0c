//! Stage 9: the joint torque of eq. 44 from the pre-step estimates, and its saturation at the
//! configured joint limits.

use nalgebra::{Matrix3, RealField, SMatrix, Vector3, Vector6};

use crate::config::Config;
use crate::error::StepError;
use crate::grasp::GraspGeometry;
use crate::law::{Estimates, finite, join, torque};

use super::forces::ForceErrors;
use super::regressors::Regressors;

/// The inputs of eq. 44 besides the configuration and the estimates.
pub(in crate::law) struct TorqueInput<'a, T: RealField + Copy> {
    pub s: &'a Vector6<T>,
    pub reg: &'a Regressors<T>,
    pub jhat: &'a [Matrix3<T>; 2],
    pub geom: &'a GraspGeometry<T>,
    /// `E` of the internal feedback ([`super::rates::internal_directions`]) and how many of
    /// its columns act.
    pub internal_e: &'a SMatrix<T, 6, 3>,
    pub columns: usize,
    pub forces: &'a ForceErrors<T>,
    pub e_p: &'a Vector3<T>,
    pub c: &'a Vector3<T>,
}

/// Eq. 44 with the internal-force term once; the contact terms only where they act.
#[inline(always)]
pub(in crate::law) fn torque_terms<T: RealField + Copy>(
    cfg: &Config<T>,
    est: &Estimates<T>,
    i: &TorqueInput<'_, T>,
) -> torque::TorqueTerms<T> {
    let g = &cfg.gains;
    let (reg, f) = (i.reg, i.forces);
    let c_tau = if f.force_on { *i.c } else { Vector3::zeros() };
    let dl_t_tau = if f.force_on { f.dl_t } else { T::zero() };
    torque::TorqueTerms {
        k_p_s: i.s * g.k_p,
        arm_dynamics: join(
            &reg.y_d[0].mul(&est.theta_d[0]),
            &reg.y_d[1].mul(&est.theta_d[1]),
        ),
        object_dynamics: reg.y_jod.mul(&est.theta_jod),
        internal_ff: reg.y_fi.mul(&est.theta_fi) * reg.y_fi_scale,
        contact_ff: reg.y_ft.as_ref().map(|y| y.mul(&est.theta_ft) * reg.lam_t),
        internal_fb: torque::internal_feedback(
            i.jhat,
            i.internal_e,
            i.columns,
            &f.dl_i,
            &f.dl_fi,
            g.gamma,
        ),
        tip_fb: torque::tip_feedback(
            i.jhat, &i.geom.w, i.e_p, &c_tau, dl_t_tau, g.gamma_t, f.dl_ft,
        ),
    }
}

/// `tau` held within `±tau_max` (N·m) joint by joint; which joints were held. A torque that
/// is not finite is an error, never a clamped command.
#[inline(always)]
pub(in crate::law) fn saturated<T: RealField + Copy>(
    mut tau: Vector6<T>,
    tau_max: &Vector6<T>,
) -> Result<(Vector6<T>, [bool; 6]), StepError> {
    if !finite(&tau) {
        return Err(StepError::NonFiniteOutput);
    }
    let mut held = [false; 6];
    for ((t, lim_j), flag) in tau
        .as_mut_slice()
        .iter_mut()
        .zip(tau_max.as_slice())
        .zip(held.iter_mut())
    {
        if t.abs() > *lim_j {
            *flag = true;
            *t = t.max(-*lim_j).min(*lim_j);
        }
    }
    Ok((tau, held))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_holds_each_joint_at_its_limit_and_flags_it() {
        let lim = Vector6::new(1.0, 2.0, 3.0, 1.0, 2.0, 3.0);
        let tau = Vector6::new(1.5, -2.5, 0.5, -1.0, 2.0, -30.0);
        let (t, held) = saturated(tau, &lim).unwrap();
        assert_eq!(t, Vector6::new(1.0, -2.0, 0.5, -1.0, 2.0, -3.0));
        assert_eq!(held, [true, true, false, false, false, true]);
    }

    #[test]
    fn a_torque_that_is_not_finite_is_rejected_not_clamped() {
        let lim = Vector6::from_element(1.0);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut tau = Vector6::zeros();
            tau[4] = bad;
            assert_eq!(saturated(tau, &lim), Err(StepError::NonFiniteOutput));
        }
    }
}

#[cfg(test)]
mod terms_tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;
    use crate::law::stages::rates;

    #[test]
    fn gated_off_contact_terms_add_nothing_and_the_sum_is_eq_44() {
        let f = Fixture::full_wrench();
        let cfg = f.ctrl.config();
        let r = f.reference();
        let c = f.chain(&r, &Vector3::new(10.0, 0.0, 0.0));
        let reg = f.regressors(&c, &c.forces, cfg);
        let e = rates::internal_directions(c.basis.as_ref(), &c.geom);
        let mut with_c = c.tip.c;
        with_c.x = 1.0;
        let terms = torque_terms(
            cfg,
            c.state.estimates(),
            &TorqueInput {
                s: &c.motion.s,
                reg: &reg,
                jhat: &c.kin.jhat,
                geom: &c.geom,
                internal_e: &e,
                columns: c.internal.columns,
                forces: &c.forces,
                e_p: &c.tip.e_p,
                c: &with_c,
            },
        );
        assert!(!c.forces.force_on && terms.contact_ff.is_none());
        let free = torque::tip_feedback(
            &c.kin.jhat,
            &c.geom.w,
            &c.tip.e_p,
            &Vector3::zeros(),
            0.0,
            0.0,
            0.0,
        );
        assert_eq!(
            terms.tip_fb, free,
            "R_tJ_tᵀ must not act with the contact terms off"
        );
        let sum = terms.k_p_s
            + terms.arm_dynamics
            + terms.object_dynamics
            + terms.internal_ff
            + terms.internal_fb
            + terms.tip_fb;
        assert!((torque::torque(&terms) - sum).norm() < 1e-12);
    }
}
