//! Dynamic self-checks: during motion each wrist wrench must equal what the arm's own
//! inverse dynamics says its end-effector pushes on the object,
//! `J_iᵀ F_ei = τ_i − (M_i q̈_i + C_i q̇_i + g_i)`, computed here from scratch (moments about
//! each joint of the links' inertial and gravity forces) with `q̈` from central differences of
//! the plant's joint rates. This checks both the loop-joint impulses (arm 2) and the
//! Newton–Euler recovery of arm 1's wrench while the chain accelerates, in free space and in
//! contact; and that the object's inertia reaches the dynamics (the rapier layout-B bug).

#![allow(clippy::needless_range_loop)] // index loops mirror the equations here

use ahpf_core::surface::Surface;
use ahpf_sim::environment;
use ahpf_sim::plant::{Plant, PlantConfig, PlantState, SystemParams};

#[path = "common/layout.rs"]
mod layout;
use layout::base_config;

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// `J_iᵀ F_ei` from arm `arm`'s inverse dynamics at `(q, q̇, q̈)` under torques `tau`.
fn jt_fe_from_inverse_dynamics(
    p: &SystemParams,
    arm: usize,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &[f64],
) -> [f64; 3] {
    let l = p.link_lengths_m;
    let (mut phi, mut w, mut al) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut a, mut b, mut c) = (p.base_angle_rad[arm], 0.0, 0.0);
    for j in 0..3 {
        a += q[j];
        b += qd[j];
        c += qdd[j];
        phi[j] = a;
        w[j] = b;
        al[j] = c;
    }
    // Joint origins, COM positions and COM accelerations.
    let mut o = [[0.0; 2]; 3];
    let mut pc = [[0.0; 2]; 3];
    let mut ac = [[0.0; 2]; 3];
    let mut pj = p.base_pos_m[arm];
    let mut aj = [0.0, 0.0];
    for j in 0..3 {
        let (s, co) = phi[j].sin_cos();
        o[j] = pj;
        let acc_at = |r: f64| {
            [
                aj[0] + r * (-al[j] * s - w[j] * w[j] * co),
                aj[1] + r * (al[j] * co - w[j] * w[j] * s),
            ]
        };
        pc[j] = [pj[0] + p.link_com_m[j] * co, pj[1] + p.link_com_m[j] * s];
        ac[j] = acc_at(p.link_com_m[j]);
        let next = acc_at(l[j]);
        pj = [pj[0] + l[j] * co, pj[1] + l[j] * s];
        aj = next;
    }
    let g = [0.0, -p.gravity_mps2];
    let mut out = [0.0; 3];
    for k in 0..3 {
        let mut need = 0.0;
        for j in k..3 {
            let m = p.link_masses_kg[j];
            let f = [m * (ac[j][0] - g[0]), m * (ac[j][1] - g[1])];
            let r = [pc[j][0] - o[k][0], pc[j][1] - o[k][1]];
            need += cross(r, f) + p.link_inertias_kgm2[j] * al[j];
        }
        out[k] = tau[k] - need;
    }
    out
}

/// `J_iᵀ F` from the wrench `F` (world, at the end-effector `e`) by moments about each joint.
fn jt_times(p: &SystemParams, arm: usize, q: &[f64], f: [f64; 3]) -> [f64; 3] {
    let mut pts = [[0.0; 2]; 4];
    pts[0] = p.base_pos_m[arm];
    let mut a = p.base_angle_rad[arm];
    for j in 0..3 {
        a += q[j];
        pts[j + 1] = [
            pts[j][0] + p.link_lengths_m[j] * a.cos(),
            pts[j][1] + p.link_lengths_m[j] * a.sin(),
        ];
    }
    let e = pts[3];
    let mut out = [0.0; 3];
    for k in 0..3 {
        out[k] = f[2] + cross([e[0] - pts[k][0], e[1] - pts[k][1]], [f[0], f[1]]);
    }
    out
}

/// Smooth excitation: a gravity-ish hold, each arm pushing `push` (N, world) at its
/// end-effector, joint PD toward the start, sinusoids.
fn torques(p: &SystemParams, t: f64, s: &PlantState, q0: &[f64; 6], push: [f64; 2]) -> [f64; 6] {
    let ff = [9.3, 2.9, 0.3, -9.3, -2.9, -0.3];
    let mut tau = [0.0; 6];
    for arm in 0..2 {
        let jt = jt_times(p, arm, &s.q[3 * arm..3 * arm + 3], [push[0], push[1], 0.0]);
        for j in 0..3 {
            let i = 3 * arm + j;
            let wob = 0.6 * (2.0 * core::f64::consts::PI * (0.7 + 0.3 * i as f64) * t).sin();
            tau[i] = ff[i] + jt[j] + wob + 60.0 * (q0[i] - s.q[i]) - 3.0 * s.qd[i];
        }
    }
    tau
}

struct Run {
    states: Vec<PlantState>,
    taus: Vec<[f64; 6]>,
}

fn run(cfg: PlantConfig, n: usize, push: [f64; 2]) -> Run {
    let p = cfg.params.clone();
    let mut plant = Plant::new(cfg).expect("plant");
    let q0 = plant.state().q;
    let mut states = vec![plant.state()];
    let mut taus = Vec::new();
    for k in 0..n {
        let s = plant.state();
        let tau = torques(&p, k as f64 * 1e-3, &s, &q0, push);
        plant.step(&tau).expect("step");
        taus.push(tau);
        states.push(plant.state());
    }
    Run { states, taus }
}

