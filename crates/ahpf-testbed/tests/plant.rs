//! The plant's own dynamics against an independent model (ahpf-core's closed-form regressor,
//! `docs/regressors.md#dynamics`, the model the plant used before it had its own) and against physics
//! (energy conservation of a free arm); its geometry against the paper system.

mod common;

use ahpf_core::GRAVITY_M_PER_S2;
use ahpf_core::config::paper_system as ps;
use ahpf_core::kinematics::{ArmBase, DualArm, forward_kinematics, jacobian, jacobian_dot};
use ahpf_core::regressors::{arm_dynamics_parameters, arm_dynamics_regressor, arm_mass_matrix};
use ahpf_testbed::plant::Arm3R;
use common::Rng;
use nalgebra::{Matrix3, Vector3};

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

const CASES: usize = 2000;
const ANGLES: [f64; 3] = [3.1; 3];
const RATES: [f64; 3] = [5.0; 3];

/// Relative-to-scale closeness: `|a − b| ≤ tol·(1 + |b|)` entrywise.
fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

/// `τ = M q̈ + C q̇ + g + Jᵀ F` from Newton–Euler equals `Y_d(q, q̇, q̇, q̈) θ_d + Jᵀ F`, and
/// `M`, `J`, `J̇ q̇` and the forward kinematics equal ahpf-core's closed forms, for both arms
/// over random states.
#[test]
fn newton_euler_matches_the_closed_form_model() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let g = GRAVITY_M_PER_S2;
    let l = v3(ps::LINK_LENGTHS_M);
    let th = arm_dynamics_parameters(&l, &v3(ps::LINK_MASSES_KG));
    for case in 0..CASES {
        let arm = case % 2;
        let a = Arm3R::paper(arm);
        let (q, qd, qdd) = (rng.v3(ANGLES), rng.v3(RATES), rng.v3(RATES));
        let f = rng.v3([50.0, 50.0, 5.0]);
        let base = ArmBase {
            position: a.base,
            beta: a.beta,
        };
        let j_ref = jacobian(base.beta, &l, &q);

        let tau = a.inverse_dynamics(&q, &qd, &qdd, g, &f);
        let tau_ref =
            arm_dynamics_regressor(base.beta, &q, &qd, &qd, &qdd, g) * th + j_ref.transpose() * f;
        assert!(
            close(tau.as_slice(), tau_ref.as_slice(), 1e-12),
            "{tau} vs {tau_ref}"
        );

        let m = a.mass_matrix(&q);
        let m_ref = arm_mass_matrix(&th, &q);
        assert!(
            close(m.as_slice(), m_ref.as_slice(), 1e-12),
            "{m} vs {m_ref}"
        );
        assert!(close(m.as_slice(), m.transpose().as_slice(), 1e-13));

        let j = a.jacobian(&q);
        assert!(
            close(j.as_slice(), j_ref.as_slice(), 1e-12),
            "{j} vs {j_ref}"
        );
        let jdq = a.jacobian_dot_qd(&q, &qd);
        let jdq_ref = jacobian_dot(base.beta, &l, &q, &qd) * qd;
        assert!(
            close(jdq.as_slice(), jdq_ref.as_slice(), 1e-12),
            "{jdq} vs {jdq_ref}"
        );

        let x = a.forward_kinematics(&q);
        let x_ref = forward_kinematics(&base, &l, &q);
        assert!(close(&x.as_slice()[..2], &x_ref.as_slice()[..2], 1e-12));
        assert!((x.z - x_ref.z).sin().abs() <= 1e-12);
    }
}

