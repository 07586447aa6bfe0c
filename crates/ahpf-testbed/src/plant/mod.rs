//! A tiny rigid-body plant of the paper system (`docs/system.md#parameters`), without rapier and
//! without `std`, `alloc` or libc: two 3R arms in the vertical plane, welded to one rigid
//! object, its tip on scenario S2's sloped ceiling through the penalty contact
//! `λ_t = K_t·max(d, 0)`.
//!
//! Its dynamics are its own, not the controller's: each arm is an [`Arm3R`] of uniform rods
//! (COM at mid-length, inertia `m l²/12` about it) whose joint torques come from a planar
//! recursive Newton–Euler recursion ([`Arm3R::inverse_dynamics`]; Featherstone, *Rigid Body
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

mod arm;
mod closed_loop;
mod math;
mod scenario;

pub use arm::{Arm3R, BASES};
pub use closed_loop::{LoopError, closed_loop, measurement_as, reference_as, torque_f64};
pub use scenario::{
    DT, K_T, LAMBDA_ID, LAMBDA_TD, OBJECT_MASS_KG, SUBSTEPS, Y0, s2_reference,
    s2_reference_from_free, s2_surface,
};

use ahpf_core::config::paper_system as ps;
use ahpf_core::grasp::GraspGeometry;
use ahpf_core::{GRAVITY_M_PER_S2, Measurement, Surface};
use nalgebra::{Matrix3, Vector2, Vector3, Vector6};

use math::{PI, atan2, cos, cross2, sin, sqrt, wrap};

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
        let Surface::Flat { point, normal } = s2_surface() else {
            return Err(PlantError::Singular);
        };
        // Tip on the path start, pushed `penetration_m` along −n.
        let tip = point - normal * penetration_m;
        Self::s2_at(tip, K_T * penetration_m, squeeze_n)
    }

    /// The paper system at rest in free space with its tip at scenario S2's start height
    /// `(0, y₀)`, 30 mm below the surface (the simulator's S2 start), with the wrist wrenches
    /// of static equilibrium for the squeeze `squeeze_n` and no contact force.
    pub fn s2_free(squeeze_n: f64) -> Result<Self, PlantError> {
        Self::s2_at(Vector2::new(0.0, Y0), 0.0, squeeze_n)
    }

    /// The paper system at rest with its tip at `tip`, the contact force `lam` along the
    /// surface normal and the squeeze `squeeze_n`.
    fn s2_at(tip: Vector2<f64>, lam: f64, squeeze_n: f64) -> Result<Self, PlantError> {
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
        let com = tip - p.c[2];
        p.pose = Vector3::new(com.x, com.y, 0.0);
        p.kin = p.kinematics(&p.pose, &p.twist)?;
        // Static wrenches: F_e = (J_oᵀ)⁺ W + 𝓕ᵀ λ_I, W balancing gravity and the tip force.
        let r = p.kin.r;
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

    /// The object's true centre of mass (world, m).
    pub fn com(&self) -> Vector2<f64> {
        Vector2::new(self.pose.x, self.pose.y)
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
