//! One planar 3R arm of uniform rods and its recursive Newton–Euler dynamics (Featherstone,
//! *Rigid Body Dynamics Algorithms*, 2008, §5.3, in 2-D), independent of `ahpf-core`'s
//! regressors.

use ahpf_core::config::paper_system as ps;
use ahpf_core::kinematics::PAPER_BASE_X_M;
use nalgebra::{Matrix3, Vector2, Vector3};

use super::math::{PI, cos, cross2, sin};

/// Arm bases of the paper system (`docs/system.md#parameters`): `(±(0.505·cos 30° − 0.05), 0) ≈ (±0.387 342 8, 0)` m ([`PAPER_BASE_X_M`]), base angles
/// `0` and `π`.
pub const BASES: [([f64; 2], f64); 2] =
    [([PAPER_BASE_X_M, 0.0], 0.0), ([-PAPER_BASE_X_M, 0.0], PI)];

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
