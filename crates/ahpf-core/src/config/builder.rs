//! [`ConfigBuilder`]: a preset's configuration, edited field by field, validated once by
//! [`ConfigBuilder::build`].

use nalgebra::RealField;

use super::*;
use crate::error::ConfigError;
use crate::estimators::GraspBiasConfig;

/// Builds and validates a [`Config`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigBuilder<T: RealField + Copy> {
    /// The configuration being built; every field may be edited before [`Self::build`].
    pub config: Config<T>,
}

impl<T: RealField + Copy> ConfigBuilder<T> {
    /// The paper's system with the options and gains of `preset`, for `scheme`.
    ///
    /// For [`Preset::FullWrench`] CHPF is the fair non-adaptive comparison: the same law
    /// structure (internal basis, tangent error, contact detection with hysteresis and the
    /// guarded approach, projected `s`) with every estimate frozen at its initial guess, as
    /// in the paper's CHPF: eqs. 19 and 45–49 off, and no payload identification, so its
    /// contact estimate uses the guessed mass ([`ContactMass::Fixed`]) and its object
    /// reference point the initial eq. 19 guess. [`Self::identified_payload`] gives it the
    /// AHPF's identified mass and COM instead (the ablation's "CHPF + RLS").
    pub fn preset(preset: Preset, scheme: Scheme) -> Self {
        let b = Self::paper(scheme);
        match preset {
            Preset::Paper => b,
            Preset::Tuned => b.gains(Gains::tuned()),
            Preset::Consistent => b
                .gains(Gains::consistent())
                .sliding(Sliding::ChainProjected),
            Preset::FullWrench => b
                .gains(Gains::full_wrench())
                .sliding(Sliding::ChainProjected)
                .internal(InternalControl::Full {
                    length_scale_m: T::one(),
                })
                .position_error(PositionError::TangentInContact)
                .detection(ContactDetection::Gated(ContactHysteresis::standard()))
                .rls(RlsConfig::tared_by_maneuver())
                .encoder_aided_headings(Some(T::from_subset(&ENCODER_AIDED_HEADING_TAU_S)))
                .identified_payload_if(scheme == Scheme::Ahpf)
                .grasp_bias((scheme == Scheme::Ahpf).then(GraspBiasConfig::standard))
                .wrench_fusion(
                    (scheme == Scheme::Ahpf).then(|| T::from_subset(&WRENCH_FUSION_TAU_S)),
                ),
        }
    }

    /// The wrist-wrench RLS's identified payload used by the law: its mass in the contact
    /// estimate (eq. 15) and its COM as the object's reference point. Part of
    /// [`Preset::FullWrench`]'s AHPF; for CHPF an ablation (what the identification alone
    /// gives a non-adaptive law).
    pub fn identified_payload(self) -> Self {
        self.object_frame(ObjectFrame::Identified)
            .contact_mass(ContactMass::Identified)
    }

    fn identified_payload_if(self, yes: bool) -> Self {
        if yes { self.identified_payload() } else { self }
    }

