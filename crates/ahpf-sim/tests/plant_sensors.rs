//! Sensor model: exactness without noise, noise statistics, latency, dropouts, determinism.

#![allow(clippy::needless_range_loop)] // index loops mirror the state layout

use ahpf_core::Measurement;
use ahpf_sim::plant::{Plant, PlantState};
use ahpf_sim::sensors::{SensorConfig, Sensors};

#[path = "common/layout.rs"]
mod layout;
use layout::base_config;

/// A synthetic state whose every field is a distinct function of `k`, so shifts are visible.
fn synth(base: &PlantState, k: usize) -> PlantState {
    let t = k as f64;
    let mut s = *base;
    s.t_s = t * 1e-3;
    for i in 0..6 {
        s.q[i] = 0.1 * t + i as f64;
        s.qd[i] = 0.01 * t - i as f64;
    }
    for a in 0..2 {
        for c in 0..3 {
            s.x_e[a][c] = 1000.0 * a as f64 + 10.0 * c as f64 + t;
            s.xd_e[a][c] = -(1000.0 * a as f64 + 10.0 * c as f64 + t);
            s.f_e[a][c] = 5.0 + t * (c as f64 + 1.0);
        }
    }
    for c in 0..3 {
        s.x_t[c] = 7.0 * c as f64 + 2.0 * t;
        s.xd_t[c] = -7.0 * c as f64 - 2.0 * t;
    }
    s
}

fn base() -> PlantState {
    Plant::new(base_config()).expect("plant").state()
}

fn state(k: usize) -> PlantState {
    synth(&base(), k)
}

fn states(n: usize) -> Vec<PlantState> {
    let b = base();
    (0..n).map(|k| synth(&b, k)).collect()
}

/// The reading equals the state's exact measurement, field by field (the fresh flag aside).
fn exact(r: &Measurement<f64>, s: &PlantState) -> bool {
    Measurement {
        vision_fresh: r.vision_fresh,
        ..s.measurement()
    } == *r
}

#[test]
fn zero_noise_returns_the_state_exactly() {
    let mut sens = Sensors::new(SensorConfig::default()).expect("valid sensors");
    // A real plant state too, not only synthetic ones.
    let real = Plant::new(base_config()).expect("plant").state();
    let r = sens.read(0.0, &real);
    assert!(exact(&r, &real));
    assert!(r.vision_fresh);
    for (k, s) in states(50).iter().enumerate() {
        let r = sens.read(k as f64 * 1e-3, s);
        assert!(exact(&r, s), "step {k}");
        assert!(r.vision_fresh);
    }
}

fn std_and_mean(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var.sqrt(), mean)
}

#[test]
fn noise_statistics_match_the_configured_levels() {
    let cfg = SensorConfig {
        vision_pos_noise_m: 1e-3,
        vision_angle_noise_rad: 2e-3,
        vision_vel_noise: 5e-3,
        ft_force_noise_n: 0.2,
        ft_torque_noise_nm: 0.02,
        ft_bias: [[0.5, -0.25, 0.01], [0.0, 1.0, -0.02]],
        encoder_noise_rad: 1e-4,
        encoder_rate_noise_rad_s: 3e-3,
        seed: 42,
        ..SensorConfig::default()
    };
    let mut sens = Sensors::new(cfg.clone()).expect("valid sensors");
    let s = state(3);
    let n = 20_000;
    let reads: Vec<Measurement<f64>> = (0..n).map(|k| sens.read(k as f64 * 1e-3, &s)).collect();
    let check = |name: &str, get: &dyn Fn(&Measurement<f64>) -> f64, truth: f64, sigma: f64| {
        let x: Vec<f64> = reads.iter().map(get).collect();
        let (sd, mean) = std_and_mean(&x);
        assert!(
            (sd / sigma - 1.0).abs() < 0.1,
            "{name}: std {sd} vs {sigma}"
        );
        // Mean within 5 standard errors.
        let se = sigma / (n as f64).sqrt();
        assert!(
            (mean - truth).abs() < 5.0 * se,
            "{name}: mean {mean} vs {truth}"
        );
    };
    check("q[2]", &|r| r.q[2], s.q[2], 1e-4);
    check("qd[5]", &|r| r.qd[5], s.qd[5], 3e-3);
    check("x_e[1].y", &|r| r.x_e[1][1], s.x_e[1][1], 1e-3);
    check("x_t.theta", &|r| r.x_t[2], s.x_t[2], 2e-3);
    check("xd_t.x", &|r| r.xd_t[0], s.xd_t[0], 5e-3);
    check("xd_e[0].w", &|r| r.xd_e[0][2], s.xd_e[0][2], 5e-3);
    check("f_e[0].x", &|r| r.f_e[0][0], s.f_e[0][0] + 0.5, 0.2);
    check("f_e[1].y", &|r| r.f_e[1][1], s.f_e[1][1] + 1.0, 0.2);
    check("f_e[1].tau", &|r| r.f_e[1][2], s.f_e[1][2] - 0.02, 0.02);
    // Channels are uncorrelated.
    let a: Vec<f64> = reads.iter().map(|r| r.x_e[0][0] - s.x_e[0][0]).collect();
    let b: Vec<f64> = reads.iter().map(|r| r.x_e[0][1] - s.x_e[0][1]).collect();
    let corr = a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() / (n as f64 * 1e-6);
    assert!(corr.abs() < 0.05, "correlation {corr}");
    // Deterministic per seed, different across seeds.
    let mut again = Sensors::new(cfg.clone()).expect("valid sensors");
    let mut other = Sensors::new(SensorConfig { seed: 43, ..cfg }).expect("valid sensors");
    let r1 = again.read(0.0, &s);
    let r2 = other.read(0.0, &s);
    assert_eq!(r1, reads[0]);
    assert_ne!(r1.q, r2.q);
}

