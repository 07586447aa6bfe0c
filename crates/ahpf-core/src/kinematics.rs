//! Planar 3R arm kinematics and the kinematic regressor (paper eqs. 1–2, 16;
//! `docs/regressors.md#kinematics`; `docs/system.md#geometry`).
//!
//! Conventions: lengths in m, angles in rad, rates in rad/s, poses `(x m, y m, φ rad)` in the
//! world frame. Absolute link angles are `φ_j = β + Σ_{k≤j} q_k`, `C_j = cos φ_j`,
//! `S_j = sin φ_j`. Headings are not wrapped (they stay continuous in `q`).
//!
//! Everything here is closed form, allocation-free and panic-free.

use nalgebra::{Matrix3, RealField, Vector2, Vector3, Vector6};

use crate::trig::sin_cos;

/// Base of one arm: where joint 1 sits and how the arm's frame is turned (`docs/system.md#parameters`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ArmBase<T: RealField + Copy> {
    /// Position of joint 1 in the world frame, m.
    pub position: Vector2<T>,
    /// Base angle `β` (rotation of the arm frame about z), rad: 0 for arm 1, π for arm 2.
    pub beta: T,
}

/// Cosines and sines of the three absolute link angles, `(C_j, S_j)` (`docs/regressors.md#notation`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LinkTrig<T> {
    /// `(C₁, C₂, C₃)`.
    pub c: [T; 3],
    /// `(S₁, S₂, S₃)`.
    pub s: [T; 3],
}

/// `(C_j, S_j)` of `φ_j = β + Σ_{k≤j} q_k`, one `sin_cos` per link.
#[inline]
pub(crate) fn link_trig<T: RealField + Copy>(beta: T, q: &Vector3<T>) -> LinkTrig<T> {
    trig_of_angles(&link_angles(beta, q))
}

/// `(C_j, S_j)` of given absolute link angles `φ`.
#[inline]
fn trig_of_angles<T: RealField + Copy>(phi: &Vector3<T>) -> LinkTrig<T> {
    let (s1, c1) = sin_cos(phi.x);
    let (s2, c2) = sin_cos(phi.y);
    let (s3, c3) = sin_cos(phi.z);
    LinkTrig {
        c: [c1, c2, c3],
        s: [s1, s2, s3],
    }
}

/// The link trigonometry of both arms at one joint configuration, computed once per control
/// step ([`DualArm::trig`]) and shared by the Jacobians, the kinematic regressor and every
/// dynamic regressor (each would otherwise take its own six `sin_cos`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualTrig<T>(pub(crate) [LinkTrig<T>; 2]);

/// First three entries of a 6-vector (arm 1 block).
#[inline]
pub(crate) fn head3<T: RealField + Copy>(v: &Vector6<T>) -> Vector3<T> {
    Vector3::new(v.x, v.y, v.z)
}

/// Last three entries of a 6-vector (arm 2 block).
#[inline]
pub(crate) fn tail3<T: RealField + Copy>(v: &Vector6<T>) -> Vector3<T> {
    Vector3::new(v.w, v.a, v.b)
}

/// Partial sums `(a₁, a₁+a₂, a₁+a₂+a₃)` (e.g. `ω_j = φ̇_j` from `q̇`), same units as `a`.
#[inline]
pub(crate) fn partial_sums<T: RealField + Copy>(a: &Vector3<T>) -> Vector3<T> {
    let s1 = a.x;
    let s2 = s1 + a.y;
    Vector3::new(s1, s2, s2 + a.z)
}

/// Absolute link angles `φ_j = β + Σ_{k≤j} q_k`, rad (`docs/system.md#parameters`).
#[inline]
pub fn link_angles<T: RealField + Copy>(beta: T, q: &Vector3<T>) -> Vector3<T> {
    let p1 = beta + q.x;
    let p2 = p1 + q.y;
    Vector3::new(p1, p2, p2 + q.z)
}

/// Forward kinematics of one arm: end-effector pose `(x m, y m, φ₃ rad)`,
/// `x = p_x + Σ l_j C_j`, `y = p_y + Σ l_j S_j` (the map whose derivative is eq. 1).
#[inline]
pub fn forward_kinematics<T: RealField + Copy>(
    base: &ArmBase<T>,
    lengths: &Vector3<T>,
    q: &Vector3<T>,
) -> Vector3<T> {
    let phi = link_angles(base.beta, q);
    let t = trig_of_angles(&phi);
    let [c1, c2, c3] = t.c;
    let [s1, s2, s3] = t.s;
    Vector3::new(
        base.position.x + lengths.x * c1 + lengths.y * c2 + lengths.z * c3,
        base.position.y + lengths.x * s1 + lengths.y * s2 + lengths.z * s3,
        phi.z,
    )
}

