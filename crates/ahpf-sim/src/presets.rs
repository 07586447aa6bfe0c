//! Which controller and which of the core's presets a run uses, by the names the command
//! line, the bindings and the MCAP run info spell.

use ahpf_core::config::{ConfigBuilder, Preset};
use ahpf_core::{Config, Scheme};

/// Which controller closes the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ControllerKind {
    /// The adaptive law.
    Ahpf,
    /// The non-adaptive comparison.
    Chpf,
}

impl ControllerKind {
    /// `"ahpf"` or `"chpf"`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Ahpf => "ahpf",
            ControllerKind::Chpf => "chpf",
        }
    }

    /// Parses `ahpf`/`chpf` (any case).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "ahpf" => Some(ControllerKind::Ahpf),
            "chpf" => Some(ControllerKind::Chpf),
            _ => None,
        }
    }

    /// The core scheme.
    pub fn scheme(self) -> Scheme {
        match self {
            ControllerKind::Ahpf => Scheme::Ahpf,
            ControllerKind::Chpf => Scheme::Chpf,
        }
    }
}

/// Which gain set the default controller configuration uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum GainSet {
    /// The paper's gains (§5).
    Paper,
    /// The paper's gains with faster integral force action (see [`ahpf_core::Gains::tuned`]).
    Tuned,
    /// The paper's gains made consistent at the contact equilibrium ([`ahpf_core::Gains::consistent`]) and
    /// the sliding variable projected onto the chain's motion space
    /// ([`ahpf_core::config::Sliding::ChainProjected`]).
    Consistent,
    /// Every internal direction controlled, the contact law with a consistent equilibrium,
    /// gated force terms, the identified COM ([`Preset::FullWrench`]).
    FullWrench,
}

impl Default for GainSet {
    /// The default law: [`GainSet::FullWrench`]. The paper's law stays one flag away
    /// (`--gains paper`) and is reported beside it.
    fn default() -> Self {
        GainSet::FullWrench
    }
}

impl GainSet {
    /// `"paper"`, `"tuned"`, `"consistent"`.
    pub fn name(self) -> &'static str {
        match self {
            GainSet::Paper => "paper",
            GainSet::Tuned => "tuned",
            GainSet::Consistent => "consistent",
            GainSet::FullWrench => "full-wrench",
        }
    }

    /// Parses the names above (any case).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "paper" => Some(GainSet::Paper),
            "tuned" => Some(GainSet::Tuned),
            "consistent" => Some(GainSet::Consistent),
            "full-wrench" | "full_wrench" | "fullwrench" => Some(GainSet::FullWrench),
            _ => None,
        }
    }

    /// All presets.
    pub const ALL: [GainSet; 4] = [
        GainSet::Paper,
        GainSet::Tuned,
        GainSet::Consistent,
        GainSet::FullWrench,
    ];

    /// The core preset this names.
    pub fn preset(self) -> Preset {
        match self {
            GainSet::Paper => Preset::Paper,
            GainSet::Tuned => Preset::Tuned,
            GainSet::Consistent => Preset::Consistent,
            GainSet::FullWrench => Preset::FullWrench,
        }
    }
}

/// The controller configuration the scenarios use by default: the core preset, and for a
/// preset whose RLS runs the tare maneuver ([`ahpf_core::estimators::RlsConfig::tare`]) the
/// simulator's wrench timing: its F/T reading is the mean over the last integration substep,
/// i.e. delayed by half a substep against the vision twist
/// ([`ahpf_core::estimators::RlsConfig::wrench_delay_s`], here for the default plant's
/// substeps). The paper preset is left exactly as the core builds it.
pub fn default_controller_config(
    kind: ControllerKind,
    gains: GainSet,
) -> Result<Config<f64>, ahpf_core::ConfigError> {
    let config = ConfigBuilder::preset(gains.preset(), kind.scheme()).build()?;
    if config.rls().tare.is_none() {
        return Ok(config);
    }
    let plant = crate::plant::PlantConfig::default();
    let rls = ahpf_core::estimators::RlsConfig {
        wrench_delay_s: plant.dt_s / (2.0 * plant.substeps as f64),
        ..*config.rls()
    };
    ConfigBuilder::preset(gains.preset(), kind.scheme())
        .rls(rls)
        .build()
}
