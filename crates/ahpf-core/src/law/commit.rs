//! The end of a step: anti-windup of the force integrals, the step's [`Diagnostics`] and the
//! commit of the new state. Reached only when the whole step succeeded, so a rejected input
//! leaves the state untouched.

use nalgebra::{Matrix3, RealField, Vector2, Vector3, Vector6};

use crate::config::Config;
use crate::estimators::ComEstimator;
use crate::estimators::latency::WrenchDelay;
use crate::estimators::rls::InertialEstimate;
use crate::surface::SurfacePoint;
use crate::types::{Command, Measurement};

use super::{AtBound, Diagnostics, Previous, State};

/// Everything a successful step computed that the commit or the diagnostics need.
pub(super) struct Outcome<T: RealField + Copy> {
    /// The saturated joint torques, N·m.
    pub(super) tau: Vector6<T>,
    /// Which joints saturated.
    pub(super) saturated: [bool; 6],
    /// The contact-force integral before anti-windup, N·s.
    pub(super) dl_ft: T,
    /// The internal-force integrals before anti-windup, N·s.
    pub(super) dl_fi: Vector3<T>,
    /// COM of eq. 19, m.
    pub(super) x_o19: Vector2<T>,
    /// COM identified by the RLS, m.
    pub(super) com_rls: Vector2<T>,
    /// The object reference point used, m.
    pub(super) x_o: Vector2<T>,
    /// Identified mass within its bounds, kg.
    pub(super) mass_rls: T,
    /// The RLS estimate in physical form.
    pub(super) inertial: InertialEstimate<T>,
    /// Mass used by the contact estimator, kg.
    pub(super) mass_contact: T,
    /// Contact-force estimate, N.
    pub(super) lambda_t_hat: T,
    /// Measured squeeze force, N.
    pub(super) lambda_i: T,
    /// Measured internal-wrench components, N.
    pub(super) lambda_vec: Vector3<T>,
    /// The surface at the tip, if any.
    pub(super) surf: Option<SurfacePoint<T>>,
    /// Contact detector output.
    pub(super) in_contact: bool,
    /// Whether the force terms acted.
    pub(super) force_on: bool,
    /// Sliding variable, rad/s.
    pub(super) s: Vector6<T>,
    /// Reference joint rates, rad/s.
    pub(super) qd_r: Vector6<T>,
    /// Tip velocity estimate.
    pub(super) xd_t_hat: Vector3<T>,
    /// `R_t J_tᵀ` as used.
    pub(super) c: Vector3<T>,
    /// Which estimates sit at a bound.
    pub(super) at_bound: AtBound,
    /// The eq. 19 estimator after the step.
    pub(super) com_next: ComEstimator<T>,
    /// The wrench ring after the step (delayed camera only).
    pub(super) wrench_delay: Option<WrenchDelay<T>>,
    /// Guarded-approach offset, m.
    pub(super) approach_m: T,
    /// The pseudoinverses of eq. 27.
    pub(super) jpinv: [Matrix3<T>; 2],
    /// `σ₃²` of each pseudoinverse, Newton's warm start next step.
    pub(super) pinv_mu3: [T; 2],
    /// The tangent projector (identity when unused).
    pub(super) projector: Matrix3<T>,
    /// The adaptation wrote the spare estimates (AHPF): committed with the step.
    pub(super) adapted: bool,
    /// Step, s.
    pub(super) dt: T,
}

impl<T: RealField + Copy> Outcome<T> {
    /// Commits the step to `state` and returns its command (eq. 44's torque and the
    /// diagnostics).
    #[inline(always)]
    pub(super) fn commit(
        self,
        state: &mut State<T>,
        cfg: &Config<T>,
        m_raw: &Measurement<T>,
    ) -> Command<T> {
        let Self {
            tau,
            saturated,
            dl_ft,
            dl_fi,
            x_o19,
            com_rls,
            x_o,
            mass_rls,
            inertial,
            mass_contact,
            lambda_t_hat,
            lambda_i,
            lambda_vec,
            surf,
            in_contact,
            force_on,
            s,
            qd_r,
            xd_t_hat,
            c,
            at_bound,
            com_next,
            wrench_delay,
            approach_m,
            jpinv,
            pinv_mu3,
            projector,
            adapted,
            dt,
        } = self;
        let zero = T::zero();
        let any_sat = saturated.iter().any(|f| *f);
        // Anti-windup by conditional integration: while a joint saturates an integral may
        // shrink but not grow (freezing it outright can lock the loop in saturation).
        let hold = |old: T, new: T| {
            if any_sat && new.abs() > old.abs() {
                old
            } else {
                new
            }
        };
        let dl_ft_c = hold(state.dl_ft, dl_ft);
        let dl_fi_c = Vector3::new(
            hold(state.dl_fi.x, dl_fi.x),
            hold(state.dl_fi.y, dl_fi.y),
            hold(state.dl_fi.z, dl_fi.z),
        );
        let diag = Diagnostics {
            com_eq19: x_o19,
            com_rls,
            com_used: x_o,
            mass_rls_kg: mass_rls,
            inertia_rls_kgm2: inertial.inertia_kgm2,
            mass_contact_kg: mass_contact,
            lambda_t_hat,
            lambda_i,
            lambda_i_vec: lambda_vec,
            penetration_m: surf.map_or(zero, |sp| sp.penetration_m),
            in_contact,
            force_terms_active: force_on,
            dl_ft: dl_ft_c,
            dl_fi: dl_fi_c.x,
            dl_fi_vec: dl_fi_c,
            s,
            qd_r,
            xd_t_hat,
            rt_jt: c,
            at_bound,
        };
        if adapted {
            state.est.commit();
        }
        state.rls.commit();
        state.com = com_next;
        state.vision.commit();
        if let Some(ring) = wrench_delay {
            state.wrench_delay = ring;
        }
        state.dl_ft = dl_ft_c;
        state.dl_fi = dl_fi_c;
        state.in_contact = in_contact;
        state.approach_m = approach_m;
        // Field by field into the slot (built whole and wrapped, it was copied twice).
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
        state.bound_time_s.add(&at_bound, dt);
        state.steps = state.steps.wrapping_add(1);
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
                dt,
            );
        }
        Command {
            tau,
            saturated,
            diagnostics: diag,
        }
    }
}
