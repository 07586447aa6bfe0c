//! [`Controller::step_with_internal`]: one control period of the law, from the measurement
//! to the torque; [`super::commit`] ends it.

use nalgebra::{Matrix3, RealField, SMatrix, Vector2, Vector3, Vector6};

use crate::config::{
    ContactDetection, ContactMass, ForceFeedforward, InternalControl, ObjectFrame, PositionError,
    Scheme,
};
use crate::error::StepError;
use crate::estimators::contact_force_estimate;
use crate::grasp::GraspGeometry;
use crate::pinv::damped_pinv3_warm;
use crate::regressors::{
    arm_dynamics_regressors, contact_regressor_with, internal_regressor_with, object_parameters,
    object_regressor_with,
};
use crate::surface::Surface;
use crate::types::{Command, Measurement, Reference};

use super::internal::InternalBasis;
use super::{
    AtBound, Controller, JOD_CENTRE_MAX_REL_STD, State, adaptation, contact_state, finite,
    integrals, join, reference, rt_jt, split, torque, xy,
};

impl<T: RealField + Copy> Controller<T> {
    /// [`Self::step_with_internal`] without clearing the step's scratch on failure (the RLS,
    /// the vision filter and the estimates are written into spares committed on success).
    #[inline(always)]
    pub(super) fn run_step(
        &self,
        state: &mut State<T>,
        m_raw: &Measurement<T>,
        r: &Reference<T>,
        lambda_id: &Vector3<T>,
        dt: T,
    ) -> Result<Command<T>, StepError> {
        self.validate(m_raw, r, dt)?;
        if !finite(lambda_id) {
            return Err(StepError::NonFinite(crate::error::Input::Reference));
        }
        // As given: what the commit tells the wrench fusion and the joint-torque fit.
        let m_given = m_raw;
        // The camera's known latency: its poses predicted over it (`estimators::latency`).
        let ahead;
        let m_raw = if self.config.vision_latency_s > T::zero() {
            ahead = crate::estimators::latency::predicted(m_raw, self.config.vision_latency_s);
            &ahead
        } else {
            m_raw
        };
        // Vision pose filter (see `estimators::vision`); everything below reads the filtered
        // poses `x_e1, x_e2, x_t`; with the encoder-aided headings and the wrench fusion the
        // measurement the law reads is their copy (`estimators::sensing`); the payload
        // identification keeps the camera twists and the F/T readings of `m_raw`.
        // Link trigonometry once per step, shared by every kinematic and dynamic map below
        // and by the wrench fusion's model (the preprocessing changes no joint angle).
        let trig = self.config.arm.trig(&m_raw.q);
        let mut sensed_m = None;
        let [x_e1, x_e2, x_t] = crate::estimators::sensing::sensed(
            &self.config,
            state,
            m_raw,
            &trig,
            dt,
            &mut sensed_m,
        );
        let m = sensed_m.as_ref().unwrap_or(m_raw);
        let cfg = &self.config;
        let g = &cfg.gains;
        let lim = &cfg.limits;
        let adaptive = cfg.scheme == Scheme::Ahpf;
        let zero = T::zero();
        let gravity = cfg.gravity;

        let p1 = xy(&x_e1);
        let p2 = xy(&x_e2);
        let pt = xy(&x_t);
        // The object frame is aligned with the tip frame (the tip heading is θ_o).
        let theta_o = x_t.z;
        let omega = m.xd_t.z;

        // Surface at the measured tip.
        let surf = match r.surface {
            Surface::None => None,
            s => Some(
                s.at(&pt)
                    .filter(|sp| sp.penetration_m.is_finite())
                    .ok_or(StepError::SurfaceUndefined)?,
            ),
        };
        let n3 = match surf {
            Some(sp) => Vector3::new(sp.normal.x, sp.normal.y, zero),
            None => Vector3::zeros(),
        };

        // Wrist-wrench identification of mass and COM (`sense`).
        // (Only with a delayed camera: the ring is 0.5 KB, and copying it every cycle costs
        // ~1 500 instructions on a Cortex-M7.)
        let wrench_delay =
            (cfg.vision_latency_s > zero).then(|| state.wrench_delay.pushed(&m_raw.f_e));
        self.identify(state, m_raw, wrench_delay.as_ref(), x_t, p1, p2, surf, dt);
        // The updated RLS is the spare until the commit.
        let rls_next = state.rls.spare();
        let (mlo, mhi) = cfg.bounds.mass_kg;
        let inertial = rls_next.estimate();
        // Selects, not `max`/`min` (their NaN rule costs instructions): a NaN mass stays NaN
        // and the RLS output test fails the step.
        let mass_rls = {
            let m = inertial.mass_kg;
            let m = if m < mlo { mlo } else { m };
            if m > mhi { mhi } else { m }
        };
        // The object's rotation R(θ_o), once for the identified COM and eq. 19 (the same
        // product `RlsEstimator::com_world` forms).
        let rot_o = crate::grasp::rot2(theta_o);
        let com_rls = pt + rot_o * inertial.tip_to_com_obj;
        let mass_contact = match cfg.contact_mass {
            ContactMass::Identified => mass_rls,
            ContactMass::Adaptive => state
                .est
                .get()
                .theta_jod
                .get(0)
                .copied()
                .unwrap_or(mlo)
                .max(mlo)
                .min(mhi),
            ContactMass::Fixed => cfg.initial.inertial.mass_kg,
        };

        // COM estimate (eq. 19), frozen in CHPF, and the object model's reference point.
        let pts = [p1, p2, pt];
        let com_next = if adaptive {
            state.com.updated_rotated(&g.com, &pts, &rot_o, dt)
        } else {
            state.com
        };
        let x_o19 = com_next.com_rotated(&pts, &rot_o);
        let x_o = match cfg.object_frame {
            ObjectFrame::Eq19 => x_o19,
            ObjectFrame::Identified => com_rls,
        };
        // The failure tested first and the geometry built by value: through the `Option` of
        // `GraspGeometry::new` the 0.8 KB payload was copied out every step.
        // The grasp chord once, for the squeeze direction here and the internal basis below.
        let chord = p1 - p2;
        let chord_m = chord.norm();
        if !(chord_m > <T as approx::AbsDiffEq>::default_epsilon()) {
            return Err(StepError::GraspInconsistent { distance_m: 0.0 });
        }
        let squeeze = crate::grasp::squeeze_from_chord(&chord, chord_m);
        let geom = GraspGeometry::with_squeeze(squeeze, &p1, &p2, &pt, &x_o);
        let f_e6 = join(&m.f_e[0], &m.f_e[1]);
        // The F/T biases fused from the joint torques and the RLS (pre-step;
        // `estimators::grasp_bias`), removed from the internal-wrench measurement only: the
        // internal components see only their internal part, which the joint torques resolve.
        let f_e6 = if cfg.grasp_bias.is_some() {
            let h = state.grasp_bias.wrist_headings(&cfg.arm, &m.q);
            let two = T::one() + T::one();
            f_e6 - state.grasp_bias.internal_correction(&h, &p1, &p2, two)
        } else {
            f_e6
        };

        // Internal wrench (eq. 13, or every internal direction).
        let (l_scale, columns) = match cfg.internal {
            InternalControl::Squeeze => (T::one(), 1),
            InternalControl::Full { length_scale_m } => (length_scale_m, 3),
        };
        if !InternalBasis::is_defined(chord_m, l_scale) {
            return Err(StepError::GraspInconsistent { distance_m: 0.0 });
        }
        // The whole basis only where the law controls every internal direction; the paper's
        // law reports the components (`lambda_vec`) from the measuring basis alone.
        let basis = (columns == 3).then(|| InternalBasis::from_chord(&chord, chord_m, l_scale));
        let lambda_i = geom.internal_force(&f_e6);
        let lambda_vec = match &basis {
            Some(b) => b.components(&f_e6),
            None => InternalBasis::components_from_chord(&chord, chord_m, l_scale, &f_e6),
        };
        let lambda_i_meas = if columns == 1 {
            Vector3::new(lambda_i, zero, zero)
        } else {
            lambda_vec
        };
        let lambda_id_used = if columns == 1 {
            Vector3::new(lambda_id.x, zero, zero)
        } else {
            *lambda_id
        };

        // Contact force estimate (eq. 15), detection, force errors (eqs. 21–24).
        // With the identified mass the identified F/T biases are removed too: only the
        // combination `m̂ g⃗ − b̂₁ − b̂₂` enters, which the RLS knows better than either part.
        let f_contact = match cfg.contact_mass {
            ContactMass::Identified => rls_next.unbiased(&m.f_e),
            ContactMass::Adaptive | ContactMass::Fixed => m.f_e,
        };
        let lambda_t_hat = match surf {
            Some(sp) => contact_force_estimate(
                &sp.normal,
                &f_contact,
                mass_contact,
                gravity,
                &Vector2::zeros(),
            ),
            None => zero,
        };
        let in_contact = contact_state::in_contact(
            &cfg.detection,
            state.in_contact,
            surf.as_ref(),
            lambda_t_hat,
            lim.contact_threshold_n,
        );
        let force_on =
            contact_state::force_terms_active(&cfg.detection, surf.is_some(), in_contact);
        let dl_t = if surf.is_some() {
            r.lambda_td - lambda_t_hat
        } else {
            zero
        };
        let dl_i = lambda_id_used - lambda_i_meas;
        let dl_ft = integrals::contact_integral(state.dl_ft, dl_t, dt, in_contact, g.beta, lim);
        let dl_fi =
            integrals::internal_integral(&state.dl_fi, &dl_i, dt, lim.max_force_integral_ns);

        // Estimated kinematics and the damped pseudoinverse (eqs. 16–17, 27).
        let qds = split(&m.qd);
        if cfg.grasp_bias.is_some() {
            state.step_trig = Some(trig);
        }
        let jhat = cfg.arm.jacobian_with(&trig, &state.est.get().theta_k);
        // Newton for σ₃² warm-started from the previous step's (`pinv::damped_pinv3_warm`).
        let [h0, h1] = state.prev.as_ref().map_or([zero; 2], |p| p.pinv_mu3);
        let (jp0, mu0) = damped_pinv3_warm(&jhat[0], &g.damping, h0)
            .map_err(|_| StepError::PseudoinverseFailed(0))?;
        let (jp1, mu1) = damped_pinv3_warm(&jhat[1], &g.damping, h1)
            .map_err(|_| StepError::PseudoinverseFailed(1))?;
        let jpinv = [jp0, jp1];
        let pinv_mu3 = [mu0, mu1];
        let xe_hat_dot = join(&(jhat[0] * qds[0]), &(jhat[1] * qds[1]));
        let xd_t_hat = geom.w * xe_hat_dot;

        // Errors (eqs. 20, 25), projected on the tangent in contact if configured; during a
        // guarded approach the normal target advances into the surface at the approach speed.
        let approaching = match (&cfg.detection, surf) {
            (ContactDetection::Gated(h), Some(sp)) => {
                !in_contact && sp.penetration_m > -h.approach_band_m
            }
            _ => false,
        };
        let approach_m = match cfg.detection {
            ContactDetection::Gated(h) if approaching => {
                (state.approach_m + lim.approach_speed_m_s * dt).min(h.approach_band_m)
            }
            _ => zero,
        };
        let project = cfg.position_error == PositionError::TangentInContact && in_contact;
        // The kinematic adaptation (eq. 49) sees only the tangent error while approaching:
        // the approach offset is deliberate, not a kinematic error.
        let project_k = project || approaching;
        let projector = if project_k {
            reference::tangent_projector(&n3)
        } else {
            Matrix3::identity()
        };
        let x_tilde_raw = reference::tip_error(&r.x_td, &x_t);
        let x_tilde = if project {
            projector * x_tilde_raw
        } else if approaching {
            x_tilde_raw - n3 * approach_m
        } else {
            x_tilde_raw
        };
        let dx_hat = r.xd_td - xd_t_hat;
        let e_p = (dx_hat + x_tilde * g.alpha) * g.k;
        let c = if surf.is_some() {
            rt_jt(&cfg.rt, &n3, &e_p)
        } else {
            Vector3::zeros()
        };
        let xd_tr =
            reference::tip_reference_velocity(&r.xd_td, &x_tilde, g.alpha, &c, g.beta, dl_ft);

        // Reference joint rates (eq. 26) and their derivative (eq. 28) without force derivatives.
        let v_int = match &basis {
            None => geom.squeeze * (g.kappa * dl_fi.x),
            Some(b) => b.apply * (dl_fi * g.kappa),
        };
        let (qd_r, v) = reference::reference_joint_rates(&jpinv, &geom.g, &xd_tr, &v_int);
        let (jpinv_dot, c_dot, p_dot) = match &state.prev {
            Some(p) => (
                [
                    (jpinv[0] - p.jd_pinv[0]) / dt,
                    (jpinv[1] - p.jd_pinv[1]) / dt,
                ],
                (c - p.rt_jt) / dt,
                (projector - p.projector) / dt,
            ),
            None => ([Matrix3::zeros(); 2], Vector3::zeros(), Matrix3::zeros()),
        };
        let x_tilde_dot_raw = r.xd_td - m.xd_t;
        let x_tilde_dot = if project {
            projector * x_tilde_dot_raw + p_dot * x_tilde_raw
        } else if approaching {
            x_tilde_dot_raw - n3 * ((approach_m - state.approach_m) / dt)
        } else {
            x_tilde_dot_raw
        };
        let xdd_tr = reference::tip_reference_acceleration(
            &r.xdd_td,
            &x_tilde_dot,
            g.alpha,
            &c,
            &c_dot,
            g.beta,
            dl_t,
            dl_ft,
        );
        let v_int_dot = match &basis {
            None => (geom.squeeze_dot(omega) * dl_fi.x + geom.squeeze * dl_i.x) * g.kappa,
            Some(b) => (b.apply_dot_times(omega, &dl_fi) + b.apply * dl_i) * g.kappa,
        };
        let v_dot = geom.g_dot_times(omega, &xd_tr) + geom.g * xdd_tr + v_int_dot;
        let qdd_r = reference::reference_joint_accelerations(&jpinv, &jpinv_dot, &v, &v_dot);

        // Sliding variable (eq. 29).
        let s = reference::sliding(&qd_r, &m.qd, cfg.sliding, &jpinv, &geom.g);

        // Regressors (eqs. 35–40).
        let y_d = arm_dynamics_regressors(&trig, &m.qd, &qd_r, &qdd_r, gravity);
        let xdd_or = geom.tip_map_dot_times(omega, &xd_tr) + geom.tip_map * xdd_tr;
        let y_jod = object_regressor_with(&trig, &geom.p, &xdd_or, gravity);
        let (lam_t, lam_i) = match cfg.feedforward {
            ForceFeedforward::Measured => (lambda_t_hat.max(zero), lambda_i_meas),
            ForceFeedforward::Desired => (
                if surf.is_some() { r.lambda_td } else { zero },
                lambda_id_used,
            ),
        };
        // Y_fI θ̂_fI λ_I: the paper's one column, or Y_fI of the whole internal wrench E λ_I
        // (Y_fI is linear in the wrench, so this is Σ_j Y_fI(E_j) λ_I,j).
        let (y_fi, y_fi_scale) = match &basis {
            None => (internal_regressor_with(&trig, &geom.squeeze), lam_i.x),
            Some(b) => (internal_regressor_with(&trig, &(b.apply * lam_i)), T::one()),
        };
        let y_ft = if force_on {
            let rjt = geom.tip_map_inv.transpose() * n3;
            Some(contact_regressor_with(&trig, &geom.p, &rjt))
        } else {
            None
        };

        // Torque (eq. 44, internal-force term once).
        let est = state.est.get();
        let c_tau = if force_on { c } else { Vector3::zeros() };
        let dl_t_tau = if force_on { dl_t } else { zero };
        let internal_e = match &basis {
            None => SMatrix::<T, 6, 3>::from_columns(&[
                geom.squeeze,
                Vector6::zeros(),
                Vector6::zeros(),
            ]),
            Some(b) => b.apply,
        };
        let terms = torque::TorqueTerms {
            k_p_s: s * g.k_p,
            arm_dynamics: join(&y_d[0].mul(&est.theta_d[0]), &y_d[1].mul(&est.theta_d[1])),
            object_dynamics: y_jod.mul(&est.theta_jod),
            internal_ff: y_fi.mul(&est.theta_fi) * y_fi_scale,
            contact_ff: y_ft.as_ref().map(|y| y.mul(&est.theta_ft) * lam_t),
            internal_fb: torque::internal_feedback(
                &jhat,
                &internal_e,
                columns,
                &dl_i,
                &dl_fi,
                g.gamma,
            ),
            tip_fb: torque::tip_feedback(&jhat, &geom.w, &e_p, &c_tau, dl_t_tau, g.gamma_t, dl_ft),
        };
        let mut tau = torque::torque(&terms);

        if !finite(&tau) {
            return Err(StepError::NonFiniteOutput);
        }
        let mut saturated = [false; 6];
        for ((t, lim_j), flag) in tau
            .as_mut_slice()
            .iter_mut()
            .zip(lim.tau_max.as_slice())
            .zip(saturated.iter_mut())
        {
            if t.abs() > *lim_j {
                *flag = true;
                *t = t.max(-*lim_j).min(*lim_j);
            }
        }

        // Adaptation (eqs. 45–49), explicit Euler, then projection onto the bounds.
        let b = &cfg.bounds;
        // Into the spare estimates: a failure below leaves the committed ones as they were.
        let mut at_bound = if adaptive {
            let e_k = if project_k {
                projector * (x_tilde_dot_raw + x_tilde_raw * g.alpha)
            } else {
                let mut e = r.xd_td - m.xd_t;
                e += x_tilde * g.alpha;
                e
            };
            let kin_error = split(&(geom.w.transpose() * (e_k * g.k)));
            let y_k = cfg.arm.kinematic_regressor_with(&trig, &m.qd);
            let inp = adaptation::AdaptationInput {
                s: &s,
                y_d: &y_d,
                y_jod: &y_jod,
                y_ft: y_ft.as_ref().map(|y| (y, lam_t)),
                y_fi: (&y_fi, y_fi_scale),
                y_k: &y_k,
                kin_error: &kin_error,
                jod_centre: (cfg.runs_rls() && g.sigma_jod > zero).then(|| {
                    // Each inertial parameter from the RLS where it is confident (1σ within
                    // `JOD_CENTRE_MAX_REL_STD` of its value), else the initial guess: an
                    // unconverged identification must not pull θ̂_Jod anywhere.
                    let (sd_mass, sd_inertia) = rls_next.payload_std_devs();
                    let sure =
                        |v: T, sd: T| sd <= v.abs() * T::from_subset(&JOD_CENTRE_MAX_REL_STD);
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
                    object_parameters(&est.theta_k, m_c, i_c)
                }),
                d_centre: (cfg.grasp_bias.is_some() && g.sigma_d > zero)
                    .then(|| state.grasp_bias.theta_d()),
            };
            let gains = adaptation::AdaptationGains {
                l: [g.l_d, g.l_jod, g.l_ft, g.l_fi, g.l_k],
                sigma: g.sigma,
                sigma_jod: g.sigma_jod,
                sigma_d: g.sigma_d,
                dt_s: dt,
            };
            let (cur, next) = state.est.split();
            adaptation::adapt_into(cur, next, &inp, &gains, b, &cfg.initial)
        } else {
            AtBound::default()
        };
        // The adapted estimates are the spare until the commit.
        let est_next = if adaptive {
            state.est.spare()
        } else {
            state.est.get()
        };
        if cfg.runs_rls() {
            at_bound.mass = !(inertial.mass_kg > mlo && inertial.mass_kg < mhi);
            let c_len = inertial.tip_to_com_obj.norm();
            at_bound.com = c_len >= b.max_tip_to_com_m * T::from_subset(&(1.0 - 1e-9));
        }
        // Every estimate the step leaves, and `q̈_r`, finite: one sum (`crate::parts_finite`).
        let [f0, f1, f2] = &com_next.f_hat;
        let [v0, v1, v2] = &state.vision.spare().pose;
        let outputs: [&[T]; 14] = [
            est_next.theta_k.as_slice(),
            est_next.theta_d[0].as_slice(),
            est_next.theta_d[1].as_slice(),
            est_next.theta_jod.as_slice(),
            est_next.theta_ft.as_slice(),
            est_next.theta_fi.as_slice(),
            rls_next.theta().as_slice(),
            f0.as_slice(),
            f1.as_slice(),
            f2.as_slice(),
            v0.as_slice(),
            v1.as_slice(),
            v2.as_slice(),
            qdd_r.as_slice(),
        ];
        if !crate::parts_finite(&outputs) {
            return Err(StepError::NonFiniteOutput);
        }

        Ok(super::commit::Outcome {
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
            adapted: adaptive,
            dt,
        }
        .commit(state, cfg, m_given))
    }
}
