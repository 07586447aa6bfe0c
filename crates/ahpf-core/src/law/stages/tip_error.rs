//! Stage 6: the tip errors. The guarded approach, the tip pose error `x̃_t` of eq. 20
//! (projected on the tangent in contact where configured), `e_p = K(Δx̂_t + αx̃_t)` and the tip
//! reference velocity of eq. 25.

use nalgebra::{Matrix3, RealField, Vector3};

use crate::config::{Config, ContactDetection, PositionError};
use crate::law::reference;
use crate::surface::SurfacePoint;
use crate::types::Reference;

use super::forces::ForceErrors;
use super::sensing::SurfaceAtTip;

/// The guarded approach: out of contact within the approach band of a gated detector, the
/// normal target advances into the surface at the approach speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct Approach<T> {
    /// Whether the tip is approaching the surface.
    pub approaching: bool,
    /// The target's advance into the surface, m (0 when not approaching).
    pub approach_m: T,
}

/// The guarded approach this step from the previous advance `prev_m` (m).
#[inline(always)]
pub(in crate::law) fn approach<T: RealField + Copy>(
    cfg: &Config<T>,
    point: Option<&SurfacePoint<T>>,
    in_contact: bool,
    prev_m: T,
    dt: T,
) -> Approach<T> {
    let ContactDetection::Gated(h) = cfg.detection else {
        return Approach {
            approaching: false,
            approach_m: T::zero(),
        };
    };
    let approaching = match point {
        Some(sp) => !in_contact && sp.penetration_m > -h.approach_band_m,
        None => false,
    };
    let approach_m = if approaching {
        (prev_m + cfg.limits.approach_speed_m_s * dt).min(h.approach_band_m)
    } else {
        T::zero()
    };
    Approach {
        approaching,
        approach_m,
    }
}

/// The tip errors of this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct TipErrors<T: RealField + Copy> {
    /// The guarded approach.
    pub approach: Approach<T>,
    /// The position error is projected on the tangent (in contact, where configured).
    pub project: bool,
    /// The kinematic adaptation sees only the tangent error (projected, or approaching: the
    /// approach offset is deliberate, not a kinematic error).
    pub project_k: bool,
    /// `P = I − J_tᵀJ_t` where `project_k`, else the identity.
    pub projector: Matrix3<T>,
    /// `x̃_t` of eq. 20 as measured (heading wrapped), m, rad.
    pub x_tilde_raw: Vector3<T>,
    /// `x̃_t` as used (projected, or offset by the approach).
    pub x_tilde: Vector3<T>,
    /// `e_p = K(Δx̂_t + αx̃_t)`.
    pub e_p: Vector3<T>,
    /// `R_tJ_tᵀ` as used (zero in free space).
    pub c: Vector3<T>,
    /// The tip reference velocity `ẋ_tr` (eq. 25).
    pub xd_tr: Vector3<T>,
}