/// Jacobian of one arm (eq. 1, `docs/system.md#geometry`): column k is
/// `(−Σ_{j≥k} l_j S_j, Σ_{j≥k} l_j C_j, 1)`; maps rad/s to `(m/s, m/s, rad/s)`.
#[inline]
pub fn jacobian<T: RealField + Copy>(beta: T, lengths: &Vector3<T>, q: &Vector3<T>) -> Matrix3<T> {
    jacobian_from_trig(&link_trig(beta, q), lengths)
}

/// [`jacobian`] from precomputed link trigonometry.
#[inline]
pub(crate) fn jacobian_from_trig<T: RealField + Copy>(
    t: &LinkTrig<T>,
    lengths: &Vector3<T>,
) -> Matrix3<T> {
    let [c1, c2, c3] = t.c;
    let [s1, s2, s3] = t.s;
    let x3 = lengths.z * s3;
    let x2 = x3 + lengths.y * s2;
    let x1 = x2 + lengths.x * s1;
    let y3 = lengths.z * c3;
    let y2 = y3 + lengths.y * c2;
    let y1 = y2 + lengths.x * c1;
    let one = T::one();
    Matrix3::new(-x1, -x2, -x3, y1, y2, y3, one, one, one)
}

/// Time derivative `J̇(q, q̇)` of the arm Jacobian of eq. 1: column k is
/// `(−Σ_{j≥k} l_j C_j ω_j, −Σ_{j≥k} l_j S_j ω_j, 0)` with `ω_j = φ̇_j`; units m/rad·s⁻¹.
#[inline]
pub fn jacobian_dot<T: RealField + Copy>(
    beta: T,
    lengths: &Vector3<T>,
    q: &Vector3<T>,
    qd: &Vector3<T>,
) -> Matrix3<T> {
    let t = link_trig(beta, q);
    let [c1, c2, c3] = t.c;
    let [s1, s2, s3] = t.s;
    let w = partial_sums(qd);
    let a3 = lengths.z * w.z;
    let a2 = lengths.y * w.y;
    let a1 = lengths.x * w.x;
    let x3 = a3 * c3;
    let x2 = x3 + a2 * c2;
    let x1 = x2 + a1 * c1;
    let y3 = a3 * s3;
    let y2 = y3 + a2 * s2;
    let y1 = y2 + a1 * s1;
    let z = T::zero();
    Matrix3::new(-x1, -x2, -x3, -y1, -y2, -y3, z, z, z)
}

/// Kinematic regressor `Y_k(q, q̇)` of one arm (eq. 2, `docs/regressors.md#kinematics`):
/// `J q̇ = Y_k (l₁, l₂, l₃)ᵀ + kinematic_affine(q̇)`,
/// `Y_k = [[−S₁ω₁, −S₂ω₂, −S₃ω₃], [C₁ω₁, C₂ω₂, C₃ω₃], [0, 0, 0]]`; units rad/s
/// (times m gives m/s).
#[inline]
pub fn kinematic_regressor<T: RealField + Copy>(
    beta: T,
    q: &Vector3<T>,
    qd: &Vector3<T>,
) -> Matrix3<T> {
    kinematic_regressor_from_trig(&link_trig(beta, q), qd)
}

/// [`kinematic_regressor`] from precomputed link trigonometry.
#[inline]
pub(crate) fn kinematic_regressor_from_trig<T: RealField + Copy>(
    t: &LinkTrig<T>,
    qd: &Vector3<T>,
) -> Matrix3<T> {
    let [c1, c2, c3] = t.c;
    let [s1, s2, s3] = t.s;
    let w = partial_sums(qd);
    let z = T::zero();
    Matrix3::new(
        -s1 * w.x,
        -s2 * w.y,
        -s3 * w.z,
        c1 * w.x,
        c2 * w.y,
        c3 * w.z,
        z,
        z,
        z,
    )
}

/// The length-free part of `J q̇` (`docs/regressors.md#kinematics`; the paper's eq. 2 omits it):
/// `(0, 0, q̇₁+q̇₂+q̇₃)`, rad/s.
#[inline]
pub fn kinematic_affine<T: RealField + Copy>(qd: &Vector3<T>) -> Vector3<T> {
    let z = T::zero();
    Vector3::new(z, z, qd.x + qd.y + qd.z)
}

/// The two-arm system (eq. 1 with `J_D = blockdiag(J₁, J₂)`): arm 1 first in every
/// 6-vector (`q_D = (q₁; q₂)`, `θ_k = (l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct DualArm<T: RealField + Copy> {
    /// Bases of arm 1 and arm 2.
    pub bases: [ArmBase<T>; 2],
}

