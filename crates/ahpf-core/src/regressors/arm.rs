//! The arm dynamics regressor `Y_d` of one 3R arm (eq. 35, `docs/regressors.md#dynamics`), its
//! parameters and mass matrix.

use nalgebra::{ArrayStorage, Matrix3, RealField, SMatrix, SVector, Vector3, Vector6};

use crate::kinematics::{DualTrig, LinkTrig, head3, link_trig, partial_sums, tail3};

/// Number of lumped dynamic parameters per arm, `p = 9` (`docs/regressors.md#dynamics`, COMs on the
/// link axes).
pub const ARM_DYN_PARAMS: usize = 9;

/// Slotine–Li dynamics regressor `Y_d(q, q̇, q̇_r, q̈_r)` of one 3R arm (eq. 35,
/// `docs/regressors.md#dynamics` table), 3×9, such that
/// `Y_d θ_d = M(q) q̈_r + C(q, q̇) q̇_r + g(q)` (N·m) with
/// `θ_d = (Z₁, Z₂, Z₃, l₁X₂, l₁X₃, l₂X₃, X₁, X₂, X₃)` (kg·m², kg·m).
///
/// `beta` is the base angle (rad), `q` rad, `qd`, `qd_r` rad/s, `qdd_r` rad/s², `g` the
/// gravity magnitude (m/s², acting along −y). Y_d holds no length and no mass.
#[inline]
pub fn arm_dynamics_regressor<T: RealField + Copy>(
    beta: T,
    q: &Vector3<T>,
    qd: &Vector3<T>,
    qd_r: &Vector3<T>,
    qdd_r: &Vector3<T>,
    g: T,
) -> SMatrix<T, 3, ARM_DYN_PARAMS> {
    arm_dynamics_regressor_from_trig(&link_trig(beta, q), qd, qd_r, qdd_r, g)
}

/// [`arm_dynamics_regressor`] for both arms from the trigonometry of [`DualArm::trig`](crate::kinematics::DualArm::trig), in
/// the compact form the law multiplies with ([`ArmRegressor`]); the relative angles' sines
/// and cosines come from `trig` too, so the joint angles are not needed.
#[inline(never)]
pub fn arm_dynamics_regressors<T: RealField + Copy>(
    trig: &DualTrig<T>,
    qd: &Vector6<T>,
    qd_r: &Vector6<T>,
    qdd_r: &Vector6<T>,
    g: T,
) -> [ArmRegressor<T>; 2] {
    let [t1, t2] = &trig.0;
    [
        arm_regressor_from_trig(t1, &head3(qd), &head3(qd_r), &head3(qdd_r), g),
        arm_regressor_from_trig(t2, &tail3(qd), &tail3(qd_r), &tail3(qdd_r), g),
    ]
}

/// The arm dynamics regressor `Y_d` (eq. 35) by its 15 structurally non-zero entries, named
/// by column (`docs/regressors.md#dynamics` table): column k of `Y_d` is
///
/// `a₁(1,0,0)`, `a₂(1,1,0)`, `a₃(1,1,1)`, `(y4₁, y4₂, 0)`, `(y5₁, y5₂, y5₂)`, `(y6₁, y6₁, y6₃)`,
/// `g₁(1,0,0)`, `g₂(1,1,0)`, `g₃(1,1,1)`.
///
/// [`Self::mul`] and [`Self::tr_mul`] give `Y_d θ` and `Y_dᵀ s` from these entries alone,
/// factorised over the shared columns (the dense 3×9 product of [`Self::matrix`] to rounding:
/// `tests/regressors.rs`), under half the work of the dense one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmRegressor<T> {
    /// `(a₁, a₂, a₃)`: partial sums of `q̈_r` (columns 1–3).
    pub a: [T; 3],
    /// `(y4₁, y4₂)` (column 4, `l₁X₂`).
    pub y4: [T; 2],
    /// `(y5₁, y5₂)` (column 5, `l₁X₃`).
    pub y5: [T; 2],
    /// `(y6₁, y6₃)` (column 6, `l₂X₃`).
    pub y6: [T; 2],
    /// `(g C₁, g C₂, g C₃)` (columns 7–9).
    pub g: [T; 3],
}

