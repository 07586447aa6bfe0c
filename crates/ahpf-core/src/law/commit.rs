//! The end of a step: anti-windup of the force integrals, the step's [`Diagnostics`] and the
//! commit of the new state. Reached only when the whole step succeeded, so a rejected input
//! leaves the state untouched.

use nalgebra::{RealField, Vector3, Vector6};

use crate::config::Config;
use crate::types::{Command, Measurement};

use super::stages::kinematics::EstimatedKinematics;
use super::stages::rates::ReferenceMotion;
use super::stages::tip_error::TipErrors;
use super::step::Measured;
use super::tare::Advanced;
use super::{AtBound, Diagnostics, Previous, State, TareStatus};

/// Everything a successful step computed that the commit or the diagnostics need: the
/// stages' results ([`super::stages`], by reference) and the saturated torque.
pub(super) struct Outcome<'a, T: RealField + Copy> {
    /// Stages 1–4.
    pub(super) ms: &'a Measured<'a, T>,
    /// The estimated kinematics.
    pub(super) kin: &'a EstimatedKinematics<T>,
    /// The tip errors.
    pub(super) tip: &'a TipErrors<T>,
    /// The reference motion.
    pub(super) motion: &'a ReferenceMotion<T>,
    /// The saturated joint torques, N·m.
    pub(super) tau: Vector6<T>,
    /// Which joints saturated.
    pub(super) saturated: [bool; 6],
    /// Which estimates sit at a bound.
    pub(super) at_bound: AtBound,
    /// Step, s.
    pub(super) dt: T,
}

/// Anti-windup by conditional integration: while a joint saturates an integral may shrink
/// but not grow (freezing it outright can lock the loop in saturation). Returns the contact
/// and internal integrals to commit, N·s.
#[inline(always)]
fn held_integrals<T: RealField + Copy>(
    saturated: &[bool; 6],
    old: (T, &Vector3<T>),
    new: (T, &Vector3<T>),
) -> (T, Vector3<T>) {
    let any_sat = saturated.iter().any(|f| *f);
    let hold = |old: T, new: T| {
        if any_sat && new.abs() > old.abs() {
            old
        } else {
            new
        }
    };
    let ((ft0, fi0), (ft1, fi1)) = (old, new);
    (
        hold(ft0, ft1),
        Vector3::new(hold(fi0.x, fi1.x), hold(fi0.y, fi1.y), hold(fi0.z, fi1.z)),
    )
}

impl<T: RealField + Copy> Outcome<'_, T> {
    /// Commits the step to `state` and returns its command (eq. 44's torque and the
    /// diagnostics).
    #[inline(always)]
    pub(super) fn commit(
        self,
        state: &mut State<T>,
        cfg: &Config<T>,
        (m_raw, (tare, tare_status)): (&Measurement<T>, Advanced<T>),
    ) -> Command<T> {
        let ms = self.ms;
        let f = ms.forces;
        let (dl_ft, dl_fi) = held_integrals(
            &self.saturated,
            (state.dl_ft, &state.dl_fi),
            (f.dl_ft, &f.dl_fi),
        );
        let diagnostics = self.diagnostics(dl_ft, dl_fi, tare_status);
        state.tare = tare;
        if cfg.scheme == crate::config::Scheme::Ahpf {
            state.est.commit();
        }
        state.rls.commit();
        state.com = ms.obj.com_next;
        state.vision.commit();
        if let Some(ring) = ms.wrench_delay {
            state.wrench_delay = *ring;
        }
        state.dl_ft = dl_ft;
        state.dl_fi = dl_fi;
        state.in_contact = f.in_contact;
        state.approach_m = self.tip.approach.approach_m;
        self.commit_previous(state);
        state.bound_time_s.add(&self.at_bound, self.dt);
        state.steps = state.steps.wrapping_add(1);
        let tau = self.tau;
        // The wrench fusion's next state was computed by the preprocessing from the pre-step
        // estimates (`estimators::sensing`); it is told the torque applied next and
        // committed only now that the step has succeeded.
        if let Some(w) = state.pending_fusion.take() {
            state.wrench_fusion = w.applied(&tau, &m_raw.qd);
        }
        // Set by the step exactly when the joint-torque fit runs.
        if let Some(trig) = state.step_trig.take() {
            crate::estimators::sensing::commit_grasp_bias(
                cfg,
                state.rls.get(),
                &mut state.grasp_bias,
                &trig,
                m_raw,
                &tau,
                self.dt,
            );
        }
        Command {
            tau,
            saturated: self.saturated,
            diagnostics,
        }
    }

    /// What eq. 28's differences need next step, field by field into the slot (built whole
    /// and wrapped, it was copied twice).
    #[inline(always)]
    fn commit_previous(&self, state: &mut State<T>) {
        let (jpinv, pinv_mu3) = (self.kin.jpinv, self.kin.pinv_mu3);
        let (c, projector) = (self.tip.c, self.tip.projector);
        match &mut state.prev {
            Some(p) => {
                // Matrix by matrix: the 144 B array whole was a `memcpy` call.
                let ([j0, j1], [d0, d1]) = (jpinv, &mut p.jd_pinv);
                *d0 = j0;
                *d1 = j1;
                p.pinv_mu3 = pinv_mu3;
                p.rt_jt = c;
                p.projector = projector;
            }
            None => {
                state.prev = Some(Previous {
                    jd_pinv: jpinv,
                    pinv_mu3,
                    rt_jt: c,
                    projector,
                })
            }
        }
    }

    /// The step's diagnostics with the committed integrals `dl_ft`, `dl_fi` (N·s).
    #[inline(always)]
    fn diagnostics(&self, dl_ft: T, dl_fi: Vector3<T>, tare: TareStatus<T>) -> Diagnostics<T> {
        let ms = self.ms;
        let (p, f) = (ms.pay, ms.forces);
        Diagnostics {
            com_eq19: ms.obj.x_o19,
            com_rls: p.com_rls,
            com_used: ms.obj.x_o,
            mass_rls_kg: p.mass_rls,
            inertia_rls_kgm2: p.inertial.inertia_kgm2,
            mass_contact_kg: p.mass_contact,
            lambda_t_hat: f.lambda_t_hat,
            lambda_i: ms.internal.lambda_i,
            lambda_i_vec: ms.internal.lambda_vec,
            penetration_m: ms.surf.point.map_or(T::zero(), |sp| sp.penetration_m),
            in_contact: f.in_contact,
            force_terms_active: f.force_on,
            dl_ft,
            dl_fi: dl_fi.x,
            dl_fi_vec: dl_fi,
            s: self.motion.s,
            qd_r: self.motion.qd_r,
            xd_t_hat: self.kin.xd_t_hat,
            rt_jt: self.tip.c,
            at_bound: self.at_bound,
            tare,
        }
    }
}
