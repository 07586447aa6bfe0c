//! The plant's own state bookkeeping (the physics is checked in `tests/plant_*.rs`).

use super::*;

/// `state()` returns the state measured when the world or the environment last changed;
/// it must equal a fresh measurement at every read, in both layouts.
#[test]
fn the_kept_state_is_a_fresh_measurement_after_steps_and_surface_changes() {
    for layout in [PlantLayout::ImpulseJoints, PlantLayout::MultibodyLoop] {
        let s2 = environment::s2_flat();
        let mut plant = Plant::new(PlantConfig {
            environment: s2,
            ..PlantConfig::for_layout(layout)
        })
        .expect("plant");
        assert_eq!(plant.state(), plant.measure(), "{layout:?} at t = 0");
        let tau = [1.0, -0.5, 0.2, -1.0, 0.5, -0.2];
        for k in 0..20 {
            plant.step(&tau).expect("step");
            assert_eq!(plant.state(), plant.measure(), "{layout:?} step {k}");
        }
        // The penetration follows the surface without a step in between.
        let before = plant.state().penetration_m;
        plant
            .set_environment(environment::shifted(&s2, 0.01))
            .expect("shifted surface");
        assert_eq!(plant.state(), plant.measure(), "{layout:?} after the shift");
        assert!((before - plant.state().penetration_m - 0.01).abs() < 1e-12);
        // A rejected torque leaves the plant, and so its state, untouched.
        let kept = plant.state();
        assert!(plant.step(&[f64::NAN; 6]).is_err());
        assert_eq!(plant.state(), kept);
    }
}
