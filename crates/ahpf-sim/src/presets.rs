//! Which controller ([`Scheme`]) and which of the core's presets ([`Preset`]) a run uses: the
//! core's own types (their names are what the command line, the bindings and the MCAP run
//! info spell: [`Scheme::name`], [`Preset::name`]).

use ahpf_core::Config;
pub use ahpf_core::Scheme;
use ahpf_core::config::ConfigBuilder;

use crate::plant::PlantConfig;
pub use ahpf_core::config::Preset;

/// The controller configuration the scenarios use by default: the core preset, with the
/// wrench timing of the default plant ([`WrenchTiming::HalfSubstep`] applied to
/// [`PlantConfig::default`]). The paper preset is left exactly as the core builds it.
pub fn default_controller_config(
    scheme: Scheme,
    preset: Preset,
) -> Result<Config<f64>, ahpf_core::ConfigError> {
    let config = ConfigBuilder::preset(preset, scheme).build()?;
    WrenchTiming::default().apply(config, &PlantConfig::default())
}

/// How a run sets the controller's wrist-wrench timing
/// ([`ahpf_core::estimators::RlsConfig::wrench_delay_s`]) against the plant it runs on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrenchTiming {
    /// The simulator's: its F/T reading is the mean over the last integration substep, i.e.
    /// delayed by half a substep (`dt_s / (2 substeps)`) against the vision twist. Set for a
    /// configuration whose RLS runs the tare maneuver
    /// ([`ahpf_core::estimators::RlsConfig::tare`]), from the plant the run actually uses, so
    /// that changing the layout or the substeps keeps it right; other configurations are left
    /// as they are.
    ///
    /// Exact at one substep (the default), where the reading is the momentum change over the
    /// same period the RLS's velocity difference spans: the default law's S1 mass comes out
    /// 4.6e-6 % off (layout A; C 2.1e-6 %), against 0.033 % uncompensated. With more substeps
    /// it is only a model: measured S1 mass errors for δ = 0 / h/4 / h/2 / dt/2 are, layout C at
    /// 2 substeps, 3.4e-4 / 1.7e-5 / 3.1e-4 / 9.5e-4 %, at 4 substeps 7.8e-3 / 3.9e-3 (h/2) /
    /// 1.3e-4 (h) / 8.1e-3 %; layout A at 2 and 4 substeps is closest at dt/2 (7e-5 and
    /// 4e-5 %), with h/2 leaving 0.017 and 0.025 %: its last-substep wrench does not act as
    /// the mean over that substep. Every figure is far below the 2 % the sweep's bars allow.
    #[default]
    HalfSubstep,
    /// The configuration's own value, whatever the plant (e.g. 0 to measure what the
    /// compensation buys).
    AsConfigured,
}

impl WrenchTiming {
    /// `config` with this timing for `plant`.
    pub fn apply(
        self,
        config: Config<f64>,
        plant: &PlantConfig,
    ) -> Result<Config<f64>, ahpf_core::ConfigError> {
        if self == WrenchTiming::AsConfigured || config.rls().tare.is_none() {
            return Ok(config);
        }
        let rls = ahpf_core::estimators::RlsConfig {
            wrench_delay_s: plant.dt_s / (2.0 * plant.substeps as f64),
            ..*config.rls()
        };
        ConfigBuilder { config }.rls(rls).build()
    }
}
