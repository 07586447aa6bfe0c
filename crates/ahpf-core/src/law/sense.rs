//! The sensing end of a step: the vision pose filter and the wrist-wrench identification
//! (with a delayed camera, on the wrenches of the instant its frame shows).

use nalgebra::{RealField, Vector2, Vector3};

use crate::estimators::VisionFilter;
use crate::estimators::latency::WrenchDelay;
use crate::estimators::rls::RlsSample;
use crate::surface::SurfacePoint;
use crate::types::Measurement;

use super::{Controller, State};

impl<T: RealField + Copy> Controller<T> {
    /// The vision filter after this measurement and the poses `x_e1, x_e2, x_t` everything
    /// downstream reads (the filtered ones, or the measured ones without a filter).
    #[inline(always)]
    pub(super) fn filtered_poses(
        &self,
        state: &State<T>,
        m_raw: &Measurement<T>,
        dt: T,
    ) -> (VisionFilter<T>, [Vector3<T>; 3]) {
        // Vision pose filter (see `estimators::vision`); everything below reads the filtered
        // poses `x_e1, x_e2, x_t` (the rest of the measurement is used as given, not copied).
        match self.config.vision_filter_tau_s {
            Some(tau) => {
                let zv = [m_raw.x_e[0], m_raw.x_e[1], m_raw.x_t];
                let v = [m_raw.xd_e[0], m_raw.xd_e[1], m_raw.xd_t];
                let f = state.vision.updated(&zv, &v, m_raw.vision_fresh, tau, dt);
                let pose = f.pose;
                (f, pose)
            }
            None => (state.vision, [m_raw.x_e[0], m_raw.x_e[1], m_raw.x_t]),
        }
    }

    /// Updates the RLS in `state` in place with this sample and projects its report onto the
    /// configured bounds (the caller puts the saved RLS back if the step fails). `ring` is the
    /// wrench ring after this sample, `None` without a delayed camera (the caller keeps and
    /// commits it: returning the 0.5 KB `Option` from here cost a copy every step).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn identify(
        &self,
        state: &mut State<T>,
        m: &Measurement<T>,
        ring: Option<&WrenchDelay<T>>,
        x_t: Vector3<T>,
        p1: Vector2<T>,
        p2: Vector2<T>,
        surf: Option<SurfacePoint<T>>,
        dt: T,
    ) {
        let cfg = &self.config;
        let gravity = cfg.gravity;
        // Wrist-wrench identification of mass and COM; with a delayed camera, the wrenches of
        // the instant its frame shows (`estimators::latency::WrenchDelay`).
        let f_rls = if let Some(ring) = ring {
            let steps = (cfg.vision_latency_s / dt).round();
            let steps = if steps.is_finite() {
                steps.to_subset().map_or(0, |s: f64| s.max(0.0) as usize)
            } else {
                0
            };
            ring.delayed(steps)
        } else {
            m.f_e
        };
        if cfg.runs_rls() {
            let sample = RlsSample {
                x_t,
                xd_t: m.xd_t,
                p_e: [p1, p2],
                f_e: f_rls,
                normal: surf.and_then(|s| cfg.rls.contact_normal(Some(s.normal), s.penetration_m)),
            };
            state.rls.update(&cfg.rls, &sample, gravity, dt);
        }
        let (mlo, mhi) = cfg.bounds.mass_kg;
        state.rls.project(mlo, mhi, cfg.bounds.max_tip_to_com_m);
    }
}
