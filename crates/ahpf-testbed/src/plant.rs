//! A tiny rigid-body plant of the paper system (`ahpf-planar.md` §1), without rapier and
//! without `std`, `alloc` or libc: two 3R arms in the vertical plane, welded to one rigid
//! object, its tip on scenario S2's sloped ceiling through the penalty contact
//! `λ_t = K_t·max(d, 0)`.
//!
//! Its dynamics are its own, not the controller's: each arm is an [`Arm3R`] of uniform rods
//! (COM at mid-length, inertia `m l²/12` about it) whose joint torques come from a planar
//! recursive Newton–Euler pass ([`Arm3R::inverse_dynamics`]; Featherstone, *Rigid Body
//! Dynamics Algorithms*, 2008, §5.3, in 2-D). `M(q)` is three unit-acceleration passes,
//! `h(q, q̇) = C q̇ + g` one pass at `q̈ = 0`, `J̇ q̇` the end-effector acceleration of that pass,
//! `J` the geometric Jacobian. Nothing here uses `ahpf-core`'s regressors, kinematics or
//! parameter lumping; its tests check the result against them and against energy
//! conservation.
//!
//! The closed chain has three degrees of freedom, the object's pose. The arms follow it
//! rigidly (inverse kinematics), so the weld is exact by construction. With `V = (ẋ_o, ẏ_o, ω)`
//! the object's COM twist, `J_oi` the twist transfer to grasp `i`, `J_i` the true arm Jacobian,
//! `A_i = J_i⁻ᵀ M_i J_i⁻¹` the arm's inertia seen at its end-effector and
//! `b_i = J_i⁻ᵀ(τ_i − h_i) − A_i(a_ci − J̇_i q̇_i)` (`a_ci = −ω² r_i` the centripetal part of
//! the grasp acceleration), the wrench arm `i` exerts on the object is
//! `F_ei = b_i − A_i J_oi V̇` and the object's Newton–Euler equation becomes
//!
//! `(M_o + Σ J_oiᵀ A_i J_oi) V̇ = Σ J_oiᵀ b_i + W_t − (0, m_o g, 0)`,
//!
//! `W_t` the tip force and its moment about the COM. Integrated by semi-implicit Euler with
//! `substeps` substeps per control period, the torques held (zero-order hold). Sensors are
//! exact: `F_ei` of the last substep is the wrist wrench the controller reads next period.
//!
//! Shared by the firmware and the Cortex-M build (through `ahpf_testbed::run`), the criterion
//! benches and the callgrind example, so all of them run the same measurement stream.

// Not every user calls every helper.
#![allow(dead_code)]

use ahpf_core::config::paper_system as ps;
use ahpf_core::grasp::GraspGeometry;
use ahpf_core::{GRAVITY_M_PER_S2, Measurement, Reference, Surface};
use nalgebra::{ComplexField, Matrix3, RealField, Vector2, Vector3, Vector6};

#[inline]
fn sin(x: f64) -> f64 {
    <f64 as ComplexField>::sin(x)
}
#[inline]
fn cos(x: f64) -> f64 {
    <f64 as ComplexField>::cos(x)
}
#[inline]
fn sqrt(x: f64) -> f64 {
    <f64 as ComplexField>::sqrt(x)
}
#[inline]
fn atan2(y: f64, x: f64) -> f64 {
    <f64 as RealField>::atan2(y, x)
}

const PI: f64 = core::f64::consts::PI;

