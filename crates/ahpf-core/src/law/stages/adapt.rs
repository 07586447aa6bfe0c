//! Stage 10: the adaptation (eqs. 45–49), explicit Euler into the spare estimates, each
//! projected onto its bounds, and which estimates sit at a bound.

use nalgebra::{RealField, SVector, Vector3};

use crate::config::{Config, Scheme};
use crate::estimators::rls::InertialEstimate;
use crate::estimators::{GraspBiasEstimator, RlsEstimator};
use crate::grasp::GraspGeometry;
use crate::kinematics::DualTrig;
use crate::law::state::Buffered;
use crate::law::{AtBound, Estimates, JOD_CENTRE_MAX_REL_STD, adaptation, split};
use crate::regressors::object_parameters;
use crate::types::Measurement;

use super::payload::Payload;
use super::rates::ReferenceMotion;
use super::regressors::Regressors;
use super::tip_error::TipErrors;

/// The kinematic error of eq. 49, `(𝓡⁻¹J_o†)ᵀ K(x̃̇_t + αx̃_t)` split per arm; only its tangent
/// part where the tip error is projected or the tip approaches.
#[inline(always)]
pub(in crate::law) fn kinematic_error<T: RealField + Copy>(
    cfg: &Config<T>,
    tip: &TipErrors<T>,
    motion: &ReferenceMotion<T>,
    geom: &GraspGeometry<T>,
) -> [Vector3<T>; 2] {
    let g = &cfg.gains;
    let e_k = if tip.project_k {
        tip.projector * (motion.x_tilde_dot_raw + tip.x_tilde_raw * g.alpha)
    } else {
        let mut e = motion.x_tilde_dot_raw;
        e += tip.x_tilde * g.alpha;
        e
    };
    split(&(geom.w.transpose() * (e_k * g.k)))
}

/// The centre of `θ̂_Jod`'s leakage: each inertial parameter from the RLS where it is
/// confident (1σ within [`JOD_CENTRE_MAX_REL_STD`] of its value), else the initial guess, so
/// an unconverged identification pulls `θ̂_Jod` nowhere. `theta_k` are the link lengths, m.
#[inline(always)]
pub(in crate::law) fn jod_centre<T: RealField + Copy>(
    cfg: &Config<T>,
    rls_next: &RlsEstimator<T>,
    mass_rls: T,
    inertial: &InertialEstimate<T>,
    theta_k: &nalgebra::Vector6<T>,
) -> SVector<T, 14> {
    let (sd_mass, sd_inertia) = rls_next.payload_std_devs();
    let sure = |v: T, sd: T| sd <= v.abs() * T::from_subset(&JOD_CENTRE_MAX_REL_STD);
    let i0 = &cfg.initial.inertial;
    let m_c = if sure(mass_rls, sd_mass) {
        mass_rls
    } else {
        i0.mass_kg
    };
    let i_c = if sure(inertial.inertia_kgm2, sd_inertia) {
        inertial.inertia_kgm2
    } else {
        i0.inertia_kgm2
    };
    object_parameters(theta_k, m_c, i_c)
}

/// The inputs of eqs. 45–49 besides the configuration.
pub(in crate::law) struct AdaptInput<'a, T: RealField + Copy> {
    pub trig: &'a DualTrig<T>,
    pub m: &'a Measurement<T>,
    pub geom: &'a GraspGeometry<T>,
    pub tip: &'a TipErrors<T>,
    pub motion: &'a ReferenceMotion<T>,
    pub reg: &'a Regressors<T>,
    pub payload: &'a Payload<T>,
    pub rls_next: &'a RlsEstimator<T>,
    pub grasp_bias: &'a GraspBiasEstimator<T>,
    pub dt: T,
}

/// Eqs. 45–49 into `est`'s spare (AHPF; CHPF adapts nothing), then the identified mass's and
/// COM's bound flags where the RLS runs.
#[inline(always)]
pub(in crate::law) fn adapted<T: RealField + Copy>(
    cfg: &Config<T>,
    est: &mut Buffered<Estimates<T>>,
    i: &AdaptInput<'_, T>,
) -> AtBound {
    let mut at_bound = if cfg.scheme == Scheme::Ahpf {
        euler_step(cfg, est, i)
    } else {
        AtBound::default()
    };
    if cfg.runs_rls() {
        let (mlo, mhi) = cfg.bounds.mass_kg;
        let inertial = &i.payload.inertial;
        at_bound.mass = !(inertial.mass_kg > mlo && inertial.mass_kg < mhi);
        let c_len = inertial.tip_to_com_obj.norm();
        at_bound.com = c_len >= cfg.bounds.max_tip_to_com_m * T::from_subset(&(1.0 - 1e-9));
    }
    at_bound
}