impl<T: RealField + Copy> ArmRegressor<T> {
    /// The dense 3×9 `Y_d`.
    #[inline]
    pub fn matrix(&self) -> SMatrix<T, 3, ARM_DYN_PARAMS> {
        let z = T::zero();
        let [a1, a2, a3] = self.a;
        let [y4_1, y4_2] = self.y4;
        let [y5_1, y5_2] = self.y5;
        let [y6_1, y6_3] = self.y6;
        let [g1, g2, g3] = self.g;
        // Column-major storage: each inner array is one column (τ₁, τ₂, τ₃).
        SMatrix::from_array_storage(ArrayStorage([
            [a1, z, z],
            [a2, a2, z],
            [a3, a3, a3],
            [y4_1, y4_2, z],
            [y5_1, y5_2, y5_2],
            [y6_1, y6_1, y6_3],
            [g1, z, z],
            [g2, g2, z],
            [g3, g3, g3],
        ]))
    }

    /// `Y_d θ` (N·m for `θ = θ_d`), factorised: the terms of joint 3 are shared by joint 2,
    /// those of joint 2 by joint 1 (12 multiplications instead of the dense 27).
    #[inline(never)]
    pub fn mul(&self, th: &SVector<T, ARM_DYN_PARAMS>) -> Vector3<T> {
        let [a1, a2, a3] = self.a;
        let [y4_1, y4_2] = self.y4;
        let [y5_1, y5_2] = self.y5;
        let [y6_1, y6_3] = self.y6;
        let [g1, g2, g3] = self.g;
        let [[t0, t1, t2, t3, t4, t5, t6, t7, t8]] = th.data.0;
        let (all3, y5t) = (a3 * t2 + g3 * t8, y5_2 * t4);
        let from2 = (all3 + a2 * t1) + (g2 * t7 + y6_1 * t5);
        Vector3::new(
            from2 + (a1 * t0 + g1 * t6) + (y4_1 * t3 + y5_1 * t4),
            from2 + (y4_2 * t3 + y5t),
            all3 + (y5t + y6_3 * t5),
        )
    }

    /// `Y_dᵀ s` (one arm's block of the sliding variable, rad/s), on the partial sums of `s`
    /// (12 multiplications instead of the dense 27).
    #[inline]
    pub fn tr_mul(&self, s: &Vector3<T>) -> SVector<T, ARM_DYN_PARAMS> {
        let [a1, a2, a3] = self.a;
        let [y4_1, y4_2] = self.y4;
        let [y5_1, y5_2] = self.y5;
        let [y6_1, y6_3] = self.y6;
        let [g1, g2, g3] = self.g;
        let (s0, s1, s2) = (s.x, s.y, s.z);
        let (s01, s12) = (s0 + s1, s1 + s2);
        let s012 = s01 + s2;
        SVector::from_array_storage(ArrayStorage([[
            a1 * s0,
            a2 * s01,
            a3 * s012,
            y4_1 * s0 + y4_2 * s1,
            y5_1 * s0 + y5_2 * s12,
            y6_1 * s01 + y6_3 * s2,
            g1 * s0,
            g2 * s01,
            g3 * s012,
        ]]))
    }
}

#[inline]
fn arm_dynamics_regressor_from_trig<T: RealField + Copy>(
    t: &LinkTrig<T>,
    qd: &Vector3<T>,
    qd_r: &Vector3<T>,
    qdd_r: &Vector3<T>,
    g: T,
) -> SMatrix<T, 3, ARM_DYN_PARAMS> {
    arm_regressor_from_trig(t, qd, qd_r, qdd_r, g).matrix()
}

