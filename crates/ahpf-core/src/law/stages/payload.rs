//! Stage 2: the payload as the step uses it. The wrist-wrench identification
//! ([`crate::law::Controller::identify`], run before this stage into the RLS's spare) read in
//! physical form and held in its bounds, the mass the contact estimator uses, and the object's
//! reference point: the eq. 19 estimate or the identified COM.

use nalgebra::{Matrix2, RealField, Vector2};

use crate::config::{Config, ContactMass, ObjectFrame, Scheme};
use crate::estimators::ComEstimator;
use crate::estimators::RlsEstimator;
use crate::estimators::rls::InertialEstimate;
use crate::law::Estimates;

use super::sensing::Poses;

/// `x` held in `[lo, hi]` by selects, not `max`/`min`: a NaN stays NaN, so the step's output
/// test rejects it instead of a bound silently replacing it.
#[inline(always)]
pub(in crate::law) fn within<T: RealField + Copy>(x: T, lo: T, hi: T) -> T {
    let x = if x < lo { lo } else { x };
    if x > hi { hi } else { x }
}

/// The identified payload this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct Payload<T: RealField + Copy> {
    /// The RLS estimate in physical form (after this step's update).
    pub inertial: InertialEstimate<T>,
    /// The identified mass held in its bounds, kg.
    pub mass_rls: T,
    /// The object's rotation `R(θ_o)`.
    pub rot_o: Matrix2<T>,
    /// The identified COM, world, m.
    pub com_rls: Vector2<T>,
    /// The mass the contact-force estimate of eq. 15 uses, kg.
    pub mass_contact: T,
}

/// The payload from the updated RLS `rls_next`, the pre-step estimates `est` (for the
/// adaptive contact mass) and the tip pose.
#[inline(always)]
pub(in crate::law) fn identified_payload<T: RealField + Copy>(
    cfg: &Config<T>,
    rls_next: &RlsEstimator<T>,
    est: &Estimates<T>,
    poses: &Poses<T>,
) -> Payload<T> {
    let (mlo, mhi) = cfg.bounds.mass_kg;
    let inertial = rls_next.estimate();
    let mass_rls = within(inertial.mass_kg, mlo, mhi);
    // The object's rotation, once for the identified COM and eq. 19 (the same product
    // `RlsEstimator::com_world` forms).
    let rot_o = crate::grasp::rot2(poses.x_t.z);
    let com_rls = poses.pt + rot_o * inertial.tip_to_com_obj;
    let mass_contact = match cfg.contact_mass {
        ContactMass::Identified => mass_rls,
        ContactMass::Adaptive => within(est.theta_jod.get(0).copied().unwrap_or(mlo), mlo, mhi),
        ContactMass::Fixed => cfg.initial.inertial.mass_kg,
    };
    Payload {
        inertial,
        mass_rls,
        rot_o,
        com_rls,
        mass_contact,
    }
}

/// The object's reference point of the object model (eqs. 3–4, 40).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct ObjectPoint<T: RealField + Copy> {
    /// The eq. 19 estimator after this step (frozen in CHPF).
    pub com_next: ComEstimator<T>,
    /// The eq. 19 COM, world, m.
    pub x_o19: Vector2<T>,
    /// The reference point used, world, m.
    pub x_o: Vector2<T>,
}

/// Eq. 19 (adapted in AHPF, frozen in CHPF) and the configured reference point.
#[inline(always)]
pub(in crate::law) fn object_point<T: RealField + Copy>(
    cfg: &Config<T>,
    com: &ComEstimator<T>,
    poses: &Poses<T>,
    payload: &Payload<T>,
    dt: T,
) -> ObjectPoint<T> {
    let pts = [poses.p1, poses.p2, poses.pt];
    let com_next = if cfg.scheme == Scheme::Ahpf {
        com.updated_rotated(&cfg.gains.com, &pts, &payload.rot_o, dt)
    } else {
        *com
    };
    let x_o19 = com_next.com_rotated(&pts, &payload.rot_o);
    let x_o = match cfg.object_frame {
        ObjectFrame::Eq19 => x_o19,
        ObjectFrame::Identified => payload.com_rls,
    };
    ObjectPoint {
        com_next,
        x_o19,
        x_o,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn within_holds_a_value_in_its_bounds_and_keeps_a_nan() {
        assert_eq!(within(2.0, 0.5, 1.5), 1.5);
        assert_eq!(within(0.1, 0.5, 1.5), 0.5);
        assert_eq!(within(0.7, 0.5, 1.5), 0.7);
        assert!(within(f64::NAN, 0.5, 1.5).is_nan());
    }

    #[test]
    fn the_initial_payload_is_the_configured_guess_at_the_tip() {
        let f = Fixture::full_wrench();
        let state = f.ctrl.initial_state();
        let cfg = f.ctrl.config();
        let poses = f.poses();
        let p = identified_payload(cfg, state.rls(), state.estimates(), &poses);
        let i0 = &cfg.initial.inertial;
        assert_eq!(
            p.mass_rls,
            within(i0.mass_kg, cfg.bounds.mass_kg.0, cfg.bounds.mass_kg.1)
        );
        let want = poses.pt + crate::grasp::rot2(poses.x_t.z) * p.inertial.tip_to_com_obj;
        assert!((p.com_rls - want).norm() < 1e-15);
        assert_eq!(
            p.mass_contact, p.mass_rls,
            "the default law's contact mass is identified"
        );
    }

    #[test]
    fn chpf_freezes_eq19_and_the_identified_frame_uses_the_rls_com() {
        let f = Fixture::paper();
        let mut cfg = *f.ctrl.config();
        let state = f.ctrl.initial_state();
        let poses = f.poses();
        let p = identified_payload(&cfg, state.rls(), state.estimates(), &poses);
        cfg.scheme = Scheme::Chpf;
        let o = object_point(&cfg, &state.com, &poses, &p, 1e-3);
        assert_eq!(o.com_next, state.com);
        assert_eq!(o.x_o, o.x_o19);
        cfg.object_frame = ObjectFrame::Identified;
        let o = object_point(&cfg, &state.com, &poses, &p, 1e-3);
        assert_eq!(o.x_o, p.com_rls);
    }
}
