//! `ahpf_core::estimators::grasp_bias` against this crate's independent Newton–Euler arms
//! ([`Arm3R::inverse_dynamics`], not the core's regressor): joint torques of two arms that
//! sweep their postures while holding time-varying wrist wrenches, F/T readings with constant
//! biases (and white noise), exact encoders and vision. The fit must recover the link lengths
//! from vision, each wrist's grasp-line (`b_x`) and torque bias from the joint torques, leave
//! the vertical bias (a point mass at the wrist to the joint torques) near its prior, and
//! report a 1σ that covers its error.

mod common;

use ahpf_core::GRAVITY_M_PER_S2;
use ahpf_core::config::paper_system as ps;
use ahpf_core::estimators::rls::BiasFrame;
use ahpf_core::estimators::{GraspBiasConfig, GraspBiasEstimator};
use ahpf_core::kinematics::DualArm;
use ahpf_core::regressors::arm_dynamics_parameters;
use ahpf_core::types::Measurement;
use ahpf_testbed::plant::Arm3R;
use common::Rng;
use nalgebra::{SVector, Vector3, Vector6};

const BIAS: [[f64; 3]; 2] = [[2.0, -1.5, 0.2], [-1.8, 1.0, -0.15]];
const DT: f64 = 1e-3;

/// Posture `q(t)` of arm `i` about the paper's start pose (rates and accelerations analytic):
/// each joint swings by ±0.12–0.2 rad at its own frequency.
fn posture(i: usize, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let pi = std::f64::consts::PI;
    let sign = if i == 0 { 1.0 } else { -1.0 };
    let q0 = [sign * pi / 3.0, sign * pi / 2.0, 0.0];
    let amp = [0.12, 0.2, 0.15];
    let w = [0.9 + 0.1 * i as f64, 1.7, 2.3 + 0.2 * i as f64];
    let mut q = Vector3::zeros();
    let mut qd = Vector3::zeros();
    let mut qdd = Vector3::zeros();
    for j in 0..3 {
        let (s, c) = (w[j] * t).sin_cos();
        q[j] = q0[j] + amp[j] * s;
        qd[j] = amp[j] * w[j] * c;
        qdd[j] = -amp[j] * w[j] * w[j] * s;
    }
    (q, qd, qdd)
}

/// The wrench arm `i` exerts on what it holds at `t`: a squeeze, a share of a payload's
/// weight and slow variation (N, N, N·m).
fn wrench(i: usize, t: f64) -> Vector3<f64> {
    let s = if i == 0 { -1.0 } else { 1.0 };
    Vector3::new(
        s * (8.0 + 3.0 * (0.7 * t).sin()),
        5.0 + 2.0 * (1.1 * t + i as f64).cos(),
        0.3 * (0.5 * t).sin(),
    )
}

struct Fit {
    est: GraspBiasEstimator<f64>,
    phi: [f64; 2],
}

