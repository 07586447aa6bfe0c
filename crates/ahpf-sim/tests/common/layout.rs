//! The plant configuration the plant tests start from (shared by `plant_static`,
//! `plant_dynamic`, `plant_sensors` and `reference_plant`).

use ahpf_sim::plant::{PlantConfig, PlantLayout};

/// The default plant configuration, overridden by environment variables so that the same
/// tests check any layout and solver setting:
/// `AHPF_PLANT_LAYOUT` (`multibody` or `impulse`: that layout at its own default resolution,
/// [`PlantConfig::for_layout`]), `AHPF_PLANT_SUBSTEPS`, `AHPF_PLANT_ITERATIONS`,
/// `AHPF_PLANT_STABILIZATION` (rapier's stabilization iterations) and `AHPF_PLANT_WARMSTART`
/// (`0` or `1`), e.g.
/// `AHPF_PLANT_LAYOUT=multibody cargo test -p ahpf-sim --test plant_static`.
#[allow(dead_code)] // not every test crate that includes `common` uses it
pub fn base_config() -> PlantConfig {
    let mut cfg = PlantConfig::default();
    if let Ok(name) = std::env::var("AHPF_PLANT_LAYOUT") {
        let layout = PlantLayout::from_name(&name)
            .unwrap_or_else(|| panic!("AHPF_PLANT_LAYOUT: unknown layout `{name}`"));
        cfg = PlantConfig::for_layout(layout);
    }
    let number = |var: &str| {
        std::env::var(var).ok().map(|v| {
            v.parse::<usize>()
                .unwrap_or_else(|_| panic!("{var}: `{v}` is not a count"))
        })
    };
    if let Some(n) = number("AHPF_PLANT_SUBSTEPS") {
        cfg.substeps = n;
    }
    if let Some(n) = number("AHPF_PLANT_ITERATIONS") {
        cfg.solver_iterations = n;
    }
    if let Some(n) = number("AHPF_PLANT_STABILIZATION") {
        cfg.stabilization_iterations = n;
    }
    if let Some(n) = number("AHPF_PLANT_WARMSTART") {
        cfg.warmstart_joints = n != 0;
    }
    cfg
}
