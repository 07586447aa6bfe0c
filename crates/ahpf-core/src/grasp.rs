//! Grasp geometry of the closed chain (paper eqs. 3–4, 11–13 and Appendix C), planar
//! (`p = m = 3`, twists and wrenches `(x, y, θ)`).
//!
//! `r_i` are world vectors from the object's (estimated) COM to the grasp points and the tip.
//! Everything here is built from vision positions, never from the uncertain link lengths.

use nalgebra::{Matrix3, RealField, SMatrix, Vector2, Vector3, Vector6};

/// `S v = (−v_y, v_x)`: the planar cross product `ω × v` for unit `ω` about z.
#[inline]
pub fn perp<T: RealField + Copy>(v: &Vector2<T>) -> Vector2<T> {
    Vector2::new(-v.y, v.x)
}

/// Planar cross product `a × b = a_x b_y − a_y b_x` (N·m for a lever arm in m and a force in N).
#[inline]
pub fn cross2<T: RealField + Copy>(a: &Vector2<T>, b: &Vector2<T>) -> T {
    a.x * b.y - a.y * b.x
}

/// Wraps an angle to `(−π, π]`, rad.
#[inline]
pub fn wrap_angle<T: RealField + Copy>(a: T) -> T {
    // Already in (−π, π]: `a % 2π` would return `a` exactly and neither branch below fires;
    // skip the `fmod` (a software routine on an MCU, ~110 instructions on a Cortex-M4F).
    if a > -T::pi() && a <= T::pi() {
        return a;
    }
    let two_pi = T::two_pi();
    let mut x = a % two_pi;
    if x > T::pi() {
        x -= two_pi;
    } else if x <= -T::pi() {
        x += two_pi;
    }
    x
}

/// `√2` as a constant: the correctly rounded value, i.e. exactly what `(1 + 1).sqrt()` gives
/// in f32 and f64, without a square root at run time (a software routine on a Cortex-M).
#[inline]
pub(crate) fn sqrt2<T: RealField + Copy>() -> T {
    T::from_subset(&core::f64::consts::SQRT_2)
}

/// Rotation matrix `R(θ)` of the plane.
#[inline]
pub fn rot2<T: RealField + Copy>(theta: T) -> nalgebra::Matrix2<T> {
    let (s, c) = crate::trig::sin_cos(theta);
    nalgebra::Matrix2::new(c, -s, s, c)
}

/// Rigid twist transfer `J_oi` (eq. 3): the twist of a point at `r` (m) from the reference
/// point's twist, `[[1, 0, −r_y], [0, 1, r_x], [0, 0, 1]]`.
#[inline]
pub fn twist_transfer<T: RealField + Copy>(r: &Vector2<T>) -> Matrix3<T> {
    let (o, z) = (T::one(), T::zero());
    Matrix3::new(o, z, -r.y, z, o, r.x, z, z, o)
}

/// Grasp matrix `J_o` (eq. 3), 6×3: `ẋ_e = J_o ẋ_o` from COM→grasp vectors `r₁`, `r₂` (m).
#[inline]
pub fn grasp_matrix<T: RealField + Copy>(r1: &Vector2<T>, r2: &Vector2<T>) -> SMatrix<T, 6, 3> {
    let mut j = SMatrix::<T, 6, 3>::zeros();
    j.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&twist_transfer(r1));
    j.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&twist_transfer(r2));
    j
}

/// `J_o M` for the grasp matrix of `r₁`, `r₂` (eq. 3) from its structure: block i is
/// `[[1, 0, −r_y], [0, 1, r_x], [0, 0, 1]]`, so its rows of the product are `M₀ − r_y M₂`,
/// `M₁ + r_x M₂` and `M₂` (`Mₖ` the rows of `M`). The dense product's numbers: its terms with
/// the ones and zeros are exact (up to the sign of a zero), for 12 instead of 54
/// multiplications.
#[inline]
fn grasp_times<T: RealField + Copy>(
    r1: &Vector2<T>,
    r2: &Vector2<T>,
    m: &Matrix3<T>,
) -> SMatrix<T, 6, 3> {
    let mut out = SMatrix::<T, 6, 3>::zeros();
    for (mut col, mc) in out.column_iter_mut().zip(m.column_iter()) {
        let (m0, m1, m2) = (mc.x, mc.y, mc.z);
        col.copy_from_slice(&[
            m0 + -r1.y * m2,
            m1 + r1.x * m2,
            m2,
            m0 + -r2.y * m2,
            m1 + r2.x * m2,
            m2,
        ]);
    }
    out
}