/// Max over steps and joints of |J_iᵀF_ei(plant) − J_iᵀF_ei(inverse dynamics)| (N·m), and the
/// RMS joint acceleration seen (rad/s²). The first 0.2 s are skipped: the torques jump at
/// t = 0 and central differences of q̇ do not resolve that jerk. What remains is the
/// O(dt²) error of the differences (it does not shrink with more substeps: 5.0 / 4.4 / 4.1
/// mN·m at 1 / 4 / 16 substeps).
fn wrench_consistency(p: &SystemParams, r: &Run) -> (f64, f64) {
    let dt = 1e-3;
    let mut worst: f64 = 0.0;
    let mut acc2 = 0.0;
    let mut cnt = 0.0;
    for k in 200..r.states.len() - 1 {
        let s = &r.states[k];
        let mut qdd = [0.0; 6];
        for i in 0..6 {
            qdd[i] = (r.states[k + 1].qd[i] - r.states[k - 1].qd[i]) / (2.0 * dt);
            acc2 += qdd[i] * qdd[i];
            cnt += 1.0;
        }
        // The wrench sampled at step k acted under the torque held over step k (taus[k-1]).
        let tau = &r.taus[k - 1];
        for arm in 0..2 {
            let sl = 3 * arm..3 * arm + 3;
            let id = jt_fe_from_inverse_dynamics(
                p,
                arm,
                &s.q[sl.clone()],
                &s.qd[sl.clone()],
                &qdd[sl.clone()],
                &tau[sl.clone()],
            );
            let pl = jt_times(p, arm, &s.q[sl], s.f_e[arm]);
            for j in 0..3 {
                worst = worst.max((id[j] - pl[j]).abs());
            }
        }
    }
    (worst, (acc2 / cnt).sqrt())
}

#[test]
fn wrist_wrenches_match_arm_inverse_dynamics_in_free_motion() {
    let cfg = base_config();
    let p = cfg.params.clone();
    let r = run(cfg, 1500, [0.0, 0.0]);
    let (err, acc) = wrench_consistency(&p, &r);
    let moved = (0..6)
        .map(|i| (r.states.last().map_or(0.0, |s| s.q[i]) - r.states[0].q[i]).abs())
        .fold(0.0, f64::max);
    eprintln!("free: max |JᵀF error| {err:.3e} N·m, RMS q̈ {acc:.3} rad/s², moved {moved:.3} rad");
    assert!(
        acc > 0.3,
        "the excitation must actually accelerate the chain"
    );
    assert!(err < 0.02, "{err}");
}

#[test]
fn wrist_wrenches_match_arm_inverse_dynamics_in_contact() {
    // A flat surface (S2's slope) 2 mm into the tip: ~60 N of contact that varies as it moves.
    let Surface::Flat { normal: n, .. } = environment::s2_flat() else {
        panic!("flat")
    };
    let tip = Plant::new(base_config()).expect("plant").state().x_t;
    let d0 = 2e-3;
    let cfg = PlantConfig {
        environment: Surface::Flat {
            point: nalgebra::Vector2::new(tip[0] + d0 * n[0], tip[1] + d0 * n[1]),
            normal: n,
        },
        ..base_config()
    };
    let p = cfg.params.clone();
    let k = p.contact_stiffness_n_per_m;
    // Each arm pushes against half the initial contact force.
    let r = run(cfg, 1500, [-0.5 * k * d0 * n[0], -0.5 * k * d0 * n[1]]);
    let (err, acc) = wrench_consistency(&p, &r);
    let fmax = r.states[200..]
        .iter()
        .map(|s| s.contact_force[0].hypot(s.contact_force[1]))
        .fold(0.0, f64::max);
    // (The tip bounces briefly at the start, before 0.05 s; the check window starts at 0.2 s.)
    let fmin = r.states[200..]
        .iter()
        .map(|s| s.contact_force[0].hypot(s.contact_force[1]))
        .fold(f64::MAX, f64::min);
    eprintln!(
        "contact: max |JᵀF error| {err:.3e} N·m, RMS q̈ {acc:.3}, contact {fmin:.1}..{fmax:.1} N"
    );
    assert!(
        fmin > 1.0 && fmax > fmin + 1.0,
        "contact must persist and vary"
    );
    assert!(err < 0.02, "{err}");
}

#[test]
fn object_inertia_reaches_the_dynamics() {
    // rapier's layout B ignored the object's inertia; here changing it must change the motion.
    let base = base_config();
    let heavy = PlantConfig {
        params: SystemParams {
            object_inertia_kgm2: 0.2,
            ..SystemParams::default()
        },
        ..base_config()
    };
    let fall = |cfg: PlantConfig| {
        let mut plant = Plant::new(cfg).expect("plant");
        for _ in 0..200 {
            plant.step(&[0.0; 6]).expect("step");
        }
        plant.state()
    };
    let a = fall(base);
    let b = fall(heavy);
    let da = (a.object_angle - b.object_angle).abs();
    eprintln!(
        "falling 0.2 s: object angle {:.4} rad with I_o = 0.02, {:.4} rad with 0.2",
        a.object_angle, b.object_angle
    );
    assert!(da > 0.1 * a.object_angle.abs().max(1e-3), "{da}");
}

#[test]
fn chain_stays_closed_when_falling() {
    // Unactuated fall for 0.5 s: the loop must hold and the state stay finite.
    let mut plant = Plant::new(base_config()).expect("plant");
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        plant.step(&[0.0; 6]).expect("step");
        worst = worst.max(plant.state().chain_violation_m);
    }
    eprintln!("fall: max loop violation {worst:.3e} m");
    assert!(worst < 1e-4, "{worst}");
}
