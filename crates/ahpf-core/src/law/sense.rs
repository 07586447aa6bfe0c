//! The identifying end of a step's sensing: the wrist-wrench identification (with a delayed
//! camera, on the wrenches of the instant its frame shows). The vision filter, the
//! encoder-aided headings and the wrench fusion are in [`crate::estimators::sensing`].

use nalgebra::RealField;

use crate::estimators::latency::WrenchDelay;
use crate::estimators::rls::RlsSample;
use crate::surface::SurfacePoint;
use crate::types::Measurement;

use super::stages::sensing::Poses;
use super::{Controller, State};

impl<T: RealField + Copy> Controller<T> {
    /// Updates the RLS of `state` with this sample into its spare and projects its report
    /// onto the configured bounds (the step's commit makes the spare current). `ring` is the
    /// wrench ring after this sample, `None` without a delayed camera (the caller keeps and
    /// commits it: returning the 0.5 KB `Option` from here cost a copy every step).
    #[inline(always)]
    pub(super) fn identify(
        &self,
        state: &mut State<T>,
        m: &Measurement<T>,
        ring: Option<&WrenchDelay<T>>,
        poses: &Poses<T>,
        surf: Option<SurfacePoint<T>>,
        dt: T,
    ) {
        let Poses { x_t, p1, p2, .. } = *poses;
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
            let (cur, next) = state.rls.split();
            cur.update_into(next, &cfg.rls, &sample, gravity, dt);
        } else {
            // Not identified: only the reporting bounds are set (as the initial state's).
            let (cur, next) = state.rls.split();
            *next = *cur;
        }
        let (mlo, mhi) = cfg.bounds.mass_kg;
        state
            .rls
            .split()
            .1
            .project(mlo, mhi, cfg.bounds.max_tip_to_com_m);
    }
}
