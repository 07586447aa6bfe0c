//! An independent reference plant for validating the rapier2d-f64 simulator.
//!
//! The system is the one of `docs/system.md#parameters`: two identical 3R arms in the vertical
//! plane (gravity `g = 9.81` along −y) rigidly welded at their end-effectors to one object,
//! which may touch a known environment at its tip through a frictionless penalty spring
//! `K_t = 30000 N/m`.
//!
//! Formulation (deliberately independent of `docs/regressors.md` and of any physics engine):
//!
//! * **Coordinates.** `z = (q₁₁, q₁₂, q₁₃, q₂₁, q₂₂, q₂₃, x_o, y_o, θ_o)`: the six joint
//!   angles plus the object as a free planar rigid body (COM position and angle).
//! * **Arm dynamics** by a planar recursive Newton–Euler algorithm ([`rne`]): the mass
//!   matrix column by column `M e_k = RNE(q, 0, e_k; g = 0)`, the bias
//!   `h(q, q̇) = C(q, q̇) q̇ + g(q) = RNE(q, q̇, 0; g)`, and `RNE(q, 0, 0; F; g = 0) = Jᵀ F`
//!   for a wrench `F` that the end-effector exerts on the next body.
//! * **Object dynamics** at the COM: `diag(m_o, m_o, I_o) ẍ_o = (0, −m_o g, 0) + Q_t + Q_c`
//!   (no velocity term for a planar body described at its COM), `Q_t` the penalty force at
//!   the tip as a generalized force, `Q_c` the weld forces.
//! * **Weld constraints** (6, holonomic): for arm `i`,
//!   `Φ_i = (p_ei(q_i) − p_o − R(θ_o) r_gi,  φ_i3(q_i) − θ_o − δ_i) = 0`, with `r_gi` the
//!   grasp point in the object frame and `δ_i` the relative angle, both fixed at t = 0.
//! * **DAE** (index-1 form with Baumgarte stabilisation), per RK4 stage:
//!   `[[M, −Φ_zᵀ], [Φ_z, 0]] [z̈; λ] = [Q(z, ż, τ); −Φ̇_z ż − 2α Φ̇ − β² Φ]`, so that the
//!   constraint force is `Φ_zᵀ λ`. On arm `i` it is `J_iᵀ λ_i`, i.e. the object pushes the
//!   end-effector with the wrench `λ_i`; the wrench end-effector `i` exerts on the object
//!   (world axes, at the grasp point) is therefore `F_ei = −λ_i`.
//!   [`ReferencePlant::eval`] solves it by block elimination (`M` is block diagonal:
//!   `(Φ_z M⁻¹ Φ_zᵀ) λ = rhs − Φ_z M⁻¹ Q`, then `z̈ = M⁻¹(Q + Φ_zᵀ λ)`);
//!   [`ReferencePlant::eval_augmented`] solves the 15×15 system directly from separately
//!   written `Φ`, `Φ_z`, `Φ̇_z ż`, and a test checks that the two agree.
//! * **Contact** is re-evaluated at every RK4 stage (the penalty force is a function of the
//!   state, not held over a step).
//!
//! Torque convention: `τ_ij` acts on link `j` of arm `i` (and its reaction on link `j − 1`
//! or on the base), positive counter-clockwise. Sub-steps are classical RK4 (default 0.1 ms)
//! with the torque held constant (zero-order hold) over the call to [`ReferencePlant::step`].
//!
//! Geometry at t = 0: arm 1's base x is the exact `0.15 − 0.2 + 0.505·√3/2` (see
//! [`BASE_X`]); the object COM is end-effector 1 minus the nominal COM→grasp 1, and grasp 2
//! is where end-effector 2 is, so the chain closes exactly at t = 0.
// Not every test that includes `mod common;` uses every item; index loops are kept where
// they spell out a matrix formula entry by entry.
#![allow(dead_code, clippy::needless_range_loop)]

use std::f64::consts::PI;

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Gravity, m/s², along −y (`docs/system.md#parameters`).
pub const G: f64 = 9.81;
/// Link lengths l₁, l₂, l₃ of each arm, m.
pub const LINK_LENGTHS: [f64; 3] = [0.400, 0.285, 0.220];
/// Link masses of each arm, kg.
pub const LINK_MASSES: [f64; 3] = [2.0, 1.5, 1.0];
/// Base x of arm 1 (arm 2 mirrored), m: `0.15 − 0.2 + 0.505·√3/2 = 0.3873427`, the design
/// note's 0.38734 to its five decimals. The exact value puts EE1 at x = 0.150 at `q0`, so the
/// end-effectors are exactly the nominal grasp spacing (0.300 m) apart; with the rounded
/// 0.38734 they would be 0.2999946 m apart, a 5.4 µm loop mismatch.
pub const BASE_X: f64 = 0.15 - 0.2 + 0.505 * 0.866_025_403_784_438_6;
/// Base positions of arm 1 and arm 2, m.
pub const BASES: [[f64; 2]; 2] = [[BASE_X, 0.0], [-BASE_X, 0.0]];
/// Base angles β₁ = 0, β₂ = π.
pub const BASE_ANGLES: [f64; 2] = [0.0, PI];
/// Object mass, kg.
pub const M_O: f64 = 1.0;
/// Object inertia about its COM, kg·m².
pub const I_O: f64 = 0.02;
/// Nominal COM→grasp 1, COM→grasp 2 vectors in the object frame, m (`docs/system.md`).
pub const R_GRASP_NOMINAL: [[f64; 2]; 2] = [[0.120, -0.08109], [-0.180, -0.08109]];
/// COM→tip in the object frame, m.
pub const R_TIP: [f64; 2] = [-0.030, 0.21796];
/// Tip penalty stiffness, N/m.
pub const K_T: f64 = 30_000.0;
/// Default internal RK4 sub-step, s.
pub const DEFAULT_SUBSTEP_S: f64 = 1e-4;