#[inline]
fn arm_regressor_from_trig<T: RealField + Copy>(
    t: &LinkTrig<T>,
    qd: &Vector3<T>,
    qd_r: &Vector3<T>,
    qdd_r: &Vector3<T>,
    g: T,
) -> ArmRegressor<T> {
    let [c1, c2, c3] = t.c;
    let [s1, s2, s3] = t.s;
    // The relative angles ψ = φ_k − φ_j from the links' own trigonometry (no `sin_cos`):
    // cos ψ = C_k C_j + S_k S_j, sin ψ = S_k C_j − C_k S_j; q₂ = φ₂ − φ₁, q₃ = φ₃ − φ₂,
    // q₂ + q₃ = φ₃ − φ₁ (equal to `sin_cos(q)` up to the rounding of φ).
    let c_2 = c2 * c1 + s2 * s1;
    let s_2 = s2 * c1 - c2 * s1;
    let c_3 = c3 * c2 + s3 * s2;
    let s_3 = s3 * c2 - c3 * s2;
    let c_23 = c3 * c1 + s3 * s1;
    let s_23 = s3 * c1 - c3 * s1;

    let w = partial_sums(qd);
    let n = partial_sums(qd_r);
    let a = partial_sums(qdd_r);
    let (a1, a2, a3) = (a.x, a.y, a.z);
    let wn1 = w.x * n.x;
    let wn2 = w.y * n.y;
    let wn3 = w.z * n.z;

    // Column 4 (l₁X₂), ψ = q₂.
    let y4_2 = c_2 * a1 + s_2 * wn1;
    let y4_1 = y4_2 + c_2 * a2 - s_2 * wn2;
    // Column 5 (l₁X₃), ψ = q₂ + q₃.
    let y5_2 = c_23 * a1 + s_23 * wn1;
    let y5_1 = y5_2 + c_23 * a3 - s_23 * wn3;
    // Column 6 (l₂X₃), ψ = q₃.
    let y6_3 = c_3 * a2 + s_3 * wn2;
    let y6_1 = y6_3 + c_3 * a3 - s_3 * wn3;
    ArmRegressor {
        a: [a1, a2, a3],
        y4: [y4_1, y4_2],
        y5: [y5_1, y5_2],
        y6: [y6_1, y6_3],
        g: [g * c1, g * c2, g * c3],
    }
}

/// True `θ_d` (`docs/regressors.md#dynamics`) for links with mid-length COM and inertia `m l²/12` about
/// the COM: `Z₁ = m₁l₁²/3 + (m₂+m₃)l₁²`, `Z₂ = m₂l₂²/3 + m₃l₂²`, `Z₃ = m₃l₃²/3` (kg·m²),
/// `X₁ = m₁l₁/2 + (m₂+m₃)l₁`, `X₂ = m₂l₂/2 + m₃l₂`, `X₃ = m₃l₃/2` (kg·m); lengths m, masses kg.
#[inline]
pub fn arm_dynamics_parameters<T: RealField + Copy>(
    lengths: &Vector3<T>,
    masses: &Vector3<T>,
) -> SVector<T, ARM_DYN_PARAMS> {
    let half = T::from_subset(&0.5f64);
    let third = T::from_subset(&(1.0f64 / 3.0));
    let (l1, l2, l3) = (lengths.x, lengths.y, lengths.z);
    let (m1, m2, m3) = (masses.x, masses.y, masses.z);
    let z1 = m1 * l1 * l1 * third + (m2 + m3) * l1 * l1;
    let z2 = m2 * l2 * l2 * third + m3 * l2 * l2;
    let z3 = m3 * l3 * l3 * third;
    let x1 = m1 * l1 * half + (m2 + m3) * l1;
    let x2 = m2 * l2 * half + m3 * l2;
    let x3 = m3 * l3 * half;
    SVector::from_array_storage(ArrayStorage([[
        z1,
        z2,
        z3,
        l1 * x2,
        l1 * x3,
        l2 * x3,
        x1,
        x2,
        x3,
    ]]))
}

/// Joint-space mass matrix `M(q)` (kg·m²) of one arm from `θ_d` (`docs/regressors.md#dynamics`, "The
/// model behind it"): `M = Σ_j Z_j𝟙_j𝟙_jᵀ + Σ_{k<j} l_kX_j cos ψ_kj (𝟙_k𝟙_jᵀ + 𝟙_j𝟙_kᵀ)`,
/// `ψ₁₂ = q₂`, `ψ₁₃ = q₂ + q₃`, `ψ₂₃ = q₃`. Independent of the base angle.
#[inline]
pub fn arm_mass_matrix<T: RealField + Copy>(
    theta_d: &SVector<T, ARM_DYN_PARAMS>,
    q: &Vector3<T>,
) -> Matrix3<T> {
    let [[z1, z2, z3, p12, p13, p23, _, _, _]] = theta_d.data.0;
    let c_2 = q.y.cos();
    let c_23 = (q.y + q.z).cos();
    let c_3 = q.z.cos();
    let a = p12 * c_2;
    let b = p13 * c_23;
    let c = p23 * c_3;
    let two = T::from_subset(&2.0f64);
    let m33 = z3;
    let m23 = z3 + c;
    let m22 = z2 + z3 + two * c;
    let m13 = z3 + b + c;
    let m12 = z2 + z3 + a + b + two * c;
    let m11 = z1 + z2 + z3 + two * (a + b + c);
    Matrix3::new(m11, m12, m13, m12, m22, m23, m13, m23, m33)
}
