//! The internal wrench of the grasp: a basis of `null(J_oᵀ)` (paper eqs. 12–13, extended from
//! the squeeze direction to all three internal directions).
//!
//! Wrenches at the two grasps `F_e = (f₁, τ₁, f₂, τ₂)` that move nothing (`J_oᵀF_e = 0`) form a
//! three-dimensional space, independent of the object's reference point. With
//! `u = (p₁ − p₂)/d` the unit grasp line, `d = |p₁ − p₂|` and `w = S u` its normal, it is
//! spanned by
//!
//! - the squeeze `(−u, 0, u, 0)` (eq. 13: positive when the grippers press together),
//! - the opposed wrist moments `(0, 1, 0, −1)` (twisting the object between the grippers),
//! - the shear `(w, −d/2, −w, −d/2)` (opposed forces across the grasp line, their couple
//!   balanced by equal wrist moments).
//!
//! They are mutually orthogonal under any metric `D = diag(1, 1, 1/L, 1, 1, 1/L)` that weights a
//! moment by a length `L`. Normalising them in that metric gives an orthonormal `Ē`; the
//! controller **applies** internal wrenches along `E_w = D⁻¹Ē` and **measures** their
//! components as `λ_I = E_mᵀF_e` with `E_m = DĒ`, so `E_mᵀE_w = I` and `E_mᵀ` annihilates every
//! wrench in `range(D⁻²J_o)` (the motion wrenches in that metric). With `L = 1 m`, `E_w = E_m`
//! is orthonormal and `E_m E_mᵀ = N` of eq. 12: `λ_I` is then the Moore–Penrose internal wrench,
//! the one the simulator's metrics report.

use nalgebra::{RealField, SMatrix, Vector2, Vector3, Vector6};

use crate::grasp::perp;

/// The internal-wrench basis at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InternalBasis<T: RealField + Copy> {
    /// `E_w` (6×3): columns are the grasp wrenches (N, N·m) of one unit of each internal
    /// component — squeeze, moment, shear.
    pub apply: SMatrix<T, 6, 3>,
    /// `E_m` (6×3): `λ_I = E_mᵀ F_e`, components in N.
    pub measure: SMatrix<T, 6, 3>,
    /// `Ė_w` per unit object rate (the grasp line turns with the object), 1/rad.
    apply_rate: SMatrix<T, 6, 3>,
}

impl<T: RealField + Copy> InternalBasis<T> {
    /// The basis for grasp points `p₁`, `p₂` (m) and length scale `l_m` (m, > 0). `None` when
    /// the grasp points coincide.
    pub fn new(p1: &Vector2<T>, p2: &Vector2<T>, l_m: T) -> Option<Self> {
        let dv = p1 - p2;
        let d = dv.norm();
        Self::is_defined(d, l_m).then(|| Self::from_chord(&dv, d, l_m))
    }

    /// Whether [`Self::new`] is defined for grasp points `d` apart (m) and length scale `l_m`.
    #[inline]
    pub(crate) fn is_defined(d: T, l_m: T) -> bool {
        d > <T as approx::AbsDiffEq>::default_epsilon() && l_m > T::zero()
    }

    /// [`Self::new`] from the chord `p₁ − p₂` and its length, where [`Self::is_defined`]: by
    /// value (the control step moved the 0.4 KB `Option` payload out every cycle).
    pub(crate) fn from_chord(dv: &Vector2<T>, d: T, l_m: T) -> Self {
        let line = Line::new(dv, d, l_m);
        let Line {
            u,
            w,
            half_d,
            shear_norm,
            r2,
        } = line;
        let z = T::zero();
        let measure_cols = line.measure_columns(l_m);
        let [squeeze, _, _] = measure_cols;
        let apply = SMatrix::<T, 6, 3>::from_columns(&[
            squeeze,
            Vector6::new(z, z, l_m, z, z, -l_m) / r2,
            Vector6::new(w.x, w.y, -half_d, -w.x, -w.y, -half_d) / shear_norm,
        ]);
        let measure = SMatrix::<T, 6, 3>::from_columns(&measure_cols);
        // u̇ = ω w and ẇ = −ω u for a rigid grasp turning at ω.
        let apply_rate = SMatrix::<T, 6, 3>::from_columns(&[
            Vector6::new(-w.x, -w.y, z, w.x, w.y, z) / r2,
            Vector6::zeros(),
            Vector6::new(-u.x, -u.y, z, u.x, u.y, z) / shear_norm,
        ]);
        Self {
            apply,
            measure,
            apply_rate,
        }
    }