/// Eqs. 20 and 25 for the tip pose `x_t`, its estimated velocity `xd_t_hat`, the contact
/// detector and the contact integral of `forces`.
#[inline(always)]
pub(in crate::law) fn tip_errors<T: RealField + Copy>(
    cfg: &Config<T>,
    r: &Reference<T>,
    x_t: &Vector3<T>,
    xd_t_hat: &Vector3<T>,
    surf: &SurfaceAtTip<T>,
    forces: &ForceErrors<T>,
    approach: Approach<T>,
) -> TipErrors<T> {
    let g = &cfg.gains;
    let n3 = &surf.n3;
    let dl_ft = forces.dl_ft;
    let project = cfg.position_error == PositionError::TangentInContact && forces.in_contact;
    let project_k = project || approach.approaching;
    let projector = if project_k {
        reference::tangent_projector(n3)
    } else {
        Matrix3::identity()
    };
    let x_tilde_raw = reference::tip_error(&r.x_td, x_t);
    let x_tilde = if project {
        projector * x_tilde_raw
    } else if approach.approaching {
        x_tilde_raw - n3 * approach.approach_m
    } else {
        x_tilde_raw
    };
    let dx_hat = r.xd_td - xd_t_hat;
    let e_p = (dx_hat + x_tilde * g.alpha) * g.k;
    // `R_t J_tᵀ` with `R_t = I` (eqs. 58–59 are garbled in the paper; `docs/law.md`).
    let c = if surf.point.is_some() {
        *n3
    } else {
        Vector3::zeros()
    };
    let xd_tr = reference::tip_reference_velocity(&r.xd_td, &x_tilde, g.alpha, &c, g.beta, dl_ft);
    TipErrors {
        approach,
        project,
        project_k,
        projector,
        x_tilde_raw,
        x_tilde,
        e_p,
        c,
        xd_tr,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;
    use nalgebra::Vector2;

    fn forces(in_contact: bool, dl_ft: f64) -> ForceErrors<f64> {
        ForceErrors {
            lambda_t_hat: 0.0,
            in_contact,
            force_on: in_contact,
            dl_t: 0.0,
            dl_i: Vector3::zeros(),
            dl_ft,
            dl_fi: Vector3::zeros(),
        }
    }

    fn on_surface(penetration_m: f64) -> SurfaceAtTip<f64> {
        let normal = Vector2::new(0.6, 0.8);
        SurfaceAtTip {
            point: Some(SurfacePoint {
                penetration_m,
                normal,
            }),
            n3: Vector3::new(normal.x, normal.y, 0.0),
        }
    }

    #[test]
    fn in_contact_the_default_law_keeps_no_normal_position_error() {
        let f = Fixture::full_wrench();
        let cfg = f.ctrl.config();
        let mut r = f.reference();
        r.x_td += Vector3::new(0.01, -0.02, 0.03);
        let surf = on_surface(1e-4);
        let a = approach(cfg, surf.point.as_ref(), true, 0.0, 1e-3);
        assert!(!a.approaching);
        let e = tip_errors(cfg, &r, &f.m.x_t, &f.m.xd_t, &surf, &forces(true, 0.0), a);
        assert!(e.project && e.project_k);
        assert!(e.x_tilde.dot(&surf.n3).abs() < 1e-15, "{}", e.x_tilde);
        assert!((e.x_tilde_raw - Vector3::new(0.01, -0.02, 0.03)).norm() < 1e-15);
    }

    #[test]
    fn the_guarded_approach_advances_at_its_speed_up_to_its_band() {
        let f = Fixture::full_wrench();
        let cfg = f.ctrl.config();
        let ContactDetection::Gated(h) = cfg.detection else {
            panic!("the default law gates its contact terms")
        };
        let surf = on_surface(-0.5 * h.approach_band_m);
        let a = approach(cfg, surf.point.as_ref(), false, 0.0, 1e-3);
        assert!(a.approaching);
        assert!((a.approach_m - cfg.limits.approach_speed_m_s * 1e-3).abs() < 1e-15);
        let a = approach(cfg, surf.point.as_ref(), false, h.approach_band_m, 1e-3);
        assert_eq!(a.approach_m, h.approach_band_m);
        let r = f.reference();
        let e = tip_errors(cfg, &r, &f.m.x_t, &f.m.xd_t, &surf, &forces(false, 0.0), a);
        assert!((e.x_tilde - (e.x_tilde_raw - surf.n3 * h.approach_band_m)).norm() < 1e-15);
        // Far from the surface nothing approaches.
        let far = on_surface(-2.0 * h.approach_band_m);
        assert!(!approach(cfg, far.point.as_ref(), false, 0.0, 1e-3).approaching);
    }

    #[test]
    fn in_free_space_eq25_is_the_reference_velocity_plus_alpha_times_the_error() {
        let f = Fixture::paper();
        let cfg = f.ctrl.config();
        let mut r = f.reference();
        r.x_td += Vector3::new(0.01, 0.0, 0.0);
        let surf = SurfaceAtTip {
            point: None,
            n3: Vector3::zeros(),
        };
        let a = approach(cfg, None, false, 0.0, 1e-3);
        let e = tip_errors(cfg, &r, &f.m.x_t, &f.m.xd_t, &surf, &forces(false, 1.0), a);
        assert_eq!(e.c, Vector3::zeros());
        assert!((e.xd_tr - (r.xd_td + e.x_tilde * cfg.gains.alpha)).norm() < 1e-15);
        assert_eq!(e.projector, Matrix3::identity());
    }
}
