//! Contact detection: which force terms act (paper §3 assumes contact is known; the law
//! `docs/law.md`, "The full-wrench law", says why detection needs more than the force
//! estimate).

use nalgebra::RealField;

use crate::config::ContactDetection;
use crate::surface::SurfacePoint;

/// Whether the tip is in contact this step.
///
/// - [`ContactDetection::ForceThreshold`]: `λ̂_t > threshold_n`, memoryless.
/// - [`ContactDetection::Gated`]: made when the measured penetration **and** `λ̂_t` pass their
///   entry thresholds, lost when either falls below its (lower) exit threshold, otherwise
///   `was` is kept. A biased `λ̂_t` alone cannot declare contact in free air, and noise around
///   one threshold cannot chatter.
pub fn in_contact<T: RealField + Copy>(
    mode: &ContactDetection<T>,
    was: bool,
    surface: Option<&SurfacePoint<T>>,
    lambda_t_hat_n: T,
    threshold_n: T,
) -> bool {
    let Some(sp) = surface else {
        return false;
    };
    match mode {
        ContactDetection::ForceThreshold => lambda_t_hat_n > threshold_n,
        ContactDetection::Gated(h) => {
            let d = sp.penetration_m;
            if was {
                !(d < h.exit_penetration_m || lambda_t_hat_n < h.exit_force_n)
            } else {
                d >= h.enter_penetration_m && lambda_t_hat_n >= h.enter_force_n
            }
        }
    }
}

/// Whether the contact-force terms of eqs. 25 (beyond the approach cap), 44 and 47 act: with
/// [`ContactDetection::ForceThreshold`] whenever a surface is given (the paper's reading), with
/// [`ContactDetection::Gated`] only in contact.
#[inline]
pub fn force_terms_active<T: RealField + Copy>(
    mode: &ContactDetection<T>,
    has_surface: bool,
    in_contact: bool,
) -> bool {
    match mode {
        ContactDetection::ForceThreshold => has_surface,
        ContactDetection::Gated(_) => in_contact,
    }
}
