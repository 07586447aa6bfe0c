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
//!
//! # Encoder-aided headings ([`VisionFilter::updated_aided_into`])
//!
//! The vision headings are the law's noisiest input: at the README's 1 mrad, filtered as
//! above with `τ` = 20 ms, 2× that noise alone left 0.82 N RMS of true squeeze in S2 and
//! 0.52 N in S1 (the position noise 0.08 N, the twist noise ≤ 0.17 N). Yet the
//! headings need no vision at high frequency: every frame is welded to its end-effector, and
//! an end-effector's heading is `φ_i = β_i + q_i1 + q_i2 + q_i3` exactly, from the encoders
//! and the known base angle alone, with no link length (the heading row of `J_i` is
//! `(1, 1, 1)`). Vision only has to supply the constant offset between each tracked frame and
//! its encoder heading (the grasp's relative orientation). This is the complementary filter
//! (W. T. Higgins, *IEEE Trans. Aerosp. Electron. Syst.* AES-11(3), 1975; R. Mahony,
//! T. Hamel, J.-M. Pflimlin, *IEEE Trans. Autom. Control* 53(5), 2008): the high-pass of the
//! encoder heading plus the low-pass of the vision heading,
//!
//! `ô ← ô + k·wrap(z_θ − φ_enc − ô)`, `k = dt/(τ_θ + dt)`, `θ̂ = wrap(φ_enc + ô)`,
//!
//! with `φ_enc = φ_i` for end-effector `i` and the mid-angle `φ₁ + wrap(φ₂ − φ₁)/2` for the
//! tip. With the encoders' rate, the frames' angular rates are `φ̇_i = Σ_k q̇_ik` (the tip's,
//! the mean of both): [`encoder_rates`]. Since the encoder part is exact (up to the encoders'
//! own noise, µrad), `τ_θ` only sets how fast a changed grasp offset is followed: white vision
//! heading noise is divided by `√((2τ_θ + dt)/dt)` (32 at the typical 0.5 s, 6.4 at 20 ms).
//! Positions keep the filter above (their prediction needs the estimated link lengths).

use nalgebra::{RealField, Vector3, Vector6};

use crate::grasp::wrap_angle as wrap;
use crate::kinematics::DualArm;
use crate::types::Measurement;

/// State of the pose filter for the three tracked frames (grasp 1, grasp 2, tip).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisionFilter<T: RealField + Copy> {
    /// Filtered poses.
    pub pose: [Vector3<T>; 3],
    /// Last twists (for the trapezoid).
    last_twist: [Vector3<T>; 3],
    /// Encoder-aided headings: the estimated offsets `ô` of the vision headings of EE1, EE2
    /// and the tip from their encoder headings, rad (zero unless aided).
    pub heading_offset: [T; 3],
    primed: bool,
}

/// The encoder headings `(φ₁, φ₂, φ̄)` of EE1, EE2 and their mid-angle (the tip's reference),
/// rad: `φ_i = β_i + Σ_k q_ik`, `φ̄ = φ₁ + wrap(φ₂ − φ₁)/2`.
pub fn encoder_headings<T: RealField + Copy>(arm: &DualArm<T>, q: &Vector6<T>) -> [T; 3] {
    let h1 = arm.bases[0].beta + q[0] + q[1] + q[2];
    let h2 = arm.bases[1].beta + q[3] + q[4] + q[5];
    let mid = h1 + wrap(h2 - h1) * T::from_subset(&0.5);
    [wrap(h1), wrap(h2), wrap(mid)]
}

/// The encoder angular rates of EE1, EE2 and the tip (the mean of both), rad/s: the heading
/// row of `J_i` is `(1, 1, 1)`, independent of the link lengths.
pub fn encoder_rates<T: RealField + Copy>(qd: &Vector6<T>) -> [T; 3] {
    let w1 = qd[0] + qd[1] + qd[2];
    let w2 = qd[3] + qd[4] + qd[5];
    [w1, w2, (w1 + w2) * T::from_subset(&0.5)]
}

/// The measurement with the vision angular rates of EE1, EE2 and the tip replaced by the
/// encoder rates ([`encoder_rates`]); everything else as given.
pub fn with_encoder_rates<T: RealField + Copy>(m: &Measurement<T>) -> Measurement<T> {
    let [w1, w2, wt] = encoder_rates(&m.qd);
    let mut out = *m;
    out.xd_e[0].z = w1;
    out.xd_e[1].z = w2;
    out.xd_t.z = wt;
    out
}

impl<T: RealField + Copy> Default for VisionFilter<T> {
    fn default() -> Self {
        Self {
            pose: [Vector3::zeros(); 3],
            last_twist: [Vector3::zeros(); 3],
            heading_offset: [T::zero(); 3],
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
        let mut next = *self;
        self.updated_into(&mut next, z, v, fresh, tau_s, dt);
        next
    }

    /// [`Self::updated`] into `next` (every field written; the law's step filters into its
    /// spare filter this way, without a copy of the returned state).
    pub fn updated_into(
        &self,
        next: &mut Self,
        z: &[Vector3<T>; 3],
        v: &[Vector3<T>; 3],
        fresh: bool,
        tau_s: T,
        dt: T,
    ) {
        next.last_twist = *v;
        next.heading_offset = self.heading_offset;
        next.primed = true;
        if !self.primed {
            next.pose = *z;
            return;
        }
        let stale = !fresh;
        let k = dt / (tau_s + dt);
        let half = T::from_subset(&0.5);
        for ((((n, p), zi), vi), vp) in next
            .pose
            .iter_mut()
            .zip(self.pose.iter())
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
            *n = pred;
        }
    }

