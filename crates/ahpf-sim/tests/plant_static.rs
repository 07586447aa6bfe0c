//! Static self-checks of the plant against an independent closed-chain statics computation
//! written here from `docs/system.md` (forward kinematics, Jacobians and gravity torques of
//! the 3R arms, the object's balance), not from the plant's own helpers.

#![allow(clippy::needless_range_loop)] // index loops mirror the equations here

use ahpf_core::surface::Surface;
use ahpf_sim::environment;
use ahpf_sim::plant::{Plant, PlantConfig, PlantState, SimError, SystemParams};

#[path = "common/layout.rs"]
mod layout;
use layout::base_config;

const DEG: f64 = core::f64::consts::PI / 180.0;

/// Joint positions (base, joint 2, joint 3, end-effector) and absolute link angles of one arm.
fn chain(p: &SystemParams, arm: usize, q: &[f64]) -> ([[f64; 2]; 4], [f64; 3]) {
    let mut phi = [0.0; 3];
    let mut acc = p.base_angle_rad[arm];
    for j in 0..3 {
        acc += q[j];
        phi[j] = acc;
    }
    let mut pts = [[0.0; 2]; 4];
    pts[0] = p.base_pos_m[arm];
    for j in 0..3 {
        let l = p.link_lengths_m[j];
        pts[j + 1] = [pts[j][0] + l * phi[j].cos(), pts[j][1] + l * phi[j].sin()];
    }
    (pts, phi)
}

/// Joint torques that hold arm `arm` static at `q` while its end-effector exerts the wrench
/// `fe` (world, at the grasp point) on the object: `τ = g(q) + Jᵀ F_e`, with both terms
/// computed from moments about each joint (virtual work), not from a Jacobian routine.
fn holding_torques(p: &SystemParams, arm: usize, q: &[f64], fe: [f64; 3]) -> [f64; 3] {
    let (pts, phi) = chain(p, arm, q);
    let g = p.gravity_mps2;
    let e = pts[3];
    let mut tau = [0.0; 3];
    for k in 0..3 {
        let o = pts[k];
        // Gravity of links k.. about joint k: the motor must cancel m g (x_c − x_k).
        for j in k..3 {
            let xc = pts[j][0] + p.link_com_m[j] * phi[j].cos();
            tau[k] += p.link_masses_kg[j] * g * (xc - o[0]);
        }
        // The object pushes back on the end-effector with −F_e: the motor supplies
        // τ_z + (e − o) × f.
        tau[k] += fe[2] + (e[0] - o[0]) * fe[1] - (e[1] - o[1]) * fe[0];
    }
    tau
}

