//! Controller configuration, kept apart from the mutable [`crate::State`] and validated once
//! by [`ConfigBuilder::build`], so that [`crate::Controller::step`] only fails on bad input.
//!
//! Defaults are the paper's (§5): gains, the initial estimates 0.8× the plant's values, and
//! the damping of eq. 27. Where a paper value is unusable at 1 kHz the tuned preset says why.

use nalgebra::{RealField, SVector, Vector2, Vector3, Vector6};

use crate::error::ConfigError;
use crate::estimators::{InertialEstimate, RlsConfig};
use crate::kinematics::DualArm;
use crate::regressors::{arm_dynamics_parameters, lumped_lengths, object_parameters};

mod gains;
mod options;

pub use gains::Gains;
pub use options::{
    ContactDetection, ContactHysteresis, ContactMass, ForceFeedforward, InternalControl,
    ObjectFrame, PositionError, Preset, RtMode, Scheme, Sliding,
};

/// Initial values of every estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialEstimates<T: RealField + Copy> {
    /// `θ̂_k(0)`: the six link lengths, m.
    pub theta_k: Vector6<T>,
    /// `θ̂_d(0)` per arm (regressors.md §1 lumped parameters).
    pub theta_d: [SVector<T, 9>; 2],
    /// `θ̂_Jod(0) = (m̂_o ϑ; Î_o ϑ)`.
    pub theta_jod: SVector<T, 14>,
    /// `θ̂_ft(0) = ϑ` (first entry the known constant 1, frozen).
    pub theta_ft: SVector<T, 7>,
    /// `θ̂_fI(0) = ϑ` (first entry frozen).
    pub theta_fi: SVector<T, 7>,
    /// `f̂(0)` of eq. 19, object frame, m (zero: start at the centroid).
    pub com_f_hat: [Vector2<T>; 3],
    /// Starting guess of the RLS identification (mass, tip→COM, inertia).
    pub inertial: InertialEstimate<T>,
}

/// Box bounds `[lo, hi]` for one parameter vector (projection, on by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds<T: RealField + Copy, const N: usize> {
    /// Lower bounds.
    pub lo: SVector<T, N>,
    /// Upper bounds.
    pub hi: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Bounds<T, N> {
    /// Bounds `[a·v, b·v]` (ordered per entry) around a nominal `v`.
    pub fn around(v: &SVector<T, N>, a: T, b: T) -> Self {
        let lo = v.map(|x| (x * a).min(x * b));
        let hi = v.map(|x| (x * a).max(x * b));
        Self { lo, hi }
    }

    /// Projects `v` onto the box.
    #[inline]
    pub fn project(&self, v: &SVector<T, N>) -> SVector<T, N> {
        SVector::<T, N>::from_fn(|i, _| {
            let x = v.get(i).copied().unwrap_or_else(T::zero);
            let lo = self.lo.get(i).copied().unwrap_or_else(T::zero);
            let hi = self.hi.get(i).copied().unwrap_or_else(T::zero);
            x.max(lo).min(hi)
        })
    }

    fn valid(&self) -> bool {
        self.lo
            .iter()
            .zip(self.hi.iter())
            .all(|(l, h)| l.is_finite() && h.is_finite() && l <= h)
    }

    fn contains(&self, v: &SVector<T, N>) -> bool {
        v.iter()
            .zip(self.lo.iter().zip(self.hi.iter()))
            .all(|(x, (l, h))| l <= x && x <= h)
    }
}

/// Parameter projection bounds for every estimate (issue: estimates never leave them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamBounds<T: RealField + Copy> {
    /// Link lengths.
    pub theta_k: Bounds<T, 6>,
    /// Arm dynamics, per arm.
    pub theta_d: [Bounds<T, 9>; 2],
    /// Object dynamics.
    pub theta_jod: Bounds<T, 14>,
    /// Contact-force regressor parameters.
    pub theta_ft: Bounds<T, 7>,
    /// Internal-force regressor parameters.
    pub theta_fi: Bounds<T, 7>,
    /// Identified object mass `[lo, hi]`, kg.
    pub mass_kg: (T, T),
    /// Largest identified tip→COM distance, m.
    pub max_tip_to_com_m: T,
}

