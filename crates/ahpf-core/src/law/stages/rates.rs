//! Stage 7: the reference joint motion. The internal-force twist, the reference joint rates
//! of eq. 26, their derivative of eq. 28 (the pseudoinverse and `R_tJ_tᵀ` differenced across
//! periods, no force derivative) and the sliding variable of eq. 29.

use nalgebra::{Matrix3, RealField, SMatrix, Vector3, Vector6};

use crate::config::Config;
use crate::grasp::GraspGeometry;
use crate::law::internal::InternalBasis;
use crate::law::reference;
use crate::law::state::Previous;
use crate::types::{Measurement, Reference};

use super::forces::ForceErrors;
use super::tip_error::TipErrors;

/// `(d/dt)` of the quantities eq. 28 differentiates, by backward differences over `dt` from
/// the previous period's (zero at the first step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct Differences<T: RealField + Copy> {
    /// `d(Ĵ_D†)/dt` per arm.
    pub jpinv_dot: [Matrix3<T>; 2],
    /// `d(R_tJ_tᵀ)/dt`.
    pub c_dot: Vector3<T>,
    /// `dP/dt` of the tangent projector.
    pub p_dot: Matrix3<T>,
}

/// The backward differences of `jpinv`, `c` and `projector` against `prev`.
#[inline(always)]
pub(in crate::law) fn differences<T: RealField + Copy>(
    prev: Option<&Previous<T>>,
    jpinv: &[Matrix3<T>; 2],
    c: &Vector3<T>,
    projector: &Matrix3<T>,
    dt: T,
) -> Differences<T> {
    match prev {
        Some(p) => Differences {
            jpinv_dot: [
                (jpinv[0] - p.jd_pinv[0]) / dt,
                (jpinv[1] - p.jd_pinv[1]) / dt,
            ],
            c_dot: (c - p.rt_jt) / dt,
            p_dot: (projector - p.projector) / dt,
        },
        None => Differences {
            jpinv_dot: [Matrix3::zeros(); 2],
            c_dot: Vector3::zeros(),
            p_dot: Matrix3::zeros(),
        },
    }
}

/// The internal-force twist `v_I = κ E Δλ_FI` of eq. 26 (`κ𝓕ᵀΔλ_FI` with the squeeze alone)
/// and its derivative `κ(Ė Δλ_FI + E Δλ_I)` for a grasp turning at `omega` rad/s.
#[inline(always)]
pub(in crate::law) fn internal_twist<T: RealField + Copy>(
    basis: Option<&InternalBasis<T>>,
    geom: &GraspGeometry<T>,
    forces: &ForceErrors<T>,
    kappa: T,
    omega: T,
) -> (Vector6<T>, Vector6<T>) {
    let (dl_fi, dl_i) = (&forces.dl_fi, &forces.dl_i);
    match basis {
        None => (
            geom.squeeze * (kappa * dl_fi.x),
            (geom.squeeze_dot(omega) * dl_fi.x + geom.squeeze * dl_i.x) * kappa,
        ),
        Some(b) => (
            b.apply * (dl_fi * kappa),
            (b.apply_dot_times(omega, dl_fi) + b.apply * dl_i) * kappa,
        ),
    }
}

/// The derivative of the tip error as eq. 25 uses it (from measured velocities): projected,
/// `P x̃̇ + Ṗ x̃`; approaching, less the approach's rate.
#[inline(always)]
fn tip_error_rate<T: RealField + Copy>(
    e: &TipErrors<T>,
    n3: &Vector3<T>,
    x_tilde_dot_raw: &Vector3<T>,
    p_dot: &Matrix3<T>,
    prev_approach_m: T,
    dt: T,
) -> Vector3<T> {
    if e.project {
        e.projector * x_tilde_dot_raw + p_dot * e.x_tilde_raw
    } else if e.approach.approaching {
        x_tilde_dot_raw - n3 * ((e.approach.approach_m - prev_approach_m) / dt)
    } else {
        *x_tilde_dot_raw
    }
}

/// The reference joint motion of this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct ReferenceMotion<T: RealField + Copy> {
    /// `q̇_r` (eq. 26), rad/s.
    pub qd_r: Vector6<T>,
    /// `q̈_r` (eq. 28), rad/s².
    pub qdd_r: Vector6<T>,
    /// The sliding variable `s` (eq. 29) as used, rad/s.
    pub s: Vector6<T>,
    /// `ẍ_tr`, the derivative of eq. 25.
    pub xdd_tr: Vector3<T>,
    /// `ẋ_td − ẋ_t` from the measured tip twist.
    pub x_tilde_dot_raw: Vector3<T>,
}