/// One projected Euler step of eqs. 45–49 ([`adaptation::adapt_into`]).
#[inline(always)]
fn euler_step<T: RealField + Copy>(
    cfg: &Config<T>,
    est: &mut Buffered<Estimates<T>>,
    i: &AdaptInput<'_, T>,
) -> AtBound {
    let g = &cfg.gains;
    let zero = T::zero();
    let reg = i.reg;
    let kin_error = kinematic_error(cfg, i.tip, i.motion, i.geom);
    let y_k = cfg.arm.kinematic_regressor_with(i.trig, &i.m.qd);
    let (cur, next) = est.split();
    let p = i.payload;
    let inp = adaptation::AdaptationInput {
        s: &i.motion.s,
        y_d: &reg.y_d,
        y_jod: &reg.y_jod,
        y_ft: reg.y_ft.as_ref().map(|y| (y, reg.lam_t)),
        y_fi: (&reg.y_fi, reg.y_fi_scale),
        y_k: &y_k,
        kin_error: &kin_error,
        jod_centre: (cfg.runs_rls() && g.sigma_jod > zero)
            .then(|| jod_centre(cfg, i.rls_next, p.mass_rls, &p.inertial, &cur.theta_k)),
        d_centre: (cfg.grasp_bias.is_some() && g.sigma_d > zero).then(|| i.grasp_bias.theta_d()),
    };
    let gains = adaptation::AdaptationGains {
        l: [g.l_d, g.l_jod, g.l_ft, g.l_fi, g.l_k],
        sigma: g.sigma,
        sigma_jod: g.sigma_jod,
        sigma_d: g.sigma_d,
        dt_s: i.dt,
    };
    adaptation::adapt_into(cur, next, &inp, &gains, &cfg.bounds, &cfg.initial)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn an_unconverged_identification_centres_theta_jod_on_the_initial_guess() {
        let f = Fixture::full_wrench();
        let cfg = f.ctrl.config();
        let state = f.ctrl.initial_state();
        let rls = state.rls();
        let i = rls.estimate();
        let got = jod_centre(cfg, rls, i.mass_kg * 2.0, &i, &state.estimates().theta_k);
        let i0 = &cfg.initial.inertial;
        let want = object_parameters(&state.estimates().theta_k, i0.mass_kg, i0.inertia_kgm2);
        assert_eq!(got, want);
    }

    #[test]
    fn on_the_reference_the_kinematic_error_vanishes_and_chpf_adapts_nothing() {
        let f = Fixture::paper();
        let mut r = f.reference();
        r.xd_td = f.m.xd_t;
        let c = f.chain(&r, &nalgebra::Vector3::zeros());
        let mut cfg = *f.ctrl.config();
        let k = kinematic_error(&cfg, &c.tip, &c.motion, &c.geom);
        assert!(k[0].norm() + k[1].norm() < 1e-12, "{k:?}");
        cfg.scheme = Scheme::Chpf;
        let mut est = c.state.est;
        let trig = cfg.arm.trig(&f.m.q);
        let reg = f.regressors(&c, &c.forces, &cfg);
        let pay = crate::law::stages::payload::identified_payload(
            &cfg,
            c.state.rls(),
            c.state.estimates(),
            &c.poses,
        );
        let at = adapted(
            &cfg,
            &mut est,
            &AdaptInput {
                trig: &trig,
                m: &f.m,
                geom: &c.geom,
                tip: &c.tip,
                motion: &c.motion,
                reg: &reg,
                payload: &pay,
                rls_next: c.state.rls(),
                grasp_bias: &c.state.grasp_bias,
                dt: 1e-3,
            },
        );
        assert_eq!(est.spare(), c.state.est.spare(), "CHPF writes no estimate");
        assert!(!at.theta_k && !at.theta_jod);
    }
}