/// Wraps an angle to `(−π, π]`.
fn wrap(mut a: f64) -> f64 {
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// `y₀ = 0.81·√3 − 0.505`, the tip height at t = 0 (m).
pub const Y0: f64 = 0.81 * 1.732_050_807_568_877_2 - 0.505;
/// Penalty stiffness of the environment, N/m.
pub const K_T: f64 = 30_000.0;
/// True object mass, kg.
pub const OBJECT_MASS_KG: f64 = ps::OBJECT_MASS_KG;
/// Desired contact force in S2, N.
pub const LAMBDA_TD: f64 = 15.0;
/// Desired squeeze force, N.
pub const LAMBDA_ID: f64 = 20.0;
/// Control period, s (1 kHz).
pub const DT: f64 = 1.0e-3;
/// Physics substeps per control period.
pub const SUBSTEPS: usize = 10;

/// Scenario S2's surface, `x/2 + y = y₀ + 0.03`, environment above (a sloped ceiling).
pub fn s2_surface() -> Surface<f64> {
    let s = sqrt(1.25);
    Surface::Flat {
        point: Vector2::new(0.0, Y0 + 0.03),
        normal: Vector2::new(-0.5 / s, -1.0 / s),
    }
}

/// The S2 reference (`ahpf-planar.md` §5) at `t` s: the path lies on the surface and starts at
/// `(0, y₀ + 0.03)`; `θ_td = −t/60`; `λ_td = 15 N`, `λ_Id = 20 N`. No blend is needed since the
/// plant starts on the path (see [`Plant::s2_in_contact`]).
pub fn s2_reference(t: f64) -> Reference<f64> {
    let w = 0.2 * PI;
    let (s, c) = (sin(w * t), cos(w * t));
    Reference {
        x_td: Vector3::new(0.08 * c - 0.08, Y0 + 0.04 * (1.0 - c) + 0.03, -t / 60.0),
        xd_td: Vector3::new(-0.08 * w * s, 0.04 * w * s, -1.0 / 60.0),
        xdd_td: Vector3::new(-0.08 * w * w * c, 0.04 * w * w * c, 0.0),
        lambda_id: LAMBDA_ID,
        lambda_td: LAMBDA_TD,
        surface: s2_surface(),
    }
}

/// Arm bases of the paper system (`ahpf-planar.md` §1): `(±0.38734283, 0)` m, base angles
/// `0` and `π`.
pub const BASES: [([f64; 2], f64); 2] = [([0.387_342_83, 0.0], 0.0), ([-0.387_342_83, 0.0], PI)];

/// One planar 3R arm of uniform rods: link `j` has length `l_j` (m), mass `m_j` (kg), its COM
/// at mid-length and inertia `m_j l_j²/12` (kg·m²) about it. Joint 1 sits at `base` (m) and
/// the absolute angle of link `j` is `φ_j = β + q₁ + … + q_j` (rad). Gravity acts along −y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm3R {
    /// Position of joint 1 (world), m.
    pub base: Vector2<f64>,
    /// Base angle β, rad (0 or π in the paper system).
    pub beta: f64,
    /// Link lengths, m (paper: 0.400, 0.285, 0.220).
    pub lengths: [f64; 3],
    /// Link masses, kg (paper: 2.0, 1.5, 1.0).
    pub masses: [f64; 3],
}

/// Forward pass of the Newton–Euler recursion.
struct Forward {
    /// Joint 1, 2, 3 positions and the end-effector, m.
    p: [Vector2<f64>; 4],
    /// Link COM positions, m.
    c: [Vector2<f64>; 3],
    /// Link COM accelerations (gravity folded in as a base acceleration `+g ŷ`), m/s².
    a_c: [Vector2<f64>; 3],
    /// Link angular accelerations, rad/s².
    alpha: [f64; 3],
    /// End-effector acceleration (gravity folded in), m/s².
    a_e: Vector2<f64>,
    /// End-effector heading φ₃, rad.
    phi: f64,
}

impl Arm3R {
    /// Arm `i` (0 or 1) of the paper system.
    pub fn paper(i: usize) -> Self {
        let ([x, y], beta) = BASES[i & 1];
        Self {
            base: Vector2::new(x, y),
            beta,
            lengths: ps::LINK_LENGTHS_M,
            masses: ps::LINK_MASSES_KG,
        }
    }

    /// Positions, velocities-dependent and acceleration-dependent terms, link by link from the
    /// base: a point at `r` from joint `j` on link `j` accelerates as
    /// `a_j + α_j ẑ×r − ω_j² r`.
    fn forward(&self, q: &Vector3<f64>, qd: &Vector3<f64>, qdd: &Vector3<f64>, g: f64) -> Forward {
        let mut phi = self.beta;
        let (mut w, mut al) = (0.0, 0.0);
        let mut a = Vector2::new(0.0, g);
        let mut f = Forward {
            p: [self.base; 4],
            c: [Vector2::zeros(); 3],
            a_c: [Vector2::zeros(); 3],
            alpha: [0.0; 3],
            a_e: Vector2::zeros(),
            phi: 0.0,
        };
        for j in 0..3 {
            phi += q[j];
            w += qd[j];
            al += qdd[j];
            let r = Vector2::new(cos(phi), sin(phi)) * self.lengths[j];
            let da = Vector2::new(-r.y, r.x) * al - r * (w * w);
            f.c[j] = f.p[j] + r * 0.5;
            f.a_c[j] = a + da * 0.5;
            f.alpha[j] = al;
            a += da;
            f.p[j + 1] = f.p[j] + r;
        }
        f.a_e = a;
        f.phi = phi;
        f
    }

