//! Tests of the independent reference plant (`common::reference_plant`) and the comparison
//! of the rapier2d-f64 plant (`ahpf_sim::plant`) against it.
//!
//! Run with `--nocapture` to see the measured numbers.

// Index loops spell out the matrix formulas entry by entry.
#![allow(clippy::needless_range_loop)]

mod common;

use common::reference_plant::*;
use nalgebra::Matrix3;

// ---------------------------------------------------------------------------------------
// Small helpers.
// ---------------------------------------------------------------------------------------

/// A deterministic pseudo-random generator (xorshift64*), uniform in [lo, hi).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Prints a slice in `{:.2e}` style.
struct Fmt<'a>(&'a [f64]);

impl std::fmt::LowerExp for Fmt<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = f.precision().unwrap_or(2);
        let parts: Vec<String> = self.0.iter().map(|v| format!("{v:.p$e}")).collect();
        write!(f, "[{}]", parts.join(", "))
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The closed-form model of `docs/regressors.md#dynamics` for our arms (COMs on the link axes):
/// `M = Σ_j Z_j 𝟙_j𝟙_jᵀ + Σ_{k<j} l_kX_j cos ψ (𝟙_k𝟙_jᵀ + 𝟙_j𝟙_kᵀ)`,
/// `C = Σ_{k<j} l_kX_j sin ψ (ω_k 𝟙_j𝟙_kᵀ − ω_j 𝟙_k𝟙_jᵀ)`, `g = g Σ_j X_j C_j 𝟙_j`,
/// written here from the physical parameters only to cross-check the RNE.
fn closed_form_model(arm: usize, q: &[f64; 3], qd: &[f64; 3]) -> (Matrix3<f64>, [f64; 3]) {
    let l = LINK_LENGTHS;
    let m = LINK_MASSES;
    let c = [l[0] / 2.0, l[1] / 2.0, l[2] / 2.0];
    let z = [
        link_inertia(0) + m[0] * c[0] * c[0] + (m[1] + m[2]) * l[0] * l[0],
        link_inertia(1) + m[1] * c[1] * c[1] + m[2] * l[1] * l[1],
        link_inertia(2) + m[2] * c[2] * c[2],
    ];
    let x = [
        m[0] * c[0] + (m[1] + m[2]) * l[0],
        m[1] * c[1] + m[2] * l[1],
        m[2] * c[2],
    ];
    let ind = |j: usize| -> [f64; 3] { std::array::from_fn(|r| if r <= j { 1.0 } else { 0.0 }) };
    let outer = |a: [f64; 3], b: [f64; 3]| Matrix3::from_fn(|r, cc| a[r] * b[cc]);
    let phi = {
        let mut p = [0.0; 3];
        let mut s = BASE_ANGLES[arm];
        for j in 0..3 {
            s += q[j];
            p[j] = s;
        }
        p
    };
    let omega = [qd[0], qd[0] + qd[1], qd[0] + qd[1] + qd[2]];
    let mut mm = Matrix3::zeros();
    let mut cm = Matrix3::zeros();
    for j in 0..3 {
        mm += outer(ind(j), ind(j)) * z[j];
        for k in 0..j {
            let psi = phi[j] - phi[k];
            let lx = l[k] * x[j];
            mm += (outer(ind(k), ind(j)) + outer(ind(j), ind(k))) * (lx * psi.cos());
            cm += (outer(ind(j), ind(k)) * omega[k] - outer(ind(k), ind(j)) * omega[j])
                * (lx * psi.sin());
        }
    }
    let cqd = cm * nalgebra::Vector3::from(*qd);
    let mut h = [cqd[0], cqd[1], cqd[2]];
    for j in 0..3 {
        for r in 0..=j {
            h[r] += G * x[j] * phi[j].cos();
        }
    }
    (mm, h)
}

// ---------------------------------------------------------------------------------------
// Self-tests of the reference plant.
// ---------------------------------------------------------------------------------------

/// The RNE-derived `M` and `C q̇ + g` agree with the closed form of `docs/regressors.md#dynamics`,
/// `M` is symmetric positive definite, and `RNE(q, 0, 0; F; g = 0) = Jᵀ F`.
#[test]
fn rne_matches_closed_form_model() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut worst = [0.0f64; 3];
    for _ in 0..500 {
        for arm in 0..2 {
            let q: [f64; 3] = std::array::from_fn(|_| rng.uniform(-3.0, 3.0));
            let qd: [f64; 3] = std::array::from_fn(|_| rng.uniform(-4.0, 4.0));
            let f: [f64; 3] = std::array::from_fn(|_| rng.uniform(-30.0, 30.0));
            let (mc, hc) = closed_form_model(arm, &q, &qd);
            let mr = arm_mass_matrix(arm, &q);
            let hr = arm_bias(arm, &q, &qd);
            worst[0] = worst[0].max((mr - mc).abs().max());
            worst[0] = worst[0].max((mr - mr.transpose()).abs().max());
            worst[1] = worst[1].max(max_abs_diff(&hr, &hc));
            let jtf = arm_jacobian(arm, &q).transpose() * nalgebra::Vector3::from(f);
            let tr = rne(arm, &q, &[0.0; 3], &[0.0; 3], 0.0, f);
            worst[2] = worst[2].max(max_abs_diff(&tr, jtf.as_slice()));
            assert!(mr.cholesky().is_some(), "M not positive definite at {q:?}");
        }
    }
    println!(
        "RNE vs closed form: |ΔM| {:.2e}, |Δh| {:.2e}, |RNE(F) − JᵀF| {:.2e}",
        worst[0], worst[1], worst[2]
    );
    assert!(worst.iter().all(|w| *w < 1e-12), "{worst:?}");
}