/// `M J_oᵀ` for the grasp matrix of `d₁`, `d₂`, by its structure as [`grasp_times`]: the
/// columns of block i are `M⁰ − d_y M²`, `M¹ + d_x M²` and `M²` (`Mᵏ` the columns of `M`).
#[inline]
fn times_grasp_transpose<T: RealField + Copy>(
    m: &Matrix3<T>,
    d1: &Vector2<T>,
    d2: &Vector2<T>,
) -> SMatrix<T, 3, 6> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    let block = |d: &Vector2<T>| [c0 + c2 * -d.y, c1 + c2 * d.x, c2.into_owned()];
    let ([a0, a1, a2], [b0, b1, b2]) = (block(d1), block(d2));
    SMatrix::<T, 3, 6>::from_columns(&[a0, a1, a2, b0, b1, b2])
}

/// `(J_oᵀ J_o)⁻¹` for a grasp matrix built from `r₁`, `r₂`: always invertible, its
/// determinant is `4(2 + |r₁|² + |r₂|²) − 2|r₁ + r₂|² ≥ 8`.
#[inline]
fn gram_inverse<T: RealField + Copy>(r1: &Vector2<T>, r2: &Vector2<T>) -> Matrix3<T> {
    let two = T::one() + T::one();
    let sx = r1.x + r2.x;
    let sy = r1.y + r2.y;
    let c = two + r1.norm_squared() + r2.norm_squared();
    // Gram matrix [[2, 0, −sy], [0, 2, sx], [−sy, sx, c]], inverted in closed form.
    let det = two * (two * c - sx * sx) - sy * sy * two;
    let inv_det = T::one() / det;
    Matrix3::new(
        (two * c - sx * sx) * inv_det,
        -(sx * sy) * inv_det,
        (two * sy) * inv_det,
        -(sx * sy) * inv_det,
        (two * c - sy * sy) * inv_det,
        -(two * sx) * inv_det,
        (two * sy) * inv_det,
        -(two * sx) * inv_det,
        (two * two) * inv_det,
    )
}

/// Squeeze direction `𝓕ᵀ` (eq. 13) from the two grasp positions (m):
/// `u = (p₁ − p₂)/|p₁ − p₂|`, `𝓕ᵀ = (−u, 0, u, 0)/√2`. `J_oᵀ𝓕ᵀ = 0`, `𝓕𝓕ᵀ = 1`, and
/// `λ_I = 𝓕F_e > 0` when the grippers squeeze. `None` if the points coincide.
#[inline]
pub fn squeeze_direction<T: RealField + Copy>(
    p1: &Vector2<T>,
    p2: &Vector2<T>,
) -> Option<Vector6<T>> {
    let d = p1 - p2;
    let n = d.norm();
    (n > <T as approx::AbsDiffEq>::default_epsilon()).then(|| squeeze_from_chord(&d, n))
}

/// [`squeeze_direction`] from the chord `d = p₁ − p₂` and its length `n = |d| > ε` (m), for a
/// caller that has them already.
#[inline]
pub(crate) fn squeeze_from_chord<T: RealField + Copy>(d: &Vector2<T>, n: T) -> Vector6<T> {
    let u = d / (n * sqrt2::<T>());
    let z = T::zero();
    Vector6::new(-u.x, -u.y, z, u.x, u.y, z)
}

/// Internal-force projector `N = I − J_o (J_oᵀJ_o)⁻¹ J_oᵀ` (eq. 12, C3): projects grasp
/// wrenches onto the null space of `J_oᵀ` (wrenches that move nothing).
pub fn null_space_projector<T: RealField + Copy>(
    r1: &Vector2<T>,
    r2: &Vector2<T>,
) -> SMatrix<T, 6, 6> {
    let j = grasp_matrix(r1, r2);
    let p = j * gram_inverse(r1, r2);
    SMatrix::<T, 6, 6>::identity() - p * j.transpose()
}