/// Link inertia about its COM, `m l² / 12` (uniform rod, COM at mid-length).
pub fn link_inertia(j: usize) -> f64 {
    LINK_MASSES[j] * LINK_LENGTHS[j] * LINK_LENGTHS[j] / 12.0
}

/// The paper's tip height at t = 0, `y₀ = 0.81·√3 − 0.505` m.
pub fn y0() -> f64 {
    0.81 * 3f64.sqrt() - 0.505
}

/// Initial joints `q₁ = (π/3, π/2, 0)`, `q₂ = (−π/3, −π/2, 0)`.
pub fn q_init() -> [f64; 6] {
    [PI / 3.0, PI / 2.0, 0.0, -PI / 3.0, -PI / 2.0, 0.0]
}

/// `R(θ) v`.
pub fn rot(theta: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// `k × v` for a planar vector (rotation by +90°).
fn perp(v: [f64; 2]) -> [f64; 2] {
    [-v[1], v[0]]
}

/// z-component of `a × b`.
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

// ---------------------------------------------------------------------------------------
// Environment (docs/system.md#parameters): penalty contact at the tip.
// ---------------------------------------------------------------------------------------

/// The environment the tip may touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Env {
    /// Free space.
    None,
    /// Half-plane `{p : n·(p − point) < 0}`, `n` the unit outward normal (pointing into free
    /// space). Penetration `d = −n·(p − point)`.
    Flat { point: [f64; 2], normal: [f64; 2] },
    /// Disc about `centre`; penetration `d = radius − |p − c|`, normal `(p − c)/|p − c|`.
    Disc { centre: [f64; 2], radius: f64 },
}

impl Env {
    /// Scenario S2's sloped ceiling: point `(0, y₀ + 0.03)`, `n = −(0.5, 1)/√1.25`.
    pub fn flat() -> Self {
        let s = 1.25f64.sqrt();
        Env::Flat {
            point: [0.0, y0() + 0.03],
            normal: [-0.5 / s, -1.0 / s],
        }
    }

    /// Scenario S3's disc: centre `(0, y₀ + 0.43)`, radius 0.4.
    pub fn disc() -> Self {
        Env::Disc {
            centre: [0.0, y0() + 0.43],
            radius: 0.4,
        }
    }

    /// Signed penetration `d` (positive inside the environment) and the unit normal `n`
    /// pointing out of the environment, at point `p`.
    pub fn penetration(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        match *self {
            Env::None => (f64::NEG_INFINITY, [0.0, 0.0]),
            Env::Flat { point, normal } => {
                let d = -(normal[0] * (p[0] - point[0]) + normal[1] * (p[1] - point[1]));
                (d, normal)
            }
            Env::Disc { centre, radius } => {
                let v = [p[0] - centre[0], p[1] - centre[1]];
                let r = (v[0] * v[0] + v[1] * v[1]).sqrt();
                if r == 0.0 {
                    return (radius, [0.0, -1.0]);
                }
                (radius - r, [v[0] / r, v[1] / r])
            }
        }
    }

    /// Penalty force on the tip, `F_t = K_t·max(d, 0)·n`.
    pub fn force(&self, p: [f64; 2]) -> [f64; 2] {
        let (d, n) = self.penetration(p);
        if d > 0.0 {
            [K_T * d * n[0], K_T * d * n[1]]
        } else {
            [0.0, 0.0]
        }
    }

    /// Potential energy of the penalty spring, `½ K_t max(d, 0)²`.
    pub fn energy(&self, p: [f64; 2]) -> f64 {
        let (d, _) = self.penetration(p);
        if d > 0.0 { 0.5 * K_T * d * d } else { 0.0 }
    }
}

// ---------------------------------------------------------------------------------------
// One arm: forward kinematics, Jacobian and planar recursive Newton–Euler.
// ---------------------------------------------------------------------------------------

/// Forward kinematics of one arm: absolute link angles, joint positions, link COMs.
#[derive(Clone, Copy, Debug)]
pub struct ArmFk {
    /// Absolute link angles `φ_j = β + Σ_{k≤j} q_k`.
    pub phi: [f64; 3],
    /// Joint positions `p_1` (base) … `p_3`, and `p_4` the end-effector (grasp point).
    pub joints: [[f64; 2]; 4],
    /// Link COM positions (mid-length).
    pub coms: [[f64; 2]; 3],
}

impl ArmFk {
    /// End-effector pose `(x, y, φ₃)`.
    pub fn ee(&self) -> [f64; 3] {
        [self.joints[3][0], self.joints[3][1], self.phi[2]]
    }
}

/// Forward kinematics of arm `arm` (0 or 1) at joints `q`.
pub fn arm_fk(arm: usize, q: &[f64; 3]) -> ArmFk {
    let mut phi = [0.0; 3];
    let mut joints = [[0.0; 2]; 4];
    let mut coms = [[0.0; 2]; 3];
    joints[0] = BASES[arm];
    let mut a = BASE_ANGLES[arm];
    for j in 0..3 {
        a += q[j];
        phi[j] = a;
        let e = [a.cos(), a.sin()];
        let l = LINK_LENGTHS[j];
        coms[j] = [joints[j][0] + 0.5 * l * e[0], joints[j][1] + 0.5 * l * e[1]];
        joints[j + 1] = [joints[j][0] + l * e[0], joints[j][1] + l * e[1]];
    }
    ArmFk { phi, joints, coms }
}

