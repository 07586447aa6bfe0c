//! Vision latency compensation (beyond the paper).
//!
//! A camera delivers each pose `L` seconds after it was taken; the law acting on it tracks a
//! tip that is `L·ẋ` behind (0.25 mm per 1 ms period at S1's 0.25 m/s), and the phase the
//! delay takes out of the pose loops destabilises light arms (measured: the Monte-Carlo
//! sweep's S1 runs with 3 periods of latency and link masses ≤ ×0.7 fault out). With the
//! latency known (a camera's is fixed and calibrated), each pose is predicted over it with its
//! own twist, first order (the smith-predictor idea of compensating a known dead time,
//! O. J. M. Smith, *Chem. Eng. Prog.* 53, 1957, here on the measurement):
//!
//! `x̂(t) = x(t − L) + L·ẋ(t − L)`, the heading wrapped to (−π, π].
//!
//! The error left is `L²/2·ẍ` (≈ 5 µm at 3 ms and 1 m/s²). The twists themselves are used
//! as measured.

use nalgebra::{RealField, Vector3};

use crate::grasp::wrap_angle;
use crate::types::Measurement;

/// The measurement with its vision poses predicted over `latency_s` seconds (eq. above).
pub fn predicted<T: RealField + Copy>(m: &Measurement<T>, latency_s: T) -> Measurement<T> {
    let ahead = |x: &Vector3<T>, v: &Vector3<T>| {
        let mut p = x + v * latency_s;
        p.z = wrap_angle(p.z);
        p
    };
    Measurement {
        x_e: [ahead(&m.x_e[0], &m.xd_e[0]), ahead(&m.x_e[1], &m.xd_e[1])],
        x_t: ahead(&m.x_t, &m.xd_t),
        ..*m
    }
}

/// The most control periods of vision latency [`WrenchDelay`] aligns (10 ms at 1 kHz).
pub const MAX_LATENCY_STEPS: usize = 10;

/// The last wrist-wrench samples, so the payload identification can pair each delayed vision
/// frame with the wrenches of the same instant: its accelerations come from the camera's
/// (delayed) twists, and pairing them with the current wrenches biases the mass by
/// ≈ −(ωL)²/2 at the tare's frequencies (measured: 0.1 / 0.4 / 1.2 % at 1 / 2 / 3 periods,
/// far outside its reported 2σ). A fixed ring of [`MAX_LATENCY_STEPS`] + 1 samples, no heap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchDelay<T: RealField + Copy> {
    ring: [[Vector3<T>; 2]; MAX_LATENCY_STEPS + 1],
    /// Index of the newest sample.
    head: usize,
    /// Samples held (saturates at the ring's length).
    held: usize,
}

impl<T: RealField + Copy> Default for WrenchDelay<T> {
    fn default() -> Self {
        Self {
            ring: [[Vector3::zeros(); 2]; MAX_LATENCY_STEPS + 1],
            head: 0,
            held: 0,
        }
    }
}

impl<T: RealField + Copy> WrenchDelay<T> {
    /// The ring with `f_e` as its newest sample.
    pub fn pushed(&self, f_e: &[Vector3<T>; 2]) -> Self {
        let n = MAX_LATENCY_STEPS + 1;
        let head = if self.held == 0 {
            0
        } else {
            (self.head + 1) % n
        };
        let mut ring = self.ring;
        if let Some(slot) = ring.get_mut(head) {
            *slot = *f_e;
        }
        Self {
            ring,
            head,
            held: (self.held + 1).min(n),
        }
    }

    /// The sample `steps` periods before the newest (the oldest held if fewer are; steps
    /// beyond [`MAX_LATENCY_STEPS`] are clamped to it).
    pub fn delayed(&self, steps: usize) -> [Vector3<T>; 2] {
        let n = MAX_LATENCY_STEPS + 1;
        let back = steps.min(self.held.saturating_sub(1));
        let i = (self.head + n - back) % n;
        self.ring.get(i).copied().unwrap_or([Vector3::zeros(); 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector6};

    #[test]
    fn poses_move_along_their_twists_and_the_heading_wraps() {
        let z = Vector3::zeros();
        let m = Measurement {
            q: Vector6::zeros(),
            qd: Vector6::zeros(),
            x_e: [
                Vector3::new(1.0f64, 2.0, 0.1),
                Vector3::new(0.0, 0.0, 3.135),
            ],
            xd_e: [Vector3::new(0.5, -1.0, 2.0), Vector3::new(0.0, 0.0, 10.0)],
            x_t: Vector3::new(0.3, 0.4, 0.0),
            xd_t: Vector3::new(0.25, 0.0, 0.0),
            f_e: [z, z],
            vision_fresh: true,
        };
        let p = predicted(&m, 0.003);
        assert!((p.x_e[0] - Vector3::new(1.0015, 1.997, 0.106)).amax() < 1e-15);
        assert!((p.x_t.x - 0.30075).abs() < 1e-15);
        // 3.135 + 0.03 passes π: wrapped.
        assert!((p.x_e[1].z - (3.165 - 2.0 * core::f64::consts::PI)).abs() < 1e-12);
        assert_eq!(
            (p.q, p.qd, p.xd_e, p.xd_t, p.f_e),
            (m.q, m.qd, m.xd_e, m.xd_t, m.f_e)
        );
        assert_eq!(predicted(&m, 0.0).x_e[0], m.x_e[0]);
    }

    #[test]
    fn the_wrench_ring_returns_the_sample_of_that_many_periods_ago() {
        let f = |k: usize| {
            [
                Vector3::new(k as f64, 0.0, 0.0),
                Vector3::new(0.0, k as f64, 0.0),
            ]
        };
        let mut d = WrenchDelay::<f64>::default();
        assert_eq!(d.delayed(3), [Vector3::zeros(); 2], "empty");
        for k in 0..25 {
            d = d.pushed(&f(k));
            for back in 0..=MAX_LATENCY_STEPS {
                // Fewer held than asked: the oldest held.
                let want = k.saturating_sub(back);
                assert_eq!(d.delayed(back), f(want), "k {k} back {back}");
            }
            // Clamped beyond the ring.
            assert_eq!(d.delayed(99), f(k.saturating_sub(MAX_LATENCY_STEPS)));
        }
    }
}