/// Runs the fit for `seconds` with F/T noise `sigma_f` N / `sigma_t` N·m (seeded).
fn run(cfg: &GraspBiasConfig<f64>, seconds: f64, sigma_f: f64, sigma_t: f64, seed: u64) -> Fit {
    let arm = DualArm::<f64>::paper();
    let arms = [Arm3R::paper(0), Arm3R::paper(1)];
    let l = ps::LINK_LENGTHS_M;
    // The law's guesses: 0.8× the plant (lengths and dynamics), as the paper's.
    let l0 = Vector3::new(l[0], l[1], l[2]) * 0.8;
    let m = Vector3::new(
        ps::LINK_MASSES_KG[0],
        ps::LINK_MASSES_KG[1],
        ps::LINK_MASSES_KG[2],
    );
    let th0: SVector<f64, 9> = arm_dynamics_parameters(&l0, &m) * 0.8;
    let theta_k0 = Vector6::new(l0.x, l0.y, l0.z, l0.x, l0.y, l0.z);
    let mut est = GraspBiasEstimator::new(&[th0, th0], &theta_k0, cfg, BiasFrame::World);
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let g = GRAVITY_M_PER_S2;
    let steps = (seconds / DT) as usize;
    let mut phi = [0.0; 2];
    for k in 0..=steps {
        let t = k as f64 * DT;
        let mut q6 = Vector6::zeros();
        let mut qd6 = Vector6::zeros();
        let mut tau6 = Vector6::zeros();
        let mut x_e = [Vector3::zeros(); 2];
        let mut f_e = [Vector3::zeros(); 2];
        for i in 0..2 {
            let (q, qd, _) = posture(i, t);
            // The torque of the coming period [t, t + dt], at its midpoint.
            let (qm, qdm, qddm) = posture(i, t + DT / 2.0);
            let tau = arms[i].inverse_dynamics(&qm, &qdm, &qddm, g, &wrench(i, t + DT / 2.0));
            q6.fixed_rows_mut::<3>(3 * i).copy_from(&q);
            qd6.fixed_rows_mut::<3>(3 * i).copy_from(&qd);
            tau6.fixed_rows_mut::<3>(3 * i).copy_from(&tau);
            x_e[i] = arms[i].forward_kinematics(&q);
            phi[i] = x_e[i].z;
            // The reading at t: the wrench over the period that just ended, plus bias and noise.
            let w = wrench(i, t - DT / 2.0);
            f_e[i] = w
                + Vector3::from(BIAS[i])
                + Vector3::new(
                    sigma_f * rng.normal(),
                    sigma_f * rng.normal(),
                    sigma_t * rng.normal(),
                );
        }
        let meas = Measurement {
            q: q6,
            qd: qd6,
            x_e,
            xd_e: [Vector3::zeros(); 2],
            x_t: Vector3::zeros(),
            xd_t: Vector3::zeros(),
            f_e,
            vision_fresh: true,
        };
        est.update(cfg, &arm, &meas, g, DT);
        est.apply(&tau6, &qd6);
    }
    Fit { est, phi }
}

#[test]
fn exact_readings_give_the_lengths_and_the_grasp_line_and_torque_biases() {
    // Exact readings, and the fit told so (1 mN / 0.1 mN·m): what is left is the model's
    // mismatch with the Newton–Euler arms (the discrete torque/rate timing), not the prior.
    let cfg = GraspBiasConfig {
        force_noise_n: 1e-3,
        torque_noise_nm: 1e-4,
        ..GraspBiasConfig::standard()
    };
    let f = run(&cfg, 20.0, 0.0, 0.0, 1);
    let l = f.est.lengths();
    for (i, li) in l.iter().enumerate() {
        let truth = ps::LINK_LENGTHS_M[i % 3];
        assert!((li - truth).abs() < 1e-6, "length {i}: {li} vs {truth}");
    }
    let b = f.est.joint_torque_bias(&f.phi);
    let sd = f.est.bias_std();
    for i in 0..2 {
        eprintln!(
            "arm {i}: bias {:?} (true {:?}), 1σ {:?}",
            b[i], BIAS[i], sd[i]
        );
        assert!(
            (b[i].x - BIAS[i][0]).abs() < 0.02,
            "b_x arm {i}: {}",
            b[i].x
        );
        assert!(
            (b[i].z - BIAS[i][2]).abs() < 0.005,
            "τ_b arm {i}: {}",
            b[i].z
        );
        // The vertical bias is a point mass at the wrist to the joint torques: it stays near
        // its prior (2 N).
        assert!(
            sd[i].y > 0.5,
            "b_y arm {i} should stay unidentified: 1σ {}",
            sd[i].y
        );
    }
}

#[test]
fn reported_one_sigma_covers_the_bias_error_under_ft_noise() {
    let seeds = 12;
    let (mut inside, mut total) = (0, 0);
    let mut z2 = 0.0;
    for seed in 0..seeds {
        let f = run(&GraspBiasConfig::standard(), 10.0, 0.5, 0.05, 100 + seed);
        let b = f.est.joint_torque_bias(&f.phi);
        let sd = f.est.bias_std();
        for i in 0..2 {
            for (c, truth) in [(0, BIAS[i][0]), (2, BIAS[i][2])] {
                let z = (b[i][c] - truth) / sd[i][c];
                z2 += z * z;
                total += 1;
                if z.abs() <= 2.0 {
                    inside += 1;
                }
            }
        }
    }
    let rms_z = (z2 / total as f64).sqrt();
    eprintln!("inside 2σ: {inside}/{total}, RMS(error/σ) {rms_z:.2}");
    assert!(
        inside as f64 >= 0.85 * total as f64,
        "{inside}/{total} inside 2σ"
    );
    // Not grossly conservative either.
    assert!(rms_z > 0.2, "RMS(error/σ) {rms_z}");
}
