//! The plant configuration the plant tests start from (shared by `plant_static`,
//! `plant_dynamic`, `plant_sensors` and `reference_plant`).

use ahpf_sim::plant::{PlantConfig, PlantLayout};

/// The default plant configuration, in the joint layout named by the environment variable
/// `AHPF_PLANT_LAYOUT` (`multibody` or `impulse`) if it is set, so that the same tests check
/// either layout (`AHPF_PLANT_LAYOUT=impulse cargo test -p ahpf-sim --test plant_static`).
#[allow(dead_code)] // not every test crate that includes `common` uses it
pub fn base_config() -> PlantConfig {
    let mut cfg = PlantConfig::default();
    if let Ok(name) = std::env::var("AHPF_PLANT_LAYOUT") {
        cfg.layout = PlantLayout::from_name(&name)
            .unwrap_or_else(|| panic!("AHPF_PLANT_LAYOUT: unknown layout `{name}`"));
    }
    cfg
}
