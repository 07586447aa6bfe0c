//! Which controller ([`Scheme`]) and which of the core's presets ([`Preset`]) a run uses: the
//! core's own types (their names are what the command line, the bindings and the MCAP run
//! info spell: [`Scheme::name`], [`Preset::name`]).

use ahpf_core::Config;
pub use ahpf_core::Scheme;
use ahpf_core::config::ConfigBuilder;
pub use ahpf_core::config::Preset;

/// The controller configuration the scenarios use by default.
pub fn default_controller_config(
    scheme: Scheme,
    preset: Preset,
) -> Result<Config<f64>, ahpf_core::ConfigError> {
    ConfigBuilder::preset(preset, scheme).build()
}