/// Split the load of the object (gravity plus a tip force `ft` at the tip) between the two
/// grasps with a chosen squeeze `s` (N along the grasp line) and internal moment `mu` (N·m):
/// solves the object's static balance `Σ f + m g⃗ + F_t = 0`, `Σ (τ + r × f) + r_t × F_t = 0`.
fn designed_wrenches(
    p: &SystemParams,
    s0: &PlantState,
    ft: [f64; 2],
    s: f64,
    mu: f64,
) -> [[f64; 3]; 2] {
    let c = s0.com;
    let r1 = [s0.x_e[0][0] - c[0], s0.x_e[0][1] - c[1]];
    let r2 = [s0.x_e[1][0] - c[0], s0.x_e[1][1] - c[1]];
    let rt = [s0.x_t[0] - c[0], s0.x_t[1] - c[1]];
    let u = {
        let d = [r1[0] - r2[0], r1[1] - r2[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        [d[0] / n, d[1] / n]
    };
    // Needed total: F = −(m g⃗ + F_t), moment about COM M = −r_t × F_t.
    let fx = -ft[0];
    let fy = p.object_mass_kg * p.gravity_mps2 - ft[1];
    let m = -(rt[0] * ft[1] - rt[1] * ft[0]);
    // Unknowns: f1 = a + (−u s/√2), f2 = b + (u s/√2), τ1 = mu, τ2 = −mu, with a, b carrying
    // the load: split the x force evenly, solve the y forces from the moment balance.
    let sq = s / 2f64.sqrt();
    let (a_x, b_x) = (fx / 2.0, fx / 2.0);
    // Moment: r1x a_y − r1y a_x + r2x b_y − r2y b_x + squeeze moment (zero along u) = m,
    // a_y + b_y = fy.
    let rhs = m + r1[1] * a_x + r2[1] * b_x;
    let b_y = (rhs - r1[0] * fy) / (r2[0] - r1[0]);
    let a_y = fy - b_y;
    [
        [a_x - u[0] * sq, a_y - u[1] * sq, mu],
        [b_x + u[0] * sq, b_y + u[1] * sq, -mu],
    ]
}

/// Holds the plant at its initial pose with the designed feedforward plus a stiff joint PD for
/// `n` steps and returns the final state.
fn hold(plant: &mut Plant, fe: [[f64; 3]; 2], n: usize) -> PlantState {
    let p = plant.config().params.clone();
    let s0 = plant.state();
    let mut ff = [0.0; 6];
    for arm in 0..2 {
        let t = holding_torques(&p, arm, &s0.q[3 * arm..3 * arm + 3], fe[arm]);
        ff[3 * arm..3 * arm + 3].copy_from_slice(&t);
    }
    for _ in 0..n {
        let s = plant.state();
        let mut tau = ff;
        for i in 0..6 {
            tau[i] += 400.0 * (s0.q[i] - s.q[i]) - 4.0 * s.qd[i];
        }
        plant.step(&tau).expect("step");
    }
    plant.state()
}

fn max_wrench_err(a: &[[f64; 3]; 2], b: &[[f64; 3]; 2]) -> f64 {
    let mut e: f64 = 0.0;
    for i in 0..2 {
        for k in 0..3 {
            e = e.max((a[i][k] - b[i][k]).abs());
        }
    }
    e
}

#[test]
fn initial_pose_matches_design_note() {
    let plant = Plant::new(base_config()).expect("plant");
    let s = plant.state();
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() < tol;
    assert!(close(s.x_e[0][0], 0.150, 1e-5) && close(s.x_e[0][1], 0.59891, 1e-5));
    assert!(close(s.x_e[0][2], 150.0 * DEG, 1e-12));
    assert!(close(s.x_e[1][0], -0.150, 1e-5) && close(s.x_e[1][1], 0.59891, 1e-5));
    assert!(close(s.x_e[1][2], 30.0 * DEG, 1e-12));
    assert!(close(s.x_t[0], 0.0, 1e-5) && close(s.x_t[1], 0.897961, 1e-5));
    assert!(close(s.x_t[2], 0.0, 1e-15) && close(s.object_angle, 0.0, 1e-15));
    assert!(close(s.com[0], 0.030, 1e-6) && close(s.com[1], 0.680, 1e-6));
    assert!(s.chain_violation_m < 1e-12, "{}", s.chain_violation_m);
    let third = core::f64::consts::FRAC_PI_3;
    let half = core::f64::consts::FRAC_PI_2;
    let q_expected = [third, half, 0.0, -third, -half, 0.0];
    for i in 0..6 {
        assert!(close(s.q[i], q_expected[i], 1e-12), "q[{i}] = {}", s.q[i]);
        assert_eq!(s.qd[i], 0.0);
    }
    // The state's poses are the forward kinematics of its joint angles.
    let p = SystemParams::default();
    for arm in 0..2 {
        let (pts, phi) = chain(&p, arm, &s.q[3 * arm..3 * arm + 3]);
        assert!(close(pts[3][0], s.x_e[arm][0], 1e-12));
        assert!(close(pts[3][1], s.x_e[arm][1], 1e-12));
        assert!(close(phi[2], s.x_e[arm][2], 1e-12));
    }
}

#[test]
fn gravity_hold_wrenches_match_closed_chain_statics() {
    let mut plant = Plant::new(base_config()).expect("plant");
    let p = plant.config().params.clone();
    let s0 = plant.state();
    // 20 N squeeze and a 0.3 N·m internal moment, so the internal directions are exercised.
    let fe = designed_wrenches(&p, &s0, [0.0, 0.0], 20.0, 0.3);
    let s = hold(&mut plant, fe, 500);
    let sum_fy = s.f_e[0][1] + s.f_e[1][1];
    let mg = p.object_mass_kg * p.gravity_mps2;
    eprintln!("f_e {:?}\ndesigned {:?}", s.f_e, fe);
    eprintln!(
        "sum f_y − m g = {:.3e} N, max wrench error {:.3e}",
        sum_fy - mg,
        max_wrench_err(&s.f_e, &fe)
    );
    assert!((sum_fy - mg).abs() < 1e-3, "Σf_y = {sum_fy}");
    assert!(max_wrench_err(&s.f_e, &fe) < 1e-3);
    let dq = (0..6).map(|i| (s.q[i] - s0.q[i]).abs()).fold(0.0, f64::max);
    assert!(dq < 1e-5, "drifted {dq} rad");
    assert!(s.chain_violation_m < 1e-6);
}

#[test]
fn wrench_distribution_follows_the_commanded_internal_force() {
    // Different internal wrenches, same load: the plant must report each one, not just a sum.
    let p = SystemParams::default();
    for (s_n, mu) in [(0.0, 0.0), (-5.0, 0.0), (35.0, -0.8)] {
        let mut plant = Plant::new(base_config()).expect("plant");
        let s0 = plant.state();
        let fe = designed_wrenches(&p, &s0, [0.0, 0.0], s_n, mu);
        let s = hold(&mut plant, fe, 300);
        let err = max_wrench_err(&s.f_e, &fe);
        eprintln!("squeeze {s_n} N, moment {mu} N·m: max wrench error {err:.3e}");
        assert!(
            err < 1e-3,
            "squeeze {s_n}, moment {mu}: {:?} vs {:?}",
            s.f_e,
            fe
        );
    }
}

#[test]
fn contact_force_is_stiffness_times_penetration_along_normal() {
    // A sloped ceiling (S2's normal) placed 1 mm into the tip at t = 0.
    let s2 = environment::s2_flat();
    let Surface::Flat { normal: n, .. } = s2 else {
        panic!("s2 is flat")
    };
    let plant0 = Plant::new(base_config()).expect("plant");
    let tip = plant0.state().x_t;
    let d0 = 1e-3;
    let env = Surface::Flat {
        point: nalgebra::Vector2::new(tip[0] + d0 * n[0], tip[1] + d0 * n[1]),
        normal: n,
    };
    let cfg = PlantConfig {
        environment: env,
        ..base_config()
    };
    let mut plant = Plant::new(cfg).expect("plant");
    let p = plant.config().params.clone();
    let k = p.contact_stiffness_n_per_m;
    let s0 = plant.state();
    assert!((s0.penetration_m - d0).abs() < 1e-12);
    // Hold the pose while the arms balance the 30 N tip force as well as gravity.
    let ft = [k * d0 * n[0], k * d0 * n[1]];
    let fe = designed_wrenches(&p, &s0, ft, 20.0, 0.0);
    let s = hold(&mut plant, fe, 500);
    let f = s.contact_force;
    let mag = (f[0] * f[0] + f[1] * f[1]).sqrt();
    eprintln!(
        "contact {f:?} |F| = {mag} N, K d = {} N, wrench err {:.3e}",
        k * s.penetration_m,
        max_wrench_err(&s.f_e, &fe)
    );
    // Along n exactly, magnitude K·d (d moves by < 1 µm over the hold).
    assert!((f[0] * n[1] - f[1] * n[0]).abs() < 1e-9 * mag);
    assert!(f[0] * n[0] + f[1] * n[1] > 0.0);
    assert!(
        (mag - k * s.penetration_m).abs() < 0.05,
        "{mag} vs {}",
        k * s.penetration_m
    );
    assert!((mag - k * d0).abs() < 0.05);
    // The arms carry the tip force at the right point: wrenches match the statics that
    // include it.
    assert!(max_wrench_err(&s.f_e, &fe) < 2e-3);
    // Retracting the surface removes the force.
    plant.set_environment(Surface::None).expect("free space");
    let s_free = hold(&mut plant, fe, 1);
    assert_eq!(s_free.contact_force, [0.0, 0.0]);
    let bad = Surface::Disc {
        centre: nalgebra::Vector2::new(0.0, 0.0),
        radius: -1.0,
    };
    assert!(matches!(
        plant.set_environment(bad),
        Err(SimError::InvalidConfig(_))
    ));
    // Rejected, not replaced: the plant keeps the free space it had.
    assert_eq!(plant.config().environment, Surface::None);
}

#[test]
fn deterministic_bit_identical_reruns() {
    let run = || {
        let cfg = PlantConfig {
            environment: environment::s3_disc(),
            ..base_config()
        };
        let mut plant = Plant::new(cfg).expect("plant");
        let mut out = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let tau = [
                9.0 + (5.0 * t).sin(),
                2.0,
                0.3,
                -9.0,
                -2.0 + (3.0 * t).cos(),
                -0.3,
            ];
            plant.step(&tau).expect("step");
            out.push(plant.state());
        }
        out
    };
    let a = run();
    let b = run();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(format!("{x:?}"), format!("{y:?}"));
        for i in 0..6 {
            assert_eq!(x.q[i].to_bits(), y.q[i].to_bits());
            assert_eq!(x.qd[i].to_bits(), y.qd[i].to_bits());
        }
    }
}