    /// Internal-wrench components `λ_I = E_mᵀ F_e` (squeeze, moment, shear), N.
    #[inline]
    pub fn components(&self, f_e: &Vector6<T>) -> Vector3<T> {
        self.measure.transpose() * f_e
    }

    /// [`Self::components`] of the basis [`Self::from_chord`] would build, from its measuring
    /// columns alone (the same product, so the same numbers).
    #[inline]
    pub(crate) fn components_from_chord(
        dv: &Vector2<T>,
        d: T,
        l_m: T,
        f_e: &Vector6<T>,
    ) -> Vector3<T> {
        let measure = SMatrix::<T, 6, 3>::from_columns(&Line::new(dv, d, l_m).measure_columns(l_m));
        measure.transpose() * f_e
    }

    /// `Ė_w` for an object turning at `omega` rad/s.
    #[inline]
    pub fn apply_dot(&self, omega: T) -> SMatrix<T, 6, 3> {
        self.apply_rate * omega
    }

    /// `Ė_w x` (= `self.apply_dot(omega) * x`, up to the sign of a zero): the moment column
    /// of `Ė_w` and the moment rows are zero.
    #[inline]
    pub fn apply_dot_times(&self, omega: T, x: &Vector3<T>) -> Vector6<T> {
        let a = &self.apply_rate;
        let row = |i: usize| -> T {
            let e = |j: usize| a.get((i, j)).copied().unwrap_or_else(T::zero) * omega;
            e(0) * x.x + e(2) * x.z
        };
        Vector6::new(row(0), row(1), T::zero(), row(3), row(4), T::zero())
    }
}

/// The grasp line's quantities both bases are built from: the unit line `u = (p₁ − p₂)/d`,
/// its normal `w = S u`, `d/2` (m), the shear column's norm in the metric of length `l_m`, `√2`.
#[derive(Clone, Copy)]
struct Line<T> {
    u: Vector2<T>,
    w: Vector2<T>,
    half_d: T,
    shear_norm: T,
    r2: T,
}

impl<T: RealField + Copy> Line<T> {
    #[inline]
    fn new(dv: &Vector2<T>, d: T, l_m: T) -> Self {
        let u = dv / d;
        let two = T::one() + T::one();
        let half_d = d / two;
        Self {
            u,
            w: perp(&u),
            half_d,
            shear_norm: (two + half_d * half_d * two / (l_m * l_m)).sqrt(),
            r2: crate::grasp::sqrt2::<T>(),
        }
    }

    /// The columns of `E_m` (squeeze, moment, shear) for the length scale `l_m` (m).
    #[inline]
    fn measure_columns(&self, l_m: T) -> [Vector6<T>; 3] {
        let Self {
            u,
            w,
            half_d,
            shear_norm,
            r2,
        } = *self;
        let z = T::zero();
        let l2 = l_m * l_m;
        [
            Vector6::new(-u.x, -u.y, z, u.x, u.y, z) / r2,
            Vector6::new(z, z, T::one() / l_m, z, z, -T::one() / l_m) / r2,
            Vector6::new(w.x, w.y, -half_d / l2, -w.x, -w.y, -half_d / l2) / shear_norm,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::InternalBasis;
    use nalgebra::{Vector2, Vector6};
    use proptest::prelude::*;

    proptest! {
        // The components from the measuring columns alone are the whole basis's, bit for bit.
        #[test]
        fn components_from_the_chord_equal_the_basis_components(
            p in prop::array::uniform4(-1.0f64..1.0),
            f in prop::array::uniform6(-100.0f64..100.0),
            l_m in 0.05f64..2.0,
        ) {
            let dv = Vector2::new(p[0], p[1]) - Vector2::new(p[2], p[3]);
            let d = dv.norm();
            prop_assume!(InternalBasis::<f64>::is_defined(d, l_m));
            let f = Vector6::from(f);
            let full = InternalBasis::from_chord(&dv, d, l_m).components(&f);
            let alone = InternalBasis::components_from_chord(&dv, d, l_m, &f);
            prop_assert_eq!(
                full.map(f64::to_bits),
                alone.map(f64::to_bits)
            );
        }
    }
}