/// Geometric Jacobian of the end-effector pose `(x, y, φ₃)` of one arm, from the
/// joint positions: column k = `(k × (p_e − p_k), 1)` (revolute joint k about z).
pub fn arm_jacobian(arm: usize, q: &[f64; 3]) -> Matrix3<f64> {
    let fk = arm_fk(arm, q);
    let pe = fk.joints[3];
    let mut j = Matrix3::zeros();
    for k in 0..3 {
        let r = [pe[0] - fk.joints[k][0], pe[1] - fk.joints[k][1]];
        let c = perp(r);
        j[(0, k)] = c[0];
        j[(1, k)] = c[1];
        j[(2, k)] = 1.0;
    }
    j
}

/// Planar recursive Newton–Euler inverse dynamics of one arm.
///
/// Returns the joint torques that produce accelerations `qdd` at state `(q, qd)`, under
/// gravity `g_acc` (m/s² along −y; pass 0 to drop gravity), while the end-effector exerts
/// the wrench `f_end = (f_x, f_y, n_z)` (world axes, at the end-effector point) on the next
/// body (the object).
///
/// Forward recursion (base fixed, gravity as a fictitious upward base acceleration
/// `a_p1 = (0, g)`): `ω_j = Σ q̇`, `α_j = Σ q̈`,
/// `a_cj = a_pj + α_j k×r_cj − ω_j² r_cj`, `a_p(j+1) = a_pj + α_j k×r_ej − ω_j² r_ej`,
/// with `r_ej = l_j e_j` the link vector and `r_cj = r_ej/2` the joint→COM vector.
/// Backward pass, with `f_j, n_j` the force and moment link `j − 1` exerts on link `j` at
/// joint `j` (`f_4, n_4` = `f_end`): Newton `f_j = f_(j+1) + m_j a_cj`; Euler about the COM
/// `n_j − n_(j+1) − r_cj×f_j − (r_ej − r_cj)×f_(j+1) = I_j α_j`; the motor torque is `n_j`.
pub fn rne(
    arm: usize,
    q: &[f64; 3],
    qd: &[f64; 3],
    qdd: &[f64; 3],
    g_acc: f64,
    f_end: [f64; 3],
) -> [f64; 3] {
    rne_fk(&arm_fk(arm, q), qd, qdd, g_acc, f_end)
}

/// [`rne`] with the forward kinematics already computed.
fn rne_fk(fk: &ArmFk, qd: &[f64; 3], qdd: &[f64; 3], g_acc: f64, f_end: [f64; 3]) -> [f64; 3] {
    let mut omega = [0.0; 3];
    let mut alpha = [0.0; 3];
    let mut a_c = [[0.0; 2]; 3];
    let mut r_c = [[0.0; 2]; 3];
    let mut r_e = [[0.0; 2]; 3];
    let (mut w, mut al) = (0.0, 0.0);
    let mut a_p = [0.0, g_acc];
    for j in 0..3 {
        w += qd[j];
        al += qdd[j];
        omega[j] = w;
        alpha[j] = al;
        let l = LINK_LENGTHS[j];
        let e = [fk.phi[j].cos(), fk.phi[j].sin()];
        r_e[j] = [l * e[0], l * e[1]];
        r_c[j] = [
            fk.coms[j][0] - fk.joints[j][0],
            fk.coms[j][1] - fk.joints[j][1],
        ];
        let pc = perp(r_c[j]);
        a_c[j] = [
            a_p[0] + al * pc[0] - w * w * r_c[j][0],
            a_p[1] + al * pc[1] - w * w * r_c[j][1],
        ];
        let pe = perp(r_e[j]);
        a_p = [
            a_p[0] + al * pe[0] - w * w * r_e[j][0],
            a_p[1] + al * pe[1] - w * w * r_e[j][1],
        ];
    }
    let mut f_next = [f_end[0], f_end[1]];
    let mut n_next = f_end[2];
    let mut tau = [0.0; 3];
    for j in (0..3).rev() {
        let m = LINK_MASSES[j];
        let f = [f_next[0] + m * a_c[j][0], f_next[1] + m * a_c[j][1]];
        let r_ce = [r_e[j][0] - r_c[j][0], r_e[j][1] - r_c[j][1]];
        let n = n_next + link_inertia(j) * alpha[j] + cross(r_c[j], f) + cross(r_ce, f_next);
        tau[j] = n;
        f_next = f;
        n_next = n;
    }
    tau
}

/// Joint-space mass matrix of one arm, `M e_k = RNE(q, 0, e_k; g = 0)`.
pub fn arm_mass_matrix(arm: usize, q: &[f64; 3]) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for k in 0..3 {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let col = rne(arm, q, &[0.0; 3], &e, 0.0, [0.0; 3]);
        for r in 0..3 {
            m[(r, k)] = col[r];
        }
    }
    m
}

/// Bias torques `C(q, q̇) q̇ + g(q) = RNE(q, q̇, 0; g)` of one arm.
pub fn arm_bias(arm: usize, q: &[f64; 3], qd: &[f64; 3]) -> [f64; 3] {
    rne(arm, q, qd, &[0.0; 3], G, [0.0; 3])
}

/// Gravity torques `g(q) = RNE(q, 0, 0; g)` of one arm.
pub fn arm_gravity(arm: usize, q: &[f64; 3]) -> [f64; 3] {
    rne(arm, q, &[0.0; 3], &[0.0; 3], G, [0.0; 3])
}

/// Split a 6-vector of joints into the two arms.
pub fn split(q: &[f64; 6]) -> [[f64; 3]; 2] {
    [[q[0], q[1], q[2]], [q[3], q[4], q[5]]]
}

/// Grasp matrix block `J_oi = [[1, 0, −r_y], [0, 1, r_x], [0, 0, 1]]` for a world vector
/// `r` from the COM to the point: it maps the COM twist to the point twist, and its
/// transpose a wrench at the point to the equivalent wrench at the COM.
pub fn point_map(r: [f64; 2]) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, -r[1], 0.0, 1.0, r[0], 0.0, 0.0, 1.0)
}

