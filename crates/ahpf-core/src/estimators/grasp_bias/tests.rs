//! Unit tests of the settings, the prior and the law's correction (the identification
//! itself: `ahpf-testbed`'s and `ahpf-sim`'s `tests/grasp_bias.rs`).
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use super::*;
use crate::config::{ConfigBuilder, Preset, Scheme};
use crate::error::ConfigError;

#[test]
fn every_setting_is_checked_with_its_name() {
    assert_eq!(GraspBiasConfig::<f64>::standard().validate(), Ok(()));
    let bad = |f: fn(&mut GraspBiasConfig<f64>), name: &'static str| {
        let mut c = GraspBiasConfig::standard();
        f(&mut c);
        assert_eq!(c.validate(), Err(ConfigError::NotPositive(name)));
        // The builder refuses it too, with the same error.
        let built = ConfigBuilder::preset(Preset::FullWrench, Scheme::Ahpf)
            .grasp_bias(Some(c))
            .build();
        assert_eq!(built.err(), Some(ConfigError::NotPositive(name)));
    };
    bad(|c| c.block_s = 0.0, "grasp_bias.block_s");
    bad(|c| c.force_noise_n = -1.0, "grasp_bias.force_noise_n");
    bad(
        |c| c.torque_noise_nm = f64::NAN,
        "grasp_bias.torque_noise_nm",
    );
    bad(
        |c| c.dynamics_prior_rel = 0.0,
        "grasp_bias.dynamics_prior_rel",
    );
    bad(
        |c| c.bias_force_prior_n = f64::INFINITY,
        "grasp_bias.bias_force_prior_n",
    );
    bad(
        |c| c.bias_torque_prior_nm = 0.0,
        "grasp_bias.bias_torque_prior_nm",
    );
    bad(|c| c.length_prior_rel = 0.0, "grasp_bias.length_prior_rel");
    bad(
        |c| c.vision_position_noise_m = 0.0,
        "grasp_bias.vision_position_noise_m",
    );
    bad(|c| c.length_settled_m = 0.0, "grasp_bias.length_settled_m");
    let mut c = GraspBiasConfig::<f64>::standard();
    c.block_s = 2.0;
    assert_eq!(
        c.validate(),
        Err(ConfigError::OutOfRange("grasp_bias.block_s"))
    );
}

#[test]
fn only_the_default_laws_ahpf_runs_it() {
    let on = |p, s| {
        ConfigBuilder::<f64>::preset(p, s)
            .build()
            .unwrap()
            .grasp_bias()
            .is_some()
    };
    assert!(on(Preset::FullWrench, Scheme::Ahpf));
    assert!(!on(Preset::FullWrench, Scheme::Chpf));
    assert!(!on(Preset::Paper, Scheme::Ahpf));
}

/// At its prior the estimate is zero and nothing is significant: no correction.
#[test]
fn at_the_prior_nothing_is_corrected() {
    let cfg = GraspBiasConfig::<f64>::standard();
    let th = SVector::<f64, ARM_DYN_PARAMS>::from_element(0.2);
    let lk = Vector6::new(0.4, 0.285, 0.22, 0.4, 0.285, 0.22);
    let e = GraspBiasEstimator::new(&[th, th], &lk, &cfg, BiasFrame::World);
    let phi = [0.0, 3.0];
    assert_eq!(e.bias_wrenches(&phi), [Vector3::zeros(); 2]);
    let sd = e.bias_std();
    assert_eq!(sd[0], Vector3::new(2.0, 2.0, 0.2));
    let (p1, p2) = (Vector2::new(0.1, 0.3), Vector2::new(-0.1, 0.3));
    assert_eq!(e.internal_correction(&phi, &p1, &p2, 2.0), Vector6::zeros());
    assert_eq!(e.internal_correction(&phi, &p1, &p1, 2.0), Vector6::zeros());
}

/// The soft threshold: a fused bias far above its 1σ is removed less `k` σ, one below
/// `k` σ not at all; the squeeze component is `𝓕 b̂` (the law's sign).
#[test]
fn internal_correction_soft_thresholds_each_direction() {
    let cfg = GraspBiasConfig::<f64>::standard();
    let th = SVector::<f64, ARM_DYN_PARAMS>::from_element(0.2);
    let lk = Vector6::new(0.4, 0.285, 0.22, 0.4, 0.285, 0.22);
    let mut e = GraspBiasEstimator::new(&[th, th], &lk, &cfg, BiasFrame::World);
    let (p1, p2) = (Vector2::new(0.1, 0.3), Vector2::new(-0.1, 0.3));
    e.fused = Vector6::new(2.0, 0.0, 0.0, -2.0, 0.0, 0.0);
    e.fused_cov = SMatrix::<f64, 6, 6>::identity() * 0.01;
    let c = e.internal_correction(&[0.0; 2], &p1, &p2, 2.0);
    let f = crate::grasp::squeeze_direction(&p1, &p2).unwrap();
    let sq = f.dot(&e.fused);
    // |𝓕b̂| = 2√2 ≈ 2.83 N, 1σ 0.1 N: 2.63 N removed along 𝓕ᵀ, nothing else.
    assert!(
        (f.dot(&c) - (sq - 0.2 * sq.signum())).abs() < 1e-12,
        "{c:?}"
    );
    assert!((c - f * f.dot(&c)).amax() < 1e-12, "{c:?}");
    e.fused_cov = SMatrix::<f64, 6, 6>::identity() * 4.0;
    assert_eq!(
        e.internal_correction(&[0.0; 2], &p1, &p2, 2.0),
        Vector6::zeros()
    );
}
