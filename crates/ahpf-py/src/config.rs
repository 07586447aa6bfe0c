//! Controller configuration from Python options: scheme, gains, `R_t`, sliding variable,
//! feedforward, contact mass, limits.

use ahpf_core::config::{ContactMass, ForceFeedforward, Limits, RtMode, Sliding};
use ahpf_core::{Config, ConfigBuilder, Gains, Scheme};
use ahpf_sim::runner::default_controller_config;
use ahpf_sim::{ControllerKind, GainSet};
use nalgebra::Vector6;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args;

/// The gain names accepted in a `gains` dict, in the order of [`Gains`].
pub const GAIN_KEYS: [&str; 17] = [
    "k_p",
    "alpha",
    "gamma",
    "gamma_t",
    "k",
    "beta",
    "kappa",
    "l_k",
    "l_d",
    "l_ft",
    "l_fi",
    "l_jod",
    "sigma",
    "damping_lambda_max",
    "damping_epsilon",
    "com_phi",
    "com_nu",
];

fn gain_mut<'a>(g: &'a mut Gains<f64>, key: &str) -> Option<&'a mut f64> {
    Some(match key {
        "k_p" => &mut g.k_p,
        "alpha" => &mut g.alpha,
        "gamma" => &mut g.gamma,
        "gamma_t" => &mut g.gamma_t,
        "k" => &mut g.k,
        "beta" => &mut g.beta,
        "kappa" => &mut g.kappa,
        "l_k" => &mut g.l_k,
        "l_d" => &mut g.l_d,
        "l_ft" => &mut g.l_ft,
        "l_fi" => &mut g.l_fi,
        "l_jod" => &mut g.l_jod,
        "sigma" => &mut g.sigma,
        "damping_lambda_max" => &mut g.damping.lambda_max,
        "damping_epsilon" => &mut g.damping.epsilon,
        "com_phi" => &mut g.com.phi,
        "com_nu" => &mut g.com.nu,
        _ => return None,
    })
}

/// The gains as `(name, value)` pairs.
pub fn gains_items(g: &Gains<f64>) -> Vec<(&'static str, f64)> {
    let mut g = *g;
    GAIN_KEYS
        .iter()
        .map(|k| (*k, gain_mut(&mut g, k).map_or(f64::NAN, |v| *v)))
        .collect()
}

/// What the Python options asked for, resolved.
#[derive(Clone, Debug)]
pub struct ConfigSpec {
    /// The gain preset the configuration starts from.
    pub preset: GainSet,
    /// Gains changed from the preset's, by name.
    pub overrides: Vec<(String, f64)>,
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

/// The names of the gain presets (`paper`, `tuned`, …), as `ahpf-sim --gains` takes them.
pub fn preset_names() -> Vec<&'static str> {
    GainSet::ALL.iter().map(|g| g.name()).collect()
}

fn preset(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<GainSet> {
    let names = preset_names();
    let s = args::choice(obj, name, &names)?;
    GainSet::parse(&s).ok_or_else(|| PyValueError::new_err(format!("argument `{name}`: `{s}`")))
}

/// Parses the `gains` option: a preset name or a dict of overrides (with an optional
/// `"preset"` key, default `default_preset`).
fn parse_gains(
    obj: Option<&Bound<'_, PyAny>>,
    default_preset: GainSet,
) -> PyResult<(GainSet, Vec<(String, f64)>)> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok((default_preset, Vec::new()));
    };
    if obj.cast::<PyDict>().is_err() {
        return Ok((preset(obj, "gains")?, Vec::new()));
    }
    let d = args::dict(obj, "gains")?;
    let mut allowed: Vec<&str> = GAIN_KEYS.to_vec();
    allowed.push("preset");
    let items = args::entries(&d, "gains", &allowed)?;
    let mut base = default_preset;
    let mut overrides = Vec::new();
    for (k, v) in &items {
        if k == "preset" {
            base = preset(v, "gains['preset']")?;
        } else {
            overrides.push((k.clone(), args::real(v, &format!("gains['{k}']"))?));
        }
    }
    Ok((base, overrides))
}

