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
//! A repeated (stale) frame, as a vision system delivers while it drops frames, is flagged by
//! the sensor (`Measurement::vision_fresh` false): the filter then only predicts.

use nalgebra::{RealField, Vector3};

use crate::grasp::wrap_angle as wrap;

/// State of the pose filter for the three tracked frames (grasp 1, grasp 2, tip).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisionFilter<T: RealField + Copy> {
    /// Filtered poses.
    pub pose: [Vector3<T>; 3],
    /// Last twists (for the trapezoid).
    last_twist: [Vector3<T>; 3],
    primed: bool,
}

impl<T: RealField + Copy> Default for VisionFilter<T> {
    fn default() -> Self {
        Self {
            pose: [Vector3::zeros(); 3],
            last_twist: [Vector3::zeros(); 3],
            primed: false,
        }
    }
}

impl<T: RealField + Copy> VisionFilter<T> {
    /// The filter after one frame of poses `z` and twists `v` (`fresh`: a new camera frame,
    /// else a repeated one, which is only predicted over), with time constant `tau_s` (s) and
    /// period `dt` (s). The first frame initialises it to the measurement.
    pub fn updated(
        &self,
        z: &[Vector3<T>; 3],
        v: &[Vector3<T>; 3],
        fresh: bool,
        tau_s: T,
        dt: T,
    ) -> Self {
        if !self.primed {
            return Self {
                pose: *z,
                last_twist: *v,
                primed: true,
            };
        }
        let stale = !fresh;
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
            last_twist: *v,
            primed: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (issue 10): the filter guessed stale frames by bitwise equality with the
    /// previous one; the sensor's flag says it now. A frame flagged stale is only predicted
    /// over with the twist, whatever its values; a fresh one equal to the last is corrected
    /// towards as any other.
    #[test]
    fn a_frame_flagged_stale_is_only_predicted_and_a_fresh_repeat_is_a_measurement() {
        let v = [Vector3::new(0.1f64, 0.0, 0.0); 3];
        let z0 = [Vector3::zeros(); 3];
        let f = VisionFilter::default().updated(&z0, &v, true, 0.02, 1e-3);
        // Stale, with a wildly different pose: pure prediction, 0.1 m/s for 1 ms.
        let far = [Vector3::new(5.0, 5.0, 1.0); 3];
        let s = f.updated(&far, &v, false, 0.02, 1e-3);
        assert!(
            (s.pose[0] - Vector3::new(1e-4, 0.0, 0.0)).amax() < 1e-15,
            "{:?}",
            s.pose
        );
        // Fresh, bitwise equal to the last frame: corrected towards it (k = dt/(τ + dt)).
        let r = f.updated(&z0, &v, true, 0.02, 1e-3);
        let k = 1e-3 / (0.02 + 1e-3);
        assert!(
            (r.pose[0].x - 1e-4 * (1.0 - k)).abs() < 1e-15,
            "{:?}",
            r.pose
        );
    }
}