    /// Sets the scheme (AHPF or CHPF).
    pub fn scheme(mut self, scheme: Scheme) -> Self {
        self.config.scheme = scheme;
        self
    }
    /// Replaces the initial estimates.
    pub fn initial(mut self, initial: InitialEstimates<T>) -> Self {
        self.config.initial = initial;
        self
    }
    /// Replaces the projection bounds.
    pub fn bounds(mut self, bounds: ParamBounds<T>) -> Self {
        self.config.bounds = bounds;
        self
    }
    /// Replaces the arm bases.
    pub fn arm(mut self, arm: DualArm<T>) -> Self {
        self.config.arm = arm;
        self
    }
    /// Replaces the gains.
    pub fn gains(mut self, gains: Gains<T>) -> Self {
        self.config.gains = gains;
        self
    }
    /// Sets the mass source of the contact estimator.
    pub fn contact_mass(mut self, m: ContactMass) -> Self {
        self.config.contact_mass = m;
        self
    }
    /// Sets the sliding-variable variant.
    pub fn sliding(mut self, s: Sliding) -> Self {
        self.config.sliding = s;
        self
    }
    /// Sets the input limits.
    pub fn limits(mut self, l: Limits<T>) -> Self {
        self.config.limits = l;
        self
    }
    /// Sets the vision pose filter time constant, s (`None`: raw poses; typical 0.02).
    pub fn vision_filter(mut self, tau_s: Option<T>) -> Self {
        self.config.vision_filter_tau_s = tau_s;
        self
    }
    /// Encoder-aided headings ([`crate::estimators::vision`], "Encoder-aided headings"): each
    /// tracked frame's heading is its end-effector's encoder heading `β_i + Σq_i` plus an
    /// offset that the vision headings correct with time constant `tau_s`, s, and the frames'
    /// angular rates are the encoders' `Σq̇_i` (`None`: vision headings and rates, the paper's;
    /// typical 0.5: white heading noise ÷32; part of [`Preset::FullWrench`]).
    pub fn encoder_aided_headings(mut self, tau_s: Option<T>) -> Self {
        self.config.vision_heading_tau_s = tau_s;
        self
    }
    /// Wrist wrenches fused from the F/T sensors and the joint torques
    /// ([`crate::estimators::wrench`]): the law's internal and contact forces use the
    /// arms' model wrench `Ĵ⁻ᵀ(τ − Y_dθ_d)` plus the F/T-minus-model difference low-passed
    /// with time constant `tau_s`, s; the payload identification keeps the F/T readings
    /// (`None`: the F/T wrenches as read, the paper's; typical [`WRENCH_FUSION_TAU_S`] = 0.01:
    /// white F/T noise ÷4.6; on in [`Preset::FullWrench`]'s AHPF). The model is the
    /// joint-torque fit's identified arm parameters and vision-fitted lengths when
    /// [`Self::grasp_bias`] runs, else the law's adaptive `θ̂_d`, `θ̂_k`: with the adaptive
    /// ones the fusion closes a loop through the adaptation, and `tests/soak.rs` saw `θ̂_fI`
    /// move 12–18 % more over [300, 600] s than over [0, 300] s on three noise seeds (with the
    /// identified model it does not).
    pub fn wrench_fusion(mut self, tau_s: Option<T>) -> Self {
        self.config.wrench_fusion_tau_s = tau_s;
        self
    }
    /// The F/T bias along the grasp line identified from the arms' joint torques
    /// ([`crate::estimators::grasp_bias`]) and removed from the measured squeeze: the one
    /// bias direction the wrist-wrench identification cannot see (`None`: off, the paper's;
    /// [`Preset::FullWrench`]'s AHPF: [`GraspBiasConfig::standard`]).
    pub fn grasp_bias(mut self, cfg: Option<GraspBiasConfig<T>>) -> Self {
        self.config.grasp_bias = cfg;
        self
    }
    /// Sets the camera's known latency, s: each vision pose is predicted over it with its
    /// twist ([`crate::estimators::latency`]). Default 0 (the paper's instantaneous vision);
    /// typical 0–3 ms (0–3 periods at 1 kHz); at most [`MAX_VISION_LATENCY_S`].
    pub fn vision_latency(mut self, latency_s: T) -> Self {
        self.config.vision_latency_s = latency_s;
        self
    }
    /// Sets the RLS settings.
    pub fn rls(mut self, r: RlsConfig<T>) -> Self {
        self.config.rls = r;
        self
    }
    /// Sets which internal directions are controlled.
    pub fn internal(mut self, i: InternalControl<T>) -> Self {
        self.config.internal = i;
        self
    }
    /// Sets which part of the position error acts in contact.
    pub fn position_error(mut self, p: PositionError) -> Self {
        self.config.position_error = p;
        self
    }
    /// Sets contact detection and gating.
    pub fn detection(mut self, d: ContactDetection<T>) -> Self {
        self.config.detection = d;
        self
    }
    /// Sets the object model's reference point.
    pub fn object_frame(mut self, f: ObjectFrame) -> Self {
        self.config.object_frame = f;
        self
    }

