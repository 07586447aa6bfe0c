//! The reference trajectory of the law: eqs. 25, 26, 28 and the sliding variable of eq. 29.
//!
//! Force terms enter through the force errors and their integrals only: `q̈_r` needs no force
//! derivative (eq. 28 uses `Δλ` itself as the derivative of `Δλ_F`).

use nalgebra::{Matrix3, RealField, SMatrix, Vector3, Vector6};

use crate::config::Sliding;

use super::{join, split};

/// Tip pose error `x̃_t = x_td − x_t` (eq. 20), heading wrapped to `(−π, π]`.
#[inline]
pub fn tip_error<T: RealField + Copy>(x_td: &Vector3<T>, x_t: &Vector3<T>) -> Vector3<T> {
    let mut e = x_td - x_t;
    e.z = crate::grasp::wrap_angle(e.z);
    e
}

/// `P = I − J_tᵀJ_t` (3×3) for `J_t = (n_x, n_y, 0)`: keeps the tangential and heading parts of
/// a tip error (`docs/law.md`, "A consistent contact equilibrium").
#[inline]
pub fn tangent_projector<T: RealField + Copy>(n3: &Vector3<T>) -> Matrix3<T> {
    Matrix3::identity() - n3 * n3.transpose()
}

/// Eq. 25: `ẋ_tr = ẋ_td + α x̃ − β R_tJ_tᵀ Δλ_Ft`, with `x̃` the (possibly projected) position
/// error and `c = R_tJ_tᵀ`.
#[inline]
pub fn tip_reference_velocity<T: RealField + Copy>(
    xd_td: &Vector3<T>,
    x_tilde: &Vector3<T>,
    alpha: T,
    c: &Vector3<T>,
    beta: T,
    dl_ft: T,
) -> Vector3<T> {
    xd_td + x_tilde * alpha - c * (beta * dl_ft)
}

/// Time derivative of eq. 25 without force derivatives:
/// `ẍ_tr = ẍ_td + α x̃̇ − β(c Δλ_t + ċ Δλ_Ft)`, with `x̃̇` the derivative of the error used in
/// eq. 25 (from measured velocities).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn tip_reference_acceleration<T: RealField + Copy>(
    xdd_td: &Vector3<T>,
    x_tilde_dot: &Vector3<T>,
    alpha: T,
    c: &Vector3<T>,
    c_dot: &Vector3<T>,
    beta: T,
    dl_t: T,
    dl_ft: T,
) -> Vector3<T> {
    xdd_td + x_tilde_dot * alpha - (c * dl_t + c_dot * dl_ft) * beta
}

/// Eq. 26 per arm: `q̇_r = Ĵ_D†(J_o𝓡 ẋ_tr + v_I)`, with `v_I` the internal-force term
/// (`κ𝓕ᵀΔλ_FI`, or `κ E Δλ_FI` with every internal direction). Returns `(q̇_r, v)`, `v` the
/// grasp twist before the pseudoinverse.
#[inline(never)]
pub fn reference_joint_rates<T: RealField + Copy>(
    jpinv: &[Matrix3<T>; 2],
    g: &SMatrix<T, 6, 3>,
    xd_tr: &Vector3<T>,
    v_internal: &Vector6<T>,
) -> (Vector6<T>, Vector6<T>) {
    let v = g * xd_tr + v_internal;
    let vs = split(&v);
    (join(&(jpinv[0] * vs[0]), &(jpinv[1] * vs[1])), v)
}

/// Eq. 28: `q̈_r = d(Ĵ_D†)/dt v + Ĵ_D† v̇`, with `d(Ĵ_D†)/dt` differenced across cycles.
#[inline(never)]
pub fn reference_joint_accelerations<T: RealField + Copy>(
    jpinv: &[Matrix3<T>; 2],
    jpinv_dot: &[Matrix3<T>; 2],
    v: &Vector6<T>,
    v_dot: &Vector6<T>,
) -> Vector6<T> {
    let vs = split(v);
    let vds = split(v_dot);
    join(
        &(jpinv_dot[0] * vs[0] + jpinv[0] * vds[0]),
        &(jpinv_dot[1] * vs[1] + jpinv[1] * vds[1]),
    )
}

/// Eq. 29, `s = q̇_r − q̇`, optionally projected orthogonally onto the estimated motion space
/// of the closed chain `range(B)`, `B = Ĵ_D†J_o𝓡` (see [`Sliding::ChainProjected`]).
pub fn sliding<T: RealField + Copy>(
    qd_r: &Vector6<T>,
    qd: &Vector6<T>,
    mode: Sliding,
    jpinv: &[Matrix3<T>; 2],
    g: &SMatrix<T, 6, 3>,
) -> Vector6<T> {
    let s = qd_r - qd;
    if mode == Sliding::Paper {
        return s;
    }
    let mut b = SMatrix::<T, 6, 3>::zeros();
    b.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(jpinv[0] * g.fixed_view::<3, 3>(0, 0)));
    b.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(jpinv[1] * g.fixed_view::<3, 3>(3, 0)));
    match (b.transpose() * b).try_inverse() {
        Some(gi) => b * (gi * (b.transpose() * s)),
        None => s,
    }
}
