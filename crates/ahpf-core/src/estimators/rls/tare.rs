//! The tare maneuver: a short excitation the controller runs before the task so the wrist-wrench
//! RLS can tell the F/T biases from the payload (`crates/ahpf-core/RLS.md`, "Tare phase").
//!
//! With biases constant in world axes no static pose separates the mass from the vertical
//! bias sum, nor the COM from the wrist-to-wrist bias difference (module doc of
//! [`super`]): only accelerations do. The plan shakes the tip along x and y (both linear
//! accelerations excite the mass and, through the moment row, the COM) and oscillates the
//! heading (the angular acceleration excites the COM through the force rows), inside a
//! smooth envelope: the offset, its rate and its acceleration are zero at
//! both ends, so the task starts from rest at the pose it would have started from.
//!
//! The plan is only a reference generator: the application adds [`TarePlan::offset`] to the
//! task's start pose for `t ∈ [0, duration_s)` and starts the task afterwards, with the
//! controller (and its RLS) running throughout. Nothing here changes the estimator.

use nalgebra::{RealField, Vector3};

use crate::error::ConfigError;

/// A tare maneuver: the tip oscillates along x and y and in heading, each at its own
/// frequency, inside a smooth envelope.
///
/// Three distinct, non-harmonic frequencies keep the three excitations uncorrelated, and each
/// acceleration uncorrelated with its own rate of change: a timing mismatch `δ` between the
/// wrench and the differentiated vision velocity then only adds noise, where a tip circle
/// (whose jerk is its acceleration turned by 90°) turns the identified COM by `ω δ`
/// (measured: 3.4 mm at 5 Hz with a half-sample mismatch).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TarePlan<T> {
    /// Length of the maneuver, s (typical 10).
    pub duration_s: T,
    /// Length of the envelope's rise and of its fall, s (typical 0.5; at most half the
    /// duration). The envelope is the quintic smoothstep, so the reference's acceleration is
    /// continuous.
    pub ramp_s: T,
    /// Amplitude of the horizontal oscillation, m (typical 0.009; 0.012 faulted out on the
    /// wrist-wrench limit with 2 periods of vision latency).
    pub x_m: T,
    /// Its frequency, Hz (typical 5.3).
    pub x_hz: T,
    /// Amplitude of the vertical oscillation, m (typical 0.009).
    pub y_m: T,
    /// Its frequency, Hz (typical 6.1).
    pub y_hz: T,
    /// Amplitude of the heading oscillation, rad (typical 0.015).
    pub heading_rad: T,
    /// Its frequency, Hz (typical 2.3).
    pub heading_hz: T,
}

/// The maneuver's offset from the start pose at one instant, each `(x m, y m, θ rad)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TareOffset<T: RealField + Copy> {
    /// Pose offset.
    pub x: Vector3<T>,
    /// Its rate.
    pub xd: Vector3<T>,
    /// Its acceleration.
    pub xdd: Vector3<T>,
}

impl<T: RealField + Copy> TarePlan<T> {
    /// The typical plan (each field's doc).
    pub fn standard() -> Self {
        let c = |v: f64| T::from_subset(&v);
        Self {
            duration_s: c(10.0),
            ramp_s: c(0.5),
            x_m: c(0.009),
            x_hz: c(5.3),
            y_m: c(0.009),
            y_hz: c(6.1),
            heading_rad: c(0.015),
            heading_hz: c(2.3),
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |v: T| v.is_finite() && v > T::zero();
        let nonneg = |v: T| v.is_finite() && v >= T::zero();
        if !pos(self.duration_s) {
            return Err(ConfigError::NotPositive("rls.tare.duration_s"));
        }
        if !(pos(self.ramp_s) && self.ramp_s * T::from_subset(&2.0) <= self.duration_s) {
            return Err(ConfigError::OutOfRange("rls.tare.ramp_s"));
        }
        let amps = [
            (self.x_m, "rls.tare.x_m"),
            (self.y_m, "rls.tare.y_m"),
            (self.heading_rad, "rls.tare.heading_rad"),
        ];
        for (v, name) in amps {
            if !nonneg(v) {
                return Err(ConfigError::OutOfRange(name));
            }
        }
        let freqs = [
            (self.x_hz, "rls.tare.x_hz"),
            (self.y_hz, "rls.tare.y_hz"),
            (self.heading_hz, "rls.tare.heading_hz"),
        ];
        for (v, name) in freqs {
            if !pos(v) {
                return Err(ConfigError::NotPositive(name));
            }
        }
        Ok(())
    }

    /// The envelope `w(t)` and its first two time derivatives: 0 before 0 and after the
    /// duration, 1 on the plateau, the quintic smoothstep `6u⁵ − 15u⁴ + 10u³` on the ramps.
    fn envelope(&self, t: T) -> (T, T, T) {
        let z = T::zero();
        let d = self.duration_s;
        let r = self.ramp_s;
        if !(t > z && t < d) {
            return (z, z, z);
        }
        let c = |v: f64| T::from_subset(&v);
        let rise = |u: T| {
            let u2 = u * u;
            let u3 = u2 * u;
            (
                u3 * (c(10.0) - c(15.0) * u + c(6.0) * u2),
                c(30.0) * u2 * (T::one() - u) * (T::one() - u),
                c(60.0) * u * (T::one() - u) * (T::one() - c(2.0) * u),
            )
        };
        if t < r {
            let (w, wd, wdd) = rise(t / r);
            (w, wd / r, wdd / (r * r))
        } else if t > d - r {
            let (w, wd, wdd) = rise((d - t) / r);
            (w, -wd / r, wdd / (r * r))
        } else {
            (T::one(), z, z)
        }
    }

    /// The offset from the start pose at `t` s after the maneuver began (zero outside
    /// `[0, duration_s]`): `w(t)·(A_x sin ω_x t, A_y sin ω_y t, Θ sin ω_h t)`, with `w` the
    /// envelope.
    pub fn offset(&self, t: T) -> TareOffset<T> {
        let (w, wd, wdd) = self.envelope(t);
        let two = T::from_subset(&2.0);
        let axis = |amp: T, hz: T| {
            let om = T::two_pi() * hz;
            let (s, c) = (om * t).sin_cos();
            let g = (amp * s, amp * om * c, -amp * om * om * s);
            (
                w * g.0,
                wd * g.0 + w * g.1,
                wdd * g.0 + two * wd * g.1 + w * g.2,
            )
        };
        let x = axis(self.x_m, self.x_hz);
        let y = axis(self.y_m, self.y_hz);
        let h = axis(self.heading_rad, self.heading_hz);
        TareOffset {
            x: Vector3::new(x.0, y.0, h.0),
            xd: Vector3::new(x.1, y.1, h.1),
            xdd: Vector3::new(x.2, y.2, h.2),
        }
    }
}
