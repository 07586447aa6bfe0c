//! What a configuration holds besides gains and options: the initial estimates, the
//! projection bounds of every estimate and the input limits.

use nalgebra::{RealField, SVector, Vector2, Vector6};

use crate::estimators::InertialEstimate;

/// Initial values of every estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct InitialEstimates<T: RealField + Copy> {
    /// `θ̂_k(0)`: the six link lengths, m.
    pub theta_k: Vector6<T>,
    /// `θ̂_d(0)` per arm (docs/regressors.md#dynamics lumped parameters).
    pub theta_d: [SVector<T, 9>; 2],
    /// `θ̂_Jod(0) = (m̂_o ϑ; Î_o ϑ)`.
    pub theta_jod: SVector<T, 14>,
    /// `θ̂_ft(0) = ϑ` (first entry the known constant 1, frozen).
    pub theta_ft: SVector<T, 7>,
    /// `θ̂_fI(0) = ϑ` (first entry frozen).
    pub theta_fi: SVector<T, 7>,
    /// `f̂(0)` of eq. 19, object frame, m (zero: start at the centroid).
    pub com_f_hat: [Vector2<T>; 3],
    /// Starting guess of the RLS identification (mass, tip→COM, inertia).
    pub inertial: InertialEstimate<T>,
}

/// Box bounds `[lo, hi]` for one parameter vector (projection, on by default).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Bounds<T: RealField + Copy, const N: usize> {
    /// Lower bounds.
    pub lo: SVector<T, N>,
    /// Upper bounds.
    pub hi: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Bounds<T, N> {
    /// Bounds `[a·v, b·v]` (ordered per entry) around a nominal `v`.
    pub fn around(v: &SVector<T, N>, a: T, b: T) -> Self {
        let lo = v.map(|x| (x * a).min(x * b));
        let hi = v.map(|x| (x * a).max(x * b));
        Self { lo, hi }
    }

    /// Projects `v` onto the box.
    #[inline]
    pub fn project(&self, v: &SVector<T, N>) -> SVector<T, N> {
        SVector::<T, N>::from_fn(|i, _| {
            let x = v.get(i).copied().unwrap_or_else(T::zero);
            let lo = self.lo.get(i).copied().unwrap_or_else(T::zero);
            let hi = self.hi.get(i).copied().unwrap_or_else(T::zero);
            x.max(lo).min(hi)
        })
    }

    pub(super) fn valid(&self) -> bool {
        self.lo
            .iter()
            .zip(self.hi.iter())
            .all(|(l, h)| l.is_finite() && h.is_finite() && l <= h)
    }

    pub(super) fn contains(&self, v: &SVector<T, N>) -> bool {
        v.iter()
            .zip(self.lo.iter().zip(self.hi.iter()))
            .all(|(x, (l, h))| l <= x && x <= h)
    }
}

/// Parameter projection bounds for every estimate (issue: estimates never leave them).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ParamBounds<T: RealField + Copy> {
    /// Link lengths.
    pub theta_k: Bounds<T, 6>,
    /// Arm dynamics, per arm.
    pub theta_d: [Bounds<T, 9>; 2],
    /// Object dynamics.
    pub theta_jod: Bounds<T, 14>,
    /// Contact-force regressor parameters.
    pub theta_ft: Bounds<T, 7>,
    /// Internal-force regressor parameters.
    pub theta_fi: Bounds<T, 7>,
    /// Identified object mass `[lo, hi]`, kg.
    pub mass_kg: (T, T),
    /// Largest identified tip→COM distance, m.
    pub max_tip_to_com_m: T,
}

/// Input limits and safety settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Limits<T: RealField + Copy> {
    /// Largest accepted `dt`, s (typical 0.01).
    pub dt_max_s: T,
    /// Joint range, rad (lower, upper).
    pub joint_lo: Vector6<T>,
    /// Joint range upper bounds, rad.
    pub joint_hi: Vector6<T>,
    /// Torque limit per joint, N·m (saturation with anti-windup; typical 100).
    pub tau_max: Vector6<T>,
    /// Largest accepted joint rate magnitude, rad/s (typical 20).
    pub max_joint_rate_rad_s: T,
    /// Largest accepted vision linear speed, m/s (typical 5).
    pub max_vision_speed_m_s: T,
    /// Largest accepted vision angular rate, rad/s (typical 20).
    pub max_vision_rate_rad_s: T,
    /// Largest accepted wrist force magnitude, N (typical 500).
    pub max_wrist_force_n: T,
    /// Largest accepted wrist torque magnitude, N·m (typical 100).
    pub max_wrist_torque_nm: T,
    /// Smallest accepted distance between the grasp points, m (typical 0.01).
    pub min_grasp_distance_m: T,
    /// Nominal grasp distance and tolerance, m: vision poses further off are rejected.
    pub grasp_distance_m: Option<(T, T)>,
    /// Nominal distance from the grasp midpoint to the tip and tolerance, m: a tip pose
    /// further off is rejected as inconsistent with the grasp.
    pub tip_distance_m: Option<(T, T)>,
    /// Contact detected when `λ̂_t` exceeds this, N (typical 1). The contact-force integral
    /// only integrates in contact and decays otherwise, so it cannot wind up in free flight.
    pub contact_threshold_n: T,
    /// Out of contact the contact-force integral may only build up to the value whose
    /// reference-velocity term `β Δλ_Ft` (eq. 25) moves the tip into the surface at this
    /// speed, m/s (typical 0.005); above it, it decays. It lets the loop find the surface
    /// (without it the adaptive terms learn to hold the tip exactly on the surface path and the
    /// force never builds: a deadlock seen in S2) and bounds the wind-up when contact is lost.
    pub approach_speed_m_s: T,
    /// Decay rate of the contact-force integral out of contact, 1/s (typical 10).
    pub contact_integral_leak_per_s: T,
    /// Bound on both force-error integrals `|Δλ_F|`, N·s (typical 20).
    pub max_force_integral_ns: T,
}