fn parse_rt(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<RtMode<f64>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let (mut delta, mut max_angle) = (0.05, 0.5);
    if obj.cast::<PyDict>().is_ok() {
        let d = args::dict(obj, "rt")?;
        let mut mode = "orthogonal".to_string();
        for (k, v) in args::entries(&d, "rt", &["mode", "delta", "max_angle_rad"])? {
            match k.as_str() {
                "mode" => mode = args::choice(&v, "rt['mode']", &["identity", "orthogonal"])?,
                "delta" => delta = args::real(&v, "rt['delta']")?,
                _ => max_angle = args::real(&v, "rt['max_angle_rad']")?,
            }
        }
        return Ok(Some(if mode == "identity" {
            RtMode::Identity
        } else {
            RtMode::Orthogonal {
                delta,
                max_angle_rad: max_angle,
            }
        }));
    }
    Ok(Some(
        match args::choice(obj, "rt", &["identity", "orthogonal"])?.as_str() {
            "identity" => RtMode::Identity,
            _ => RtMode::Orthogonal {
                delta,
                max_angle_rad: max_angle,
            },
        },
    ))
}

fn parse_limits(obj: &Bound<'_, PyAny>, lim: &mut Limits<f64>) -> PyResult<()> {
    const KEYS: [&str; 16] = [
        "dt_max_s",
        "joint_lo",
        "joint_hi",
        "tau_max",
        "max_wrist_force_n",
        "max_wrist_torque_nm",
        "min_grasp_distance_m",
        "grasp_distance_m",
        "tip_distance_m",
        "contact_threshold_n",
        "approach_speed_m_s",
        "max_joint_rate_rad_s",
        "max_vision_speed_m_s",
        "max_vision_rate_rad_s",
        "contact_integral_leak_per_s",
        "max_force_integral_ns",
    ];
    let d = args::dict(obj, "limits")?;
    for (k, v) in args::entries(&d, "limits", &KEYS)? {
        let name = format!("limits['{k}']");
        match k.as_str() {
            "joint_lo" => lim.joint_lo = Vector6::from(args::six_or_scalar(&v, &name)?),
            "joint_hi" => lim.joint_hi = Vector6::from(args::six_or_scalar(&v, &name)?),
            "tau_max" => lim.tau_max = Vector6::from(args::six_or_scalar(&v, &name)?),
            "grasp_distance_m" | "tip_distance_m" => {
                let val = if v.is_none() {
                    None
                } else {
                    let [d, tol] = args::floats_opt::<2>(&v, &name, &[2], false)?;
                    Some((d, tol))
                };
                if k == "grasp_distance_m" {
                    lim.grasp_distance_m = val;
                } else {
                    lim.tip_distance_m = val;
                }
            }
            _ => {
                let x = args::real(&v, &name)?;
                let slot = match k.as_str() {
                    "dt_max_s" => &mut lim.dt_max_s,
                    "max_wrist_force_n" => &mut lim.max_wrist_force_n,
                    "max_wrist_torque_nm" => &mut lim.max_wrist_torque_nm,
                    "min_grasp_distance_m" => &mut lim.min_grasp_distance_m,
                    "contact_threshold_n" => &mut lim.contact_threshold_n,
                    "approach_speed_m_s" => &mut lim.approach_speed_m_s,
                    "max_joint_rate_rad_s" => &mut lim.max_joint_rate_rad_s,
                    "max_vision_speed_m_s" => &mut lim.max_vision_speed_m_s,
                    "max_vision_rate_rad_s" => &mut lim.max_vision_rate_rad_s,
                    "contact_integral_leak_per_s" => &mut lim.contact_integral_leak_per_s,
                    _ => &mut lim.max_force_integral_ns,
                };
                *slot = x;
            }
        }
    }
    Ok(())
}

/// The limits as `(name, value)` pairs for Python (vectors as lists).
pub fn limits_items(l: &Limits<f64>) -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("dt_max_s", vec![l.dt_max_s]),
        ("joint_lo", l.joint_lo.iter().copied().collect()),
        ("joint_hi", l.joint_hi.iter().copied().collect()),
        ("tau_max", l.tau_max.iter().copied().collect()),
        ("max_wrist_force_n", vec![l.max_wrist_force_n]),
        ("max_wrist_torque_nm", vec![l.max_wrist_torque_nm]),
        ("min_grasp_distance_m", vec![l.min_grasp_distance_m]),
        (
            "grasp_distance_m",
            l.grasp_distance_m
                .map_or_else(Vec::new, |(d, t)| vec![d, t]),
        ),
        (
            "tip_distance_m",
            l.tip_distance_m.map_or_else(Vec::new, |(d, t)| vec![d, t]),
        ),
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

