//! The identifying end of a step's sensing: the wrist-wrench identification (with a delayed
//! camera, on the wrenches of the instant its frame shows). The vision filter, the
//! encoder-aided headings and the wrench fusion are in [`crate::estimators::sensing`].

use nalgebra::{RealField, Vector2, Vector3};

use crate::estimators::latency::WrenchDelay;
use crate::estimators::rls::RlsSample;
use crate::surface::SurfacePoint;
use crate::types::Measurement;

use super::{Controller, State};

impl<T: RealField + Copy> Controller<T> {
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
