//! The force-error integrals `Δλ_Ft`, `Δλ_FI` (paper eqs. 21–24), explicit Euler.

use nalgebra::{RealField, Vector3};

use crate::config::Limits;

/// `Δλ_Ft(k+1)` (eq. 23) from `Δλ_t = λ_td − λ̂_t` (N) over `dt` (s).
///
/// In contact it integrates, bounded by `±max_force_integral_ns`. Out of contact it may only
/// build up to the approach cap `approach_speed_m_s / β` (so `β Δλ_Ft` of eq. 25 moves the
/// reference into the surface at that speed and the loop finds it) and decays above it at
/// `contact_integral_leak_per_s` (no wind-up after a contact loss).
pub fn contact_integral<T: RealField + Copy>(
    prev_ns: T,
    dl_t_n: T,
    dt_s: T,
    in_contact: bool,
    beta: T,
    lim: &Limits<T>,
) -> T {
    let zero = T::zero();
    let imax = lim.max_force_integral_ns;
    let grown = prev_ns + dl_t_n * dt_s;
    if in_contact {
        clamp(grown, imax)
    } else {
        let cap = if beta > zero {
            (lim.approach_speed_m_s / beta).min(imax)
        } else {
            zero
        };
        if prev_ns.abs() <= cap {
            clamp(grown, cap)
        } else {
            prev_ns / (T::one() + lim.contact_integral_leak_per_s * dt_s)
        }
    }
}

/// `Δλ_FI(k+1)` (eq. 24, one entry per controlled internal direction), each bounded by
/// `±max_ns`.
#[inline]
pub fn internal_integral<T: RealField + Copy>(
    prev_ns: &Vector3<T>,
    dl_i_n: &Vector3<T>,
    dt_s: T,
    max_ns: T,
) -> Vector3<T> {
    (prev_ns + dl_i_n * dt_s).map(|v| clamp(v, max_ns))
}

/// `v` limited to `[−m, m]` by selects: two instructions a bound where `max`/`min` cost
/// several for their NaN rule, and a NaN stays NaN (then the torque is not finite and the step
/// fails) instead of becoming `−m`.
#[inline]
fn clamp<T: RealField + Copy>(v: T, m: T) -> T {
    let y = if v < -m { -m } else { v };
    if y > m { m } else { y }
}
