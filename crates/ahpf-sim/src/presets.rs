//! Which controller ([`Scheme`]) and which of the core's presets ([`Preset`]) a run uses: the
//! core's own types (their names are what the command line, the bindings and the MCAP run
//! info spell: [`Scheme::name`], [`Preset::name`]).

use ahpf_core::Config;
pub use ahpf_core::Scheme;
use ahpf_core::config::ConfigBuilder;
pub use ahpf_core::config::Preset;

/// The controller configuration the scenarios use by default: the core preset, and for a
/// preset whose RLS runs the tare maneuver ([`ahpf_core::estimators::RlsConfig::tare`]) the
/// simulator's wrench timing: its F/T reading is the mean over the last integration substep,
/// i.e. delayed by half a substep against the vision twist
/// ([`ahpf_core::estimators::RlsConfig::wrench_delay_s`], here for the default plant's
/// substeps). The paper preset is left exactly as the core builds it.
pub fn default_controller_config(
    scheme: Scheme,
    preset: Preset,
) -> Result<Config<f64>, ahpf_core::ConfigError> {
    let config = ConfigBuilder::preset(preset, scheme).build()?;
    if config.rls().tare.is_none() {
        return Ok(config);
    }
    let plant = crate::plant::PlantConfig::default();
    let rls = ahpf_core::estimators::RlsConfig {
        wrench_delay_s: plant.dt_s / (2.0 * plant.substeps as f64),
        ..*config.rls()
    };
    ConfigBuilder::preset(preset, scheme).rls(rls).build()
}