/// The block-eliminated solver used for stepping equals the direct 15×15 augmented solve,
/// at random states near the initial pose (velocities, torques, Baumgarte terms, a weld
/// residual and tip contact all active).
#[test]
fn block_solver_matches_augmented_system() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut p = ReferencePlant::new(Env::flat());
    let (z0, _) = p.state();
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let z: [f64; 9] = std::array::from_fn(|k| z0[k] + rng.uniform(-0.05, 0.05));
        let zd: [f64; 9] = std::array::from_fn(|_| rng.uniform(-2.0, 2.0));
        let tau: [f64; 6] = std::array::from_fn(|_| rng.uniform(-20.0, 20.0));
        p.set_state(z, zd);
        let (zv, zdv) = (z.into(), zd.into());
        let a = p.eval(&zv, &zdv, &tau);
        let b = p.eval_augmented(&zv, &zdv, &tau);
        worst.0 = worst.0.max((a.zdd - b.zdd).abs().max() / b.zdd.abs().max());
        worst.1 = worst
            .1
            .max((a.lambda - b.lambda).abs().max() / b.lambda.abs().max());
        assert_eq!(a.f_tip, b.f_tip);
    }
    println!(
        "block vs augmented solve: relative |Δz̈| {:.2e}, |Δλ| {:.2e}",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-9 && worst.1 < 1e-9, "{worst:?}");
}

/// Initial geometry as in `docs/system.md#parameters`: EE1 = (0.150, 0.59891, 150°),
/// EE2 = (−0.150, 0.59891, 30°), tip at (0, y₀), welds satisfied.
#[test]
fn initial_configuration_matches_design_note() {
    let qs = split(&q_init());
    let e1 = arm_fk(0, &qs[0]).ee();
    let e2 = arm_fk(1, &qs[1]).ee();
    assert!(max_abs_diff(&e1[..2], &[0.150, 0.59891]) < 1e-5, "{e1:?}");
    assert!(max_abs_diff(&e2[..2], &[-0.150, 0.59891]) < 1e-5, "{e2:?}");
    assert!((e1[2] - 150f64.to_radians()).abs() < 1e-12);
    assert!((e2[2] - 30f64.to_radians()).abs() < 1e-12);
    let p = ReferencePlant::new(Env::None);
    let tip = p.tip();
    // The tip vector is rounded to 10 µm: tip y = 0.8979602 vs y₀ = 0.8979611.
    assert!(
        max_abs_diff(&tip, &[0.0, y0(), 0.0]) < 2e-6,
        "{tip:?} vs y0 {}",
        y0()
    );
    assert!(p.constraint_violation() < 1e-15 && p.angle_violation() < 1e-15);
    let w = Weld::initial();
    let dev = max_abs_diff(&w.r_grasp.concat(), &R_GRASP_NOMINAL.concat());
    println!(
        "weld grasp vectors {:?} (nominal {:?}, |Δ| {dev:.2e} m)",
        w.r_grasp, R_GRASP_NOMINAL
    );
    assert!(dev < 1e-15, "{dev}");
    // The IK inverts the chain at the initial tip pose.
    let q = chain_ik(&w, p.tip());
    assert!(max_abs_diff(&q, &q_init()) < 1e-12, "{q:?}");
    // The flat surface lies 30 mm above the tip at x = 0; the disc's lowest point too.
    assert!((Env::flat().penetration([0.0, y0()]).0 + 0.03 / 1.25f64.sqrt()).abs() < 1e-12);
    assert!((Env::disc().penetration([0.0, y0()]).0 + 0.03).abs() < 1e-12);
}