    /// Joint torques (N·m) for `q` (rad), `q̇` (rad/s), `q̈` (rad/s²), gravity `g` (m/s²) and
    /// the wrench `wrench = (f_x, f_y, τ_z)` the end-effector exerts on what it holds (N, N·m,
    /// world axes, at the end-effector): `τ = M q̈ + C q̇ + g(q) + Jᵀ wrench`. Backward pass:
    /// `f_j = f_{j+1} + m_j a_cj`, `n_j = n_{j+1} + I_j α_j + (c_j − p_j)×f_j + (p_{j+1} − c_j)×f_{j+1}`,
    /// `τ_j = n_j`.
    pub fn inverse_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        qdd: &Vector3<f64>,
        g: f64,
        wrench: &Vector3<f64>,
    ) -> Vector3<f64> {
        let fw = self.forward(q, qd, qdd, g);
        let mut f = Vector2::new(wrench.x, wrench.y);
        let mut n = wrench.z;
        let mut tau = Vector3::zeros();
        for j in (0..3).rev() {
            let (m, l) = (self.masses[j], self.lengths[j]);
            let f_next = f;
            f = f_next + fw.a_c[j] * m;
            n = n
                + m * l * l / 12.0 * fw.alpha[j]
                + cross2(&(fw.c[j] - fw.p[j]), &f)
                + cross2(&(fw.p[j + 1] - fw.c[j]), &f_next);
            tau[j] = n;
        }
        tau
    }

    /// Joint-space mass matrix `M(q)`, kg·m²: column `k` is the torque of `q̈ = e_k` alone.
    pub fn mass_matrix(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let z = Vector3::zeros();
        let mut m = Matrix3::zeros();
        for k in 0..3 {
            let col = self.inverse_dynamics(q, &z, &Vector3::ith(k, 1.0), 0.0, &z);
            m.set_column(k, &col);
        }
        m
    }

    /// `h(q, q̇) = C(q, q̇) q̇ + g(q)`, N·m, for gravity `g` m/s².
    pub fn bias(&self, q: &Vector3<f64>, qd: &Vector3<f64>, g: f64) -> Vector3<f64> {
        let z = Vector3::zeros();
        self.inverse_dynamics(q, qd, &z, g, &z)
    }

    /// End-effector pose `(x, y, φ₃)`, m and rad.
    pub fn forward_kinematics(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let z = Vector3::zeros();
        let f = self.forward(q, &z, &z, 0.0);
        Vector3::new(f.p[3].x, f.p[3].y, f.phi)
    }

    /// Geometric Jacobian of `(x, y, φ₃)`: column `k` is `(ẑ × (p_e − p_k), 1)`.
    pub fn jacobian(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let z = Vector3::zeros();
        let f = self.forward(q, &z, &z, 0.0);
        let mut j = Matrix3::zeros();
        for k in 0..3 {
            let r = f.p[3] - f.p[k];
            j.set_column(k, &Vector3::new(-r.y, r.x, 1.0));
        }
        j
    }

    /// `J̇(q, q̇) q̇`: the end-effector acceleration at `q̈ = 0` without gravity (m/s², m/s²,
    /// rad/s²; the angular part is 0 for a planar chain).
    pub fn jacobian_dot_qd(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Vector3<f64> {
        let z = Vector3::zeros();
        let f = self.forward(q, qd, &z, 0.0);
        Vector3::new(f.a_e.x, f.a_e.y, 0.0)
    }

    /// Kinetic plus potential energy (J, potential 0 at y = 0), from the links' own COM
    /// velocities `v_c = v_j + ω_j ẑ×(c − p_j)` and spins (`½ m v_c² + ½ (m l²/12) ω²`), not from
    /// `M(q)`, so that it checks the Newton–Euler pass.
    pub fn energy(&self, q: &Vector3<f64>, qd: &Vector3<f64>, g: f64) -> f64 {
        let (mut phi, mut w) = (self.beta, 0.0);
        let (mut p, mut v) = (self.base, Vector2::zeros());
        let mut e = 0.0;
        for j in 0..3 {
            phi += q[j];
            w += qd[j];
            let (m, l) = (self.masses[j], self.lengths[j]);
            let r = Vector2::new(cos(phi), sin(phi)) * l;
            let v_c = v + Vector2::new(-r.y, r.x) * (0.5 * w);
            let c = p + r * 0.5;
            e += 0.5 * m * v_c.norm_squared() + 0.5 * (m * l * l / 12.0) * w * w + m * g * c.y;
            v += Vector2::new(-r.y, r.x) * w;
            p += r;
        }
        e
    }
}