/// Finite differences: `J` is the derivative of the forward kinematics, and `J̇ q̇` is
/// `d/dt (J q̇)` at constant `q̇`.
#[test]
fn jacobian_is_the_derivative_of_the_pose() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    for case in 0..CASES {
        let a = Arm3R::paper(case % 2);
        let (q, qd) = (rng.v3(ANGLES), rng.v3(RATES));
        let h = 1e-6;
        let num =
            (a.forward_kinematics(&(q + qd * h)) - a.forward_kinematics(&(q - qd * h))) / (2.0 * h);
        let ana = a.jacobian(&q) * qd;
        assert!(
            close(num.as_slice(), ana.as_slice(), 1e-6),
            "{num} vs {ana}"
        );
        let num_d = (a.jacobian(&(q + qd * h)) * qd - a.jacobian(&(q - qd * h)) * qd) / (2.0 * h);
        let ana_d = a.jacobian_dot_qd(&q, &qd);
        assert!(
            close(num_d.as_slice(), ana_d.as_slice(), 1e-5),
            "{num_d} vs {ana_d}"
        );
    }
}

fn accel(a: &Arm3R, q: &Vector3<f64>, qd: &Vector3<f64>) -> Vector3<f64> {
    let m: Matrix3<f64> = a.mass_matrix(q);
    m.try_inverse().expect("M is positive definite") * (-a.bias(q, qd, GRAVITY_M_PER_S2))
}

/// A free arm (no torque, no load) swinging under gravity for 2 s conserves its energy: RK4 at
/// 0.1 ms keeps `E` within 1e-7 of its swing (a sign or factor error in any term of `M`, `C`
/// or `g` breaks this by orders of magnitude).
#[test]
fn free_arm_conserves_energy() {
    for arm in 0..2 {
        let a = Arm3R::paper(arm);
        let mut q = Vector3::new(0.3, 1.2, -0.7);
        let mut qd = Vector3::new(1.0, -2.0, 3.0);
        let e0 = a.energy(&q, &qd, GRAVITY_M_PER_S2);
        let h = 1e-4;
        let (mut e_min, mut e_max) = (e0, e0);
        let mut ke_max = 0.0f64;
        for _ in 0..20_000 {
            let k1 = (qd, accel(&a, &q, &qd));
            let k2 = (
                qd + k1.1 * (h / 2.0),
                accel(&a, &(q + k1.0 * (h / 2.0)), &(qd + k1.1 * (h / 2.0))),
            );
            let k3 = (
                qd + k2.1 * (h / 2.0),
                accel(&a, &(q + k2.0 * (h / 2.0)), &(qd + k2.1 * (h / 2.0))),
            );
            let k4 = (qd + k3.1 * h, accel(&a, &(q + k3.0 * h), &(qd + k3.1 * h)));
            q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (h / 6.0);
            qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (h / 6.0);
            let e = a.energy(&q, &qd, GRAVITY_M_PER_S2);
            e_min = e_min.min(e);
            e_max = e_max.max(e);
            ke_max = ke_max.max(a.energy(&q, &qd, 0.0) - a.energy(&q, &Vector3::zeros(), 0.0));
        }
        assert!(ke_max > 1.0, "the arm must actually swing ({ke_max} J)");
        assert!(
            e_max - e_min <= 1e-7 * ke_max,
            "arm {arm}: energy drift {} J over a swing of {ke_max} J",
            e_max - e_min
        );
    }
}

/// The plant's arm bases are the paper system's, `x = ±(0.505·√3/2 − 0.05)` m
/// (`docs/system.md#parameters`), and the controller's `DualArm::paper` within its rounding
/// (it uses ±0.38734 m, 2.8 µm off).
#[test]
fn bases_are_the_paper_systems() {
    let d = DualArm::<f64>::paper();
    let x = 0.505 * 3f64.sqrt() / 2.0 - 0.05;
    for i in 0..2 {
        let a = Arm3R::paper(i);
        let sign = if i == 0 { 1.0 } else { -1.0 };
        // Exact, not the rounded 0.387 342 83 the testbed once used (1.1e-9 m off).
        assert!((a.base.x - sign * x).abs() < 1e-15 && a.base.y == 0.0);
        assert_eq!(a.base, d.bases[i].position);
        assert!((a.beta - d.bases[i].beta).abs() < 1e-12);
    }
}