/// Zero torque, no contact: the chain falls freely. Total energy (computed from the link
/// velocities, not from `M`) is conserved and the welds stay closed, with Baumgarte off
/// and with the default Baumgarte terms.
#[test]
fn energy_conserved_zero_torque() {
    for (alpha, beta) in [(0.0, 0.0), (20.0, 20.0)] {
        let mut p = ReferencePlant::new(Env::None);
        p.baumgarte_alpha = alpha;
        p.baumgarte_beta = beta;
        let e0 = p.energy();
        let (mut drift, mut viol, mut aviol, mut moved) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for _ in 0..1000 {
            p.step(&[0.0; 6], 1e-3);
            drift = drift.max((p.energy() - e0).abs());
            viol = viol.max(p.constraint_violation());
            aviol = aviol.max(p.angle_violation());
            moved = moved.max(max_abs_diff(&p.q(), &q_init()));
        }
        let ke: f64 = {
            let (_, zd) = p.state();
            zd.iter().map(|v| v * v).sum::<f64>().sqrt()
        };
        println!(
            "zero torque, Baumgarte α = {alpha}, β = {beta}: |ΔE| max {drift:.3e} J over 1 s \
             (E0 {e0:.4} J), weld violation {viol:.2e} m / {aviol:.2e} rad, joints moved {moved:.3} rad, |ż| {ke:.3}"
        );
        assert!(moved > 0.1, "the chain should fall: moved {moved}");
        assert!(drift < 1e-7, "energy drift {drift} J");
        assert!(
            viol < 1e-9 && aviol < 1e-9,
            "violation {viol} m, {aviol} rad"
        );
    }
}

/// The holding torques `τ = g(q) + J_Dᵀ F_e` for the minimum-norm `F_e` balancing the
/// object keep the plant still; the recovered wrist wrenches equal `F_e` and their vertical
/// components sum to `m_o g`. Same for a particular `F_e` with a 20 N squeeze and internal
/// moments added (the multipliers are unique, so the recovered wrenches must follow).
#[test]
fn static_hold_recovers_chosen_wrenches() {
    let w = Weld::initial();
    let min_norm = min_norm_wrenches(&w, 0.0, [0.0, M_O * G, 0.0]);
    // Internal directions: squeeze along u = (p_e1 − p_e2)/|…|, and equal-and-opposite
    // moments compensated by forces (any F_e with J_oᵀ F_e = 0 is internal).
    let r = grasp_vectors(&w, 0.0);
    let du = [r[0][0] - r[1][0], r[0][1] - r[1][1]];
    let n = (du[0] * du[0] + du[1] * du[1]).sqrt();
    let u = [du[0] / n, du[1] / n];
    let sq = 20.0 / 2f64.sqrt();
    let mut squeezed = min_norm;
    for k in 0..2 {
        squeezed[0][k] -= sq * u[k];
        squeezed[1][k] += sq * u[k];
    }
    squeezed[0][2] += 0.7;
    squeezed[1][2] -= 0.7;
    // Moments 0.7 and −0.7 cancel at the COM; check J_oᵀ(F − F_min) = 0.
    for (label, fe) in [("min-norm", min_norm), ("squeeze + moments", squeezed)] {
        let mut resid = [0.0; 3];
        for i in 0..2 {
            resid[0] += fe[i][0];
            resid[1] += fe[i][1];
            resid[2] += fe[i][2] + r[i][0] * fe[i][1] - r[i][1] * fe[i][0];
        }
        assert!(
            max_abs_diff(&resid, &[0.0, M_O * G, 0.0]) < 1e-12,
            "{label}: {resid:?}"
        );
        let tau = holding_torques(&q_init(), &fe);
        let mut p = ReferencePlant::new(Env::None);
        let mut werr = 0.0f64;
        let mut qerr = 0.0f64;
        let mut sum_err = 0.0f64;
        for _ in 0..1000 {
            p.step(&tau, 1e-3);
            let we = p.wrist_wrenches();
            werr = werr.max(max_abs_diff(&we.concat(), &fe.concat()));
            qerr = qerr.max(max_abs_diff(&p.q(), &q_init()));
            sum_err = sum_err.max((we[0][1] + we[1][1] - M_O * G).abs());
        }
        println!(
            "static ({label}): F_e {fe:?}, τ {tau:?}; over 1 s |Δq| {qerr:.2e} rad, \
             |F_e − chosen| {werr:.2e}, |Σf_y − m_o g| {sum_err:.2e} N"
        );
        assert!(qerr < 1e-12, "{label}: drifted {qerr}");
        // The equilibrium under constant torques is unstable: a 1e-4 N·m error on joint 1
        // is not held by a restoring stiffness but runs away (reported, not asserted).
        let mut tau_p = tau;
        tau_p[0] += 1e-4;
        let mut p = ReferencePlant::new(Env::None);
        let mut dq = Vec::new();
        for k in 1..=1000 {
            p.step(&tau_p, 1e-3);
            if k % 250 == 0 {
                dq.push(max_abs_diff(&p.q(), &q_init()));
            }
        }
        println!(
            "  with τ₁₁ + 1e-4 N·m: |Δq| at 0.25/0.5/0.75/1 s = {:.2e}",
            Fmt(&dq)
        );
        assert!(werr < 1e-10, "{label}: wrench error {werr}");
        assert!(sum_err < 1e-10, "{label}: vertical sum error {sum_err}");
    }
}

