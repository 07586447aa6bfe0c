//! Singularity-robust Gaussian-damped pseudoinverse (paper eq. 27, after Ren et al.).
//!
//! `J† = Σ σ_i/(σ_i² + λ_i²) v_i u_iᵀ` with `λ_i = λ_max·exp(−(σ_i/ε)²)`, where `v_i` are the
//! right (input) and `u_i` the left (output) singular vectors (the paper swaps the names).
//! Far from singularity the damping underflows and `J†` is the plain inverse; near it the
//! damping bounds `‖J†‖` by `1/(2λ)`, continuously.
//!
//! Since `J_D` is block diagonal, the law applies this per arm to a 3×3 block.

use nalgebra::{Matrix3, RealField, SVD};

/// Damping parameters of eq. 27.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping<T> {
    /// Largest damping factor `λ_max` (paper: 0.1; same unit as the singular values).
    pub lambda_max: T,
    /// Size of the singular region `ε` (paper: 0.05).
    pub epsilon: T,
}

/// Why the pseudoinverse could not be formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PinvError {
    /// The matrix holds NaN or ±∞.
    NonFinite,
    /// The SVD did not converge within its iteration bound.
    NoConvergence,
}

/// Maximum SVD sweeps; the 3×3 SVD converges in a handful.
const SVD_MAX_ITER: usize = 64;

/// Damping factor `λ(σ) = λ_max exp(−(σ/ε)²)` (eq. 27).
#[inline]
pub fn damping_factor<T: RealField + Copy>(sigma: T, d: &Damping<T>) -> T {
    let x = sigma / d.epsilon;
    d.lambda_max * (-(x * x)).exp()
}

/// Gaussian-damped pseudoinverse of a 3×3 Jacobian block (eq. 27).
///
/// Fast path: a lower bound on the smallest singular value, `σ₃ ≥ 2|det J| / ‖J‖_F²`, is checked
/// first; when the damping at that bound perturbs `1/σ` by less than machine epsilon
/// (relative), the SVD is skipped and the exact inverse returned, which is then equal to
/// eq. 27 to rounding. Otherwise `SVD::try_new` with a bounded iteration count.
pub fn damped_pinv3<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
) -> Result<Matrix3<T>, PinvError> {
    if !j.iter().all(|v| v.is_finite()) {
        return Err(PinvError::NonFinite);
    }
    let det = j.determinant();
    let fro2 = j.norm_squared();
    let two = T::one() + T::one();
    if fro2 > T::zero() {
        let sigma_lb = two * det.abs() / fro2;
        let lam = damping_factor(sigma_lb, d);
        if sigma_lb > T::zero()
            && lam * lam <= <T as approx::AbsDiffEq>::default_epsilon() * sigma_lb * sigma_lb
            && let Some(inv) = j.try_inverse()
        {
            return Ok(inv);
        }
    }
    damped_pinv3_svd(j, d)
}

/// Eq. 27 evaluated through the SVD unconditionally (reference path, also used by tests).
pub fn damped_pinv3_svd<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
) -> Result<Matrix3<T>, PinvError> {
    if !j.iter().all(|v| v.is_finite()) {
        return Err(PinvError::NonFinite);
    }
    let svd = SVD::try_new(
        *j,
        true,
        true,
        <T as approx::AbsDiffEq>::default_epsilon(),
        SVD_MAX_ITER,
    )
    .ok_or(PinvError::NoConvergence)?;
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(PinvError::NoConvergence);
    };
    let mut out = Matrix3::zeros();
    for (i, &sigma) in svd.singular_values.iter().enumerate() {
        let lam = damping_factor(sigma, d);
        let denom = sigma * sigma + lam * lam;
        if denom > T::zero() {
            let w = sigma / denom;
            // v_i u_iᵀ: row i of Vᵀ transposed times column i of U transposed.
            out += v_t.row(i).transpose() * u.column(i).transpose() * w;
        }
    }
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(PinvError::NonFinite)
    }
}
