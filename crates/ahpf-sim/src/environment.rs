//! The environment the tool tip touches: the core's [`Surface<f64>`] (the controller knows it,
//! assumption 3; the simulator uses the same type), as the plant evaluates it for the penalty
//! contact `λ_t = K_t·max(d, 0)` along the outward normal (`docs/system.md#parameters`).

use ahpf_core::surface::Surface;
use nalgebra::Vector2;

use crate::plant::SimError;

pub use ahpf_core::scenario::{s2_flat, s3_disc};

/// `y₀ = 0.81·√3 − 0.505`, the tip height at t = 0 (m): [`ahpf_core::scenario::Y0_M`].
pub fn y0() -> f64 {
    ahpf_core::scenario::Y0_M
}

/// Penetration `d` (m, ≤ 0 outside the environment) and unit outward normal `n` at `p`, as
/// the plant's penalty contact uses them: `(−∞, 0)` in free space; at the exact centre of a
/// disc, where the normal is undefined, `(radius, (0, −1))`. A flat normal is used normalised
/// (the core accepts unit normals to 1e-3; one unit to rounding is used as given).
pub fn penetration(env: &Surface<f64>, p: [f64; 2]) -> (f64, [f64; 2]) {
    let p = Vector2::new(p[0], p[1]);
    match *env {
        Surface::None => (f64::NEG_INFINITY, [0.0, 0.0]),
        Surface::Flat { point, normal } => {
            // Renormalised only when off unit by more than rounding, so a unit normal is used
            // exactly as given.
            let nn = normal.norm();
            let n = if (nn - 1.0).abs() > 1e-12 {
                normal / nn
            } else {
                normal
            };
            (-n.dot(&(p - point)), [n.x, n.y])
        }
        Surface::Disc { centre, radius } => {
            let r = p - centre;
            let dist = r.norm();
            if dist > 0.0 {
                (radius - dist, [r.x / dist, r.y / dist])
            } else {
                (radius, [0.0, -1.0])
            }
        }
    }
}

/// The environment moved `by` metres away from the tip: against the outward normal (a
/// retracting surface).
pub fn shifted(env: &Surface<f64>, by: f64) -> Surface<f64> {
    match *env {
        Surface::None => Surface::None,
        Surface::Flat { point, normal } => Surface::Flat {
            point: point - normal * by,
            normal,
        },
        Surface::Disc { centre, radius } => Surface::Disc {
            centre,
            radius: radius - by,
        },
    }
}

/// Accepts what the controller accepts ([`Surface::is_valid`]: finite, unit normal to 1e-3,
/// positive radius).
///
/// # Errors
/// [`SimError::InvalidConfig`] naming what is wrong.
pub fn validate(env: &Surface<f64>) -> Result<(), SimError> {
    if env.is_valid() {
        return Ok(());
    }
    Err(SimError::InvalidConfig(match env {
        Surface::None => "free space is always valid".into(),
        Surface::Flat { point, normal } => format!(
            "flat environment: point {point:?} must be finite and the normal {normal:?} unit \
             (|n| = {})",
            normal.norm()
        ),
        Surface::Disc { centre, radius } => format!(
            "disc environment: centre {centre:?} must be finite and the radius {radius} \
             finite and > 0"
        ),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penetration_agrees_with_the_core_surface_away_from_its_special_points() {
        for env in [s2_flat(), s3_disc()] {
            for p in [[0.0, y0()], [0.05, y0() + 0.031], [-0.2, 0.9]] {
                let (d, n) = penetration(&env, p);
                let sp = env.at(&Vector2::new(p[0], p[1])).expect("defined");
                assert!((d - sp.penetration_m).abs() < 1e-15, "{env:?} {p:?}");
                assert!((n[0] - sp.normal.x).abs() < 1e-15 && (n[1] - sp.normal.y).abs() < 1e-15);
            }
        }
        assert_eq!(
            penetration(&Surface::None, [0.0, 0.0]),
            (f64::NEG_INFINITY, [0.0, 0.0])
        );
        let c = [0.0, y0() + 0.43];
        assert_eq!(penetration(&s3_disc(), c), (0.4, [0.0, -1.0]));
    }

    #[test]
    fn the_scenarios_start_30_mm_from_their_surfaces_and_a_shift_moves_them_away() {
        let tip = [0.0, y0()];
        assert!((penetration(&s2_flat(), tip).0 + 0.03 / 1.25f64.sqrt()).abs() < 1e-12);
        assert!((penetration(&s3_disc(), tip).0 + 0.03).abs() < 1e-12);
        for env in [s2_flat(), s3_disc()] {
            let (d0, _) = penetration(&env, tip);
            let (d1, _) = penetration(&shifted(&env, 0.01), tip);
            assert!((d0 - d1 - 0.01).abs() < 1e-12, "{env:?}");
        }
    }

    #[test]
    fn invalid_environments_are_rejected_with_the_reason() {
        let bad_normal = Surface::Flat {
            point: Vector2::zeros(),
            normal: Vector2::new(0.0, 2.0),
        };
        let e = validate(&bad_normal).unwrap_err();
        assert!(e.to_string().contains("unit"), "{e}");
        let bad_disc = Surface::Disc {
            centre: Vector2::new(f64::NAN, 0.0),
            radius: 0.4,
        };
        assert!(validate(&bad_disc).is_err());
        let neg = Surface::Disc {
            centre: Vector2::zeros(),
            radius: -1.0,
        };
        assert!(validate(&neg).unwrap_err().to_string().contains("radius"));
        assert!(validate(&s2_flat()).is_ok() && validate(&Surface::None).is_ok());
    }
}