/// Static in contact: at the pose with the tip 1 mm inside the flat surface, the holding
/// torques for the penalty force there keep the plant still, and the wrist wrenches
/// balance gravity plus the 30 N contact force.
#[test]
fn static_hold_in_contact() {
    let w = Weld::initial();
    let env = Env::flat();
    let s = 1.25f64.sqrt();
    let tip = [0.01, y0() + 0.03 + 1e-3 * s - 0.005, 0.02];
    let (d, n) = env.penetration([tip[0], tip[1]]);
    assert!((d - 1e-3).abs() < 1e-12);
    let q = chain_ik(&w, tip);
    let o = object_from_tip(tip);
    let ft = env.force([tip[0], tip[1]]);
    let rt = rot(tip[2], R_TIP);
    let fe = min_norm_wrenches(
        &w,
        tip[2],
        [-ft[0], M_O * G - ft[1], -(rt[0] * ft[1] - rt[1] * ft[0])],
    );
    let tau = holding_torques(&q, &fe);
    let mut p = ReferencePlant::new(env);
    let mut z = [0.0; 9];
    z[..6].copy_from_slice(&q);
    z[6..].copy_from_slice(&o);
    p.set_state(z, [0.0; 9]);
    assert!(
        p.constraint_violation() < 1e-12,
        "{}",
        p.constraint_violation()
    );
    let (mut qerr, mut werr) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        p.step(&tau, 1e-3);
        qerr = qerr.max(max_abs_diff(&p.q(), &q));
        werr = werr.max(max_abs_diff(&p.wrist_wrenches().concat(), &fe.concat()));
    }
    let we = p.wrist_wrenches();
    let fsum = [
        we[0][0] + we[1][0] + ft[0],
        we[0][1] + we[1][1] + ft[1] - M_O * G,
    ];
    println!(
        "static in contact: λ_t {:.3} N (n {n:?}), |Δq| {qerr:.2e}, |F_e − chosen| {werr:.2e}, \
         residual force {fsum:?}",
        K_T * d
    );
    assert!(qerr < 1e-10 && werr < 1e-8);
    assert!(fsum.iter().all(|v| v.abs() < 1e-8));
}

// ---------------------------------------------------------------------------------------
// Closed-loop scenarios: one joint-space control law, run on each plant's own state.
// ---------------------------------------------------------------------------------------

/// Control period, s.
const DT: f64 = 1e-3;

/// Depth the tip reference goes into the environment, m (30 N at K_t = 30000 N/m).
const PEN: f64 = 1e-3;

/// Quintic smoothstep `10u³ − 15u⁴ + 6u⁵` on [0, 1], clamped.
fn s5(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// A closed-loop test case: an environment and a desired tip pose `(x_t, y_t, θ_o)(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scenario {
    /// Rise 30 mm from (0, y₀) to 1 mm inside the sloped ceiling (S2's surface) over 0.5 s,
    /// then slide 60 mm along it keeping the 1 mm over 1.5 s; the object turns by −0.08 rad
    /// over the 2 s. The tip touches the surface at about 0.42 s.
    FlatContact,
    /// Rise to 1 mm inside S3's disc at its lowest point over 0.5 s, then slide 0.12 rad
    /// around it over 1.5 s; the object turns by +0.06 rad.
    DiscContact,
    /// Free space, faster: 60 mm × 40 mm (1 − cos) excursions at 0.8 and 1.2 Hz and a
    /// ±0.1 rad turn at 1 Hz (joint rates up to ~1 rad/s, exercising the velocity terms).
    FreeFast,
}

impl Scenario {
    fn env(self) -> Env {
        match self {
            Scenario::FlatContact => Env::flat(),
            Scenario::DiscContact => Env::disc(),
            Scenario::FreeFast => Env::None,
        }
    }

    fn tip_reference(self, t: f64) -> [f64; 3] {
        match self {
            Scenario::FlatContact => {
                // Line 1 mm inside the surface x/2 + y = y₀ + 0.03 (penetration along n).
                let y_line = |x: f64| y0() + 0.03 + PEN * 1.25f64.sqrt() - 0.5 * x;
                let th = -0.08 * s5(t / 2.0);
                if t < 0.5 {
                    [0.0, y0() + s5(t / 0.5) * (y_line(0.0) - y0()), th]
                } else {
                    let x = -0.06 * s5((t - 0.5) / 1.5);
                    [x, y_line(x), th]
                }
            }
            Scenario::DiscContact => {
                // Circle of radius 0.4 − 1 mm about the disc centre (0, y₀ + 0.43).
                let (cy, r) = (y0() + 0.43, 0.4 - PEN);
                let th = 0.06 * s5(t / 2.0);
                if t < 0.5 {
                    [0.0, y0() + s5(t / 0.5) * (cy - r - y0()), th]
                } else {
                    let psi = 0.12 * s5((t - 0.5) / 1.5);
                    [-r * psi.sin(), cy - r * psi.cos(), th]
                }
            }
            Scenario::FreeFast => {
                let w = 2.0 * std::f64::consts::PI;
                [
                    0.06 * (1.0 - (0.8 * w * t).cos()),
                    y0() - 0.04 * (1.0 - (1.2 * w * t).cos()),
                    0.1 * (1.0 * w * t).sin() * s5(t / 0.2),
                ]
            }
        }
    }
}

