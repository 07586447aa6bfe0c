//! Scenario S2 as the testbed runs it (`docs/system.md#scenarios`): the constants, the sloped
//! ceiling and the reference.

use ahpf_core::config::paper_system as ps;
use ahpf_core::{Reference, Surface};
use nalgebra::{Vector2, Vector3};

use super::math::{PI, cos, sin, sqrt};

/// `y₀ = 0.81·√3 − 0.505`, the tip height at t = 0 (m).
pub const Y0: f64 = 0.81 * 1.732_050_807_568_877_2 - 0.505;
/// Penalty stiffness of the environment, N/m.
pub const K_T: f64 = 30_000.0;
/// True object mass, kg.
pub const OBJECT_MASS_KG: f64 = ps::OBJECT_MASS_KG;
/// Desired contact force in S2, N.
pub const LAMBDA_TD: f64 = 15.0;
/// Desired squeeze force, N.
pub const LAMBDA_ID: f64 = 20.0;
/// Control period, s (1 kHz).
pub const DT: f64 = 1.0e-3;
/// Physics substeps per control period.
pub const SUBSTEPS: usize = 10;

/// Scenario S2's surface, `x/2 + y = y₀ + 0.03`, environment above (a sloped ceiling).
pub fn s2_surface() -> Surface<f64> {
    let s = sqrt(1.25);
    Surface::Flat {
        point: Vector2::new(0.0, Y0 + 0.03),
        normal: Vector2::new(-0.5 / s, -1.0 / s),
    }
}

/// The S2 reference (`docs/system.md#scenarios`) at `t` s: the path lies on the surface and starts at
/// `(0, y₀ + 0.03)`; `θ_td = −t/60`; `λ_td = 15 N`, `λ_Id = 20 N`. No blend is needed since the
/// plant starts on the path (see [`Plant::s2_in_contact`]).
pub fn s2_reference(t: f64) -> Reference<f64> {
    let w = 0.2 * PI;
    let (s, c) = (sin(w * t), cos(w * t));
    Reference {
        x_td: Vector3::new(0.08 * c - 0.08, Y0 + 0.04 * (1.0 - c) + 0.03, -t / 60.0),
        xd_td: Vector3::new(-0.08 * w * s, 0.04 * w * s, -1.0 / 60.0),
        xdd_td: Vector3::new(-0.08 * w * w * c, 0.04 * w * w * c, 0.0),
        lambda_id: LAMBDA_ID,
        lambda_td: LAMBDA_TD,
        surface: s2_surface(),
    }
}