    /// The filter with encoder-aided headings (module doc), written into `next` (every field,
    /// as [`Self::updated_into`]): positions as [`Self::updated`]
    /// with `tau_pos_s` (`None`: the vision positions as given), headings `wrap(φ_enc + ô)`
    /// with the offsets `ô` corrected on fresh frames with time constant `tau_heading_s`.
    /// `phi_enc` are the current [`encoder_headings`]; `v` the twists the positions are
    /// predicted with. The first frame sets `ô` to the vision headings' offsets.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn updated_aided_into(
        &self,
        next: &mut Self,
        z: &[Vector3<T>; 3],
        v: &[Vector3<T>; 3],
        fresh: bool,
        tau_pos_s: Option<T>,
        tau_heading_s: T,
        phi_enc: &[T; 3],
        dt: T,
    ) {
        match tau_pos_s {
            Some(tau) => self.updated_into(next, z, v, fresh, tau, dt),
            None => {
                next.pose = *z;
                next.last_twist = *v;
                next.heading_offset = self.heading_offset;
                next.primed = true;
            }
        }
        let k = if self.primed {
            dt / (tau_heading_s + dt)
        } else {
            T::one()
        };
        for (((p, off), zi), phi) in next
            .pose
            .iter_mut()
            .zip(next.heading_offset.iter_mut())
            .zip(z.iter())
            .zip(phi_enc.iter())
        {
            if fresh || !self.primed {
                *off = wrap(*off + wrap(zi.z - *phi - *off) * k);
            }
            p.z = wrap(*phi + *off);
        }
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Regression: stale frames are not guessed by bitwise equality with the previous one;
    /// the sensor's flag says so. A frame flagged stale is only predicted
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

    /// The encoder headings are the forward kinematics' end-effector headings (computed
    /// there from the link angles, with any lengths), and the tip's reference the mid-angle.
    #[test]
    fn encoder_headings_are_the_forward_kinematics_headings() {
        let arm = DualArm::<f64>::paper();
        let lengths = Vector6::new(0.3, 0.2, 0.1, 0.5, 0.4, 0.3);
        let q = Vector6::new(1.0, 1.5, 0.1, -1.0, -1.5, -0.1);
        let fk = arm.forward_kinematics(&lengths, &q);
        let h = encoder_headings(&arm, &q);
        assert!((wrap(h[0] - fk[0].z)).abs() < 1e-12, "{h:?} {fk:?}");
        assert!((wrap(h[1] - fk[1].z)).abs() < 1e-12, "{h:?} {fk:?}");
        let d = wrap(fk[1].z - fk[0].z);
        assert!((wrap(h[2] - fk[0].z - d / 2.0)).abs() < 1e-12);
        let r = encoder_rates(&Vector6::new(1.0, 2.0, 3.0, -1.0, 0.5, 0.25));
        assert_eq!(r, [6.0, -0.25, 2.875]);
    }

    /// Aided headings: the encoder heading plus the vision offset, low-passed. With a fixed
    /// offset and ±σ alternating vision noise the heading error ends far below σ (the filter's
    /// residual of a square wave of period 2 dt), a stale frame leaves the offset alone, and
    /// the positions are those of [`VisionFilter::updated`].
    #[test]
    fn aided_headings_follow_the_encoders_and_average_the_vision_offset() {
        let (dt, tau_h, tau_p, sigma, off) = (1e-3, 0.5, 0.02, 2e-3, [0.3, -0.2, 0.1]);
        let v = [Vector3::zeros(); 3];
        let mut f = VisionFilter::<f64>::default();
        let mut plain = VisionFilter::<f64>::default();
        let mut phi = [0.0; 3];
        for k in 0..5000 {
            let t = k as f64 * dt;
            phi = [t.sin(), 0.5 * t, -t];
            let n = if k % 2 == 0 { sigma } else { -sigma };
            let z: [Vector3<f64>; 3] = core::array::from_fn(|i| {
                Vector3::new(0.1 * i as f64, n, wrap(phi[i] + off[i] + n))
            });
            let mut n = f;
            f.updated_aided_into(&mut n, &z, &v, true, Some(tau_p), tau_h, &phi, dt);
            f = n;
            plain = plain.updated(&z, &v, true, tau_p, dt);
            for i in 0..3 {
                assert_eq!(f.pose[i].xy(), plain.pose[i].xy());
            }
        }
        for i in 0..3 {
            let err = wrap(f.pose[i].z - phi[i] - off[i]);
            assert!(err.abs() < 0.01 * sigma, "frame {i}: {err}");
        }
        let stale = [Vector3::new(0.0, 0.0, 3.0); 3];
        let mut g = f;
        f.updated_aided_into(&mut g, &stale, &v, false, Some(tau_p), tau_h, &phi, dt);
        assert_eq!(g.heading_offset, f.heading_offset);
    }
}