/// Everything the law needs from the grasp at one instant, built from vision positions and
/// the estimated COM.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspGeometry<T: RealField + Copy> {
    /// COM→grasp vectors `r₁`, `r₂` and COM→tip `r_t`, world axes, m.
    pub r: [Vector2<T>; 3],
    /// Grasp matrix `J_o` (eq. 3), 6×3.
    pub j_o: SMatrix<T, 6, 3>,
    /// `(J_oᵀ)⁺ = J_o (J_oᵀJ_o)⁻¹`, 6×3: distributes a COM wrench to the grasps (eq. 12).
    pub p: SMatrix<T, 6, 3>,
    /// `𝓡 = J_ot⁻¹` (eq. 4): `ẋ_o = 𝓡 ẋ_t`.
    pub tip_map: Matrix3<T>,
    /// `𝓡⁻¹ = J_ot`: COM twist → tip twist.
    pub tip_map_inv: Matrix3<T>,
    /// `G = J_o 𝓡`, 6×3: tip twist → grasp twists. Depends only on the tip→grasp vectors.
    pub g: SMatrix<T, 6, 3>,
    /// `W = 𝓡⁻¹ J_o† = G⁺`, 3×6: grasp twists → tip twist (least squares), as in eq. 17.
    pub w: SMatrix<T, 3, 6>,
    /// Squeeze direction `𝓕ᵀ` (eq. 13).
    pub squeeze: Vector6<T>,
}

impl<T: RealField + Copy> GraspGeometry<T> {
    /// Builds the geometry from the grasp positions `p₁`, `p₂`, the tip position `p_t` and the
    /// COM estimate `x_o` (all m, world). `None` if the grasp points coincide.
    pub fn new(
        p1: &Vector2<T>,
        p2: &Vector2<T>,
        p_t: &Vector2<T>,
        x_o: &Vector2<T>,
    ) -> Option<Self> {
        Some(Self::with_squeeze(
            squeeze_direction(p1, p2)?,
            p1,
            p2,
            p_t,
            x_o,
        ))
    }

    /// [`Self::new`] with the squeeze direction already found (`squeeze_direction(p₁, p₂)`):
    /// cannot fail, and returns the geometry by value rather than in an `Option` (the control
    /// step moved the 0.8 KB `Option` payload out every cycle).
    pub(crate) fn with_squeeze(
        squeeze: Vector6<T>,
        p1: &Vector2<T>,
        p2: &Vector2<T>,
        p_t: &Vector2<T>,
        x_o: &Vector2<T>,
    ) -> Self {
        let r1 = p1 - x_o;
        let r2 = p2 - x_o;
        let rt = p_t - x_o;
        let j_o = grasp_matrix(&r1, &r2);
        let p = grasp_times(&r1, &r2, &gram_inverse(&r1, &r2));
        let (o, z) = (T::one(), T::zero());
        let tip_map = Matrix3::new(o, z, rt.y, z, o, -rt.x, z, z, o);
        let tip_map_inv = twist_transfer(&rt);
        // G = J_o 𝓡 = J_o with the tip→grasp vectors d_i = r_i − r_t.
        let d1 = r1 - rt;
        let d2 = r2 - rt;
        let g = grasp_matrix(&d1, &d2);
        let w = times_grasp_transpose(&gram_inverse(&d1, &d2), &d1, &d2);
        Self {
            r: [r1, r2, rt],
            j_o,
            p,
            tip_map,
            tip_map_inv,
            g,
            w,
            squeeze,
        }
    }

    /// Internal (squeeze) force `λ_I = 𝓕 F_e` (eq. 13), N.
    #[inline]
    pub fn internal_force(&self, f_e: &Vector6<T>) -> T {
        self.squeeze.dot(f_e)
    }

    /// Decomposition `F_e = F_E + F_I` (eq. 12): `F_E = (J_oᵀ)⁺ J_oᵀ F_e` moves the object,
    /// `F_I = N F_e` only strains it.
    pub fn decompose(&self, f_e: &Vector6<T>) -> (Vector6<T>, Vector6<T>) {
        let f_motion = self.p * (self.j_o.transpose() * f_e);
        (f_motion, f_e - f_motion)
    }

    /// Time derivative of `G = J_o𝓡` for a rigid object turning at `omega` rad/s: the
    /// tip→grasp vectors turn, `ḋ_i = ω S d_i`.
    pub fn g_dot(&self, omega: T) -> SMatrix<T, 6, 3> {
        let mut gd = SMatrix::<T, 6, 3>::zeros();
        for (i, r) in self.r.iter().take(2).enumerate() {
            let d = r - self.r[2];
            // Column 3 of G_i is (−d_y, d_x, 1); its rate is (−ω d_x, −ω d_y, 0).
            gd.fixed_view_mut::<2, 1>(3 * i, 2)
                .copy_from(&Vector2::new(-omega * d.x, -omega * d.y));
        }
        gd
    }