/// Input limits and safety settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits<T: RealField + Copy> {
    /// Largest accepted `dt`, s (typical 0.01).
    pub dt_max_s: T,
    /// Joint range, rad (lower, upper).
    pub joint_lo: Vector6<T>,
    /// Joint range upper bounds, rad.
    pub joint_hi: Vector6<T>,
    /// Torque limit per joint, N·m (saturation with anti-windup; typical 100).
    pub tau_max: Vector6<T>,
    /// Largest accepted joint rate magnitude, rad/s (typical 20).
    pub max_joint_rate_rad_s: T,
    /// Largest accepted vision linear speed, m/s (typical 5).
    pub max_vision_speed_m_s: T,
    /// Largest accepted vision angular rate, rad/s (typical 20).
    pub max_vision_rate_rad_s: T,
    /// Largest accepted wrist force magnitude, N (typical 500).
    pub max_wrist_force_n: T,
    /// Largest accepted wrist torque magnitude, N·m (typical 100).
    pub max_wrist_torque_nm: T,
    /// Smallest accepted distance between the grasp points, m (typical 0.01).
    pub min_grasp_distance_m: T,
    /// Nominal grasp distance and tolerance, m: vision poses further off are rejected.
    pub grasp_distance_m: Option<(T, T)>,
    /// Nominal distance from the grasp midpoint to the tip and tolerance, m: a tip pose
    /// further off is rejected as inconsistent with the grasp.
    pub tip_distance_m: Option<(T, T)>,
    /// Contact detected when `λ̂_t` exceeds this, N (typical 1). The contact-force integral
    /// only integrates in contact and decays otherwise, so it cannot wind up in free flight.
    pub contact_threshold_n: T,
    /// Out of contact the contact-force integral may only build up to the value whose
    /// reference-velocity term `β Δλ_Ft` (eq. 25) moves the tip into the surface at this
    /// speed, m/s (typical 0.005); above it, it decays. It lets the loop find the surface
    /// (without it the adaptive terms learn to hold the tip exactly on the surface path and the
    /// force never builds: a deadlock seen in S2) and bounds the wind-up when contact is lost.
    pub approach_speed_m_s: T,
    /// Decay rate of the contact-force integral out of contact, 1/s (typical 10).
    pub contact_integral_leak_per_s: T,
    /// Bound on both force-error integrals `|Δλ_F|`, N·s (typical 20).
    pub max_force_integral_ns: T,
}

/// A validated controller configuration. Build it with [`ConfigBuilder`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<T: RealField + Copy> {
    pub(crate) scheme: Scheme,
    pub(crate) gains: Gains<T>,
    pub(crate) arm: DualArm<T>,
    pub(crate) gravity: T,
    pub(crate) initial: InitialEstimates<T>,
    pub(crate) bounds: ParamBounds<T>,
    pub(crate) limits: Limits<T>,
    pub(crate) rt: RtMode<T>,
    pub(crate) feedforward: ForceFeedforward,
    pub(crate) contact_mass: ContactMass,
    pub(crate) sliding: Sliding,
    pub(crate) rls: RlsConfig<T>,
    pub(crate) vision_filter_tau_s: Option<T>,
    pub(crate) internal: InternalControl<T>,
    pub(crate) position_error: PositionError,
    pub(crate) detection: ContactDetection<T>,
    pub(crate) object_frame: ObjectFrame,
}