/// The joint-space control law, identical for both plants and closed on each plant's own
/// joint state: `τ = τ_ff(t) + K_p (q_d − q) + K_d (q̇_d − q̇)`, with `q_d(t)` the chain IK
/// of the tip reference, `q̇_d` by central differences, and `τ_ff(t)` the static holding
/// torques along the reference (`g(q_d) + J_Dᵀ F_e`) for gravity plus the penalty force of the
/// reference's own penetration (minimum-norm wrist wrenches). `τ_ff` depends on time only.
struct Pd {
    scenario: Scenario,
    weld: Weld,
    kp: f64,
    kd: f64,
}

impl Pd {
    fn new(scenario: Scenario) -> Self {
        Pd {
            scenario,
            weld: Weld::initial(),
            kp: 300.0,
            kd: 8.0,
        }
    }

    fn reference(&self, t: f64) -> ([f64; 6], [f64; 6], [f64; 6]) {
        let q_of = |t: f64| chain_ik(&self.weld, self.scenario.tip_reference(t));
        let q_d = q_of(t);
        let h = 1e-6;
        let (qp, qm) = (q_of(t + h), q_of(t - h));
        let v_d: [f64; 6] = std::array::from_fn(|k| (qp[k] - qm[k]) / (2.0 * h));
        let tip = self.scenario.tip_reference(t);
        let ft = self.scenario.env().force([tip[0], tip[1]]);
        let rt = rot(tip[2], R_TIP);
        let fe = min_norm_wrenches(
            &self.weld,
            tip[2],
            [-ft[0], M_O * G - ft[1], -(rt[0] * ft[1] - rt[1] * ft[0])],
        );
        (q_d, v_d, holding_torques(&q_d, &fe))
    }

    fn torque(&self, t: f64, q: &[f64; 6], qd: &[f64; 6]) -> [f64; 6] {
        let (q_d, v_d, ff) = self.reference(t);
        std::array::from_fn(|k| ff[k] + self.kp * (q_d[k] - q[k]) + self.kd * (v_d[k] - qd[k]))
    }
}

/// One closed-loop sample of a plant: joints and wrist wrenches after a step.
type Sample = ([f64; 6], [[f64; 3]; 2]);

/// Trajectory statistics of two runs of the same scenario.
#[derive(Debug)]
struct Comparison {
    /// Largest joint difference over all joints and samples, rad.
    max_dq: f64,
    /// RMS of the wrench difference per component (f_x1, f_y1, τ_1, f_x2, f_y2, τ_2).
    rms_df: [f64; 6],
    /// Largest wrench difference, any component, any sample.
    max_df: f64,
}

fn compare_samples(a: &[Sample], b: &[Sample]) -> Comparison {
    let (mut max_dq, mut max_df) = (0.0f64, 0.0f64);
    let mut sum_sq = [0.0f64; 6];
    for ((qa, fa), (qb, fb)) in a.iter().zip(b) {
        max_dq = max_dq.max(max_abs_diff(qa, qb));
        let (fa, fb) = (fa.concat(), fb.concat());
        for c in 0..6 {
            let d = fa[c] - fb[c];
            sum_sq[c] += d * d;
            max_df = max_df.max(d.abs());
        }
    }
    let n = a.len().min(b.len()) as f64;
    Comparison {
        max_dq,
        rms_df: std::array::from_fn(|c| (sum_sq[c] / n).sqrt()),
        max_df,
    }
}

/// What a reference run did, to check that a scenario is non-trivial.
#[derive(Debug)]
struct RunInfo {
    /// Largest joint excursion (max − min over the run, worst joint), rad.
    joint_range: f64,
    /// Largest joint rate, rad/s.
    max_rate: f64,
    /// Largest tip penetration, m (−∞ without contact).
    max_pen: f64,
    /// Contact force magnitude at the end, N.
    final_contact_n: f64,
    /// Largest weld violation, m.
    max_violation: f64,
}

