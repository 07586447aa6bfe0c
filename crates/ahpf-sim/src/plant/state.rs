//! What the plant reports: its exact state after a step ([`PlantState`], the ground truth the
//! metrics use) and its errors.

use ahpf_core::Measurement;
use nalgebra::{Vector3, Vector6};

/// Errors of the plant.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A configuration value is out of range or inconsistent; the text says which.
    InvalidConfig(String),
    /// An input (torque command) is NaN or infinite; the text says which.
    NonFiniteInput(String),
    /// The simulated state became non-finite or the closed chain tore apart.
    Diverged(String),
    /// rapier did not build the structure we asked for (internal error).
    Internal(String),
}

impl core::fmt::Display for SimError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SimError::InvalidConfig(s) => write!(f, "invalid plant configuration: {s}"),
            SimError::NonFiniteInput(s) => write!(f, "non-finite input: {s}"),
            SimError::Diverged(s) => write!(f, "simulation diverged: {s}"),
            SimError::Internal(s) => write!(f, "internal simulator error: {s}"),
        }
    }
}

impl std::error::Error for SimError {}

/// The exact (noise-free) state of the plant after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState {
    /// Time, s.
    pub t_s: f64,
    /// Joint angles, arm 1 then arm 2, rad.
    pub q: [f64; 6],
    /// Joint rates, rad/s.
    pub qd: [f64; 6],
    /// End-effector (grasp) poses `(x m, y m, θ rad)`, world; θ is the last link's absolute
    /// angle `β + Σq` (continuous, not wrapped).
    pub x_e: [[f64; 3]; 2],
    /// End-effector twists `(ẋ m/s, ẏ m/s, θ̇ rad/s)`, world.
    pub xd_e: [[f64; 3]; 2],
    /// Tool tip pose `(x m, y m, θ rad)`, θ the object angle (0 at t = 0).
    pub x_t: [f64; 3],
    /// Tool tip twist `(m/s, m/s, rad/s)`.
    pub xd_t: [f64; 3],
    /// Wrist wrench `(f_x N, f_y N, τ_z N·m)` that end-effector `i` exerts on the object, world
    /// axes, at the grasp point; from the last substep (all zero before the first step).
    pub f_e: [[f64; 3]; 2],
    /// True object COM, world, m.
    pub com: [f64; 2],
    /// True object angle, rad (0 at t = 0).
    pub object_angle: f64,
    /// True penalty force on the tip `K_t·max(d, 0)·n` applied over the last substep, N.
    pub contact_force: [f64; 2],
    /// Tip penetration `d` at the end of the step, m (≤ 0 outside; −∞ without environment).
    pub penetration_m: f64,
    /// Closed-chain position mismatch at the loop-closing joint (grasp 2), m; in layout A
    /// (every joint an impulse joint) the largest over all eight joints.
    pub chain_violation_m: f64,
    /// Closed-chain angle mismatch at the loop-closing joint, rad; in layout A the larger of
    /// the two grasps'.
    pub chain_violation_rad: f64,
}

impl PlantState {
    /// All zeros: the placeholder a plant holds for the moment between building its world and
    /// measuring it.
    pub(crate) const UNMEASURED: PlantState = PlantState {
        t_s: 0.0,
        q: [0.0; 6],
        qd: [0.0; 6],
        x_e: [[0.0; 3]; 2],
        xd_e: [[0.0; 3]; 2],
        x_t: [0.0; 3],
        xd_t: [0.0; 3],
        f_e: [[0.0; 3]; 2],
        com: [0.0; 2],
        object_angle: 0.0,
        contact_force: [0.0; 2],
        penetration_m: 0.0,
        chain_violation_m: 0.0,
        chain_violation_rad: 0.0,
    };

    /// What exact sensors would read of this state: the controller's [`Measurement`] with no
    /// noise, bias or latency and a fresh vision frame ([`crate::sensors::Sensors::read`] with
    /// the default configuration returns exactly this).
    pub fn measurement(&self) -> Measurement<f64> {
        let v3 = |a: &[f64; 3]| Vector3::from_column_slice(a);
        Measurement {
            q: Vector6::from_column_slice(&self.q),
            qd: Vector6::from_column_slice(&self.qd),
            x_e: [v3(&self.x_e[0]), v3(&self.x_e[1])],
            xd_e: [v3(&self.xd_e[0]), v3(&self.xd_e[1])],
            x_t: v3(&self.x_t),
            xd_t: v3(&self.xd_t),
            f_e: [v3(&self.f_e[0]), v3(&self.f_e[1])],
            vision_fresh: true,
        }
    }
}