// ---------------------------------------------------------------------------------------
// The closed chain.
// ---------------------------------------------------------------------------------------

type V9 = SVector<f64, 9>;
type V15 = SVector<f64, 15>;
type M15 = SMatrix<f64, 15, 15>;

/// Weld geometry fixed at t = 0: grasp points in the object frame and relative angles.
#[derive(Clone, Copy, Debug)]
pub struct Weld {
    /// COM→grasp i in the object frame (the end-effector i origin at t = 0).
    pub r_grasp: [[f64; 2]; 2],
    /// `δ_i = φ_i3 − θ_o` at t = 0.
    pub delta: [f64; 2],
}

impl Weld {
    /// The welds at the initial configuration: joints [`q_init`], object angle 0, the
    /// object COM placed so that grasp 1 is exactly the nominal `R_GRASP_NOMINAL[0]` from it
    /// ([`com_init`]), grasp 2 where end-effector 2 actually is. With the exact [`BASE_X`]
    /// grasp 2 equals `R_GRASP_NOMINAL[1]` to rounding (1e-16 m).
    pub fn initial() -> Self {
        let qs = split(&q_init());
        let com = com_init();
        let mut r_grasp = [[0.0; 2]; 2];
        let mut delta = [0.0; 2];
        for i in 0..2 {
            let ee = arm_fk(i, &qs[i]).ee();
            r_grasp[i] = [ee[0] - com[0], ee[1] - com[1]];
            delta[i] = ee[2];
        }
        Weld { r_grasp, delta }
    }
}

/// Object COM at t = 0 (object angle 0): end-effector 1 at [`q_init`] minus the nominal
/// COM→grasp 1, = (0.030, 0.6800002) m (`docs/system.md`: (0.030, 0.680)).
pub fn com_init() -> [f64; 2] {
    let ee = arm_fk(0, &split(&q_init())[0]).ee();
    [ee[0] - R_GRASP_NOMINAL[0][0], ee[1] - R_GRASP_NOMINAL[0][1]]
}

/// The DAE terms at one state (arrays, row-major).
struct Terms {
    /// Arm mass matrices `M_i`.
    m_arm: [[[f64; 3]; 3]; 2],
    /// Generalized forces without the constraint forces: `τ_i − h_i`, then the object's
    /// gravity and tip force at the COM.
    q_gen: [f64; 9],
    /// Arm Jacobians `J_i`.
    jac: [[[f64; 3]; 3]; 2],
    /// Grasp maps `J_oi`.
    jo: [[[f64; 3]; 3]; 2],
    /// Constraint right-hand side `−Φ̇_z ż − 2αΦ̇ − β²Φ`.
    rhs: [f64; 6],
    /// Penalty force on the tip.
    f_tip: [f64; 2],
}

/// `A B` for 3×3 arrays.
fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for r in 0..3 {
        for k in 0..3 {
            for j in 0..3 {
                c[r][j] += a[r][k] * b[k][j];
            }
        }
    }
    c
}

/// Inverse of a 3×3 array by the adjugate (`A⁻¹ = adj(A)/det A`).
fn inv3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c = |r: usize, k: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
        a[r1][k1] * a[r2][k2] - a[r1][k2] * a[r2][k1]
    };
    let det = a[0][0] * c(0, 0) + a[0][1] * c(0, 1) + a[0][2] * c(0, 2);
    assert!(det.abs() > 1e-300, "singular arm mass matrix");
    let mut inv = [[0.0; 3]; 3];
    for r in 0..3 {
        for k in 0..3 {
            inv[k][r] = c(r, k) / det;
        }
    }
    inv
}