/// Run `scenario` on the reference plant for `duration` with RK4 sub-steps `substep_s`.
fn run_reference(scenario: Scenario, duration: f64, substep_s: f64) -> (Vec<Sample>, RunInfo) {
    let pd = Pd::new(scenario);
    let env = scenario.env();
    let mut rp = ReferencePlant::new(env);
    rp.substep_s = substep_s;
    let n = (duration / DT).round() as usize;
    let mut out = Vec::with_capacity(n);
    let (mut qmin, mut qmax) = ([f64::INFINITY; 6], [f64::NEG_INFINITY; 6]);
    let (mut max_rate, mut max_pen, mut max_violation) = (0.0f64, f64::NEG_INFINITY, 0.0f64);
    for k in 0..n {
        let tau = pd.torque(k as f64 * DT, &rp.q(), &rp.qd());
        rp.step(&tau, DT);
        let q = rp.q();
        for j in 0..6 {
            qmin[j] = qmin[j].min(q[j]);
            qmax[j] = qmax[j].max(q[j]);
        }
        max_rate = rp.qd().iter().fold(max_rate, |m, v| m.max(v.abs()));
        let tip = rp.tip();
        max_pen = max_pen.max(env.penetration([tip[0], tip[1]]).0);
        max_violation = max_violation.max(rp.constraint_violation());
        out.push((q, rp.wrist_wrenches()));
    }
    let f = rp.tip_force();
    let info = RunInfo {
        joint_range: (0..6).map(|j| qmax[j] - qmin[j]).fold(0.0, f64::max),
        max_rate,
        max_pen,
        final_contact_n: f[0].hypot(f[1]),
        max_violation,
    };
    (out, info)
}

/// The reference plant's own discretisation error in the closed-loop scenarios is far
/// below the comparison tolerances: 0.1 ms RK4 sub-steps against 50 µs.
#[test]
fn reference_converged_in_closed_loop() {
    for scenario in [Scenario::FlatContact, Scenario::FreeFast] {
        let (a, info) = run_reference(scenario, 2.0, 1e-4);
        let (b, _) = run_reference(scenario, 2.0, 5e-5);
        let c = compare_samples(&a, &b);
        println!("reference 0.1 ms vs 50 µs sub-steps, {scenario:?}: {c:?}; run {info:?}");
        assert!(c.max_dq < 1e-9 && c.max_df < 1e-5, "{c:?}");
    }
}

// ---------------------------------------------------------------------------------------
// The rapier plant against the reference plant.
// ---------------------------------------------------------------------------------------

mod vs_rapier {
    use super::*;
    use ahpf_core::surface::Surface;
    use ahpf_sim::plant::{Plant, PlantConfig, PlantLayout, SystemParams};
    use nalgebra::Vector2;

    use super::common::layout::base_config;

    /// The rapier plant with `substeps` and otherwise the default solver settings.
    fn rapier(env: Env, substeps: usize) -> Plant {
        rapier_with(
            env,
            PlantConfig {
                substeps,
                ..base_config()
            },
        )
    }

    /// The rapier plant with the solver settings of `cfg` (its environment, params and
    /// period are replaced by the test's).
    fn rapier_with(env: Env, cfg: PlantConfig) -> Plant {
        let environment = match env {
            Env::None => Surface::None,
            Env::Flat { point, normal } => Surface::Flat {
                point: Vector2::from(point),
                normal: Vector2::from(normal),
            },
            Env::Disc { centre, radius } => Surface::Disc {
                centre: Vector2::from(centre),
                radius,
            },
        };
        Plant::new(PlantConfig {
            params: SystemParams::default(),
            environment,
            dt_s: DT,
            ..cfg
        })
        .expect("rapier plant")
    }

    /// Run `scenario` on the rapier plant with `substeps` pipeline steps per 1 ms; also
    /// returns the largest loop-closure violation it reported, m.
    fn run_rapier(scenario: Scenario, duration: f64, substeps: usize) -> (Vec<Sample>, f64) {
        run_rapier_with(
            scenario,
            duration,
            PlantConfig {
                substeps,
                ..base_config()
            },
        )
    }

    /// [`run_rapier`] with the solver settings of `cfg`.
    fn run_rapier_with(scenario: Scenario, duration: f64, cfg: PlantConfig) -> (Vec<Sample>, f64) {
        try_run_rapier(scenario, duration, cfg).expect("rapier step")
    }

    /// [`run_rapier_with`], returning the plant's error if it diverges.
    fn try_run_rapier(
        scenario: Scenario,
        duration: f64,
        cfg: PlantConfig,
    ) -> Result<(Vec<Sample>, f64), ahpf_sim::plant::SimError> {
        let pd = Pd::new(scenario);
        let mut sp = rapier_with(scenario.env(), cfg);
        let n = (duration / DT).round() as usize;
        let mut out = Vec::with_capacity(n);
        let mut chain = 0.0f64;
        for k in 0..n {
            let s = sp.state();
            let tau = pd.torque(k as f64 * DT, &s.q, &s.qd);
            sp.step(&tau)?;
            let s = sp.state();
            chain = chain.max(s.chain_violation_m);
            out.push((s.q, s.f_e));
        }
        Ok((out, chain))
    }

