//! Contact-force estimate from the wrist wrenches (paper eq. 15, planar and signed).

use nalgebra::{RealField, Vector2, Vector3};

/// Signed contact-force estimate `λ̂_t` (N) along the surface normal `n` (unit, pointing
/// out of the environment), from the object's balance `f₁ + f₂ + m̂_o g⃗ + F_t = m̂_o a_o`:
///
/// `λ̂_t = n·(m̂_o a_o − f₁ − f₂ − m̂_o g⃗)`, with `g⃗ = (0, −g)`.
///
/// Eq. 15 takes the norm of the projected force; keeping the sign tells a pull (`λ̂_t < 0`,
/// the tip is leaving the surface) from a push. `a_o` (m/s², the COM acceleration) may be
/// zero for the paper's quasi-static form. The estimate is only as good as `mass_kg`: feed it
/// an identified mass ([`super::RlsEstimator`]), not the adaptive dynamics' one.
#[inline]
pub fn contact_force_estimate<T: RealField + Copy>(
    normal: &Vector2<T>,
    f_e: &[Vector3<T>; 2],
    mass_kg: T,
    gravity_m_per_s2: T,
    accel_m_per_s2: &Vector2<T>,
) -> T {
    let [f1, f2] = f_e;
    let f_sum = Vector2::new(f1.x + f2.x, f1.y + f2.y);
    let weight = Vector2::new(T::zero(), -gravity_m_per_s2 * mass_kg);
    normal.dot(&(accel_m_per_s2 * mass_kg - f_sum - weight))
}
