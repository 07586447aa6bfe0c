//! The bilinear lumping `J_Dᵀ v = Λ(q_D, v) ϑ` and the regressors built on it: object
//! (eq. 38), contact (eq. 39) and internal (eq. 40) (`docs/regressors.md#object-terms`).

use nalgebra::{ArrayStorage, RealField, SMatrix, SVector, Vector3, Vector6};

use crate::kinematics::{DualArm, DualTrig, LinkTrig, head3, link_trig, tail3};

/// The 7 columns of `Λ` for one arm block: `(v_θ𝟙₃, 𝟙₁p₁, 𝟙₂p₂, 𝟙₃p₃)` with
/// `p_j = −S_j v_x + C_j v_y` (`docs/regressors.md#object-terms`).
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
/// [`Self::mul`] and [`Self::tr_mul`] give `Λθ` and `Λᵀs` from these entries alone, factorised
/// over the shared rows and columns: the dense product of [`Self::matrix`] to rounding
/// (`tests/regressors.rs`), for 8 instead of 42 multiplications.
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

    /// `Λθ` (joint torques, N·m, for `θ = ϑ` and `v` a wrench pair), factorised: joint j's
    /// torque is joint j+1's plus link j's term (8 multiplications instead of the dense 42).
    #[inline]
    pub fn mul(&self, th: &SVector<T, 7>) -> Vector6<T> {
        let [h1, h2] = self.h;
        let [[p1, p2, p3], [r1, r2, r3]] = self.p;
        let [[t0, t1, t2, t3, t4, t5, t6]] = th.data.0;
        let (u3, w3) = (h1 * t0 + p3 * t3, h2 * t0 + r3 * t6);
        let (u2, w2) = (u3 + p2 * t2, w3 + r2 * t5);
        Vector6::new(u2 + p1 * t1, u2, u3, w2 + r1 * t4, w2, w3)
    }

    /// `Λᵀs` (per lumped length, for `s` a joint-space 6-vector), on the partial sums of `s`
    /// (8 multiplications instead of the dense 42).
    #[inline]
    pub fn tr_mul(&self, s: &Vector6<T>) -> SVector<T, 7> {
        SVector::from_array_storage(ArrayStorage([self.tr_mul_array(s)]))
    }

    #[inline]
    fn tr_mul_array(&self, s: &Vector6<T>) -> [T; 7] {
        let [h1, h2] = self.h;
        let [[p1, p2, p3], [r1, r2, r3]] = self.p;
        let [[s0, s1, s2, s3, s4, s5]] = s.data.0;
        let (s01, s34) = (s0 + s1, s3 + s4);
        let (s012, s345) = (s01 + s2, s34 + s5);
        [
            h1 * s012 + h2 * s345,
            p1 * s0,
            p2 * s01,
            p3 * s012,
            r1 * s3,
            r2 * s34,
            r3 * s345,
        ]
    }
}

/// The object regressor `Y_Jod = [Λ(P w_m), Λ(P w_I)]` (eq. 38, [`object_regressor`]) as its two
/// compact blocks; products as [`LambdaMap`]'s.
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
    #[inline(never)]
    pub fn mul(&self, th: &SVector<T, 14>) -> Vector6<T> {
        let [[t0, t1, t2, t3, t4, t5, t6, t7, t8, t9, t10, t11, t12, t13]] = th.data.0;
        let mass = SVector::from_array_storage(ArrayStorage([[t0, t1, t2, t3, t4, t5, t6]]));
        let inertia = SVector::from_array_storage(ArrayStorage([[t7, t8, t9, t10, t11, t12, t13]]));
        self.mass.mul(&mass) + self.inertia.mul(&inertia)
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

/// `Λ(q_D, v)` (6×7, `docs/regressors.md#object-terms`) with `J_Dᵀ v = Λ(q_D, v) ϑ`,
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

/// Object regressor `Y_Jod` (eq. 38, `docs/regressors.md#object-terms`), 6×14:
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
#[inline(never)]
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

/// Contact-force regressor `Y_ft = Λ(P 𝓡⁻ᵀ J_tᵀ)` (eq. 39, `docs/regressors.md#object-terms`), 6×7 (m):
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
#[inline(never)]
pub fn contact_regressor_with<T: RealField + Copy>(
    trig: &DualTrig<T>,
    p: &SMatrix<T, 6, 3>,
    r_inv_t_jt: &Vector3<T>,
) -> LambdaMap<T> {
    let v: Vector6<T> =
        p.column(0) * r_inv_t_jt.x + p.column(1) * r_inv_t_jt.y + p.column(2) * r_inv_t_jt.z;
    lambda_from_trig(&trig.0, &v)
}

/// Internal-force regressor `Y_fI = Λ(𝓕ᵀ)` (eq. 40, `docs/regressors.md#object-terms`), 6×7:
/// `Y_fI ϑ λ_I = J_Dᵀ 𝓕ᵀ λ_I` (N·m for `λ_I` in N), `θ_fI = ϑ`. `f_t` is the 6-vector `𝓕ᵀ`
/// (`docs/system.md#geometry`); with no moment rows the first column is zero.
#[inline]
pub fn internal_regressor<T: RealField + Copy>(
    arm: &DualArm<T>,
    q: &Vector6<T>,
    f_t: &Vector6<T>,
) -> SMatrix<T, 6, 7> {
    lambda_map(arm, q, f_t)
}

/// [`internal_regressor`] from the trigonometry of [`DualArm::trig`], compact.
#[inline(never)]
pub fn internal_regressor_with<T: RealField + Copy>(
    trig: &DualTrig<T>,
    f_t: &Vector6<T>,
) -> LambdaMap<T> {
    lambda_from_trig(&trig.0, f_t)
}

/// `ϑ = (1, l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)` (`docs/regressors.md#object-terms`) from the six link lengths
/// `θ_k` (m); also `θ_ft` and `θ_fI`. The leading 1 is a known constant.
#[inline]
pub fn lumped_lengths<T: RealField + Copy>(theta_k: &Vector6<T>) -> SVector<T, 7> {
    let [[a, b, c, d, e, f]] = theta_k.data.0;
    SVector::from_array_storage(ArrayStorage([[T::one(), a, b, c, d, e, f]]))
}

/// `θ_Jod = (m_o ϑ; I_o ϑ)` (eq. 38, `docs/regressors.md#object-terms`): the object mass `m_o` (kg) and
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