    /// Validates every field once.
    pub fn build(self) -> Result<Config<T>, ConfigError> {
        let cfg = self.config;
        let g = &cfg.gains;
        let positive: [(&'static str, T); 8] = [
            ("k_p", g.k_p),
            ("alpha", g.alpha),
            ("k", g.k),
            ("damping.lambda_max", g.damping.lambda_max),
            ("damping.epsilon", g.damping.epsilon),
            ("gravity", cfg.gravity),
            ("limits.dt_max_s", cfg.limits.dt_max_s),
            ("rls.filter_tau_s", cfg.rls.filter_tau_s),
        ];
        let non_negative: [(&'static str, T); 14] = [
            ("gamma", g.gamma),
            ("gamma_t", g.gamma_t),
            ("beta", g.beta),
            ("kappa", g.kappa),
            ("l_k", g.l_k),
            ("l_d", g.l_d),
            ("l_ft", g.l_ft),
            ("l_fi", g.l_fi),
            ("l_jod", g.l_jod),
            ("com.phi", g.com.phi),
            ("com.nu", g.com.nu),
            ("sigma", g.sigma),
            ("sigma_jod", g.sigma_jod),
            ("sigma_d", g.sigma_d),
        ];
        for (name, v) in positive.iter().chain(non_negative.iter()) {
            if !v.is_finite() {
                return Err(ConfigError::NonFinite(name));
            }
        }
        for (name, v) in positive {
            if !(v > T::zero()) {
                return Err(ConfigError::NotPositive(name));
            }
        }
        for (name, v) in non_negative {
            if v < T::zero() {
                return Err(ConfigError::Negative(name));
            }
        }
        let l = &cfg.limits;
        let lim_pos: [(&'static str, T); 10] = [
            ("limits.max_wrist_force_n", l.max_wrist_force_n),
            ("limits.max_joint_rate_rad_s", l.max_joint_rate_rad_s),
            ("limits.max_vision_speed_m_s", l.max_vision_speed_m_s),
            ("limits.max_vision_rate_rad_s", l.max_vision_rate_rad_s),
            ("limits.max_wrist_torque_nm", l.max_wrist_torque_nm),
            ("limits.min_grasp_distance_m", l.min_grasp_distance_m),
            ("limits.max_force_integral_ns", l.max_force_integral_ns),
            (
                "limits.contact_integral_leak_per_s",
                l.contact_integral_leak_per_s,
            ),
            ("limits.contact_threshold_n", l.contact_threshold_n),
            ("limits.approach_speed_m_s", l.approach_speed_m_s),
        ];
        for (name, v) in lim_pos {
            if !v.is_finite() {
                return Err(ConfigError::NonFinite(name));
            }
            if !(v > T::zero()) {
                return Err(ConfigError::NotPositive(name));
            }
        }
        if !l.tau_max.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::NonFinite("limits.tau_max"));
        }
        if !l.tau_max.iter().all(|v| *v > T::zero()) {
            return Err(ConfigError::NotPositive("limits.tau_max"));
        }
        let joints_ok = l
            .joint_lo
            .iter()
            .zip(l.joint_hi.iter())
            .all(|(a, b)| a.is_finite() && b.is_finite() && a < b);
        if !joints_ok {
            return Err(ConfigError::Bounds("limits.joint_lo/joint_hi"));
        }
        for (name, lim) in [
            ("limits.grasp_distance_m", l.grasp_distance_m),
            ("limits.tip_distance_m", l.tip_distance_m),
        ] {
            if let Some((d, tol)) = lim {
                if !(d.is_finite() && tol.is_finite()) {
                    return Err(ConfigError::NonFinite(name));
                }
                if !(d > T::zero() && tol > T::zero()) {
                    return Err(ConfigError::NotPositive(name));
                }
            }
        }
        if let InternalControl::Full { length_scale_m } = cfg.internal
            && !(length_scale_m.is_finite() && length_scale_m > T::zero())
        {
            return Err(ConfigError::NotPositive("internal.length_scale_m"));
        }
        if let ContactDetection::Gated(h) = cfg.detection {
            let all = [
                h.enter_penetration_m,
                h.enter_force_n,
                h.exit_penetration_m,
                h.exit_force_n,
                h.approach_band_m,
            ];
            if !all.iter().all(|v| v.is_finite()) {
                return Err(ConfigError::NonFinite("detection"));
            }
            if !(h.exit_penetration_m < h.enter_penetration_m
                && h.exit_force_n < h.enter_force_n
                && h.exit_force_n >= T::zero()
                && h.approach_band_m >= T::zero())
            {
                return Err(ConfigError::OutOfRange("detection"));
            }
        }
        if let Some(tau) = cfg.vision_filter_tau_s
            && !(tau.is_finite() && tau > T::zero())
        {
            return Err(ConfigError::NotPositive("vision_filter_tau_s"));
        }
        if let Some(tau) = cfg.vision_heading_tau_s
            && !(tau.is_finite() && tau > T::zero())
        {
            return Err(ConfigError::NotPositive("vision_heading_tau_s"));
        }
        if let Some(tau) = cfg.wrench_fusion_tau_s
            && !(tau.is_finite() && tau > T::zero())
        {
            return Err(ConfigError::NotPositive("wrench_fusion_tau_s"));
        }
        if let Some(gb) = &cfg.grasp_bias {
            gb.validate()?;
        }
        let lat = cfg.vision_latency_s;
        if !lat.is_finite() {
            return Err(ConfigError::NonFinite("vision_latency_s"));
        }
        if !(lat >= T::zero() && lat <= T::from_subset(&MAX_VISION_LATENCY_S)) {
            return Err(ConfigError::OutOfRange("vision_latency_s"));
        }
        cfg.rls.validate()?;
        let b = &cfg.bounds;
        let i = &cfg.initial;
        let checks: [(&'static str, bool, bool); 6] = [
            ("theta_k", b.theta_k.valid(), b.theta_k.contains(&i.theta_k)),
            (
                "theta_d[0]",
                b.theta_d[0].valid(),
                b.theta_d[0].contains(&i.theta_d[0]),
            ),
            (
                "theta_d[1]",
                b.theta_d[1].valid(),
                b.theta_d[1].contains(&i.theta_d[1]),
            ),
            (
                "theta_jod",
                b.theta_jod.valid(),
                b.theta_jod.contains(&i.theta_jod),
            ),
            (
                "theta_ft",
                b.theta_ft.valid(),
                b.theta_ft.contains(&i.theta_ft),
            ),
            (
                "theta_fi",
                b.theta_fi.valid(),
                b.theta_fi.contains(&i.theta_fi),
            ),
        ];
        for (name, valid, contains) in checks {
            if !valid || !contains {
                return Err(ConfigError::Bounds(name));
            }
        }
        let (mlo, mhi) = b.mass_kg;
        let m0 = i.inertial.mass_kg;
        if !(mlo.is_finite() && mhi.is_finite() && mlo > T::zero() && mlo <= m0 && m0 <= mhi) {
            return Err(ConfigError::Bounds("mass_kg"));
        }
        if !(b.max_tip_to_com_m.is_finite() && b.max_tip_to_com_m > T::zero()) {
            return Err(ConfigError::NotPositive("max_tip_to_com_m"));
        }
        let finite_init = i.com_f_hat.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && i.inertial.tip_to_com_obj.iter().all(|x| x.is_finite())
            && i.inertial.inertia_kgm2.is_finite();
        if !finite_init {
            return Err(ConfigError::NonFinite("initial"));
        }
        if !cfg
            .arm
            .bases
            .iter()
            .all(|b| b.beta.is_finite() && b.position.iter().all(|x| x.is_finite()))
        {
            return Err(ConfigError::NonFinite("arm.bases"));
        }
        Ok(cfg)
    }
}