    /// Static: with the reference plant's holding torques (minimum-norm `F_e` balancing
    /// the object's weight), the rapier plant stays still, its wrist wrenches equal the
    /// chosen `F_e`, and their vertical components sum to `m_o g`.
    ///
    /// The equilibrium under constant torques is unstable (see
    /// `static_hold_recovers_chosen_wrenches`: a 1e-4 N·m torque error grows exponentially),
    /// so the run is kept short (0.3 s) and the stillness bar is loose; the first few steps
    /// (rapier's cold-started loop joint) are reported separately from the settled wrenches.
    #[test]
    fn rapier_static_wrenches() {
        let w = Weld::initial();
        let fe = min_norm_wrenches(&w, 0.0, [0.0, M_O * G, 0.0]);
        let tau = holding_torques(&q_init(), &fe);
        let mut failures = Vec::new();
        for substeps in [1, 2, 4, 8] {
            let mut sp = rapier(Env::None, substeps);
            let (mut qerr, mut werr0, mut werr, mut sum_err0, mut sum_err) =
                (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for k in 0..300 {
                sp.step(&tau).expect("rapier step");
                let s = sp.state();
                qerr = qerr.max(max_abs_diff(&s.q, &q_init()));
                let we = max_abs_diff(&s.f_e.concat(), &fe.concat());
                let se = (s.f_e[0][1] + s.f_e[1][1] - M_O * G).abs();
                if k < 10 {
                    werr0 = werr0.max(we);
                    sum_err0 = sum_err0.max(se);
                } else {
                    werr = werr.max(we);
                    sum_err = sum_err.max(se);
                }
            }
            let s = sp.state();
            println!(
                "rapier static, {substeps} substeps, 0.3 s: |Δq| max {qerr:.2e} rad; first 10 \
                 steps: |F_e − F_e,ref| max {werr0:.3e}, |Σf_y − m_o g| max {sum_err0:.3e} N; \
                 after: |F_e − F_e,ref| max {werr:.3e}, |Σf_y − m_o g| max {sum_err:.3e} N; \
                 F_e at 0.3 s {:?} vs {fe:?}",
                s.f_e
            );
            if qerr > 1e-5 || werr > 1e-3 || sum_err > 1e-4 {
                failures.push(format!(
                    "{substeps} substeps: |Δq| {qerr:.3e} rad (bar 1e-5), |F_e − F_e,ref| \
                     {werr:.3e} (bar 1e-3), |Σf_y − m_o g| {sum_err:.3e} N (bar 1e-4)"
                ));
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    }

    /// The bar, per scenario and substep count: the same joint PD closed on each plant's
    /// own state over 2 s, joints within 1e-3 rad at every sample, wrist wrenches within
    /// 0.1 RMS per component (N for forces, N·m for moments). Failures are collected and
    /// reported with the measured numbers.
    fn check(scenario: Scenario, substeps_list: &[usize]) {
        let (reference, info) = run_reference(scenario, 2.0, DEFAULT_SUBSTEP_S);
        println!("{scenario:?} reference run: {info:?}");
        assert!(info.joint_range > 0.05, "motion too small: {info:?}");
        assert!(info.max_violation < 1e-9, "{info:?}");
        if scenario.env() != Env::None {
            assert!(
                info.max_pen > 0.5e-3 && info.final_contact_n > 10.0,
                "{info:?}"
            );
        } else {
            assert!(info.max_rate > 1.0, "not fast: {info:?}");
        }
        let mut failures = Vec::new();
        for &substeps in substeps_list {
            let (rapier, chain) = run_rapier(scenario, 2.0, substeps);
            let c = compare_samples(&reference, &rapier);
            let rms_max = c.rms_df.iter().copied().fold(0.0, f64::max);
            println!(
                "{scenario:?}, rapier {substeps} substeps vs reference: max |Δq| {:.3e} rad, \
                 wrench RMS {:.3e} (per component {:.2e}), max |ΔF| {:.3e}, rapier loop \
                 violation max {:.2e} m",
                c.max_dq,
                rms_max,
                Fmt(&c.rms_df),
                c.max_df,
                chain
            );
            if c.max_dq > 1e-3 || rms_max > 0.1 {
                failures.push(format!(
                    "{scenario:?}, {substeps} substeps: max |Δq| {:.3e} rad (bar 1e-3), \
                     max wrench RMS {rms_max:.3e} (bar 0.1)",
                    c.max_dq
                ));
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    }

    /// The test: tip pushed 1 mm into the flat surface and slid along it.
    #[test]
    fn rapier_matches_reference_flat_contact() {
        check(Scenario::FlatContact, &[1, 2, 4, 8]);
    }

    /// The same on the disc (S3's environment).
    #[test]
    fn rapier_matches_reference_disc_contact() {
        check(Scenario::DiscContact, &[1, 4]);
    }

    /// Faster motion in free space.
    #[test]
    fn rapier_matches_reference_free_fast() {
        check(Scenario::FreeFast, &[1, 4]);
    }

    /// The default solver setting (`PlantConfig::default()`, the simulator's) meets the bars
    /// of `check` with a margin of 1.5 in all three scenarios: joints within 0.67e-3 rad,
    /// wrench RMS within 0.067 (measured at 1 substep × 8 iterations: 5.0e-4 rad, 0.061).
    #[test]
    fn default_setting_meets_bars_with_margin() {
        let mut failures = Vec::new();
        for scenario in [
            Scenario::FlatContact,
            Scenario::DiscContact,
            Scenario::FreeFast,
        ] {
            let (reference, _) = run_reference(scenario, 2.0, DEFAULT_SUBSTEP_S);
            let (rapier, chain) = run_rapier_with(scenario, 2.0, base_config());
            let c = compare_samples(&reference, &rapier);
            let rms_max = c.rms_df.iter().copied().fold(0.0, f64::max);
            println!(
                "{scenario:?}, default setting: max |Δq| {:.3e} rad, wrench RMS {rms_max:.3e}, \
                 loop violation {chain:.2e} m",
                c.max_dq
            );
            if c.max_dq > 1e-3 / 1.5 || rms_max > 0.1 / 1.5 {
                failures.push(format!("{scenario:?}: {c:?}"));
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    }

    /// The accuracy/speed curve of `docs/performance.md`: every solver setting against
    /// the reference plant in the three scenarios, printed as a markdown table (worst of the
    /// three: max |Δq| over 2 s, largest per-component wrench RMS, largest loop violation).
    /// A measurement, not a check; run with
    /// `cargo test --release -p ahpf-sim --test reference_plant -- --ignored --nocapture curve`.
    #[test]
    #[ignore = "measurement for docs/performance.md (~1 min)"]
    fn accuracy_curve() {
        let mut settings = Vec::new();
        for substeps in [1, 2, 4, 8] {
            for iters in [1, 2, 4, 8] {
                settings.push((substeps, iters, 1, false));
            }
        }
        settings.extend([
            (1, 8, 1, true),
            (1, 2, 1, true),
            (1, 8, 0, false),
            (1, 8, 2, false),
        ]);
        print_curve(PlantLayout::MultibodyLoop, &settings);
    }

    /// The same curve for layout A (`PlantLayout::ImpulseJoints`: every joint an impulse
    /// joint); run with `… -- --ignored --nocapture accuracy_curve_layout_a`.
    #[test]
    #[ignore = "measurement for docs/performance.md (~1 min)"]
    fn accuracy_curve_layout_a() {
        let mut settings = Vec::new();
        for substeps in [1, 2, 4, 8] {
            for iters in [1, 2, 4, 8, 16] {
                settings.push((substeps, iters, 1, false));
            }
        }
        settings.extend([(1, 24, 1, false), (1, 32, 1, false)]);
        settings.extend([(1, 8, 1, true), (2, 8, 1, true), (2, 4, 1, true)]);
        print_curve(PlantLayout::ImpulseJoints, &settings);
    }

    /// Prints the accuracy table of `layout` for the settings
    /// `(substeps, PGS iterations, stabilization iterations, warm-start)`.
    fn print_curve(layout: PlantLayout, settings: &[(usize, usize, usize, bool)]) {
        let scenarios = [
            Scenario::FlatContact,
            Scenario::DiscContact,
            Scenario::FreeFast,
        ];
        let refs: Vec<_> = scenarios
            .iter()
            .map(|&s| run_reference(s, 2.0, DEFAULT_SUBSTEP_S).0)
            .collect();
        println!("layout {}:", layout.name());
        println!(
            "| substeps | PGS iterations | stabilization | warm-start | max abs dq (rad) | \
             wrench RMS (N, N m) | loop violation (m) | bars |"
        );
        println!("|---|---|---|---|---|---|---|---|");
        for &(substeps, iters, stab, warm) in settings {
            let cfg = PlantConfig {
                substeps,
                solver_iterations: iters,
                stabilization_iterations: stab,
                warmstart_joints: warm,
                layout,
                ..PlantConfig::default()
            };
            let (mut dq, mut rms, mut chain) = (0.0f64, 0.0f64, 0.0f64);
            let mut diverged = None;
            for (s, r) in scenarios.iter().zip(&refs) {
                match try_run_rapier(*s, 2.0, cfg.clone()) {
                    Ok((run, ch)) => {
                        let c = compare_samples(r, &run);
                        dq = dq.max(c.max_dq);
                        rms = rms.max(c.rms_df.iter().copied().fold(0.0, f64::max));
                        chain = chain.max(ch);
                    }
                    Err(e) => diverged = Some(format!("{s:?}: {e}")),
                }
            }
            if let Some(e) = diverged {
                println!("| {substeps} | {iters} | {stab} | {warm} | – | – | – | FAIL ({e}) |");
                continue;
            }
            let ok = if dq <= 1e-3 && rms <= 0.1 {
                "pass"
            } else {
                "FAIL"
            };
            println!(
                "| {substeps} | {iters} | {stab} | {warm} | {dq:.2e} | {rms:.2e} | {chain:.1e} | {ok} |"
            );
        }
    }
}
