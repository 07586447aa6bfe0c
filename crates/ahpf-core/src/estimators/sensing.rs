//! The law's sensor preprocessing in one place, off the step's stack frame: the vision pose
//! filter ([`super::vision`]), with the encoder-aided headings and rates, and the F/T–joint-
//! torque wrench fusion ([`super::wrench`]), as the configuration selects.

use nalgebra::{RealField, Vector3};

use super::vision as vis;
use super::wrench::WrenchFusion;
use crate::config::Config;
use crate::law::{Estimates, State};
use crate::types::Measurement;

/// The preprocessing of `m_raw` (module doc) from the controller state `state`; `trig` is the
/// link trigonometry of `m_raw.q` (computed once per step by the law). Returns the poses the
/// law uses (EE1, EE2, tip); `measurement` becomes the measurement with aided rates and
/// fused wrenches (`None`: use `m_raw` as given). The vision filter's next state goes into
/// `state`'s spare filter, which the step's commit makes current, and the wrench fusion's
/// next state (before [`WrenchFusion::applied`]), if it runs, into `state.pending_fusion`.
/// (Written in place: returned in a struct, the two `Option`s were copied every step.)
#[inline(never)]
pub(crate) fn sensed<T: RealField + Copy>(
    cfg: &Config<T>,
    state: &mut State<T>,
    m_raw: &Measurement<T>,
    trig: &crate::kinematics::DualTrig<T>,
    dt: T,
    measurement: &mut Option<Measurement<T>>,
) -> [Vector3<T>; 3] {
    let zv = [m_raw.x_e[0], m_raw.x_e[1], m_raw.x_t];
    let v = [m_raw.xd_e[0], m_raw.xd_e[1], m_raw.xd_t];
    let (cur, next) = state.vision.split();
    // `None` written as such (a tag), not copied from a local `Option` (the whole 0.3 KB).
    let poses = match (cfg.vision_heading_tau_s, cfg.vision_filter_tau_s) {
        (Some(tau_h), tau_p) => {
            let phi = vis::encoder_headings(&cfg.arm, &m_raw.q);
            cur.updated_aided_into(next, &zv, &v, m_raw.vision_fresh, tau_p, tau_h, &phi, dt);
            *measurement = Some(vis::with_encoder_rates(m_raw));
            next.pose
        }
        (None, Some(tau)) => {
            cur.updated_into(next, &zv, &v, m_raw.vision_fresh, tau, dt);
            *measurement = None;
            next.pose
        }
        (None, None) => {
            *next = *cur;
            *measurement = None;
            zv
        }
    };
    let fusion = fused(
        cfg,
        state.est.get(),
        &state.grasp_bias,
        &state.wrench_fusion,
        m_raw,
        trig,
        dt,
    );
    if let Some(w) = fusion {
        let mut m = measurement.unwrap_or(*m_raw);
        m.f_e = w.wrench;
        *measurement = Some(m);
        state.pending_fusion = Some(w);
    }
    poses
}

/// The wrench fusion `wf`'s next state, if it runs: its model wrench from the joint-torque
/// fit's arm parameters and vision-fitted lengths when that fit runs
/// ([`super::grasp_bias`]: identified, not driven by the tracking error, so the fusion does not
/// close a loop through the law's adaptation), otherwise from the law's pre-step estimates
/// `est`.
fn fused<T: RealField + Copy>(
    cfg: &Config<T>,
    est: &Estimates<T>,
    gb: &super::GraspBiasEstimator<T>,
    wf: &WrenchFusion<T>,
    m_raw: &Measurement<T>,
    trig: &crate::kinematics::DualTrig<T>,
    dt: T,
) -> Option<WrenchFusion<T>> {
    cfg.wrench_fusion_tau_s.map(|tau_c| {
        let (theta_k, theta_d) = match cfg.grasp_bias {
            Some(_) => (gb.lengths(), gb.theta_d()),
            None => (est.theta_k, est.theta_d),
        };
        wf.updated_with_trig(
            &cfg.arm,
            trig,
            &theta_k,
            &theta_d,
            &m_raw.qd,
            &m_raw.f_e,
            cfg.gravity,
            tau_c,
            dt,
        )
    })
}

/// Commits the joint-torque grasp-bias fit `gb` (if it runs): this period's rows (with the
/// step's link trigonometry `trig`), fused with the RLS `rls` after the step, told
/// the torque `tau` applied next. Called once the step has succeeded.
#[inline(never)]
pub(crate) fn commit_grasp_bias<T: RealField + Copy>(
    cfg: &Config<T>,
    rls: &super::RlsEstimator<T>,
    gb: &mut super::GraspBiasEstimator<T>,
    trig: &crate::kinematics::DualTrig<T>,
    m_raw: &Measurement<T>,
    tau: &nalgebra::Vector6<T>,
    dt: T,
) {
    if let Some(c) = &cfg.grasp_bias {
        let ahead;
        let m = if cfg.vision_latency_s > T::zero() {
            ahead = super::latency::predicted(m_raw, cfg.vision_latency_s);
            &ahead
        } else {
            m_raw
        };
        gb.update_with_trig(c, &cfg.arm, trig, m, cfg.gravity, dt);
        gb.fuse_with(rls);
        gb.apply(tau, &m_raw.qd);
    }
}