impl<T: RealField + Copy> Config<T> {
    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }
    /// The gains.
    pub fn gains(&self) -> &Gains<T> {
        &self.gains
    }
    /// The arm bases.
    pub fn arm(&self) -> &DualArm<T> {
        &self.arm
    }
    /// The initial estimates.
    pub fn initial(&self) -> &InitialEstimates<T> {
        &self.initial
    }
    /// The projection bounds.
    pub fn bounds(&self) -> &ParamBounds<T> {
        &self.bounds
    }
    /// The input limits.
    pub fn limits(&self) -> &Limits<T> {
        &self.limits
    }
    /// Gravity, m/s².
    pub fn gravity(&self) -> T {
        self.gravity
    }
    /// The `R_t` mode.
    pub fn rt(&self) -> RtMode<T> {
        self.rt
    }
    /// The sliding-variable variant.
    pub fn sliding(&self) -> Sliding {
        self.sliding
    }
    /// The force feedforward choice.
    pub fn feedforward(&self) -> ForceFeedforward {
        self.feedforward
    }
    /// The contact-estimator mass source.
    pub fn contact_mass(&self) -> ContactMass {
        self.contact_mass
    }
    /// The RLS settings.
    pub fn rls(&self) -> &RlsConfig<T> {
        &self.rls
    }
    /// Time constant of the vision pose filter, s (`None`: poses used raw).
    pub fn vision_filter_tau_s(&self) -> Option<T> {
        self.vision_filter_tau_s
    }
    /// Which internal directions are controlled.
    pub fn internal(&self) -> InternalControl<T> {
        self.internal
    }
    /// Which part of the position error acts in contact.
    pub fn position_error(&self) -> PositionError {
        self.position_error
    }
    /// Contact detection and gating.
    pub fn detection(&self) -> ContactDetection<T> {
        self.detection
    }
    /// The object model's reference point.
    pub fn object_frame(&self) -> ObjectFrame {
        self.object_frame
    }
    /// Whether the wrist-wrench RLS runs: in AHPF always, in CHPF when something uses it.
    pub fn runs_rls(&self) -> bool {
        self.scheme == Scheme::Ahpf
            || self.contact_mass == ContactMass::Identified
            || self.object_frame == ObjectFrame::Identified
    }
}

/// Builds and validates a [`Config`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigBuilder<T: RealField + Copy> {
    /// The configuration being built; every field may be edited before [`Self::build`].
    pub config: Config<T>,
}

/// The plant values of the paper system (design note §1), from which the paper's
/// uncertainty set (0.8×) is formed.
pub mod paper_system {
    /// Link lengths of each arm, m.
    pub const LINK_LENGTHS_M: [f64; 3] = [0.400, 0.285, 0.220];
    /// Link masses of each arm, kg.
    pub const LINK_MASSES_KG: [f64; 3] = [2.0, 1.5, 1.0];
    /// Object mass, kg.
    pub const OBJECT_MASS_KG: f64 = 1.0;
    /// Object inertia about its COM, kg·m².
    pub const OBJECT_INERTIA_KGM2: f64 = 0.02;
    /// The paper's uncertainty: every estimate starts at this fraction of the true value.
    pub const INITIAL_FRACTION: f64 = 0.8;
    /// Tip→centroid of the three contact points at t = 0 (object frame), m: where eq. 19
    /// places the COM, and the RLS starting guess.
    pub const TIP_TO_CENTROID_M: [f64; 2] = [0.0, -0.199367];
    /// Distance between the grasp points, m.
    pub const GRASP_DISTANCE_M: f64 = 0.300;
    /// Distance from the grasp midpoint to the tip, m (|(−0.03, 0.21796) − (−0.03, −0.08109)|).
    pub const TIP_DISTANCE_M: f64 = 0.29905;
}