    /// `Ġ x` (= `self.g_dot(omega) * x`, the same numbers up to the sign of a zero) from the
    /// four non-zero entries of `Ġ`.
    #[inline]
    pub fn g_dot_times(&self, omega: T, x: &Vector3<T>) -> Vector6<T> {
        let [r1, r2, rt] = self.r;
        let (d1, d2) = (r1 - rt, r2 - rt);
        let z = T::zero();
        Vector6::new(
            (-omega * d1.x) * x.z,
            (-omega * d1.y) * x.z,
            z,
            (-omega * d2.x) * x.z,
            (-omega * d2.y) * x.z,
            z,
        )
    }

    /// `𝓡̇ x` (= `self.tip_map_dot(omega) * x`, up to the sign of a zero).
    #[inline]
    pub fn tip_map_dot_times(&self, omega: T, x: &Vector3<T>) -> Vector3<T> {
        let rt = self.r[2];
        Vector3::new((omega * rt.x) * x.z, (omega * rt.y) * x.z, T::zero())
    }

    /// Time derivative of `𝓡` for a rigid object turning at `omega` rad/s.
    pub fn tip_map_dot(&self, omega: T) -> Matrix3<T> {
        let rt = self.r[2];
        let z = T::zero();
        Matrix3::new(z, z, omega * rt.x, z, z, omega * rt.y, z, z, z)
    }

    /// Time derivative of `𝓕ᵀ` for a rigid object turning at `omega` rad/s.
    pub fn squeeze_dot(&self, omega: T) -> Vector6<T> {
        let f = &self.squeeze;
        // 𝓕ᵀ = (−u, 0, u, 0)/√2 and u̇ = ω S u.
        let z = T::zero();
        Vector6::new(-omega * f.y, omega * f.x, z, omega * f.y, -omega * f.x, z)
    }
}

/// The internal wrench the paper's law does not control: `F_I − 𝓕ᵀ(𝓕F_I)`, the part of the
/// internal wrench outside the squeeze direction (two internal moments; mixed N and N·m).
/// Its norm is what the metrics call "internal other".
pub fn uncontrolled_internal<T: RealField + Copy>(
    geom: &GraspGeometry<T>,
    f_e: &Vector6<T>,
) -> Vector6<T> {
    let (_, f_i) = geom.decompose(f_e);
    f_i - geom.squeeze * geom.squeeze.dot(&f_i)
}

/// The tip wrench seen at the COM: `𝓡⁻ᵀ F_t` (eq. 10), for a tip force along `J_tᵀ`.
#[inline]
pub fn tip_wrench_at_com<T: RealField + Copy>(
    geom: &GraspGeometry<T>,
    j_t: &Vector3<T>,
) -> Vector3<T> {
    geom.tip_map_inv.transpose() * j_t
}

#[cfg(test)]
mod tests {
    use super::{gram_inverse, grasp_matrix, grasp_times, sqrt2, times_grasp_transpose};
    use nalgebra::{ComplexField, Matrix3, Vector2};
    use proptest::prelude::*;

    proptest! {
        // The structured products are the dense ones, number for number (`==`: up to the
        // sign of a zero).
        #[test]
        fn structured_grasp_products_equal_the_dense_ones(
            r in prop::array::uniform4(-2.0f64..2.0),
            m in prop::array::uniform9(-50.0f64..50.0),
        ) {
            let (r1, r2) = (Vector2::new(r[0], r[1]), Vector2::new(r[2], r[3]));
            let m = Matrix3::from_column_slice(&m);
            let j = grasp_matrix(&r1, &r2);
            prop_assert_eq!(grasp_times(&r1, &r2, &m), j * m);
            prop_assert_eq!(times_grasp_transpose(&m, &r1, &r2), m * j.transpose());
            let g = gram_inverse(&r1, &r2);
            prop_assert_eq!(grasp_times(&r1, &r2, &g), j * g);
        }
    }

    #[test]
    fn sqrt2_constant_is_the_rounded_square_root() {
        assert_eq!(sqrt2::<f64>(), ComplexField::sqrt(2.0f64));
        assert_eq!(sqrt2::<f32>(), ComplexField::sqrt(2.0f32));
        assert_eq!(sqrt2::<f32>().to_bits(), 0x3FB5_04F3);
    }
}