/// Why the plant cannot continue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantError {
    /// An arm cannot reach its grasp (or reached its elbow singularity).
    Unreachable,
    /// A Jacobian or the chain's inertia became singular.
    Singular,
    /// A torque or state went non-finite.
    NonFinite,
}

/// Kinematic quantities of one configuration.
#[derive(Clone, Copy, Debug)]
struct Kin {
    q: [Vector3<f64>; 2],
    qd: [Vector3<f64>; 2],
    j: [Matrix3<f64>; 2],
    j_inv: [Matrix3<f64>; 2],
    /// COM→grasp 1, grasp 2, tip (world), m.
    r: [Vector2<f64>; 3],
}

/// Result of one dynamics evaluation.
struct Dynamics {
    /// COM acceleration `V̇`.
    vdot: Vector3<f64>,
    /// Wrist wrenches on the object.
    f_e: [Vector3<f64>; 2],
    /// Contact force, N.
    lam: f64,
}

/// The plant: the object's COM pose and twist, the last wrenches and the time.
#[derive(Clone, Copy, Debug)]
pub struct Plant {
    arms: [Arm3R; 2],
    mass: f64,
    inertia: f64,
    /// COM→grasp 1, grasp 2, tip in the object frame, m.
    c: [Vector2<f64>; 3],
    /// End-effector heading at θ_o = 0, rad.
    phi0: [f64; 2],
    /// Elbow branch (sign of q₂) per arm.
    elbow: [f64; 2],
    /// Surface point and outward unit normal.
    point: Vector2<f64>,
    normal: Vector2<f64>,
    /// COM pose `(x, y, θ)` and twist.
    pose: Vector3<f64>,
    twist: Vector3<f64>,
    kin: Kin,
    f_e: [Vector3<f64>; 2],
    lambda_t: f64,
    t: f64,
}

fn twist_transfer(r: &Vector2<f64>) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, -r.y, 0.0, 1.0, r.x, 0.0, 0.0, 1.0)
}

fn rot(theta: f64) -> nalgebra::Matrix2<f64> {
    let (s, c) = (sin(theta), cos(theta));
    nalgebra::Matrix2::new(c, -s, s, c)
}

fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Closed-form inverse kinematics of one 3R arm for grasp position `p` and heading `phi`.
fn ik(arm: &Arm3R, p: &Vector2<f64>, phi: f64, elbow: f64) -> Option<Vector3<f64>> {
    let [l1, l2, l3] = arm.lengths;
    let w = p - arm.base - Vector2::new(cos(phi), sin(phi)) * l3;
    let c2 = (w.norm_squared() - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if c2.is_nan() || c2.abs() >= 0.999 {
        return None;
    }
    let s2 = elbow * sqrt(1.0 - c2 * c2);
    let q2 = atan2(s2, c2);
    let phi1 = atan2(w.y, w.x) - atan2(l2 * s2, l1 + l2 * c2);
    Some(Vector3::new(
        wrap(phi1 - arm.beta),
        q2,
        wrap(phi - phi1 - q2),
    ))
}

impl Plant {
    /// The paper system with its object translated so that the tip presses `penetration_m`
    /// into S2's surface at the start of the S2 path (`(0, y₀ + 0.03)`), at rest, with the
    /// wrist wrenches of static equilibrium for the contact force `K_t·penetration_m` and the
    /// squeeze `squeeze_n`. [`Self::equilibrium_torque`] holds it there.
    pub fn s2_in_contact(penetration_m: f64, squeeze_n: f64) -> Result<Self, PlantError> {
        let arms = [Arm3R::paper(0), Arm3R::paper(1)];
        // Paper configuration: q₁ = (π/3, π/2, 0), q₂ = (−π/3, −π/2, 0).
        let q0 = [
            Vector3::new(PI / 3.0, PI / 2.0, 0.0),
            Vector3::new(-PI / 3.0, -PI / 2.0, 0.0),
        ];
        let (e1, e2) = (
            arms[0].forward_kinematics(&q0[0]),
            arms[1].forward_kinematics(&q0[1]),
        );
        let tip0 = Vector2::new(0.0, Y0);
        let com0 = Vector2::new(0.030, 0.680);
        let Surface::Flat { point, normal } = s2_surface() else {
            return Err(PlantError::Singular);
        };
        let mut p = Self {
            arms,
            mass: ps::OBJECT_MASS_KG,
            inertia: ps::OBJECT_INERTIA_KGM2,
            c: [
                Vector2::new(e1.x, e1.y) - com0,
                Vector2::new(e2.x, e2.y) - com0,
                tip0 - com0,
            ],
            phi0: [e1.z, e2.z],
            elbow: [1.0, -1.0],
            point,
            normal,
            pose: Vector3::zeros(),
            twist: Vector3::zeros(),
            kin: Kin {
                q: q0,
                qd: [Vector3::zeros(); 2],
                j: [Matrix3::identity(); 2],
                j_inv: [Matrix3::identity(); 2],
                r: [Vector2::zeros(); 3],
            },
            f_e: [Vector3::zeros(); 2],
            lambda_t: 0.0,
            t: 0.0,
        };
        // Tip on the path start, pushed `penetration_m` along −n.
        let tip = point - normal * penetration_m;
        let com = tip - p.c[2];
        p.pose = Vector3::new(com.x, com.y, 0.0);
        p.kin = p.kinematics(&p.pose, &p.twist)?;
        // Static wrenches: F_e = (J_oᵀ)⁺ W + 𝓕ᵀ λ_I, W balancing gravity and the tip force.
        let r = p.kin.r;
        let lam = K_T * penetration_m;
        let f_t = normal * lam;
        let w = Vector3::new(
            -f_t.x,
            p.mass * GRAVITY_M_PER_S2 - f_t.y,
            -cross2(&r[2], &f_t),
        );
        let (p1, p2, pt) = (com + r[0], com + r[1], com + r[2]);
        let geom = GraspGeometry::new(&p1, &p2, &pt, &com).ok_or(PlantError::Singular)?;
        let f6 = geom.p * w + geom.squeeze * squeeze_n;
        p.f_e = [
            Vector3::new(f6[0], f6[1], f6[2]),
            Vector3::new(f6[3], f6[4], f6[5]),
        ];
        p.lambda_t = lam;
        Ok(p)
    }

    /// Joint torques that hold the current state at rest with the current wrist wrenches:
    /// `τ_i = g_i(q) + J_iᵀ F_ei` (N·m). Meaningful right after [`Self::s2_in_contact`].
    pub fn equilibrium_torque(&self) -> Vector6<f64> {
        let mut tau = [Vector3::zeros(); 2];
        for (i, t) in tau.iter_mut().enumerate() {
            let z = Vector3::zeros();
            *t = self.arms[i].inverse_dynamics(
                &self.kin.q[i],
                &z,
                &z,
                GRAVITY_M_PER_S2,
                &self.f_e[i],
            );
        }
        Vector6::new(tau[0].x, tau[0].y, tau[0].z, tau[1].x, tau[1].y, tau[1].z)
    }

    #[allow(clippy::needless_range_loop)] // i indexes arms, phi0, elbow and r alike
    fn kinematics(&self, pose: &Vector3<f64>, twist: &Vector3<f64>) -> Result<Kin, PlantError> {
        let rm = rot(pose.z);
        let com = Vector2::new(pose.x, pose.y);
        let r = [rm * self.c[0], rm * self.c[1], rm * self.c[2]];
        let mut k = self.kin;
        k.r = r;
        for i in 0..2 {
            let pi = com + r[i];
            let q = ik(&self.arms[i], &pi, pose.z + self.phi0[i], self.elbow[i])
                .ok_or(PlantError::Unreachable)?;
            let j = self.arms[i].jacobian(&q);
            let j_inv = j.try_inverse().ok_or(PlantError::Singular)?;
            k.q[i] = q;
            k.j[i] = j;
            k.j_inv[i] = j_inv;
            k.qd[i] = j_inv * (twist_transfer(&r[i]) * twist);
        }
        Ok(k)
    }

    /// Tip position (world, m).
    pub fn tip(&self) -> Vector2<f64> {
        Vector2::new(self.pose.x, self.pose.y) + self.kin.r[2]
    }

    /// Penetration of the tip into the surface, m (negative: outside).
    pub fn penetration_m(&self) -> f64 {
        -self.normal.dot(&(self.tip() - self.point))
    }

    /// The true contact force `λ_t` of the last substep, N.
    pub fn contact_force_n(&self) -> f64 {
        self.lambda_t
    }

    /// The true wrist wrenches of the last substep.
    pub fn wrist_wrenches(&self) -> [Vector3<f64>; 2] {
        self.f_e
    }

    /// Unit surface normal (out of the environment) and tangent `S n`.
    pub fn normal_tangent(&self) -> (Vector2<f64>, Vector2<f64>) {
        (self.normal, Vector2::new(-self.normal.y, self.normal.x))
    }

    /// Time, s.
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// What the sensors read now (exact).
    pub fn measurement(&self) -> Measurement<f64> {
        let k = &self.kin;
        let com = Vector2::new(self.pose.x, self.pose.y);
        let th = self.pose.z;
        let pose_of = |r: &Vector2<f64>, heading: f64| {
            let p = com + r;
            Vector3::new(p.x, p.y, heading)
        };
        Measurement {
            q: Vector6::new(k.q[0].x, k.q[0].y, k.q[0].z, k.q[1].x, k.q[1].y, k.q[1].z),
            qd: Vector6::new(
                k.qd[0].x, k.qd[0].y, k.qd[0].z, k.qd[1].x, k.qd[1].y, k.qd[1].z,
            ),
            x_e: [
                pose_of(&k.r[0], th + self.phi0[0]),
                pose_of(&k.r[1], th + self.phi0[1]),
            ],
            xd_e: [
                twist_transfer(&k.r[0]) * self.twist,
                twist_transfer(&k.r[1]) * self.twist,
            ],
            x_t: pose_of(&k.r[2], th),
            xd_t: twist_transfer(&k.r[2]) * self.twist,
            f_e: self.f_e,
            vision_fresh: true,
        }
    }

    /// Accelerations, wrist wrenches and contact force for torques `tau` in the current state.
    fn dynamics(&self, tau: &Vector6<f64>) -> Result<Dynamics, PlantError> {
        let k = &self.kin;
        let om = self.twist.z;
        let g = GRAVITY_M_PER_S2;
        let mut m_tot = Matrix3::from_diagonal(&Vector3::new(self.mass, self.mass, self.inertia));
        let mut rhs = Vector3::new(0.0, -self.mass * g, 0.0);
        let mut a = [Matrix3::zeros(); 2];
        let mut b = [Vector3::zeros(); 2];
        let mut jo = [Matrix3::zeros(); 2];
        for i in 0..2 {
            let arm = &self.arms[i];
            let (q, qd) = (&k.q[i], &k.qd[i]);
            let m = arm.mass_matrix(q);
            let h = arm.bias(q, qd, g);
            let jd_qd = arm.jacobian_dot_qd(q, qd);
            let ji = k.j_inv[i];
            let ai = ji.transpose() * m * ji;
            let ac = Vector3::new(-om * om * k.r[i].x, -om * om * k.r[i].y, 0.0);
            let ti = Vector3::new(tau[3 * i], tau[3 * i + 1], tau[3 * i + 2]);
            let bi = ji.transpose() * (ti - h) - ai * (ac - jd_qd);
            let joi = twist_transfer(&k.r[i]);
            m_tot += joi.transpose() * ai * joi;
            rhs += joi.transpose() * bi;
            a[i] = ai;
            b[i] = bi;
            jo[i] = joi;
        }
        // Penalty contact at the tip (no damping, as in the paper's model).
        let d = self.penetration_m();
        let lam = if d > 0.0 { K_T * d } else { 0.0 };
        let f_t = self.normal * lam;
        rhs += Vector3::new(f_t.x, f_t.y, cross2(&k.r[2], &f_t));
        let vdot = m_tot.try_inverse().ok_or(PlantError::Singular)? * rhs;
        let f_e = [b[0] - a[0] * (jo[0] * vdot), b[1] - a[1] * (jo[1] * vdot)];
        Ok(Dynamics { vdot, f_e, lam })
    }

    /// Advances one control period `dt` s with the torques `tau` held.
    pub fn step(&mut self, tau: &Vector6<f64>, dt: f64) -> Result<(), PlantError> {
        if !tau.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFinite);
        }
        let h = dt / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let Dynamics { vdot, f_e, lam } = self.dynamics(tau)?;
            self.f_e = f_e;
            self.lambda_t = lam;
            self.twist += vdot * h;
            self.pose += self.twist * h;
            self.kin = self.kinematics(&self.pose, &self.twist)?;
        }
        self.t += dt;
        if !(self.pose.iter().all(|v| v.is_finite()) && self.twist.iter().all(|v| v.is_finite())) {
            return Err(PlantError::NonFinite);
        }
        Ok(())
    }
}

