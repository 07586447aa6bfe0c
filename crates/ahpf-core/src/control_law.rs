//! The adaptive hybrid position/force law (paper eqs. 20–49) and its non-adaptive twin.
//!
//! One [`Controller`] holds a validated [`Config`]; all mutable data lives in [`State`].
//! [`Controller::step`] validates its inputs, computes everything into locals and commits the
//! new state only when the whole step succeeded, so a rejected input leaves every estimate
//! and integrator unchanged.

use nalgebra::{Matrix3, RealField, SMatrix, SVector, Vector2, Vector3, Vector6};

use crate::config::{Config, ContactMass, ForceFeedforward, RtMode, Scheme, Sliding};
use crate::error::{Input, StepError};
use crate::estimators::rls::RlsSample;
use crate::estimators::{ComEstimator, RlsEstimator, VisionFilter, contact_force_estimate};
use crate::grasp::{GraspGeometry, wrap_angle as wrap};
use crate::pinv::damped_pinv3;
use crate::regressors::{
    arm_dynamics_regressor, contact_regressor, internal_regressor, object_regressor,
};
use crate::surface::Surface;
use crate::types::{Command, Measurement, Reference};

/// Every adaptive estimate, for logging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimates<T: RealField + Copy> {
    /// `θ̂_k`: link lengths `(l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)`, m (eq. 49).
    pub theta_k: Vector6<T>,
    /// `θ̂_d` per arm (eq. 45), regressors.md §1.
    pub theta_d: [SVector<T, 9>; 2],
    /// `θ̂_Jod = (m̂_o ϑ; Î_o ϑ)` (eq. 46).
    pub theta_jod: SVector<T, 14>,
    /// `θ̂_ft` (eq. 47).
    pub theta_ft: SVector<T, 7>,
    /// `θ̂_fI` (eq. 48).
    pub theta_fi: SVector<T, 7>,
}

/// Signals of the last successful step, for logging and analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics<T: RealField + Copy> {
    /// COM estimate of eq. 19 `x̂_o`, world, m.
    pub com_eq19: Vector2<T>,
    /// COM identified by the wrist-wrench RLS, world, m.
    pub com_rls: Vector2<T>,
    /// Object mass identified by the RLS, kg.
    pub mass_rls_kg: T,
    /// Object inertia about its COM identified by the RLS, kg·m².
    pub inertia_rls_kgm2: T,
    /// Mass used by the contact estimator, kg.
    pub mass_contact_kg: T,
    /// Estimated contact force `λ̂_t` (eq. 15, signed), N; 0 in free space.
    pub lambda_t_hat: T,
    /// Measured internal force `λ_I = 𝓕F_e` (eq. 13), N.
    pub lambda_i: T,
    /// Whether the contact loop considered the tip in contact.
    pub in_contact: bool,
    /// Integral of the contact-force error `Δλ_Ft`, N·s (eq. 23).
    pub dl_ft: T,
    /// Integral of the internal-force error `Δλ_FI`, N·s (eq. 24).
    pub dl_fi: T,
    /// Sliding variable `s` (eq. 29) as used, rad/s.
    pub s: Vector6<T>,
    /// Reference joint rates `q̇_r` (eq. 26), rad/s.
    pub qd_r: Vector6<T>,
    /// Tip velocity estimate `ẋ̂_t` (eq. 17).
    pub xd_t_hat: Vector3<T>,
    /// `R_t J_tᵀ` as used (zero in free space).
    pub rt_jt: Vector3<T>,
}

/// Values carried from one step to the next for the numerical derivatives in eq. 28.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Previous<T: RealField + Copy> {
    jd_pinv: [Matrix3<T>; 2],
    rt_jt: Vector3<T>,
}

