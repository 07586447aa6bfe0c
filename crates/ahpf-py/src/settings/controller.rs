//! The controller options shared by `Controller(...)` and `Simulation(...)`: gain preset and
//! overrides, sliding variable, contact mass, input limits, vision
//! filter. Each maps onto `ahpf_core::ConfigBuilder`; the builder validates.

use ahpf_core::config::{ContactMass, Limits, Sliding};
use ahpf_core::{Config, ConfigBuilder, Gains};
use ahpf_sim::runner::default_controller_config;
use ahpf_sim::{Preset, Scheme};
use nalgebra::Vector6;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Deserialize;

use super::values::{NameOr, Real, SecondsOrFalse, SixOrScalar, Vector, choice, explicit_none};

choice!(
    /// `"ahpf"` (adaptive) or `"chpf"` (every adaptation frozen).
    SchemeName { Ahpf = "ahpf", Chpf = "chpf" }
);

impl SchemeName {
    /// The simulator's controller kind.
    pub fn kind(self) -> Scheme {
        match self {
            SchemeName::Ahpf => Scheme::Ahpf,
            SchemeName::Chpf => Scheme::Chpf,
        }
    }
}

/// A gain preset by name (`Preset::ALL`: `paper`, `tuned`, `consistent`, `full-wrench`), as
/// `ahpf-sim --gains` takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PresetName(pub Preset);

impl<'de> Deserialize<'de> for PresetName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Preset::parse(&s.to_ascii_lowercase())
            .map(PresetName)
            .ok_or_else(|| {
                serde::de::Error::custom(format_args!(
                    "unknown gain preset `{s}`, expected one of: {}",
                    preset_names().join(", ")
                ))
            })
    }
}

/// The names of the gain presets, in `Preset::ALL` order.
pub fn preset_names() -> Vec<&'static str> {
    Preset::ALL.iter().map(|g| g.name()).collect()
}

/// One list of the gains: the dict of overrides, applying it, reading gains back and the
/// key names all come from it. Field `name => path in Gains`.
macro_rules! gains_dict {
    ($($key:ident => $($path:ident).+ : $doc:literal),+ $(,)?) => {
        /// A dict of gain overrides, with an optional base `preset`. Every gain is a real
        /// number in the units of `ahpf_core::Gains` (the builder validates the values).
        #[derive(Clone, Debug, Default, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct GainsDict {
            /// The preset the overrides apply to (default: the simulator's default, `full-wrench`).
            pub preset: Option<PresetName>,
            $(#[doc = $doc] pub $key: Option<Real>,)+
        }

        impl GainsDict {
            /// The overrides given, by name, in the order of [`GAIN_KEYS`].
            pub fn overrides(&self) -> Vec<(&'static str, f64)> {
                let mut v = Vec::new();
                $(if let Some(Real(x)) = self.$key { v.push((stringify!($key), x)); })+
                v
            }

            fn apply(&self, g: &mut Gains<f64>) {
                $(if let Some(Real(x)) = self.$key { g.$($path).+ = x; })+
            }
        }

        /// The gain names accepted in a `gains` dict, in the order of `ahpf_core::Gains`.
        pub const GAIN_KEYS: &[&str] = &[$(stringify!($key)),+];

        /// The gains as `(name, value)` pairs.
        pub fn gains_items(g: &Gains<f64>) -> Vec<(&'static str, f64)> {
            vec![$((stringify!($key), g.$($path).+)),+]
        }
    };
}

gains_dict! {
    k_p => k_p: "`K_p` (scalar × I₆), N·m·s/rad (paper: 20).",
    alpha => alpha: "`α`, 1/s (paper: 20).",
    gamma => gamma: "`γ`, 1/s: internal-force error weight in eq. 44 (paper: 15).",
    gamma_t => gamma_t: "`γ` of the contact-force error in eq. 44, 1/s (paper: 15).",
    k => k: "`K` (scalar × I₃), N·s/m (paper: 30).",
    beta => beta: "`β`, m/(N·s²): contact-force integral, eq. 25 (paper: 0.001).",
    kappa => kappa: "`κ`, m/(N·s²): internal-force integral, eq. 26 (paper: 0.0001).",
    l_k => l_k: "`L_k`, kinematic adaptation (paper: 0.2).",
    l_d => l_d: "`L_d`, arm dynamics adaptation (paper: 3).",
    l_ft => l_ft: "`L_ft`, contact-force regressor adaptation (paper: 0.5).",
    l_fi => l_fi: "`L_fI`, internal-force regressor adaptation (paper: 1.2).",
    l_jod => l_jod: "`L_Jod`, object dynamics adaptation (paper: 10).",
    sigma => sigma: "Leakage of every adaptive estimate, 1/s (paper: 0).",
    sigma_jod => sigma_jod: "Leakage of `θ̂_Jod` towards the RLS-identified payload, 1/s (paper: 0).",
    sigma_d => sigma_d: "Leakage of `θ̂_d` towards the joint-torque fit's arm parameters, 1/s (paper: 0).",
    damping_lambda_max => damping.lambda_max: "Damped pseudoinverse λ_max, eq. 27 (paper: 0.1).",
    damping_epsilon => damping.epsilon: "Damped pseudoinverse ε, eq. 27 (paper: 0.05).",
    com_phi => com.phi: "COM estimator φ, eq. 19 (paper: 1000).",
    com_nu => com.nu: "COM estimator ν, eq. 19 (paper: 5).",
}

