//! Plain data crossing the controller boundary: what the sensors give ([`Measurement`]),
//! what the task asks for ([`Reference`]) and what the controller returns ([`Command`]).
//!
//! Poses are planar `(x m, y m, θ rad)` in the world frame (gravity along −y); wrenches are
//! `(f_x N, f_y N, τ_z N·m)`. Arm 1 comes first in every 6-vector.

use nalgebra::{RealField, Vector3, Vector6};

use crate::surface::Surface;

/// One sample of every sensor the controller reads (paper assumption 2 and §2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<T: RealField + Copy> {
    /// Joint angles `q_D = (q₁; q₂)` from the encoders, rad.
    pub q: Vector6<T>,
    /// Joint rates `q̇_D`, rad/s.
    pub qd: Vector6<T>,
    /// Vision poses of the two end-effectors (grasp points), `(x m, y m, θ rad)`.
    pub x_e: [Vector3<T>; 2],
    /// Vision twists of the two end-effectors, `(ẋ m/s, ẏ m/s, θ̇ rad/s)`.
    pub xd_e: [Vector3<T>; 2],
    /// Vision pose of the tool tip `x_t`.
    pub x_t: Vector3<T>,
    /// Vision twist of the tool tip `ẋ_t`.
    pub xd_t: Vector3<T>,
    /// Wrist F/T sensors: the wrench `F_ei` that end-effector `i` exerts on the object, in
    /// world axes at the grasp point, `(f_x N, f_y N, τ_z N·m)`.
    pub f_e: [Vector3<T>; 2],
    /// Whether the vision poses and twists are a new camera frame this period; `false` when
    /// the camera repeated its last one (a dropped frame): the vision filter then only
    /// predicts ([`crate::estimators::vision`]). `true` for a camera that delivers every period.
    pub vision_fresh: bool,
}

/// The task for one control period: the tip's desired motion and the desired forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<T: RealField + Copy> {
    /// Desired tip pose `x_td`, `(m, m, rad)`.
    pub x_td: Vector3<T>,
    /// Desired tip twist `ẋ_td`.
    pub xd_td: Vector3<T>,
    /// Desired tip acceleration `ẍ_td`.
    pub xdd_td: Vector3<T>,
    /// Desired squeeze (internal) force `λ_Id`, N (typical 20).
    pub lambda_id: T,
    /// Desired contact force `λ_td`, N (typical 15; ignored in free space).
    pub lambda_td: T,
    /// The constraint surface the tip works on (eq. 5), or [`Surface::None`].
    pub surface: Surface<T>,
}

/// What one control step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<T: RealField + Copy> {
    /// Joint torques `τ` (eq. 44) after saturation, N·m.
    pub tau: Vector6<T>,
    /// Per joint: whether the torque limit clipped this joint's command.
    pub saturated: [bool; 6],
    /// The step's signals (estimates in use, force errors, contact state, bounds hit).
    pub diagnostics: crate::law::Diagnostics<T>,
}