/// The controller's mutable state: estimates, estimator states, force integrals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T: RealField + Copy> {
    est: Estimates<T>,
    com: ComEstimator<T>,
    rls: RlsEstimator<T>,
    vision: VisionFilter<T>,
    dl_ft: T,
    dl_fi: T,
    prev: Option<Previous<T>>,
    diag: Diagnostics<T>,
    steps: u64,
}

impl<T: RealField + Copy> State<T> {
    /// Every adaptive estimate.
    pub fn estimates(&self) -> &Estimates<T> {
        &self.est
    }
    /// Signals of the last successful step.
    pub fn diagnostics(&self) -> &Diagnostics<T> {
        &self.diag
    }
    /// The eq. 19 estimator state.
    pub fn com_estimator(&self) -> &ComEstimator<T> {
        &self.com
    }
    /// The vision pose filter state (filtered poses).
    pub fn vision_filter(&self) -> &VisionFilter<T> {
        &self.vision
    }
    /// The RLS identification state.
    pub fn rls(&self) -> &RlsEstimator<T> {
        &self.rls
    }
    /// Successful steps so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}

/// AHPF or CHPF (per [`Config`]'s scheme) behind one interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<T: RealField + Copy> {
    config: Config<T>,
}

#[inline]
fn xy<T: RealField + Copy>(v: &Vector3<T>) -> Vector2<T> {
    Vector2::new(v.x, v.y)
}