choice!(
    /// The sliding variable.
    SlidingName { Paper = "paper", ChainProjected = "chain_projected" }
);
choice!(
    /// The object mass of the contact-force estimator.
    ContactMassName { Identified = "identified", Adaptive = "adaptive", Fixed = "fixed" }
);

/// Overrides of the controller's input limits (`ahpf_core::config::Limits`, same names
/// and units).
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsDict {
    /// Largest accepted `dt`, s (typical 0.01).
    pub dt_max_s: Option<Real>,
    /// Lower joint limits, rad: a 6-vector or one number for all.
    pub joint_lo: Option<SixOrScalar>,
    /// Upper joint limits, rad.
    pub joint_hi: Option<SixOrScalar>,
    /// Torque saturation, N·m (typical 100).
    pub tau_max: Option<SixOrScalar>,
    /// Largest wrist force, N.
    pub max_wrist_force_n: Option<Real>,
    /// Largest wrist torque, N·m.
    pub max_wrist_torque_nm: Option<Real>,
    /// Smallest grasp distance, m.
    pub min_grasp_distance_m: Option<Real>,
    /// Expected grasp distance and tolerance `(d, tol)`, m, or None for no check.
    #[serde(default, deserialize_with = "explicit_none")]
    pub grasp_distance_m: Option<Option<Vector<2>>>,
    /// Expected grasp-midpoint-to-tip distance and tolerance, m, or None.
    #[serde(default, deserialize_with = "explicit_none")]
    pub tip_distance_m: Option<Option<Vector<2>>>,
    /// Contact detection threshold, N.
    pub contact_threshold_n: Option<Real>,
    /// Approach speed before contact, m/s.
    pub approach_speed_m_s: Option<Real>,
    /// Largest joint rate, rad/s.
    pub max_joint_rate_rad_s: Option<Real>,
    /// Largest vision speed, m/s.
    pub max_vision_speed_m_s: Option<Real>,
    /// Largest vision angular rate, rad/s.
    pub max_vision_rate_rad_s: Option<Real>,
    /// Leak of the contact integral, 1/s.
    pub contact_integral_leak_per_s: Option<Real>,
    /// Cap of the force integrals, N·s.
    pub max_force_integral_ns: Option<Real>,
}

impl LimitsDict {
    fn apply(&self, l: &mut Limits<f64>) {
        let set = |slot: &mut f64, v: Option<Real>| {
            if let Some(Real(x)) = v {
                *slot = x;
            }
        };
        set(&mut l.dt_max_s, self.dt_max_s);
        set(&mut l.max_wrist_force_n, self.max_wrist_force_n);
        set(&mut l.max_wrist_torque_nm, self.max_wrist_torque_nm);
        set(&mut l.min_grasp_distance_m, self.min_grasp_distance_m);
        set(&mut l.contact_threshold_n, self.contact_threshold_n);
        set(&mut l.approach_speed_m_s, self.approach_speed_m_s);
        set(&mut l.max_joint_rate_rad_s, self.max_joint_rate_rad_s);
        set(&mut l.max_vision_speed_m_s, self.max_vision_speed_m_s);
        set(&mut l.max_vision_rate_rad_s, self.max_vision_rate_rad_s);
        set(
            &mut l.contact_integral_leak_per_s,
            self.contact_integral_leak_per_s,
        );
        set(&mut l.max_force_integral_ns, self.max_force_integral_ns);
        for (slot, v) in [
            (&mut l.joint_lo, self.joint_lo),
            (&mut l.joint_hi, self.joint_hi),
            (&mut l.tau_max, self.tau_max),
        ] {
            if let Some(SixOrScalar(a)) = v {
                *slot = Vector6::from(a);
            }
        }
        for (slot, v) in [
            (&mut l.grasp_distance_m, self.grasp_distance_m),
            (&mut l.tip_distance_m, self.tip_distance_m),
        ] {
            if let Some(v) = v {
                *slot = v.map(|Vector([d, tol])| (d, tol));
            }
        }
    }
}