#[test]
fn latency_shifts_vision_by_exactly_n_steps() {
    let n = 7;
    let mut sens = Sensors::new(SensorConfig {
        vision_latency_steps: n,
        ..SensorConfig::default()
    })
    .expect("valid sensors");
    let ss = states(40);
    for (k, s) in ss.iter().enumerate() {
        let r = sens.read(k as f64 * 1e-3, s);
        let src = ss[k.saturating_sub(n)].measurement();
        let now = s.measurement();
        assert_eq!(r.x_e, src.x_e, "step {k}");
        assert_eq!(r.xd_e, src.xd_e);
        assert_eq!(r.x_t, src.x_t);
        assert_eq!(r.xd_t, src.xd_t);
        // Encoders and F/T have no latency.
        assert_eq!(r.q, now.q);
        assert_eq!(r.qd, now.qd);
        assert_eq!(r.f_e, now.f_e);
        assert!(r.vision_fresh);
    }
}

#[test]
fn dropout_holds_the_last_frame() {
    let mut sens = Sensors::new(SensorConfig {
        vision_dropouts: vec![(0.010, 0.020), (0.030, 0.0305)],
        vision_latency_steps: 2,
        vision_pos_noise_m: 1e-3,
        seed: 7,
        ..SensorConfig::default()
    })
    .expect("valid sensors");
    let ss = states(40);
    let mut last: Option<Measurement<f64>> = None;
    for (k, s) in ss.iter().enumerate() {
        let t = k as f64 * 1e-3;
        let r = sens.read(t, s);
        let in_drop = (10..20).contains(&k) || k == 30;
        assert_eq!(r.vision_fresh, !in_drop, "step {k}");
        if in_drop {
            let l = last.expect("a frame before the dropout");
            assert_eq!(r.x_e, l.x_e, "held at step {k}");
            assert_eq!(r.x_t, l.x_t);
            assert_eq!(r.xd_t, l.xd_t);
        } else {
            // A fresh frame from two steps ago (velocities are noise-free here).
            assert_eq!(
                r.xd_e,
                ss[k.saturating_sub(2)].measurement().xd_e,
                "step {k}"
            );
            last = Some(r);
        }
        // Encoders keep running through the dropout.
        assert_eq!(r.q, s.measurement().q);
    }
}

#[test]
fn invalid_sensor_config_is_rejected_naming_the_field() {
    let bad = SensorConfig {
        ft_force_noise_n: -1.0,
        ..SensorConfig::default()
    };
    let Err(e) = Sensors::new(bad) else {
        panic!("a negative noise level was accepted")
    };
    assert!(e.to_string().contains("ft_force_noise_n"), "{e}");
    let nan = SensorConfig {
        vision_pos_noise_m: f64::NAN,
        ..SensorConfig::default()
    };
    assert!(Sensors::new(nan).is_err());
}
