//! Stage 1: what the law reads. The camera's poses predicted over its known latency, the
//! vision filter with the encoder-aided headings and the wrench fusion
//! ([`crate::estimators::sensing`]), and the surface under the measured tip.

use nalgebra::{RealField, Vector2, Vector3};

use crate::config::Config;
use crate::error::StepError;
use crate::kinematics::DualTrig;
use crate::law::{State, xy};
use crate::surface::{Surface, SurfacePoint};
use crate::types::Measurement;

/// The poses the law uses this step (filtered where the configuration filters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct Poses<T: RealField + Copy> {
    /// Tip pose `x_t = (x, y, θ_o)`: the object frame is aligned with the tip frame, m, rad.
    pub x_t: Vector3<T>,
    /// Grasp points `p₁`, `p₂` and the tip `p_t`, world, m.
    pub p1: Vector2<T>,
    pub p2: Vector2<T>,
    pub pt: Vector2<T>,
    /// The object's rate `ω = θ̇_o`, rad/s.
    pub omega: T,
}

/// `m` with the camera's poses predicted over the configured latency
/// ([`crate::estimators::latency::predicted`]), held in `slot`; `m` itself without latency.
#[inline(always)]
pub(in crate::law) fn latency_predicted<'a, T: RealField + Copy>(
    cfg: &Config<T>,
    m: &'a Measurement<T>,
    slot: &'a mut Option<Measurement<T>>,
) -> &'a Measurement<T> {
    if cfg.vision_latency_s > T::zero() {
        slot.insert(crate::estimators::latency::predicted(
            m,
            cfg.vision_latency_s,
        ))
    } else {
        m
    }
}

/// The sensor preprocessing of `m_raw` ([`crate::estimators::sensing::sensed`]): the poses
/// the law uses; `slot` receives the measurement with aided rates and fused wrenches (`None`:
/// `m_raw` as given). The filters' next states go into `state`'s spares.
#[inline(always)]
pub(in crate::law) fn sensed_poses<T: RealField + Copy>(
    cfg: &Config<T>,
    state: &mut State<T>,
    m_raw: &Measurement<T>,
    trig: &DualTrig<T>,
    dt: T,
    slot: &mut Option<Measurement<T>>,
) -> Poses<T> {
    let [x_e1, x_e2, x_t] = crate::estimators::sensing::sensed(cfg, state, m_raw, trig, dt, slot);
    let omega = slot.as_ref().unwrap_or(m_raw).xd_t.z;
    Poses {
        x_t,
        p1: xy(&x_e1),
        p2: xy(&x_e2),
        pt: xy(&x_t),
        omega,
    }
}

/// The surface at the measured tip and its normal as a tip twist direction `n₃ = (n, 0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct SurfaceAtTip<T: RealField + Copy> {
    /// The closest surface point (`None` in free space).
    pub point: Option<SurfacePoint<T>>,
    /// `(n_x, n_y, 0)`, zero in free space.
    pub n3: Vector3<T>,
}

/// The surface of the task reference at the tip `pt` (m); an error where the surface is not
/// defined there or its penetration is not finite.
#[inline(always)]
pub(in crate::law) fn surface_at_tip<T: RealField + Copy>(
    surface: &Surface<T>,
    pt: &Vector2<T>,
) -> Result<SurfaceAtTip<T>, StepError> {
    let point = match surface {
        Surface::None => None,
        s => Some(
            s.at(pt)
                .filter(|sp| sp.penetration_m.is_finite())
                .ok_or(StepError::SurfaceUndefined)?,
        ),
    };
    let n3 = match point {
        Some(sp) => Vector3::new(sp.normal.x, sp.normal.y, T::zero()),
        None => Vector3::zeros(),
    };
    Ok(SurfaceAtTip { point, n3 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn unfiltered_poses_are_the_measurement() {
        let f = Fixture::paper();
        let mut state = f.ctrl.initial_state();
        let trig = f.ctrl.config().arm.trig(&f.m.q);
        let mut slot = None;
        let p = sensed_poses(f.ctrl.config(), &mut state, &f.m, &trig, 1e-3, &mut slot);
        assert!(
            slot.is_none(),
            "the paper law reads the measurement as given"
        );
        assert_eq!(p.x_t, f.m.x_t);
        assert_eq!(p.p1, xy(&f.m.x_e[0]));
        assert_eq!(p.p2, xy(&f.m.x_e[1]));
        assert_eq!(p.omega, f.m.xd_t.z);
    }

    #[test]
    fn latency_prediction_moves_the_camera_poses_along_their_twist() {
        let f = Fixture::paper();
        let mut cfg = *f.ctrl.config();
        let mut m = f.m;
        m.xd_t = Vector3::new(0.1, -0.2, 0.3);
        let mut slot = None;
        assert!(core::ptr::eq(latency_predicted(&cfg, &m, &mut slot), &m));
        cfg.vision_latency_s = 0.01;
        let p = *latency_predicted(&cfg, &m, &mut slot);
        let moved = p.x_t - m.x_t;
        assert!((moved - m.xd_t * 0.01).norm() < 1e-12, "{moved}");
    }

    #[test]
    fn free_space_has_no_surface_and_a_zero_normal() {
        let s = surface_at_tip::<f64>(&Surface::None, &Vector2::new(0.1, 0.2)).unwrap();
        assert!(s.point.is_none());
        assert_eq!(s.n3, Vector3::zeros());
    }

    #[test]
    fn a_plane_gives_its_normal_and_a_signed_penetration() {
        let plane = Surface::<f64>::Flat {
            point: Vector2::new(0.0, 0.5),
            normal: Vector2::new(0.0, 1.0),
        };
        let s = surface_at_tip(&plane, &Vector2::new(0.3, 0.52)).unwrap();
        let sp = s.point.unwrap();
        assert_eq!(s.n3, Vector3::new(sp.normal.x, sp.normal.y, 0.0));
        assert!((sp.normal.norm() - 1.0).abs() < 1e-12);
        assert!((sp.penetration_m.abs() - 0.02).abs() < 1e-12);
    }
}