#[test]
fn non_finite_torque_is_rejected_and_leaves_the_plant_untouched() {
    let mut plant = Plant::new(base_config()).expect("plant");
    let before = plant.state();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut tau = [0.0; 6];
        tau[4] = bad;
        match plant.step(&tau) {
            Err(SimError::NonFiniteInput(_)) => {}
            other => panic!("expected NonFiniteInput, got {other:?}"),
        }
    }
    assert_eq!(plant.time_s(), 0.0);
    assert_eq!(format!("{:?}", plant.state()), format!("{before:?}"));
}

#[test]
fn invalid_configs_are_rejected() {
    let bad_dt = PlantConfig {
        dt_s: 0.0,
        ..base_config()
    };
    assert!(matches!(
        Plant::new(bad_dt),
        Err(SimError::InvalidConfig(_))
    ));
    let bad_sub = PlantConfig {
        substeps: 0,
        ..base_config()
    };
    assert!(matches!(
        Plant::new(bad_sub),
        Err(SimError::InvalidConfig(_))
    ));
    let params = SystemParams {
        object_mass_kg: f64::NAN,
        ..SystemParams::default()
    };
    let bad_mass = PlantConfig {
        params,
        ..base_config()
    };
    assert!(matches!(
        Plant::new(bad_mass),
        Err(SimError::InvalidConfig(_))
    ));
    let bad_env = PlantConfig {
        environment: Surface::Flat {
            point: nalgebra::Vector2::new(0.0, 1.0),
            normal: nalgebra::Vector2::new(0.0, -2.0),
        },
        ..base_config()
    };
    assert!(matches!(
        Plant::new(bad_env),
        Err(SimError::InvalidConfig(_))
    ));
    // A grasp 2 that is not where arm 2's end-effector is.
    let mut params = SystemParams::default();
    params.grasp_m[1][0] += 0.01;
    let bad_grasp = PlantConfig {
        params,
        ..base_config()
    };
    assert!(matches!(
        Plant::new(bad_grasp),
        Err(SimError::InvalidConfig(_))
    ));
}

#[test]
fn unheld_chain_falls_under_gravity() {
    // Zero torque: the chain must move, downward, and stay closed.
    let mut plant = Plant::new(base_config()).expect("plant");
    let c0 = plant.state().com;
    for _ in 0..100 {
        plant.step(&[0.0; 6]).expect("step");
    }
    let s = plant.state();
    assert!(s.com[1] < c0[1] - 1e-3, "COM y {} -> {}", c0[1], s.com[1]);
    assert!(s.chain_violation_m < 1e-5, "{}", s.chain_violation_m);
    assert!((plant.time_s() - 0.1).abs() < 1e-12);
}