/// The inputs of eqs. 26, 28 and 29 besides the configuration.
pub(in crate::law) struct MotionInput<'a, T: RealField + Copy> {
    pub r: &'a Reference<T>,
    pub m: &'a Measurement<T>,
    pub geom: &'a GraspGeometry<T>,
    pub basis: Option<&'a InternalBasis<T>>,
    pub forces: &'a ForceErrors<T>,
    pub jpinv: &'a [Matrix3<T>; 2],
    pub tip: &'a TipErrors<T>,
    pub n3: &'a Vector3<T>,
    pub prev: Option<&'a Previous<T>>,
    pub prev_approach_m: T,
    pub omega: T,
    pub dt: T,
}

/// Eqs. 26, 28 and 29.
#[inline(always)]
pub(in crate::law) fn reference_motion<T: RealField + Copy>(
    cfg: &Config<T>,
    i: &MotionInput<'_, T>,
) -> ReferenceMotion<T> {
    let g = &cfg.gains;
    let (geom, tip, f) = (i.geom, i.tip, i.forces);
    let (v_int, v_int_dot) = internal_twist(i.basis, geom, f, g.kappa, i.omega);
    let (qd_r, v) = reference::reference_joint_rates(i.jpinv, &geom.g, &tip.xd_tr, &v_int);
    let d = differences(i.prev, i.jpinv, &tip.c, &tip.projector, i.dt);
    let x_tilde_dot_raw = i.r.xd_td - i.m.xd_t;
    let x_tilde_dot = tip_error_rate(
        tip,
        i.n3,
        &x_tilde_dot_raw,
        &d.p_dot,
        i.prev_approach_m,
        i.dt,
    );
    let xdd_tr = reference::tip_reference_acceleration(
        &i.r.xdd_td,
        &x_tilde_dot,
        g.alpha,
        &tip.c,
        &d.c_dot,
        g.beta,
        f.dl_t,
        f.dl_ft,
    );
    let v_dot = geom.g_dot_times(i.omega, &tip.xd_tr) + geom.g * xdd_tr + v_int_dot;
    let qdd_r = reference::reference_joint_accelerations(i.jpinv, &d.jpinv_dot, &v, &v_dot);
    let s = reference::sliding(&qd_r, &i.m.qd, cfg.sliding, i.jpinv, &geom.g);
    ReferenceMotion {
        qd_r,
        qdd_r,
        s,
        xdd_tr,
        x_tilde_dot_raw,
    }
}

/// The matrix `E` of the internal feedback: the squeeze alone padded with zero columns, or
/// the applying basis `E_w`.
#[inline(always)]
pub(in crate::law) fn internal_directions<T: RealField + Copy>(
    basis: Option<&InternalBasis<T>>,
    geom: &GraspGeometry<T>,
) -> SMatrix<T, 6, 3> {
    match basis {
        None => {
            SMatrix::<T, 6, 3>::from_columns(&[geom.squeeze, Vector6::zeros(), Vector6::zeros()])
        }
        Some(b) => b.apply,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prev(j: f64, c: f64, p: f64) -> Previous<f64> {
        Previous {
            jd_pinv: [Matrix3::from_element(j); 2],
            pinv_mu3: [0.0; 2],
            rt_jt: Vector3::from_element(c),
            projector: Matrix3::from_element(p),
        }
    }

    #[test]
    fn differences_are_backward_over_the_period_and_zero_at_the_start() {
        let jp = [Matrix3::from_element(3.0); 2];
        let c = Vector3::from_element(2.0);
        let p = Matrix3::identity();
        let z = differences(None, &jp, &c, &p, 1e-3);
        assert_eq!(z.jpinv_dot, [Matrix3::zeros(); 2]);
        assert_eq!((z.c_dot, z.p_dot), (Vector3::zeros(), Matrix3::zeros()));
        let d = differences(Some(&prev(1.0, 1.5, 0.0)), &jp, &c, &p, 0.5);
        assert_eq!(d.jpinv_dot[1], Matrix3::from_element(4.0));
        assert_eq!(d.c_dot, Vector3::from_element(1.0));
        assert_eq!(d.p_dot, Matrix3::identity() * 2.0);
    }
}

#[cfg(test)]
mod motion_tests {
    use crate::law::stages::fixture::Fixture;
    use nalgebra::Vector3;

    #[test]
    fn on_the_reference_with_the_true_lengths_the_reference_rates_are_the_joint_rates() {
        for f in [Fixture::paper(), Fixture::full_wrench()] {
            let mut r = f.reference();
            r.xd_td = f.m.xd_t;
            // Internal wrench on its reference (the fixture's wrist wrenches are zero).
            let c = f.chain(&r, &Vector3::zeros());
            assert!(c.tip.x_tilde.norm() < 1e-15);
            let err = (c.motion.qd_r - f.m.qd).norm() / f.m.qd.norm();
            assert!(err < 1e-3, "q̇_r off the joint rates by {err:e}");
            assert!((c.motion.s - (c.motion.qd_r - f.m.qd)).norm() < 1e-6 * f.m.qd.norm());
        }
    }
}
