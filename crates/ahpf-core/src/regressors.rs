//! Closed-form regressors of the planar dual-arm AHPF (paper eqs. 35–40;
//! `regressors.md` §1 and §3).
//!
//! - [`arm_dynamics_regressor`]: `Y_d θ_d = M q̈_r + C(q, q̇) q̇_r + g(q)` for one 3R arm in the
//!   vertical plane (eq. 35), `p = 9` lumped parameters.
//! - [`lambda_map`]: `J_Dᵀ v = Λ(q_D, v) ϑ`, `ϑ = (1, l₁₁, …, l₂₃)`, the bilinear lumping used
//!   by [`object_regressor`] (eq. 38), [`contact_regressor`] (eq. 39) and
//!   [`internal_regressor`] (eq. 40).
//!
//! Units: angles rad, rates rad/s, accelerations rad/s², lengths m, `g` m/s², torques N·m.
//! Everything is closed form, allocation-free and panic-free.

use nalgebra::{ArrayStorage, Matrix3, RealField, SMatrix, SVector, Vector3, Vector6};

use crate::kinematics::{DualArm, DualTrig, LinkTrig, head3, link_trig, partial_sums, tail3};

/// Number of lumped dynamic parameters per arm, `p = 9` (`regressors.md` §1, COMs on the
/// link axes).
pub const ARM_DYN_PARAMS: usize = 9;

/// Slotine–Li dynamics regressor `Y_d(q, q̇, q̇_r, q̈_r)` of one 3R arm (eq. 35,
/// `regressors.md` §1 table), 3×9, such that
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