/// Solve `S x = b` (6×6) by Gaussian elimination with partial pivoting.
fn solve6(mut s: [[f64; 6]; 6], mut b: [f64; 6]) -> [f64; 6] {
    for col in 0..6 {
        let piv = (col..6)
            .max_by(|&i, &j| s[i][col].abs().total_cmp(&s[j][col].abs()))
            .unwrap_or(col);
        assert!(
            s[piv][col].abs() > 1e-300,
            "singular constraint matrix (chain singular)"
        );
        s.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..6 {
            let f = s[r][col] / s[col][col];
            for c in col..6 {
                s[r][c] -= f * s[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let mut v = b[r];
        for c in r + 1..6 {
            v -= s[r][c] * x[c];
        }
        x[r] = v / s[r][r];
    }
    x
}

/// The constrained dynamics evaluated at one state.
#[derive(Clone, Copy, Debug)]
pub struct Eval {
    /// Generalized accelerations `z̈`.
    pub zdd: V9,
    /// Multipliers `λ`; the wrench end-effector i exerts on the object is `−λ_i`.
    pub lambda: SVector<f64, 6>,
    /// Penalty force on the tip.
    pub f_tip: [f64; 2],
}

/// The reference plant: closed-chain Lagrangian DAE integrated with RK4.
#[derive(Clone, Debug)]
pub struct ReferencePlant {
    /// Environment at the tip.
    pub env: Env,
    /// Weld geometry.
    pub weld: Weld,
    /// Baumgarte damping `α` (1/s) in `Φ̈ + 2αΦ̇ + β²Φ = 0`.
    pub baumgarte_alpha: f64,
    /// Baumgarte stiffness `β` (1/s).
    pub baumgarte_beta: f64,
    /// Internal RK4 sub-step, s.
    pub substep_s: f64,
    z: V9,
    zd: V9,
    tau: [f64; 6],
    t: f64,
}

impl ReferencePlant {
    /// At rest in the initial configuration, Baumgarte `α = β = 20 1/s`, 0.1 ms sub-steps.
    pub fn new(env: Env) -> Self {
        let q = q_init();
        let mut z = V9::zeros();
        for k in 0..6 {
            z[k] = q[k];
        }
        let com = com_init();
        z[6] = com[0];
        z[7] = com[1];
        z[8] = 0.0;
        ReferencePlant {
            env,
            weld: Weld::initial(),
            baumgarte_alpha: 20.0,
            baumgarte_beta: 20.0,
            substep_s: DEFAULT_SUBSTEP_S,
            z,
            zd: V9::zeros(),
            tau: [0.0; 6],
            t: 0.0,
        }
    }

    /// Constraint residual `Φ(z)` (6): per arm, end-effector position minus grasp point,
    /// end-effector angle minus object angle minus `δ_i`.
    pub fn phi(&self, z: &V9) -> SVector<f64, 6> {
        let mut out = SVector::<f64, 6>::zeros();
        for i in 0..2 {
            let qi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
            let ee = arm_fk(i, &qi).ee();
            let r = rot(z[8], self.weld.r_grasp[i]);
            out[3 * i] = ee[0] - z[6] - r[0];
            out[3 * i + 1] = ee[1] - z[7] - r[1];
            out[3 * i + 2] = ee[2] - z[8] - self.weld.delta[i];
        }
        out
    }

    /// Constraint Jacobian `Φ_z` (6×9): block `(i, arm i) = J_i`, block `(i, object) = −J_oi`.
    pub fn phi_z(&self, z: &V9) -> SMatrix<f64, 6, 9> {
        let mut a = SMatrix::<f64, 6, 9>::zeros();
        for i in 0..2 {
            let qi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
            let ji = arm_jacobian(i, &qi);
            let joi = point_map(rot(z[8], self.weld.r_grasp[i]));
            for r in 0..3 {
                for c in 0..3 {
                    a[(3 * i + r, 3 * i + c)] = ji[(r, c)];
                    a[(3 * i + r, 6 + c)] = -joi[(r, c)];
                }
            }
        }
        a
    }

    /// `Φ̇_z ż` (6): the constraint acceleration at `z̈ = 0`. Position rows:
    /// `d/dt(J_i q̇_i)|_{q̈=0} − d/dt(ṗ_o + θ̇ k×r_i)|_{ẍ_o=0} = −Σ_j l_j ω_j² e_j + θ̇² r_i`;
    /// angle rows: 0.
    fn phi_dot_z_zd(&self, z: &V9, zd: &V9) -> SVector<f64, 6> {
        let mut out = SVector::<f64, 6>::zeros();
        for i in 0..2 {
            let qi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
            let fk = arm_fk(i, &qi);
            let mut w = 0.0;
            let (mut ax, mut ay) = (0.0, 0.0);
            for j in 0..3 {
                w += zd[3 * i + j];
                let l = LINK_LENGTHS[j];
                ax -= l * w * w * fk.phi[j].cos();
                ay -= l * w * w * fk.phi[j].sin();
            }
            let r = rot(z[8], self.weld.r_grasp[i]);
            let th2 = zd[8] * zd[8];
            out[3 * i] = ax + th2 * r[0];
            out[3 * i + 1] = ay + th2 * r[1];
        }
        out
    }

    /// Tip position at configuration `z`: `p_o + R(θ_o) r_t`.
    fn tip_at(z: &V9) -> [f64; 2] {
        let r = rot(z[8], R_TIP);
        [z[6] + r[0], z[7] + r[1]]
    }

    /// Assemble the DAE terms at `(z, ż)` with torques `tau`.
    fn assemble(&self, z: &V9, zd: &V9, tau: &[f64; 6]) -> Terms {
        let mut t = Terms {
            m_arm: [[[0.0; 3]; 3]; 2],
            q_gen: [0.0; 9],
            jac: [[[0.0; 3]; 3]; 2],
            jo: [[[0.0; 3]; 3]; 2],
            rhs: [0.0; 6],
            f_tip: [0.0; 2],
        };
        let th = z[8];
        let thd = zd[8];
        for i in 0..2 {
            let qi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
            let qdi = [zd[3 * i], zd[3 * i + 1], zd[3 * i + 2]];
            let fk = arm_fk(i, &qi);
            // Arm i: M_i q̈_i = τ_i − h_i(q_i, q̇_i) + J_iᵀ λ_i, M_i and h_i by RNE.
            for k in 0..3 {
                let mut e = [0.0; 3];
                e[k] = 1.0;
                let col = rne_fk(&fk, &[0.0; 3], &e, 0.0, [0.0; 3]);
                for r in 0..3 {
                    t.m_arm[i][r][k] = col[r];
                }
            }
            let h = rne_fk(&fk, &qdi, &[0.0; 3], G, [0.0; 3]);
            for r in 0..3 {
                t.q_gen[3 * i + r] = tau[3 * i + r] - h[r];
            }
            // Φ_z blocks: J_i (geometric Jacobian, column k = (k × (p_e − p_k), 1)) and
            // −J_oi with r_i = R(θ_o) r_gi.
            let pe = fk.joints[3];
            for k in 0..3 {
                let c = perp([pe[0] - fk.joints[k][0], pe[1] - fk.joints[k][1]]);
                t.jac[i][0][k] = c[0];
                t.jac[i][1][k] = c[1];
                t.jac[i][2][k] = 1.0;
            }
            let r = rot(th, self.weld.r_grasp[i]);
            t.jo[i] = [[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]];
            // Φ_i and Φ̇_i = J_i q̇_i − J_oi ẋ_o.
            let phi = [
                pe[0] - z[6] - r[0],
                pe[1] - z[7] - r[1],
                fk.phi[2] - th - self.weld.delta[i],
            ];
            let xo = [zd[6], zd[7], zd[8]];
            let mut phid = [0.0; 3];
            for a in 0..3 {
                for k in 0..3 {
                    phid[a] += t.jac[i][a][k] * qdi[k] - t.jo[i][a][k] * xo[k];
                }
            }
            // Φ̇_z ż (see phi_dot_z_zd): −Σ_j l_j ω_j² e_j + θ̇² r_i, angle row 0.
            let mut w = 0.0;
            let mut acc = [thd * thd * r[0], thd * thd * r[1], 0.0];
            for j in 0..3 {
                w += qdi[j];
                acc[0] -= LINK_LENGTHS[j] * w * w * fk.phi[j].cos();
                acc[1] -= LINK_LENGTHS[j] * w * w * fk.phi[j].sin();
            }
            for a in 0..3 {
                t.rhs[3 * i + a] = -acc[a]
                    - 2.0 * self.baumgarte_alpha * phid[a]
                    - self.baumgarte_beta * self.baumgarte_beta * phi[a];
            }
        }
        // Object at its COM: diag(m_o, m_o, I_o) ẍ_o = (0, −m_o g, 0) + Q_t − Σ J_oiᵀ λ_i,
        // Q_t = (F_t, r_t × F_t) for the penalty force F_t at the tip.
        let tip = Self::tip_at(z);
        t.f_tip = self.env.force(tip);
        let r_t = rot(th, R_TIP);
        t.q_gen[6] = t.f_tip[0];
        t.q_gen[7] = -M_O * G + t.f_tip[1];
        t.q_gen[8] = cross(r_t, t.f_tip);
        t
    }

    /// Solve the constrained dynamics at `(z, ż)` with torques `tau` by block elimination
    /// of the augmented system (`M` is block diagonal): with `W = M⁻¹`,
    /// `(Φ_z W Φ_zᵀ) λ = rhs − Φ_z W Q`, then `z̈ = W (Q + Φ_zᵀ λ)`. Same solution as
    /// [`Self::eval_augmented`], about ten times cheaper.
    pub fn eval(&self, z: &V9, zd: &V9, tau: &[f64; 6]) -> Eval {
        let t = self.assemble(z, zd, tau);
        let w_arm = [inv3(&t.m_arm[0]), inv3(&t.m_arm[1])];
        let w_o = [1.0 / M_O, 1.0 / M_O, 1.0 / I_O];
        // Unconstrained accelerations a₀ = W Q.
        let mut a0 = [0.0; 9];
        for i in 0..2 {
            for r in 0..3 {
                for c in 0..3 {
                    a0[3 * i + r] += w_arm[i][r][c] * t.q_gen[3 * i + c];
                }
            }
        }
        for k in 0..3 {
            a0[6 + k] = w_o[k] * t.q_gen[6 + k];
        }
        // Per constraint block i: Φ_i z̈ = J_i q̈_i − J_oi ẍ_o.
        // S_ij = δ_ij J_i W_i J_iᵀ + J_oi W_o J_ojᵀ; b_i = rhs_i − (J_i a₀_i − J_oi a₀_o).
        let mut s = [[0.0; 6]; 6];
        let mut b = [0.0; 6];
        for i in 0..2 {
            let jw = mul3(&t.jac[i], &w_arm[i]);
            for r in 0..3 {
                for c in 0..3 {
                    let mut v = 0.0;
                    for k in 0..3 {
                        v += jw[r][k] * t.jac[i][c][k];
                    }
                    s[3 * i + r][3 * i + c] += v;
                }
                let mut v = t.rhs[3 * i + r];
                for k in 0..3 {
                    v -= t.jac[i][r][k] * a0[3 * i + k] - t.jo[i][r][k] * a0[6 + k];
                }
                b[3 * i + r] = v;
            }
            for j in 0..2 {
                for r in 0..3 {
                    for c in 0..3 {
                        let mut v = 0.0;
                        for k in 0..3 {
                            v += t.jo[i][r][k] * w_o[k] * t.jo[j][c][k];
                        }
                        s[3 * i + r][3 * j + c] += v;
                    }
                }
            }
        }
        let lam = solve6(s, b);
        // z̈ = a₀ + W Φ_zᵀ λ: arms W_i J_iᵀ λ_i, object −W_o Σ J_oiᵀ λ_i.
        let mut zdd = V9::from(a0);
        for i in 0..2 {
            let l = [lam[3 * i], lam[3 * i + 1], lam[3 * i + 2]];
            let mut jtl = [0.0; 3];
            let mut jotl = [0.0; 3];
            for k in 0..3 {
                for r in 0..3 {
                    jtl[k] += t.jac[i][r][k] * l[r];
                    jotl[k] += t.jo[i][r][k] * l[r];
                }
            }
            for r in 0..3 {
                for c in 0..3 {
                    zdd[3 * i + r] += w_arm[i][r][c] * jtl[c];
                }
                zdd[6 + r] -= w_o[r] * jotl[r];
            }
        }
        Eval {
            zdd,
            lambda: SVector::<f64, 6>::from(lam),
            f_tip: t.f_tip,
        }
    }

    /// Solve the augmented system
    /// `[[M, −Φ_zᵀ], [Φ_z, 0]] [z̈; λ] = [Q; −Φ̇_z ż − 2αΦ̇ − β²Φ]` directly (15×15 LU,
    /// constraint terms from [`Self::phi`], [`Self::phi_z`] and the separately written
    /// `phi_dot_z_zd`); a cross-check of [`Self::eval`].
    pub fn eval_augmented(&self, z: &V9, zd: &V9, tau: &[f64; 6]) -> Eval {
        let mut a = M15::zeros();
        let mut b = V15::zeros();
        // Arms: M_i q̈_i = τ_i − h_i(q_i, q̇_i) + J_iᵀ λ_i.
        for i in 0..2 {
            let qi = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
            let qdi = [zd[3 * i], zd[3 * i + 1], zd[3 * i + 2]];
            let mi = arm_mass_matrix(i, &qi);
            let hi = arm_bias(i, &qi, &qdi);
            for r in 0..3 {
                for c in 0..3 {
                    a[(3 * i + r, 3 * i + c)] = mi[(r, c)];
                }
                b[3 * i + r] = tau[3 * i + r] - hi[r];
            }
        }
        // Object at its COM: diag(m_o, m_o, I_o) ẍ_o = (0, −m_o g, 0) + Q_t − Σ J_oiᵀ λ_i.
        a[(6, 6)] = M_O;
        a[(7, 7)] = M_O;
        a[(8, 8)] = I_O;
        let tip = Self::tip_at(z);
        let f_tip = self.env.force(tip);
        let r_t = rot(z[8], R_TIP);
        b[6] = f_tip[0];
        b[7] = -M_O * G + f_tip[1];
        b[8] = cross(r_t, f_tip);
        // Constraint rows: Φ_z z̈ = −Φ̇_z ż − 2αΦ̇ − β²Φ.
        let pz = self.phi_z(z);
        let phi = self.phi(z);
        let phid = pz * zd;
        let rhs = -self.phi_dot_z_zd(z, zd)
            - 2.0 * self.baumgarte_alpha * phid
            - self.baumgarte_beta * self.baumgarte_beta * phi;
        for r in 0..6 {
            for c in 0..9 {
                a[(9 + r, c)] = pz[(r, c)];
                a[(c, 9 + r)] = -pz[(r, c)];
            }
            b[9 + r] = rhs[r];
        }
        let x = a
            .lu()
            .solve(&b)
            .expect("augmented closed-chain matrix is singular");
        Eval {
            zdd: x.fixed_rows::<9>(0).into_owned(),
            lambda: x.fixed_rows::<6>(9).into_owned(),
            f_tip,
        }
    }

    /// Advance by `dt` with the joint torques `tau` held constant, in RK4 sub-steps no
    /// longer than [`Self::substep_s`].
    pub fn step(&mut self, tau: &[f64; 6], dt: f64) {
        self.tau = *tau;
        let n = (dt / self.substep_s).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let (z, zd) = (self.z, self.zd);
            let k1 = self.eval(&z, &zd, tau).zdd;
            let (z2, zd2) = (z + zd * (0.5 * h), zd + k1 * (0.5 * h));
            let k2 = self.eval(&z2, &zd2, tau).zdd;
            let (z3, zd3) = (z + zd2 * (0.5 * h), zd + k2 * (0.5 * h));
            let k3 = self.eval(&z3, &zd3, tau).zdd;
            let (z4, zd4) = (z + zd3 * h, zd + k3 * h);
            let k4 = self.eval(&z4, &zd4, tau).zdd;
            self.z = z + (zd + zd2 * 2.0 + zd3 * 2.0 + zd4) * (h / 6.0);
            self.zd = zd + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        self.t += dt;
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Joint angles `(q₁; q₂)`.
    pub fn q(&self) -> [f64; 6] {
        std::array::from_fn(|k| self.z[k])
    }

    /// Joint rates.
    pub fn qd(&self) -> [f64; 6] {
        std::array::from_fn(|k| self.zd[k])
    }

    /// Object pose `(x_o, y_o, θ_o)` (COM).
    pub fn object_pose(&self) -> [f64; 3] {
        [self.z[6], self.z[7], self.z[8]]
    }

    /// Object twist at the COM.
    pub fn object_twist(&self) -> [f64; 3] {
        [self.zd[6], self.zd[7], self.zd[8]]
    }

    /// Tip pose `(x_t, y_t, θ_o)`.
    pub fn tip(&self) -> [f64; 3] {
        let p = Self::tip_at(&self.z);
        [p[0], p[1], self.z[8]]
    }

    /// Overwrite the state (joint and object coordinates and rates).
    pub fn set_state(&mut self, z: [f64; 9], zd: [f64; 9]) {
        self.z = V9::from(z);
        self.zd = V9::from(zd);
    }

    /// Full generalized state `(z, ż)`.
    pub fn state(&self) -> ([f64; 9], [f64; 9]) {
        (
            std::array::from_fn(|k| self.z[k]),
            std::array::from_fn(|k| self.zd[k]),
        )
    }

    /// The wrenches end-effector i exerts on the object (world axes, at the grasp point,
    /// `(f_x, f_y, τ_z)`), `F_ei = −λ_i`, at the current state with the last torques.
    pub fn wrist_wrenches(&self) -> [[f64; 3]; 2] {
        let e = self.eval(&self.z, &self.zd, &self.tau);
        [
            [-e.lambda[0], -e.lambda[1], -e.lambda[2]],
            [-e.lambda[3], -e.lambda[4], -e.lambda[5]],
        ]
    }

    /// Generalized accelerations at the current state with the last torques.
    pub fn accelerations(&self) -> [f64; 9] {
        let e = self.eval(&self.z, &self.zd, &self.tau);
        std::array::from_fn(|k| e.zdd[k])
    }

    /// Penalty force on the tip at the current state.
    pub fn tip_force(&self) -> [f64; 2] {
        self.env.force(Self::tip_at(&self.z))
    }

    /// Largest weld position residual, m.
    pub fn constraint_violation(&self) -> f64 {
        let p = self.phi(&self.z);
        [p[0], p[1], p[3], p[4]]
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max)
    }

    /// Largest weld angle residual, rad.
    pub fn angle_violation(&self) -> f64 {
        self.phi(&self.z)[2].abs().max(self.phi(&self.z)[5].abs())
    }

    /// Total mechanical energy: kinetic and gravitational energy of every link and the
    /// object, computed from the link velocities directly (not from `M`), plus the penalty
    /// spring energy.
    pub fn energy(&self) -> f64 {
        let mut e = 0.0;
        for i in 0..2 {
            let qi = [self.z[3 * i], self.z[3 * i + 1], self.z[3 * i + 2]];
            let fk = arm_fk(i, &qi);
            let mut v_joint = [0.0, 0.0];
            let mut w = 0.0;
            for j in 0..3 {
                w += self.zd[3 * i + j];
                let rc = [
                    fk.coms[j][0] - fk.joints[j][0],
                    fk.coms[j][1] - fk.joints[j][1],
                ];
                let re = [
                    fk.joints[j + 1][0] - fk.joints[j][0],
                    fk.joints[j + 1][1] - fk.joints[j][1],
                ];
                // v_c = v_joint + ω k×r_c; v_next = v_joint + ω k×r_e.
                let vc = [v_joint[0] - w * rc[1], v_joint[1] + w * rc[0]];
                let m = LINK_MASSES[j];
                e += 0.5 * m * (vc[0] * vc[0] + vc[1] * vc[1])
                    + 0.5 * link_inertia(j) * w * w
                    + m * G * fk.coms[j][1];
                v_joint = [v_joint[0] - w * re[1], v_joint[1] + w * re[0]];
            }
        }
        e += 0.5 * M_O * (self.zd[6] * self.zd[6] + self.zd[7] * self.zd[7])
            + 0.5 * I_O * self.zd[8] * self.zd[8]
            + M_O * G * self.z[7];
        e + self.env.energy(Self::tip_at(&self.z))
    }
}

// ---------------------------------------------------------------------------------------
// Statics and kinematics helpers (for holding torques and test references).
// ---------------------------------------------------------------------------------------

/// World vectors COM→grasp i for object angle `theta`.
pub fn grasp_vectors(weld: &Weld, theta: f64) -> [[f64; 2]; 2] {
    [rot(theta, weld.r_grasp[0]), rot(theta, weld.r_grasp[1])]
}

/// Minimum-norm wrist wrenches `F_e = J_o (J_oᵀ J_o)⁻¹ w` whose resultant at the COM is
/// `J_oᵀ F_e = w` (the grasp-matrix relation `F_o = J_oᵀ F_e`, docs/system.md#geometry).
pub fn min_norm_wrenches(weld: &Weld, theta: f64, w: [f64; 3]) -> [[f64; 3]; 2] {
    let r = grasp_vectors(weld, theta);
    let mut jo = SMatrix::<f64, 6, 3>::zeros();
    for i in 0..2 {
        let b = point_map(r[i]);
        for a in 0..3 {
            for c in 0..3 {
                jo[(3 * i + a, c)] = b[(a, c)];
            }
        }
    }
    let g = (jo.transpose() * jo)
        .try_inverse()
        .expect("grasp Gram matrix is singular");
    let f = jo * (g * Vector3::from(w));
    [[f[0], f[1], f[2]], [f[3], f[4], f[5]]]
}

/// Joint torques that hold the arms at `q` at rest while the end-effectors exert the
/// wrenches `f_e` on the object: `τ_i = g_i(q_i) + J_iᵀ F_ei` (RNE with `q̇ = q̈ = 0`).
pub fn holding_torques(q: &[f64; 6], f_e: &[[f64; 3]; 2]) -> [f64; 6] {
    let qs = split(q);
    let t1 = rne(0, &qs[0], &[0.0; 3], &[0.0; 3], G, f_e[0]);
    let t2 = rne(1, &qs[1], &[0.0; 3], &[0.0; 3], G, f_e[1]);
    [t1[0], t1[1], t1[2], t2[0], t2[1], t2[2]]
}

/// Closed-form inverse kinematics of one arm for an end-effector pose `(x, y, φ₃)`, on the
/// elbow branch of the initial configuration (`q₂ > 0` for arm 1, `< 0` for arm 2).
pub fn arm_ik(arm: usize, ee: [f64; 3]) -> [f64; 3] {
    let l = LINK_LENGTHS;
    let beta = BASE_ANGLES[arm];
    // Wrist point (joint 3) and its position relative to the base, in the base frame.
    let wx = ee[0] - l[2] * ee[2].cos() - BASES[arm][0];
    let wy = ee[1] - l[2] * ee[2].sin() - BASES[arm][1];
    let d = rot(-beta, [wx, wy]);
    let c2 = ((d[0] * d[0] + d[1] * d[1] - l[0] * l[0] - l[1] * l[1]) / (2.0 * l[0] * l[1]))
        .clamp(-1.0, 1.0);
    let sign = if arm == 0 { 1.0 } else { -1.0 };
    let q2 = sign * c2.acos();
    let q1 = d[1].atan2(d[0]) - (l[1] * q2.sin()).atan2(l[0] + l[1] * q2.cos());
    let q3 = ee[2] - beta - q1 - q2;
    // Keep q3 near 0 (principal branch).
    let q3 = (q3 + PI).rem_euclid(2.0 * PI) - PI;
    [q1, q2, q3]
}

/// Joints that place the tip at `(x_t, y_t)` with object angle `θ_o`, through the weld
/// geometry (object pose from the tip, grasps from the object, arms by [`arm_ik`]).
pub fn chain_ik(weld: &Weld, tip: [f64; 3]) -> [f64; 6] {
    let th = tip[2];
    let rt = rot(th, R_TIP);
    let com = [tip[0] - rt[0], tip[1] - rt[1]];
    let mut q = [0.0; 6];
    for i in 0..2 {
        let r = rot(th, weld.r_grasp[i]);
        let qi = arm_ik(i, [com[0] + r[0], com[1] + r[1], th + weld.delta[i]]);
        q[3 * i..3 * i + 3].copy_from_slice(&qi);
    }
    q
}

/// The object pose `(x_o, y_o, θ_o)` for a tip pose.
pub fn object_from_tip(tip: [f64; 3]) -> [f64; 3] {
    let rt = rot(tip[2], R_TIP);
    [tip[0] - rt[0], tip[1] - rt[1], tip[2]]
}