/// `x` of arm 1's base in the paper's layout, m: `0.505·√3/2 − 0.05`.
pub const PAPER_BASE_X_M: f64 = 0.505 * 0.866_025_403_784_438_6 - 0.05;

impl<T: RealField + Copy> DualArm<T> {
    /// The paper's layout (`docs/system.md#parameters`): arm 1 at `(+d, 0)` with `β = 0`, arm 2 at
    /// `(−d, 0)` with `β = π`, `d = 0.505·√3/2 − 0.05 = 0.387 342 8 m` exactly (the note's
    /// rounded 0.38734 leaves the grippers 0.299 994 6 m apart at `q0` instead of 0.30 m).
    #[inline]
    pub fn paper() -> Self {
        let d = T::from_subset(&PAPER_BASE_X_M);
        let z = T::zero();
        Self {
            bases: [
                ArmBase {
                    position: Vector2::new(d, z),
                    beta: z,
                },
                ArmBase {
                    position: Vector2::new(-d, z),
                    beta: T::pi(),
                },
            ],
        }
    }

    /// End-effector poses `[(x, y, φ₁₃), (x, y, φ₂₃)]` (m, m, rad) for lengths `θ_k` (m) and
    /// joints `q_D` (rad).
    #[inline]
    pub fn forward_kinematics(&self, theta_k: &Vector6<T>, q: &Vector6<T>) -> [Vector3<T>; 2] {
        let [b1, b2] = &self.bases;
        [
            forward_kinematics(b1, &head3(theta_k), &head3(q)),
            forward_kinematics(b2, &tail3(theta_k), &tail3(q)),
        ]
    }

    /// The two diagonal blocks `[J₁, J₂]` of `J_D` (eq. 1) for lengths `θ_k` (m).
    #[inline]
    pub fn jacobian(&self, theta_k: &Vector6<T>, q: &Vector6<T>) -> [Matrix3<T>; 2] {
        let [b1, b2] = &self.bases;
        [
            jacobian(b1.beta, &head3(theta_k), &head3(q)),
            jacobian(b2.beta, &tail3(theta_k), &tail3(q)),
        ]
    }

    /// The link trigonometry of both arms at `q` (six `sin_cos`).
    #[inline]
    pub fn trig(&self, q: &Vector6<T>) -> DualTrig<T> {
        let [b1, b2] = &self.bases;
        // The six angles through one lane-wise `sin_cos` (two lanes per instruction in f64).
        let (p1, p2) = (
            link_angles(b1.beta, &head3(q)),
            link_angles(b2.beta, &tail3(q)),
        );
        let (s, c) = crate::trig::sin_cos_lanes(&[p1.x, p1.y, p1.z, p2.x, p2.y, p2.z]);
        let [s11, s12, s13, s21, s22, s23] = s;
        let [c11, c12, c13, c21, c22, c23] = c;
        DualTrig([
            LinkTrig {
                c: [c11, c12, c13],
                s: [s11, s12, s13],
            },
            LinkTrig {
                c: [c21, c22, c23],
                s: [s21, s22, s23],
            },
        ])
    }

    /// [`Self::jacobian`] from the trigonometry of [`Self::trig`].
    #[inline]
    pub fn jacobian_with(&self, t: &DualTrig<T>, theta_k: &Vector6<T>) -> [Matrix3<T>; 2] {
        let [t1, t2] = &t.0;
        [
            jacobian_from_trig(t1, &head3(theta_k)),
            jacobian_from_trig(t2, &tail3(theta_k)),
        ]
    }

    /// [`Self::kinematic_regressor`] from the trigonometry of [`Self::trig`].
    #[inline]
    pub fn kinematic_regressor_with(&self, t: &DualTrig<T>, qd: &Vector6<T>) -> [Matrix3<T>; 2] {
        let [t1, t2] = &t.0;
        [
            kinematic_regressor_from_trig(t1, &head3(qd)),
            kinematic_regressor_from_trig(t2, &tail3(qd)),
        ]
    }

    /// The two diagonal blocks of `Y_k,D = blockdiag(Y_k(q₁, q̇₁; β₁), Y_k(q₂, q̇₂; β₂))`
    /// (eq. 2, `docs/regressors.md#kinematics`): `J_D q̇_D = Y_k,D θ_k + (0, 0, ω₁₃, 0, 0, ω₂₃)`.
    #[inline]
    pub fn kinematic_regressor(&self, q: &Vector6<T>, qd: &Vector6<T>) -> [Matrix3<T>; 2] {
        let [b1, b2] = &self.bases;
        [
            kinematic_regressor(b1.beta, &head3(q), &head3(qd)),
            kinematic_regressor(b2.beta, &tail3(q), &tail3(qd)),
        ]
    }
}
