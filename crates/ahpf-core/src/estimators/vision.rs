//! Complementary filter for the vision poses (beyond the paper).
//!
//! Vision poses enter the law through `x̃_t = x_td − x_t` with gains `α`, `K`, `K_p`: white pose
//! noise becomes white torque noise, and in a rigid closed chain torque in the internal
//! directions is internal force at once (1 mrad of heading noise gave 7 N RMS squeeze error
//! on this plant). The filter propagates each pose with the measured twist (trapezoidal, no
//! lag at constant acceleration up to O(dt³)) and corrects it towards the measured pose with
//! the gain `k = dt/(τ + dt)`:
//!
//! `x̂⁻ = x̂ + dt·(v_k + v_{k−1})/2`, `x̂ = x̂⁻ + k (z − x̂⁻)` (angles corrected on the circle).
//!
//! A frame bitwise identical to the previous one is taken as a repeated (stale) frame, as a
//! vision system delivers while it drops frames: the filter then only predicts.

use nalgebra::{RealField, Vector3};

use crate::grasp::wrap_angle as wrap;

/// State of the pose filter for the three tracked frames (grasp 1, grasp 2, tip).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisionFilter<T: RealField + Copy> {
    /// Filtered poses.
    pub pose: [Vector3<T>; 3],
    /// Last raw poses and twists (to detect repeated frames and for the trapezoid).
    last_raw: [Vector3<T>; 3],
    last_twist: [Vector3<T>; 3],
    primed: bool,
}

impl<T: RealField + Copy> Default for VisionFilter<T> {
    fn default() -> Self {
        Self {
            pose: [Vector3::zeros(); 3],
            last_raw: [Vector3::zeros(); 3],
            last_twist: [Vector3::zeros(); 3],
            primed: false,
        }
    }
}

impl<T: RealField + Copy> VisionFilter<T> {
    /// The filter after one frame of poses `z` and twists `v`, with time constant `tau_s` (s)
    /// and period `dt` (s). The first frame initialises it to the measurement.
    pub fn updated(&self, z: &[Vector3<T>; 3], v: &[Vector3<T>; 3], tau_s: T, dt: T) -> Self {
        if !self.primed {
            return Self {
                pose: *z,
                last_raw: *z,
                last_twist: *v,
                primed: true,
            };
        }
        let stale = *z == self.last_raw;
        let k = dt / (tau_s + dt);
        let half = T::from_subset(&0.5);
        let mut pose = self.pose;
        for (((p, zi), vi), vp) in pose
            .iter_mut()
            .zip(z.iter())
            .zip(v.iter())
            .zip(self.last_twist.iter())
        {
            let mut pred = *p + (vi + vp) * (dt * half);
            if !stale {
                let mut innov = zi - pred;
                innov.z = wrap(innov.z);
                pred += innov * k;
            }
            *p = pred;
        }
        Self {
            pose,
            last_raw: *z,
            last_twist: *v,
            primed: true,
        }
    }
}