#[inline]
fn finite<T: RealField + Copy, const N: usize>(v: &SVector<T, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[inline]
fn split<T: RealField + Copy>(v: &Vector6<T>) -> [Vector3<T>; 2] {
    [
        v.fixed_rows::<3>(0).into_owned(),
        v.fixed_rows::<3>(3).into_owned(),
    ]
}

#[inline]
fn join<T: RealField + Copy>(a: &Vector3<T>, b: &Vector3<T>) -> Vector6<T> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// `R_t J_tᵀ` for the configured mode (see [`RtMode`]).
fn rt_jt<T: RealField + Copy>(mode: &RtMode<T>, n3: &Vector3<T>, e: &Vector3<T>) -> Vector3<T> {
    match *mode {
        RtMode::Identity => *n3,
        RtMode::Orthogonal {
            delta,
            max_angle_rad,
        } => {
            let c = n3.dot(e);
            let e_perp = e - n3 * c;
            let ne = e_perp.norm();
            if !(ne > <T as approx::AbsDiffEq>::default_epsilon()) {
                return *n3;
            }
            let phi = (-(c * ne) / (ne * ne + delta * delta))
                .atan()
                .max(-max_angle_rad)
                .min(max_angle_rad);
            let (s, co) = phi.sin_cos();
            n3 * co + e_perp * (s / ne)
        }
    }
}

impl<T: RealField + Copy> Controller<T> {
    /// A controller for a validated configuration.
    pub fn new(config: Config<T>) -> Self {
        Self { config }
    }

    /// The configuration.
    pub fn config(&self) -> &Config<T> {
        &self.config
    }

    /// The state at t = 0: every estimate at its configured initial value.
    pub fn initial_state(&self) -> State<T> {
        let i = &self.config.initial;
        let z3 = Vector3::zeros();
        State {
            est: Estimates {
                theta_k: i.theta_k,
                theta_d: i.theta_d,
                theta_jod: i.theta_jod,
                theta_ft: i.theta_ft,
                theta_fi: i.theta_fi,
            },
            com: ComEstimator::new(i.com_f_hat),
            rls: RlsEstimator::new(&self.config.rls, &i.inertial),
            vision: VisionFilter::default(),
            dl_ft: T::zero(),
            dl_fi: T::zero(),
            prev: None,
            diag: Diagnostics {
                com_eq19: Vector2::zeros(),
                com_rls: Vector2::zeros(),
                mass_rls_kg: i.inertial.mass_kg,
                inertia_rls_kgm2: i.inertial.inertia_kgm2,
                mass_contact_kg: i.inertial.mass_kg,
                lambda_t_hat: T::zero(),
                lambda_i: T::zero(),
                in_contact: false,
                dl_ft: T::zero(),
                dl_fi: T::zero(),
                s: Vector6::zeros(),
                qd_r: Vector6::zeros(),
                xd_t_hat: z3,
                rt_jt: z3,
            },
            steps: 0,
        }
    }

    /// Checks every input against the configured limits.
    pub fn validate(&self, m: &Measurement<T>, r: &Reference<T>, dt: T) -> Result<(), StepError> {
        let lim = &self.config.limits;
        if !dt.is_finite() {
            return Err(StepError::NonFinite(Input::TimeStep));
        }
        if !(dt > T::zero() && dt <= lim.dt_max_s) {
            return Err(StepError::InvalidTimeStep);
        }
        let checks: [(bool, Input); 11] = [
            (finite(&m.q), Input::JointAngles),
            (finite(&m.qd), Input::JointRates),
            (finite(&m.x_e[0]), Input::EndEffectorPose(0)),
            (finite(&m.x_e[1]), Input::EndEffectorPose(1)),
            (finite(&m.xd_e[0]), Input::EndEffectorTwist(0)),
            (finite(&m.xd_e[1]), Input::EndEffectorTwist(1)),
            (finite(&m.x_t), Input::TipPose),
            (finite(&m.xd_t), Input::TipTwist),
            (finite(&m.f_e[0]), Input::WristWrench(0)),
            (finite(&m.f_e[1]), Input::WristWrench(1)),
            (
                finite(&r.x_td)
                    && finite(&r.xd_td)
                    && finite(&r.xdd_td)
                    && r.lambda_id.is_finite()
                    && r.lambda_td.is_finite(),
                Input::Reference,
            ),
        ];
        for (ok, input) in checks {
            if !ok {
                return Err(StepError::NonFinite(input));
            }
        }
        let surface_finite = match r.surface {
            Surface::None => true,
            Surface::Flat { point, normal } => finite(&point) && finite(&normal),
            Surface::Disc { centre, radius } => finite(&centre) && radius.is_finite(),
        };
        if !surface_finite {
            return Err(StepError::NonFinite(Input::Surface));
        }
        if !r.surface.is_valid() {
            return Err(StepError::SurfaceUndefined);
        }
        for (j, ((q, lo), hi)) in
            m.q.iter()
                .zip(lim.joint_lo.iter())
                .zip(lim.joint_hi.iter())
                .enumerate()
        {
            if q < lo || q > hi {
                return Err(StepError::JointOutOfRange(j as u8));
            }
        }
        if m.qd.iter().any(|v| v.abs() > lim.max_joint_rate_rad_s) {
            return Err(StepError::RateTooLarge(Input::JointRates));
        }
        let twists = [
            (&m.xd_e[0], Input::EndEffectorTwist(0)),
            (&m.xd_e[1], Input::EndEffectorTwist(1)),
            (&m.xd_t, Input::TipTwist),
        ];
        for (v, input) in twists {
            if xy(v).norm() > lim.max_vision_speed_m_s || v.z.abs() > lim.max_vision_rate_rad_s {
                return Err(StepError::RateTooLarge(input));
            }
        }
        for (a, f) in m.f_e.iter().enumerate() {
            if xy(f).norm() > lim.max_wrist_force_n || f.z.abs() > lim.max_wrist_torque_nm {
                return Err(StepError::WrenchTooLarge(a as u8));
            }
        }
        let d = (xy(&m.x_e[0]) - xy(&m.x_e[1])).norm();
        let off = match lim.grasp_distance_m {
            Some((nominal, tol)) => (d - nominal).abs() > tol,
            None => false,
        };
        if d < lim.min_grasp_distance_m || off {
            let distance_m = d.to_subset().unwrap_or(f64::NAN);
            return Err(StepError::GraspInconsistent { distance_m });
        }
        if let Some((nominal, tol)) = lim.tip_distance_m {
            let mid = (xy(&m.x_e[0]) + xy(&m.x_e[1])) * T::from_subset(&0.5);
            let dt_m = (xy(&m.x_t) - mid).norm();
            if (dt_m - nominal).abs() > tol {
                let distance_m = dt_m.to_subset().unwrap_or(f64::NAN);
                return Err(StepError::TipInconsistent { distance_m });
            }
        }
        Ok(())
    }

    /// One control period (eqs. 15, 19–49). `dt` is the time since the previous *successful*
    /// call, s (it scales the integrators and divides the finite differences of eq. 28).
    ///
    /// Returns the saturated joint torques, or an error that leaves `state` unchanged.
    pub fn step(
        &self,
        state: &mut State<T>,
        m_raw: &Measurement<T>,
        r: &Reference<T>,
        dt: T,
    ) -> Result<Command<T>, StepError> {
        self.validate(m_raw, r, dt)?;
        // Vision pose filter (see `estimators::vision`); everything below reads the filtered
        // poses.
        let (vision_next, m) = match self.config.vision_filter_tau_s {
            Some(tau) => {
                let z = [m_raw.x_e[0], m_raw.x_e[1], m_raw.x_t];
                let v = [m_raw.xd_e[0], m_raw.xd_e[1], m_raw.xd_t];
                let f = state.vision.updated(&z, &v, tau, dt);
                let [e1, e2, t] = f.pose;
                (
                    f,
                    Measurement {
                        x_e: [e1, e2],
                        x_t: t,
                        ..*m_raw
                    },
                )
            }
            None => (state.vision, *m_raw),
        };
        let m = &m;
        let cfg = &self.config;
        let g = &cfg.gains;
        let lim = &cfg.limits;
        let adaptive = cfg.scheme == Scheme::Ahpf;
        let zero = T::zero();
        let gravity = cfg.gravity;

        let p1 = xy(&m.x_e[0]);
        let p2 = xy(&m.x_e[1]);
        let pt = xy(&m.x_t);
        // The object frame is aligned with the tip frame (the tip heading is θ_o).
        let theta_o = m.x_t.z;
        let omega = m.xd_t.z;

        // COM estimate (eq. 19), frozen in CHPF.
        let pts = [p1, p2, pt];
        let com_next = if adaptive {
            state.com.updated(&g.com, &pts, theta_o, dt)
        } else {
            state.com
        };
        let x_o = com_next.com(&pts, theta_o);
        let geom = GraspGeometry::new(&p1, &p2, &pt, &x_o)
            .ok_or(StepError::GraspInconsistent { distance_m: 0.0 })?;
        let f_e6 = join(&m.f_e[0], &m.f_e[1]);
        let lambda_i = geom.internal_force(&f_e6);

        // Surface at the measured tip.
        let surf = match r.surface {
            Surface::None => None,
            s => Some(s.at(&pt).ok_or(StepError::SurfaceUndefined)?),
        };
        let n3 = match surf {
            Some(sp) => Vector3::new(sp.normal.x, sp.normal.y, zero),
            None => Vector3::zeros(),
        };

        // Wrist-wrench identification of mass and COM (AHPF only).
        let rls_next = if adaptive {
            let sample = RlsSample {
                x_t: m.x_t,
                xd_t: m.xd_t,
                p_e: [p1, p2],
                f_e: m.f_e,
                normal: surf.map(|s| s.normal),
            };
            state.rls.updated(&cfg.rls, &sample, gravity, dt)
        } else {
            state.rls
        };
        let (mlo, mhi) = cfg.bounds.mass_kg;
        let rls_next = rls_next.projected(mlo, mhi, cfg.bounds.max_tip_to_com_m);
        let inertial = rls_next.estimate();
        let mass_rls = inertial.mass_kg.max(mlo).min(mhi);
        let mass_contact = match cfg.contact_mass {
            ContactMass::Identified => mass_rls,
            ContactMass::Adaptive => state
                .est
                .theta_jod
                .get(0)
                .copied()
                .unwrap_or(mlo)
                .max(mlo)
                .min(mhi),
            ContactMass::Fixed => cfg.initial.inertial.mass_kg,
        };

        // Contact force estimate (eq. 15) and force errors (eqs. 21–24).
        let lambda_t_hat = match surf {
            Some(sp) => {
                contact_force_estimate(&sp.normal, &m.f_e, mass_contact, gravity, &Vector2::zeros())
            }
            None => zero,
        };
        let in_contact = surf.is_some() && lambda_t_hat > lim.contact_threshold_n;
        let dl_t = if surf.is_some() {
            r.lambda_td - lambda_t_hat
        } else {
            zero
        };
        let dl_i = r.lambda_id - lambda_i;
        let imax = lim.max_force_integral_ns;
        let grown = state.dl_ft + dl_t * dt;
        let dl_ft = if in_contact {
            grown.max(-imax).min(imax)
        } else {
            // Out of contact: build up only to the approach cap, decay above it.
            let cap = if g.beta > zero {
                (lim.approach_speed_m_s / g.beta).min(imax)
            } else {
                zero
            };
            if state.dl_ft.abs() <= cap {
                grown.max(-cap).min(cap)
            } else {
                state.dl_ft / (T::one() + lim.contact_integral_leak_per_s * dt)
            }
        };
        let dl_fi = (state.dl_fi + dl_i * dt).max(-imax).min(imax);

        // Estimated kinematics and the damped pseudoinverse (eqs. 16–17, 27).
        let qs = split(&m.q);
        let qds = split(&m.qd);
        let jhat = cfg.arm.jacobian(&state.est.theta_k, &m.q);
        let jpinv = [
            damped_pinv3(&jhat[0], &g.damping).map_err(|_| StepError::PseudoinverseFailed(0))?,
            damped_pinv3(&jhat[1], &g.damping).map_err(|_| StepError::PseudoinverseFailed(1))?,
        ];
        let xe_hat_dot = join(&(jhat[0] * qds[0]), &(jhat[1] * qds[1]));
        let xd_t_hat = geom.w * xe_hat_dot;

        // Errors (eqs. 20, 25) and R_t J_tᵀ.
        let mut x_tilde = r.x_td - m.x_t;
        x_tilde.z = wrap(x_tilde.z);
        let dx_hat = r.xd_td - xd_t_hat;
        let e_p = (dx_hat + x_tilde * g.alpha) * g.k;
        let c = if surf.is_some() {
            rt_jt(&cfg.rt, &n3, &e_p)
        } else {
            Vector3::zeros()
        };
        let xd_tr = r.xd_td + x_tilde * g.alpha - c * (g.beta * dl_ft);

        // Reference joint rates (eq. 26) and their derivative (eq. 28) without force derivatives.
        let v = geom.g * xd_tr + geom.squeeze * (g.kappa * dl_fi);
        let vs = split(&v);
        let qd_r = join(&(jpinv[0] * vs[0]), &(jpinv[1] * vs[1]));
        let (jpinv_dot, c_dot) = match &state.prev {
            Some(p) => (
                [
                    (jpinv[0] - p.jd_pinv[0]) / dt,
                    (jpinv[1] - p.jd_pinv[1]) / dt,
                ],
                (c - p.rt_jt) / dt,
            ),
            None => ([Matrix3::zeros(); 2], Vector3::zeros()),
        };
        let xdd_tr = r.xdd_td + (r.xd_td - m.xd_t) * g.alpha - (c * dl_t + c_dot * dl_ft) * g.beta;
        let v_dot = geom.g_dot(omega) * xd_tr
            + geom.g * xdd_tr
            + (geom.squeeze_dot(omega) * dl_fi + geom.squeeze * dl_i) * g.kappa;
        let vds = split(&v_dot);
        let qdd_r = join(
            &(jpinv_dot[0] * vs[0] + jpinv[0] * vds[0]),
            &(jpinv_dot[1] * vs[1] + jpinv[1] * vds[1]),
        );

        // Sliding variable (eq. 29).
        let mut s = qd_r - m.qd;
        if cfg.sliding == Sliding::ChainProjected {
            let b: SMatrix<T, 6, 3> = {
                let mut b = SMatrix::<T, 6, 3>::zeros();
                b.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(jpinv[0] * geom.g.fixed_view::<3, 3>(0, 0)));
                b.fixed_view_mut::<3, 3>(3, 0)
                    .copy_from(&(jpinv[1] * geom.g.fixed_view::<3, 3>(3, 0)));
                b
            };
            if let Some(gi) = (b.transpose() * b).try_inverse() {
                s = b * (gi * (b.transpose() * s));
            }
        }
        let ss = split(&s);
        let qd_rs = split(&qd_r);
        let qdd_rs = split(&qdd_r);

        // Regressors (eqs. 35–40).
        let betas = [cfg.arm.bases[0].beta, cfg.arm.bases[1].beta];
        let y_d = [
            arm_dynamics_regressor(betas[0], &qs[0], &qds[0], &qd_rs[0], &qdd_rs[0], gravity),
            arm_dynamics_regressor(betas[1], &qs[1], &qds[1], &qd_rs[1], &qdd_rs[1], gravity),
        ];
        let xdd_or = geom.tip_map_dot(omega) * xd_tr + geom.tip_map * xdd_tr;
        let y_jod = object_regressor(&cfg.arm, &m.q, &geom.p, &xdd_or, gravity);
        let y_fi = internal_regressor(&cfg.arm, &m.q, &geom.squeeze);
        let (lam_t, lam_i) = match cfg.feedforward {
            ForceFeedforward::Measured => (lambda_t_hat.max(zero), lambda_i),
            ForceFeedforward::Desired => {
                (if surf.is_some() { r.lambda_td } else { zero }, r.lambda_id)
            }
        };
        let y_ft = if surf.is_some() {
            let rjt = geom.tip_map_inv.transpose() * n3;
            Some(contact_regressor(&cfg.arm, &m.q, &geom.p, &rjt))
        } else {
            None
        };

        // Torque (eq. 44, internal-force term once).
        let est = &state.est;
        let dyn_ff = join(&(y_d[0] * est.theta_d[0]), &(y_d[1] * est.theta_d[1]));
        let mut tau = s * g.k_p + dyn_ff + y_jod * est.theta_jod + y_fi * est.theta_fi * lam_i;
        if let Some(y) = &y_ft {
            tau -= y * est.theta_ft * lam_t;
        }
        let fs = split(&geom.squeeze);
        let sq = dl_i + g.gamma * dl_fi;
        tau += join(
            &(jhat[0].transpose() * fs[0]),
            &(jhat[1].transpose() * fs[1]),
        ) * sq;
        let tip_term = e_p - c * (dl_t + g.gamma_t * dl_ft);
        let wt = split(&(geom.w.transpose() * tip_term));
        tau += join(
            &(jhat[0].transpose() * wt[0]),
            &(jhat[1].transpose() * wt[1]),
        );

        if !finite(&tau) {
            return Err(StepError::NonFiniteOutput);
        }
        let mut saturated = [false; 6];
        for ((t, lim_j), flag) in tau
            .iter_mut()
            .zip(lim.tau_max.iter())
            .zip(saturated.iter_mut())
        {
            if t.abs() > *lim_j {
                *flag = true;
                *t = t.max(-*lim_j).min(*lim_j);
            }
        }
        let any_sat = saturated.iter().any(|f| *f);

        // Adaptation (eqs. 45–49), explicit Euler, then projection onto the bounds.
        let mut est_next = *est;
        if adaptive {
            let b = &cfg.bounds;
            let i0 = &cfg.initial;
            let leak = g.sigma * dt;
            for a in 0..2 {
                if let (Some(th), Some(y), Some(sa), Some(bd), Some(th0)) = (
                    est_next.theta_d.get_mut(a),
                    y_d.get(a),
                    ss.get(a),
                    b.theta_d.get(a),
                    i0.theta_d.get(a),
                ) {
                    let upd = y.transpose() * sa * (g.l_d * dt) - (*th - th0) * leak;
                    *th = bd.project(&(*th + upd));
                }
            }
            let upd =
                y_jod.transpose() * s * (g.l_jod * dt) - (est.theta_jod - i0.theta_jod) * leak;
            est_next.theta_jod = b.theta_jod.project(&(est.theta_jod + upd));
            if let Some(y) = &y_ft {
                let upd = -(y.transpose() * s * (g.l_ft * lam_t * dt))
                    - (est.theta_ft - i0.theta_ft) * leak;
                est_next.theta_ft = b.theta_ft.project(&(est.theta_ft + upd));
            }
            let upd =
                y_fi.transpose() * s * (g.l_fi * lam_i * dt) - (est.theta_fi - i0.theta_fi) * leak;
            est_next.theta_fi = b.theta_fi.project(&(est.theta_fi + upd));
            let mut x_tilde_dot = r.xd_td - m.xd_t;
            x_tilde_dot += x_tilde * g.alpha;
            let kv = split(&(geom.w.transpose() * (x_tilde_dot * g.k)));
            let y_k = cfg.arm.kinematic_regressor(&m.q, &m.qd);
            let two = T::one() + T::one();
            let dk = join(&(y_k[0].transpose() * kv[0]), &(y_k[1].transpose() * kv[1]))
                * (two * g.l_k * dt);
            est_next.theta_k = b
                .theta_k
                .project(&(est.theta_k - dk - (est.theta_k - i0.theta_k) * leak));
        }
        let est_ok = finite(&est_next.theta_k)
            && est_next.theta_d.iter().all(finite)
            && finite(&est_next.theta_jod)
            && finite(&est_next.theta_ft)
            && finite(&est_next.theta_fi);
        let estimators_ok = rls_next.theta().iter().all(|v| v.is_finite())
            && com_next.f_hat.iter().all(finite)
            && vision_next.pose.iter().all(finite);
        if !est_ok || !estimators_ok || !finite(&qdd_r) {
            return Err(StepError::NonFiniteOutput);
        }

        // Commit.
        // Anti-windup by conditional integration: while a joint saturates an integral may
        // shrink but not grow (freezing it outright can lock the loop in saturation).
        let hold = |old: T, new: T| {
            if any_sat && new.abs() > old.abs() {
                old
            } else {
                new
            }
        };
        let (dl_ft_c, dl_fi_c) = (hold(state.dl_ft, dl_ft), hold(state.dl_fi, dl_fi));
        state.est = est_next;
        state.com = com_next;
        state.rls = rls_next;
        state.vision = vision_next;
        state.dl_ft = dl_ft_c;
        state.dl_fi = dl_fi_c;
        state.prev = Some(Previous {
            jd_pinv: jpinv,
            rt_jt: c,
        });
        state.diag = Diagnostics {
            com_eq19: x_o,
            com_rls: rls_next.com_world(&m.x_t),
            mass_rls_kg: mass_rls,
            inertia_rls_kgm2: inertial.inertia_kgm2,
            mass_contact_kg: mass_contact,
            lambda_t_hat,
            lambda_i,
            in_contact,
            dl_ft: dl_ft_c,
            dl_fi: dl_fi_c,
            s,
            qd_r,
            xd_t_hat,
            rt_jt: c,
        };
        state.steps = state.steps.wrapping_add(1);
        Ok(Command { tau, saturated })
    }
}