/// Converts a measurement to the controller's scalar type.
pub fn measurement_as<T: RealField + Copy>(m: &Measurement<f64>) -> Measurement<T> {
    let c3 = |v: &Vector3<f64>| v.map(|x| T::from_subset(&x));
    Measurement {
        q: m.q.map(|x| T::from_subset(&x)),
        qd: m.qd.map(|x| T::from_subset(&x)),
        x_e: [c3(&m.x_e[0]), c3(&m.x_e[1])],
        xd_e: [c3(&m.xd_e[0]), c3(&m.xd_e[1])],
        x_t: c3(&m.x_t),
        xd_t: c3(&m.xd_t),
        f_e: [c3(&m.f_e[0]), c3(&m.f_e[1])],
        vision_fresh: m.vision_fresh,
    }
}

/// Converts a reference to the controller's scalar type.
pub fn reference_as<T: RealField + Copy>(r: &Reference<f64>) -> Reference<T> {
    let c3 = |v: &Vector3<f64>| v.map(|x| T::from_subset(&x));
    let c2 = |v: &Vector2<f64>| v.map(|x| T::from_subset(&x));
    Reference {
        x_td: c3(&r.x_td),
        xd_td: c3(&r.xd_td),
        xdd_td: c3(&r.xdd_td),
        lambda_id: T::from_subset(&r.lambda_id),
        lambda_td: T::from_subset(&r.lambda_td),
        surface: match r.surface {
            Surface::None => Surface::None,
            Surface::Flat { point, normal } => Surface::Flat {
                point: c2(&point),
                normal: c2(&normal),
            },
            Surface::Disc { centre, radius } => Surface::Disc {
                centre: c2(&centre),
                radius: T::from_subset(&radius),
            },
        },
    }
}

