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

use nalgebra::RealField;

use crate::grasp::wrap_angle;
use crate::types::Measurement;

/// The measurement with its vision poses predicted over `latency_s` seconds (eq. above).
pub fn predicted<T: RealField + Copy>(m: &Measurement<T>, latency_s: T) -> Measurement<T> {
    let ahead = |x: &nalgebra::Vector3<T>, v: &nalgebra::Vector3<T>| {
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
}