/// [`arm_dynamics_regressor`] for both arms from the trigonometry of [`DualArm::trig`], in
/// the compact form the law multiplies with ([`ArmRegressor`]). `_q` (the joint angles the
/// trigonometry was formed at) is not read: the relative angles come from `trig` too.
#[inline]
pub fn arm_dynamics_regressors<T: RealField + Copy>(
    trig: &DualTrig<T>,
    _q: &Vector6<T>,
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
/// by column (`regressors.md` §1 table): column k of `Y_d` is
///
/// `a₁(1,0,0)`, `a₂(1,1,0)`, `a₃(1,1,1)`, `(y4₁, y4₂, 0)`, `(y5₁, y5₂, y5₂)`, `(y6₁, y6₁, y6₃)`,
/// `g₁(1,0,0)`, `g₂(1,1,0)`, `g₃(1,1,1)`.
///
/// [`Self::mul`] and [`Self::tr_mul`] give `Y_d θ` and `Y_dᵀ s` with the products of the
/// dense 3×9 matrix ([`Self::matrix`]) in nalgebra's summation order, minus the terms that are
/// structurally zero: the same numbers (up to the sign of a zero result), a third of the work.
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

    /// `Y_d θ` (N·m for `θ = θ_d`).
    #[inline]
    pub fn mul(&self, th: &SVector<T, ARM_DYN_PARAMS>) -> Vector3<T> {
        let [a1, a2, a3] = self.a;
        let [y4_1, y4_2] = self.y4;
        let [y5_1, y5_2] = self.y5;
        let [y6_1, y6_3] = self.y6;
        let [g1, g2, g3] = self.g;
        let [[t0, t1, t2, t3, t4, t5, t6, t7, t8]] = th.data.0;
        Vector3::new(
            a1 * t0
                + a2 * t1
                + a3 * t2
                + y4_1 * t3
                + y5_1 * t4
                + y6_1 * t5
                + g1 * t6
                + g2 * t7
                + g3 * t8,
            a2 * t1 + a3 * t2 + y4_2 * t3 + y5_2 * t4 + y6_1 * t5 + g2 * t7 + g3 * t8,
            a3 * t2 + y5_2 * t4 + y6_3 * t5 + g3 * t8,
        )
    }

    /// `Y_dᵀ s` (one arm's block of the sliding variable, rad/s).
    #[inline]
    pub fn tr_mul(&self, s: &Vector3<T>) -> SVector<T, ARM_DYN_PARAMS> {
        let [a1, a2, a3] = self.a;
        let [y4_1, y4_2] = self.y4;
        let [y5_1, y5_2] = self.y5;
        let [y6_1, y6_3] = self.y6;
        let [g1, g2, g3] = self.g;
        let (s0, s1, s2) = (s.x, s.y, s.z);
        SVector::from_array_storage(ArrayStorage([[
            a1 * s0,
            a2 * s0 + a2 * s1,
            a3 * s0 + a3 * s1 + a3 * s2,
            y4_1 * s0 + y4_2 * s1,
            y5_1 * s0 + y5_2 * s1 + y5_2 * s2,
            y6_1 * s0 + y6_1 * s1 + y6_3 * s2,
            g1 * s0,
            g2 * s0 + g2 * s1,
            g3 * s0 + g3 * s1 + g3 * s2,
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

/// True `θ_d` (`regressors.md` §1) for links with mid-length COM and inertia `m l²/12` about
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

/// Joint-space mass matrix `M(q)` (kg·m²) of one arm from `θ_d` (`regressors.md` §1, "The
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

/// The 7 columns of `Λ` for one arm block: `(v_θ𝟙₃, 𝟙₁p₁, 𝟙₂p₂, 𝟙₃p₃)` with
/// `p_j = −S_j v_x + C_j v_y` (`regressors.md` §3).
#[inline]
fn lambda_block<T: RealField + Copy>(t: &LinkTrig<T>, v: &Vector3<T>) -> (T, [T; 3]) {
    let [c1, c2, c3] = t.c;
    let [s1, s2, s3] = t.s;
    (
        v.z,
        [
            c1 * v.y - s1 * v.x,
            c2 * v.y - s2 * v.x,
            c3 * v.y - s3 * v.x,
        ],
    )
}

/// `Λ(q_D, v)` from precomputed link trigonometry of both arms.
#[inline]
fn lambda_from_trig<T: RealField + Copy>(t: &[LinkTrig<T>; 2], v: &Vector6<T>) -> LambdaMap<T> {
    let [t1, t2] = t;
    let (h1, p1) = lambda_block(t1, &head3(v));
    let (h2, p2) = lambda_block(t2, &tail3(v));
    LambdaMap {
        h: [h1, h2],
        p: [p1, p2],
    }
}

/// `Λ(q_D, v)` (6×7, [`lambda_map`]) by its 8 distinct structurally non-zero entries: in block
/// i (rows 3i..3i+3) column 0 is `h_i 𝟙₃` and the column of `l_ij` is `𝟙_j p_ij`
/// (`𝟙_j` = ones in the rows of joints 1..j).
///
/// [`Self::mul`] and [`Self::tr_mul`] give `Λθ` and `Λᵀs` with the products of the dense matrix
/// ([`Self::matrix`]) in nalgebra's summation order, minus the structurally zero terms: the same
/// numbers (up to the sign of a zero result) for 15 instead of 42 multiplications.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambdaMap<T> {
    /// `(h₁, h₂)`: the moment rows `v^i_θ`.
    pub h: [T; 2],
    /// `p_ij = −S_ij v^i_x + C_ij v^i_y`, arm i, link j.
    pub p: [[T; 3]; 2],
}

impl<T: RealField + Copy> LambdaMap<T> {
    /// The dense 6×7 `Λ`.
    #[inline]
    pub fn matrix(&self) -> SMatrix<T, 6, 7> {
        let [h1, h2] = self.h;
        let [[p1, p2, p3], [r1, r2, r3]] = self.p;
        let z = T::zero();
        SMatrix::from_array_storage(ArrayStorage([
            [h1, h1, h1, h2, h2, h2],
            [p1, z, z, z, z, z],
            [p2, p2, z, z, z, z],
            [p3, p3, p3, z, z, z],
            [z, z, z, r1, z, z],
            [z, z, z, r2, r2, z],
            [z, z, z, r3, r3, r3],
        ]))
    }

    /// `Λθ` (joint torques, N·m, for `θ = ϑ` and `v` a wrench pair).
    #[inline]
    pub fn mul(&self, th: &SVector<T, 7>) -> Vector6<T> {
        let [h1, h2] = self.h;
        let [[p1, p2, p3], [r1, r2, r3]] = self.p;
        let [[t0, t1, t2, t3, t4, t5, t6]] = th.data.0;
        Vector6::new(
            h1 * t0 + p1 * t1 + p2 * t2 + p3 * t3,
            h1 * t0 + p2 * t2 + p3 * t3,
            h1 * t0 + p3 * t3,
            h2 * t0 + r1 * t4 + r2 * t5 + r3 * t6,
            h2 * t0 + r2 * t5 + r3 * t6,
            h2 * t0 + r3 * t6,
        )
    }

    /// `acc + Λθ` accumulated term by term after `acc` (the order of a product with `[A, Λ]`
    /// whose first block gave `acc`).
    #[inline]
    fn mul_after(&self, acc: &Vector6<T>, th: &[T; 7]) -> Vector6<T> {
        let [h1, h2] = self.h;
        let [[p1, p2, p3], [r1, r2, r3]] = self.p;
        let [t0, t1, t2, t3, t4, t5, t6] = *th;
        Vector6::new(
            acc[0] + h1 * t0 + p1 * t1 + p2 * t2 + p3 * t3,
            acc[1] + h1 * t0 + p2 * t2 + p3 * t3,
            acc[2] + h1 * t0 + p3 * t3,
            acc[3] + h2 * t0 + r1 * t4 + r2 * t5 + r3 * t6,
            acc[4] + h2 * t0 + r2 * t5 + r3 * t6,
            acc[5] + h2 * t0 + r3 * t6,
        )
    }

    /// `Λᵀs` (per lumped length, for `s` a joint-space 6-vector).
    #[inline]
    pub fn tr_mul(&self, s: &Vector6<T>) -> SVector<T, 7> {
        SVector::from_array_storage(ArrayStorage([self.tr_mul_array(s)]))
    }

    #[inline]
    fn tr_mul_array(&self, s: &Vector6<T>) -> [T; 7] {
        let [h1, h2] = self.h;
        let [[p1, p2, p3], [r1, r2, r3]] = self.p;
        let [[s0, s1, s2, s3, s4, s5]] = s.data.0;
        [
            h1 * s0 + h1 * s1 + h1 * s2 + h2 * s3 + h2 * s4 + h2 * s5,
            p1 * s0,
            p2 * s0 + p2 * s1,
            p3 * s0 + p3 * s1 + p3 * s2,
            r1 * s3,
            r2 * s3 + r2 * s4,
            r3 * s3 + r3 * s4 + r3 * s5,
        ]
    }
}

/// The object regressor `Y_Jod = [Λ(P w_m), Λ(P w_I)]` (eq. 38, [`object_regressor`]) as its two
/// compact blocks; products as [`LambdaMap`]'s, in the dense 6×14 product's order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectRegressor<T> {
    /// `Λ(P w_m)` (columns 0–6, the mass parameters).
    pub mass: LambdaMap<T>,
    /// `Λ(P w_I)` (columns 7–13, the inertia parameters).
    pub inertia: LambdaMap<T>,
}

impl<T: RealField + Copy> ObjectRegressor<T> {
    /// The dense 6×14 `Y_Jod`.
    #[inline]
    pub fn matrix(&self) -> SMatrix<T, 6, 14> {
        let [m0, m1, m2, m3, m4, m5, m6] = self.mass.matrix().data.0;
        let [i0, i1, i2, i3, i4, i5, i6] = self.inertia.matrix().data.0;
        SMatrix::from_array_storage(ArrayStorage([
            m0, m1, m2, m3, m4, m5, m6, i0, i1, i2, i3, i4, i5, i6,
        ]))
    }

    /// `Y_Jod θ` (N·m for `θ = θ_Jod`).
    #[inline]
    pub fn mul(&self, th: &SVector<T, 14>) -> Vector6<T> {
        let [[t0, t1, t2, t3, t4, t5, t6, t7, t8, t9, t10, t11, t12, t13]] = th.data.0;
        let acc = self.mass.mul(&SVector::from_array_storage(ArrayStorage([[
            t0, t1, t2, t3, t4, t5, t6,
        ]])));
        self.inertia
            .mul_after(&acc, &[t7, t8, t9, t10, t11, t12, t13])
    }

    /// `Y_Jodᵀ s`.
    #[inline]
    pub fn tr_mul(&self, s: &Vector6<T>) -> SVector<T, 14> {
        let [a0, a1, a2, a3, a4, a5, a6] = self.mass.tr_mul_array(s);
        let [b0, b1, b2, b3, b4, b5, b6] = self.inertia.tr_mul_array(s);
        SVector::from_array_storage(ArrayStorage([[
            a0, a1, a2, a3, a4, a5, a6, b0, b1, b2, b3, b4, b5, b6,
        ]]))
    }
}

/// Link trigonometry of both arms.
#[inline]
fn dual_trig<T: RealField + Copy>(arm: &DualArm<T>, q: &Vector6<T>) -> [LinkTrig<T>; 2] {
    let [b1, b2] = &arm.bases;
    [link_trig(b1.beta, &head3(q)), link_trig(b2.beta, &tail3(q))]
}

/// `Λ(q_D, v)` (6×7, `regressors.md` §3) with `J_Dᵀ v = Λ(q_D, v) ϑ`,
/// `ϑ = (1, l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)` (see [`lumped_lengths`]). Column 0 is
/// `(v¹_θ𝟙₃; v²_θ𝟙₃)`; the column of `l_ij` holds `𝟙_j(−S_ij v^i_x + C_ij v^i_y)` in block i.
/// `v` is a pair of planar wrenches `(f_x N, f_y N, τ_z N·m)` (or any 6-vector); the product
/// `Λϑ` is then joint torques, N·m.
#[inline]
pub fn lambda_map<T: RealField + Copy>(
    arm: &DualArm<T>,
    q: &Vector6<T>,
    v: &Vector6<T>,
) -> SMatrix<T, 6, 7> {
    lambda_from_trig(&dual_trig(arm, q), v).matrix()
}

/// Object regressor `Y_Jod` (eq. 38, `regressors.md` §3), 6×14:
/// `Y_Jod θ_Jod = J_Dᵀ P (M_o ẍ_or + g_o)` (N·m) with `P = (J_oᵀ)⁺` (6×3, given),
/// `M_o = diag(m_o, m_o, I_o)`, `g_o = (0, m_o g, 0)`; `Y_Jod = [Λ(P w_m), Λ(P w_I)]`,
/// `w_m = (ẍ_or, ÿ_or + g, 0)`, `w_I = (0, 0, θ̈_or)`; `θ_Jod` from [`object_parameters`].
/// `xdd_or` is the object reference acceleration `(m/s², m/s², rad/s²)`, `g` m/s².
/// Exact only when `ẍ_or` is free of the unknown lengths (e.g. `ẋ_or = 𝓡ẋ_tr`).
#[inline]
pub fn object_regressor<T: RealField + Copy>(
    arm: &DualArm<T>,
    q: &Vector6<T>,
    p: &SMatrix<T, 6, 3>,
    xdd_or: &Vector3<T>,
    g: T,
) -> SMatrix<T, 6, 14> {
    object_regressor_with(&arm.trig(q), p, xdd_or, g).matrix()
}

/// [`object_regressor`] from the trigonometry of [`DualArm::trig`], compact.
#[inline]
pub fn object_regressor_with<T: RealField + Copy>(
    trig: &DualTrig<T>,
    p: &SMatrix<T, 6, 3>,
    xdd_or: &Vector3<T>,
    g: T,
) -> ObjectRegressor<T> {
    let t = trig.0;
    let v_m: Vector6<T> = p.column(0) * xdd_or.x + p.column(1) * (xdd_or.y + g);
    let v_i: Vector6<T> = p.column(2) * xdd_or.z;
    ObjectRegressor {
        mass: lambda_from_trig(&t, &v_m),
        inertia: lambda_from_trig(&t, &v_i),
    }
}

/// Contact-force regressor `Y_ft = Λ(P 𝓡⁻ᵀ J_tᵀ)` (eq. 39, `regressors.md` §3), 6×7 (m):
/// `Y_ft ϑ λ_t = J_Dᵀ (J_oᵀ)⁺ 𝓡⁻ᵀ J_tᵀ λ_t` (N·m for `λ_t` in N), `θ_ft = ϑ`.
/// `r_inv_t_jt` is the 3-vector `𝓡⁻ᵀ J_tᵀ` (unitless, unitless, m), `p = (J_oᵀ)⁺`.
#[inline]
pub fn contact_regressor<T: RealField + Copy>(
    arm: &DualArm<T>,
    q: &Vector6<T>,
    p: &SMatrix<T, 6, 3>,
    r_inv_t_jt: &Vector3<T>,
) -> SMatrix<T, 6, 7> {
    contact_regressor_with(&arm.trig(q), p, r_inv_t_jt).matrix()
}

/// [`contact_regressor`] from the trigonometry of [`DualArm::trig`], compact.
#[inline]
pub fn contact_regressor_with<T: RealField + Copy>(
    trig: &DualTrig<T>,
    p: &SMatrix<T, 6, 3>,
    r_inv_t_jt: &Vector3<T>,
) -> LambdaMap<T> {
    let v: Vector6<T> =
        p.column(0) * r_inv_t_jt.x + p.column(1) * r_inv_t_jt.y + p.column(2) * r_inv_t_jt.z;
    lambda_from_trig(&trig.0, &v)
}

/// Internal-force regressor `Y_fI = Λ(𝓕ᵀ)` (eq. 40, `regressors.md` §3), 6×7:
/// `Y_fI ϑ λ_I = J_Dᵀ 𝓕ᵀ λ_I` (N·m for `λ_I` in N), `θ_fI = ϑ`. `f_t` is the 6-vector `𝓕ᵀ`
/// (`ahpf-planar.md` §2); with no moment rows the first column is zero.
#[inline]
pub fn internal_regressor<T: RealField + Copy>(
    arm: &DualArm<T>,
    q: &Vector6<T>,
    f_t: &Vector6<T>,
) -> SMatrix<T, 6, 7> {
    lambda_map(arm, q, f_t)
}

/// [`internal_regressor`] from the trigonometry of [`DualArm::trig`], compact.
#[inline]
pub fn internal_regressor_with<T: RealField + Copy>(
    trig: &DualTrig<T>,
    f_t: &Vector6<T>,
) -> LambdaMap<T> {
    lambda_from_trig(&trig.0, f_t)
}

/// `ϑ = (1, l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)` (`regressors.md` §3) from the six link lengths
/// `θ_k` (m); also `θ_ft` and `θ_fI`. The leading 1 is a known constant.
#[inline]
pub fn lumped_lengths<T: RealField + Copy>(theta_k: &Vector6<T>) -> SVector<T, 7> {
    let [[a, b, c, d, e, f]] = theta_k.data.0;
    SVector::from_array_storage(ArrayStorage([[T::one(), a, b, c, d, e, f]]))
}

/// `θ_Jod = (m_o ϑ; I_o ϑ)` (eq. 38, `regressors.md` §3): the object mass `m_o` (kg) and
/// inertia `I_o` (kg·m²) times [`lumped_lengths`] (m).
#[inline]
pub fn object_parameters<T: RealField + Copy>(
    theta_k: &Vector6<T>,
    m_o: T,
    i_o: T,
) -> SVector<T, 14> {
    let [[a, b, c, d, e, f]] = theta_k.data.0;
    SVector::from_array_storage(ArrayStorage([[
        m_o,
        m_o * a,
        m_o * b,
        m_o * c,
        m_o * d,
        m_o * e,
        m_o * f,
        i_o,
        i_o * a,
        i_o * b,
        i_o * c,
        i_o * d,
        i_o * e,
        i_o * f,
    ]]))
}
