//! The joint torque of eq. 44 (with the internal-force term once: `docs/system.md`, errata):
//!
//! `τ = K_p s + Y_dθ̂_d + Y_Jodθ̂_Jod − Y_ftθ̂_ft λ_t + Y_fIθ̂_fI λ_I + Ĵ_Dᵀ E (Δλ_I + γΔλ_FI)
//!      + (𝓡⁻¹J_o†Ĵ_D)ᵀ[K(Δx̂_t + αx̃_t) − R_tJ_tᵀ(Δλ_t + γ_tΔλ_Ft)]`
//!
//! with `E = 𝓕ᵀ` (one column) in the paper and the full internal basis otherwise.

use nalgebra::{Matrix3, RealField, SMatrix, Vector3, Vector6};

use super::{join, split};

/// `Ĵ_Dᵀ w` for a grasp wrench `w` (6), per arm.
#[inline]
pub fn jt_times<T: RealField + Copy>(jhat: &[Matrix3<T>; 2], w: &Vector6<T>) -> Vector6<T> {
    let ws = split(w);
    join(
        &(jhat[0].transpose() * ws[0]),
        &(jhat[1].transpose() * ws[1]),
    )
}

/// The internal-force feedback `Σ_j (Ĵ_Dᵀ E_j)(Δλ_I,j + γΔλ_FI,j)` over the first `columns`
/// columns of `E` (1: the paper's squeeze only; 3: every internal direction).
pub fn internal_feedback<T: RealField + Copy>(
    jhat: &[Matrix3<T>; 2],
    e: &SMatrix<T, 6, 3>,
    columns: usize,
    dl_i: &Vector3<T>,
    dl_fi: &Vector3<T>,
    gamma: T,
) -> Vector6<T> {
    // Over plain arrays (nalgebra's column and strided iterators cost more than the sums).
    let cols = e.data.0;
    let [[d0, d1, d2]] = dl_i.data.0;
    let [[f0, f1, f2]] = dl_fi.data.0;
    let mut tau = Vector6::zeros();
    for (col, (di, dfi)) in cols
        .iter()
        .zip([(d0, f0), (d1, f1), (d2, f2)])
        .take(columns)
    {
        let sq = di + gamma * dfi;
        tau += jt_times(jhat, &Vector6::from(*col)) * sq;
    }
    tau
}

/// The tip term `(𝓡⁻¹J_o†Ĵ_D)ᵀ[e_p − c(Δλ_t + γ_tΔλ_Ft)]`, `e_p = K(Δx̂_t + αx̃_t)`,
/// `c = R_tJ_tᵀ` (zero where the force terms are gated off), `W = 𝓡⁻¹J_o†`.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn tip_feedback<T: RealField + Copy>(
    jhat: &[Matrix3<T>; 2],
    w: &SMatrix<T, 3, 6>,
    e_p: &Vector3<T>,
    c: &Vector3<T>,
    dl_t: T,
    gamma_t: T,
    dl_ft: T,
) -> Vector6<T> {
    let tip_term = e_p - c * (dl_t + gamma_t * dl_ft);
    jt_times(jhat, &(w.transpose() * tip_term))
}

/// The feedforward and feedback terms of eq. 44, each already evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueTerms<T: RealField + Copy> {
    /// `K_p s`, N·m.
    pub k_p_s: Vector6<T>,
    /// `Y_dθ̂_d` (both arms), N·m.
    pub arm_dynamics: Vector6<T>,
    /// `Y_Jodθ̂_Jod`, N·m.
    pub object_dynamics: Vector6<T>,
    /// `Y_fIθ̂_fI λ_I`, N·m.
    pub internal_ff: Vector6<T>,
    /// `Y_ftθ̂_ft λ_t` (subtracted), N·m; `None` where gated off.
    pub contact_ff: Option<Vector6<T>>,
    /// [`internal_feedback`], N·m.
    pub internal_fb: Vector6<T>,
    /// [`tip_feedback`], N·m.
    pub tip_fb: Vector6<T>,
}

/// Eq. 44: the sum of the terms, in the order the equation writes them.
#[inline(never)]
pub fn torque<T: RealField + Copy>(t: &TorqueTerms<T>) -> Vector6<T> {
    let mut tau = t.k_p_s + t.arm_dynamics + t.object_dynamics + t.internal_ff;
    if let Some(ff) = &t.contact_ff {
        tau -= ff;
    }
    tau += t.internal_fb;
    tau += t.tip_fb;
    tau
}