/// The controller options shared by `Controller` and `Simulation`.
#[derive(Default)]
pub struct ConfigArgs<'a, 'py> {
    /// `"paper"`, `"tuned"` or a dict.
    pub gains: Option<&'a Bound<'py, PyAny>>,
    /// `"identity"`, `"orthogonal"` or a dict.
    pub rt: Option<&'a Bound<'py, PyAny>>,
    /// `"paper"` or `"chain_projected"`.
    pub sliding: Option<&'a Bound<'py, PyAny>>,
    /// `"measured"` or `"desired"`.
    pub feedforward: Option<&'a Bound<'py, PyAny>>,
    /// `"identified"`, `"adaptive"` or `"fixed"`.
    pub contact_mass: Option<&'a Bound<'py, PyAny>>,
    /// A dict of limit overrides.
    pub limits: Option<&'a Bound<'py, PyAny>>,
    /// Time constant of the vision low-pass filter, s, or `False` for none.
    pub vision_filter: Option<&'a Bound<'py, PyAny>>,
}

fn some<'a, 'py>(o: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    o.filter(|o| !o.is_none())
}

/// Builds and validates the configuration of `scheme` from the options, starting from the
/// simulator's configuration for the gain preset (exactly what `ahpf-sim --gains` uses).
pub fn build(
    scheme: Scheme,
    a: &ConfigArgs<'_, '_>,
    default_preset: GainSet,
) -> PyResult<ConfigSpec> {
    let (preset, overrides) = parse_gains(a.gains, default_preset)?;
    let kind = match scheme {
        Scheme::Ahpf => ControllerKind::Ahpf,
        Scheme::Chpf => ControllerKind::Chpf,
    };
    let base = default_controller_config(kind, preset)
        .map_err(|e| PyValueError::new_err(format!("invalid controller configuration: {e}")))?;
    let mut b = ConfigBuilder { config: base };
    if !overrides.is_empty() {
        let mut g = *b.config.gains();
        for (k, v) in &overrides {
            if let Some(slot) = gain_mut(&mut g, k) {
                *slot = *v;
            }
        }
        b = b.gains(g);
    }
    if let Some(rt) = parse_rt(a.rt)? {
        b = b.rt(rt);
    }
    if let Some(s) = some(a.sliding) {
        b = b.sliding(
            match args::choice(s, "sliding", &["paper", "chain_projected"])?.as_str() {
                "paper" => Sliding::Paper,
                _ => Sliding::ChainProjected,
            },
        );
    }
    if let Some(f) = some(a.feedforward) {
        b = b.feedforward(
            match args::choice(f, "feedforward", &["measured", "desired"])?.as_str() {
                "measured" => ForceFeedforward::Measured,
                _ => ForceFeedforward::Desired,
            },
        );
    }
    if let Some(m) = some(a.contact_mass) {
        b = b.contact_mass(
            match args::choice(m, "contact_mass", &["identified", "adaptive", "fixed"])?.as_str() {
                "identified" => ContactMass::Identified,
                "adaptive" => ContactMass::Adaptive,
                _ => ContactMass::Fixed,
            },
        );
    }
    if let Some(v) = some(a.vision_filter) {
        let tau = if v.is_instance_of::<pyo3::types::PyBool>() {
            if args::boolean(v, "vision_filter")? {
                return Err(PyValueError::new_err(
                    "argument `vision_filter`: give a time constant in s, or False for none",
                ));
            }
            None
        } else {
            Some(args::real(v, "vision_filter")?)
        };
        b = b.vision_filter(tau);
    }
    if let Some(l) = some(a.limits) {
        let mut lim = *b.config.limits();
        parse_limits(l, &mut lim)?;
        b = b.limits(lim);
    }
    let config = b
        .build()
        .map_err(|e| PyValueError::new_err(format!("invalid controller configuration: {e}")))?;
    Ok(ConfigSpec {
        preset,
        overrides,
        config,
    })
}

/// Parses `"ahpf"`/`"chpf"`.
pub fn scheme(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Scheme> {
    Ok(match args::choice(obj, name, &["ahpf", "chpf"])?.as_str() {
        "ahpf" => Scheme::Ahpf,
        _ => Scheme::Chpf,
    })
}