/// Torques back to the plant's f64.
pub fn torque_f64<T: RealField + Copy>(tau: &Vector6<T>) -> Vector6<f64> {
    tau.map(|x| x.to_subset().unwrap_or(f64::NAN))
}

/// Why a closed-loop run stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoopError {
    /// The controller rejected a step (cycle index and error).
    Controller(usize, ahpf_core::StepError),
    /// The plant failed (cycle index and error).
    Plant(usize, PlantError),
}

/// Runs `n` cycles of the S2 closed loop at [`DT`]: measure, step, `visit(k, m, r, state,
/// command)` with the state *before* step `k` and the command (torque and diagnostics) the
/// step returned, apply the torque to the plant.
pub fn closed_loop<T: RealField + Copy>(
    ctrl: &ahpf_core::Controller<T>,
    state: &mut ahpf_core::State<T>,
    plant: &mut Plant,
    n: usize,
    mut visit: impl FnMut(
        usize,
        &Measurement<f64>,
        &Reference<f64>,
        &ahpf_core::State<T>,
        &ahpf_core::Command<T>,
    ),
) -> Result<(), LoopError> {
    let dt = T::from_subset(&DT);
    for k in 0..n {
        let m = plant.measurement();
        let r = s2_reference(plant.time_s());
        let before = *state;
        let cmd = ctrl
            .step(state, &measurement_as(&m), &reference_as(&r), dt)
            .map_err(|e| LoopError::Controller(k, e))?;
        visit(k, &m, &r, &before, &cmd);
        plant
            .step(&torque_f64(&cmd.tau), DT)
            .map_err(|e| LoopError::Plant(k, e))?;
    }
    Ok(())
}