impl<T: RealField + Copy> ConfigBuilder<T> {
    /// The paper's system and gains (`Gains::paper()`), uncertainty set 0.8×, for `scheme`.
    pub fn paper(scheme: Scheme) -> Self {
        use paper_system as ps;
        let c = |v: f64| T::from_subset(&v);
        let frac = c(ps::INITIAL_FRACTION);
        let l = Vector3::new(
            c(ps::LINK_LENGTHS_M[0]),
            c(ps::LINK_LENGTHS_M[1]),
            c(ps::LINK_LENGTHS_M[2]),
        );
        let masses = Vector3::new(
            c(ps::LINK_MASSES_KG[0]),
            c(ps::LINK_MASSES_KG[1]),
            c(ps::LINK_MASSES_KG[2]),
        );
        let theta_k_true = Vector6::new(l.x, l.y, l.z, l.x, l.y, l.z);
        let theta_k = theta_k_true * frac;
        let theta_d_arm = arm_dynamics_parameters(&l, &masses) * frac;
        let theta_jod = object_parameters(
            &theta_k_true,
            c(ps::OBJECT_MASS_KG),
            c(ps::OBJECT_INERTIA_KGM2),
        ) * frac;
        let vartheta = lumped_lengths(&theta_k);
        let initial = InitialEstimates {
            theta_k,
            theta_d: [theta_d_arm, theta_d_arm],
            theta_jod,
            theta_ft: vartheta,
            theta_fi: vartheta,
            com_f_hat: [Vector2::zeros(); 3],
            inertial: InertialEstimate {
                mass_kg: c(ps::OBJECT_MASS_KG) * frac,
                tip_to_com_obj: Vector2::new(
                    c(ps::TIP_TO_CENTROID_M[0]),
                    c(ps::TIP_TO_CENTROID_M[1]),
                ),
                inertia_kgm2: c(ps::OBJECT_INERTIA_KGM2) * frac,
            },
        };
        let mut theta_ft_b = Bounds::around(&vartheta, c(0.5), c(2.0));
        let mut theta_fi_b = theta_ft_b;
        for b in [&mut theta_ft_b, &mut theta_fi_b] {
            if let (Some(lo), Some(hi)) = (b.lo.get_mut(0), b.hi.get_mut(0)) {
                *lo = T::one();
                *hi = T::one();
            }
        }
        let bounds = ParamBounds {
            theta_k: Bounds::around(&theta_k, c(0.5), c(2.0)),
            theta_d: [Bounds::around(&theta_d_arm, c(0.25), c(4.0)); 2],
            theta_jod: Bounds::around(&theta_jod, c(0.25), c(4.0)),
            theta_ft: theta_ft_b,
            theta_fi: theta_fi_b,
            mass_kg: (
                initial.inertial.mass_kg * c(0.25),
                initial.inertial.mass_kg * c(4.0),
            ),
            max_tip_to_com_m: c(1.0),
        };
        let two_pi = c(2.0 * core::f64::consts::PI);
        let limits = Limits {
            dt_max_s: c(0.01),
            joint_lo: Vector6::repeat(-two_pi),
            joint_hi: Vector6::repeat(two_pi),
            tau_max: Vector6::repeat(c(100.0)),
            max_joint_rate_rad_s: c(20.0),
            max_vision_speed_m_s: c(5.0),
            max_vision_rate_rad_s: c(20.0),
            max_wrist_force_n: c(500.0),
            max_wrist_torque_nm: c(100.0),
            min_grasp_distance_m: c(0.01),
            grasp_distance_m: Some((c(ps::GRASP_DISTANCE_M), c(0.02))),
            tip_distance_m: Some((c(ps::TIP_DISTANCE_M), c(0.02))),
            contact_threshold_n: c(1.0),
            approach_speed_m_s: c(0.005),
            contact_integral_leak_per_s: c(10.0),
            max_force_integral_ns: c(20.0),
        };
        let contact_mass = match scheme {
            Scheme::Ahpf => ContactMass::Identified,
            Scheme::Chpf => ContactMass::Fixed,
        };
        Self {
            config: Config {
                scheme,
                gains: Gains::paper(),
                arm: DualArm::paper(),
                gravity: c(crate::GRAVITY_M_PER_S2),
                initial,
                bounds,
                limits,
                rt: RtMode::Identity,
                feedforward: ForceFeedforward::Measured,
                contact_mass,
                sliding: Sliding::Paper,
                rls: RlsConfig::standard(),
                vision_filter_tau_s: Some(c(0.02)),
                internal: InternalControl::Squeeze,
                position_error: PositionError::Full,
                detection: ContactDetection::ForceThreshold,
                object_frame: ObjectFrame::Eq19,
            },
        }
    }

    /// The paper's system with the options and gains of `preset`, for `scheme`.
    ///
    /// For [`Preset::FullWrench`] CHPF is the fair comparison: the same detection, gating,
    /// identified mass and COM, only the paper's adaptation (eqs. 19, 45–49) frozen.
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
                .object_frame(ObjectFrame::Identified)
                .contact_mass(ContactMass::Identified)
                .rls(RlsConfig::tared_by_maneuver()),
        }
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
    /// Sets the `R_t` mode.
    pub fn rt(mut self, rt: RtMode<T>) -> Self {
        self.config.rt = rt;
        self
    }
    /// Sets the force feedforward choice.
    pub fn feedforward(mut self, f: ForceFeedforward) -> Self {
        self.config.feedforward = f;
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
        let non_negative: [(&'static str, T); 13] = [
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
        if let RtMode::Orthogonal {
            delta,
            max_angle_rad,
        } = cfg.rt
        {
            if !(delta.is_finite() && delta > T::zero()) {
                return Err(ConfigError::NotPositive("rt.delta"));
            }
            if !(max_angle_rad.is_finite()
                && max_angle_rad > T::zero()
                && max_angle_rad <= T::frac_pi_2())
            {
                return Err(ConfigError::OutOfRange("rt.max_angle_rad"));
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