/// The limits as `(name, value)` pairs for Python (vectors as lists; an unset distance
/// check as an empty list).
pub fn limits_items(l: &Limits<f64>) -> Vec<(&'static str, Vec<f64>)> {
    let pair = |p: Option<(f64, f64)>| p.map_or_else(Vec::new, |(d, t)| vec![d, t]);
    vec![
        ("dt_max_s", vec![l.dt_max_s]),
        ("joint_lo", l.joint_lo.iter().copied().collect()),
        ("joint_hi", l.joint_hi.iter().copied().collect()),
        ("tau_max", l.tau_max.iter().copied().collect()),
        ("max_wrist_force_n", vec![l.max_wrist_force_n]),
        ("max_wrist_torque_nm", vec![l.max_wrist_torque_nm]),
        ("min_grasp_distance_m", vec![l.min_grasp_distance_m]),
        ("grasp_distance_m", pair(l.grasp_distance_m)),
        ("tip_distance_m", pair(l.tip_distance_m)),
        ("contact_threshold_n", vec![l.contact_threshold_n]),
        ("approach_speed_m_s", vec![l.approach_speed_m_s]),
        ("max_joint_rate_rad_s", vec![l.max_joint_rate_rad_s]),
        ("max_vision_speed_m_s", vec![l.max_vision_speed_m_s]),
        ("max_vision_rate_rad_s", vec![l.max_vision_rate_rad_s]),
        (
            "contact_integral_leak_per_s",
            vec![l.contact_integral_leak_per_s],
        ),
        ("max_force_integral_ns", vec![l.max_force_integral_ns]),
    ]
}

/// The controller options of `Controller(scheme, **options)`.
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSettings {
    /// `"ahpf"` (default) or `"chpf"`.
    pub scheme: Option<SchemeName>,
    /// A preset name or a dict of overrides (default: the simulator's default preset,
    /// `full-wrench`; `paper` is the paper's law).
    pub gains: Option<NameOr<PresetName, GainsDict>>,
    /// `"paper"` or `"chain_projected"` (default: the preset's).
    pub sliding: Option<SlidingName>,
    /// `"identified"`, `"adaptive"` or `"fixed"` (default: the preset's).
    pub contact_mass: Option<ContactMassName>,
    /// Input-limit overrides.
    pub limits: Option<LimitsDict>,
    /// Vision low-pass time constant, s (typical 0.005), or `False` for none.
    pub vision_filter: Option<SecondsOrFalse>,
}

/// What the options asked for, resolved and validated.
#[derive(Clone, Debug)]
pub struct ConfigSpec {
    /// The gain preset the configuration starts from.
    pub preset: Preset,
    /// Gains changed from the preset's, by name.
    pub overrides: Vec<(&'static str, f64)>,
    /// The validated configuration.
    pub config: Config<f64>,
}

impl ConfigSpec {
    /// The preset's name, or `custom` when gains were overridden.
    pub fn gains_name(&self) -> String {
        if self.overrides.is_empty() {
            self.preset.name().to_string()
        } else {
            "custom".to_string()
        }
    }
}

impl ControllerSettings {
    /// The configuration: the simulator's configuration of the preset (exactly what
    /// `ahpf-sim --gains` uses), then every override, validated by the core's builder.
    pub fn build(&self) -> PyResult<ConfigSpec> {
        let scheme = self.scheme.unwrap_or(SchemeName::Ahpf);
        let (preset, dict) = match &self.gains {
            None => (Preset::default(), None),
            Some(NameOr::Name(p)) => (p.0, None),
            Some(NameOr::Dict(d)) => (d.preset.map_or_else(Preset::default, |p| p.0), Some(d)),
        };
        let invalid = |e: &dyn std::fmt::Display| {
            PyValueError::new_err(format!("invalid controller configuration: {e}"))
        };
        let base = default_controller_config(scheme.kind(), preset).map_err(|e| invalid(&e))?;
        let mut b = ConfigBuilder { config: base };
        let overrides = dict.map(GainsDict::overrides).unwrap_or_default();
        if let Some(d) = dict.filter(|_| !overrides.is_empty()) {
            let mut g = *b.config.gains();
            d.apply(&mut g);
            b = b.gains(g);
        }
        if let Some(s) = self.sliding {
            b = b.sliding(match s {
                SlidingName::Paper => Sliding::Paper,
                SlidingName::ChainProjected => Sliding::ChainProjected,
            });
        }
        if let Some(m) = self.contact_mass {
            b = b.contact_mass(match m {
                ContactMassName::Identified => ContactMass::Identified,
                ContactMassName::Adaptive => ContactMass::Adaptive,
                ContactMassName::Fixed => ContactMass::Fixed,
            });
        }
        if let Some(SecondsOrFalse(tau)) = self.vision_filter {
            b = b.vision_filter(tau);
        }
        if let Some(l) = &self.limits {
            let mut lim = *b.config.limits();
            l.apply(&mut lim);
            b = b.limits(lim);
        }
        let config = b.build().map_err(|e| invalid(&e))?;
        Ok(ConfigSpec {
            preset,
            overrides,
            config,
        })
    }
}
