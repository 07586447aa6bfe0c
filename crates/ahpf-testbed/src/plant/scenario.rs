//! Scenario S2 as the testbed runs it (`docs/system.md#scenarios`): the surface, the reference
//! and the set points are [`ahpf_core::scenario`]'s (the simulator's too); the constants of
//! this plant are its own.

use ahpf_core::config::paper_system as ps;
use ahpf_core::scenario::{self as sc, OffsetStart, ScenarioId};
use ahpf_core::{Reference, Surface};
use nalgebra::Vector3;

/// `y₀ = 0.81·√3 − 0.505`, the tip height at t = 0 (m): [`sc::Y0_M`].
pub const Y0: f64 = sc::Y0_M;
/// Penalty stiffness of the environment, N/m.
pub const K_T: f64 = 30_000.0;
/// True object mass, kg.
pub const OBJECT_MASS_KG: f64 = ps::OBJECT_MASS_KG;
/// Desired contact force in S2, N: [`sc::LAMBDA_TD_N`].
pub const LAMBDA_TD: f64 = sc::LAMBDA_TD_N;
/// Desired squeeze force, N: [`sc::LAMBDA_ID_N`].
pub const LAMBDA_ID: f64 = sc::LAMBDA_ID_N;
/// Control period, s (1 kHz).
pub const DT: f64 = 1.0e-3;
/// Physics substeps per control period.
pub const SUBSTEPS: usize = 10;

/// Scenario S2's surface, `x/2 + y = y₀ + 0.03`, environment above (a sloped ceiling):
/// [`sc::s2_flat`].
pub fn s2_surface() -> Surface<f64> {
    sc::s2_flat()
}

/// The S2 reference ([`sc::desired`]) at `t` s: the path lies on the surface and starts at
/// `(0, y₀ + 0.03)`; `θ_td = −t/60` (divided, see below); `λ_td = 15 N`, `λ_Id = 20 N`. The offset is stepped in,
/// not blended, since the plant starts on the path (see [`Plant::s2_in_contact`]).
///
/// [`Plant::s2_in_contact`]: super::Plant::s2_in_contact
pub fn s2_reference(t: f64) -> Reference<f64> {
    let d = sc::desired(ScenarioId::S2, t, OffsetStart::Step, None);
    // The heading as this loop has always computed it, `−t/60`: `sc::desired`'s `−t·(1/60)`
    // (the simulator's) differs from it by one ulp at about 6 % of the instants, and both
    // are pinned bit for bit (`tests/law_pin.rs` here, the simulator's metrics there).
    let heading = -t / ScenarioId::S2.heading_period_s();
    Reference {
        x_td: Vector3::new(d.x[0], d.x[1], heading),
        xd_td: Vector3::from(d.xd),
        xdd_td: Vector3::from(d.xdd),
        lambda_id: LAMBDA_ID,
        lambda_td: LAMBDA_TD,
        surface: s2_surface(),
    }
}

/// The S2 reference from a free start ([`Plant::s2_free`]): the simulator's, the path's
/// 30 mm offset blended in over 1 s ([`OffsetStart::Blend`]), so the tip approaches the
/// surface and makes contact during the first second; heading and set points as
/// [`s2_reference`].
///
/// [`Plant::s2_free`]: super::Plant::s2_free
pub fn s2_reference_from_free(t: f64) -> Reference<f64> {
    let d = sc::desired(ScenarioId::S2, t, OffsetStart::Blend(1.0), None);
    let heading = -t / ScenarioId::S2.heading_period_s();
    Reference {
        x_td: Vector3::new(d.x[0], d.x[1], heading),
        xd_td: Vector3::from(d.xd),
        xdd_td: Vector3::from(d.xdd),
        lambda_id: LAMBDA_ID,
        lambda_td: LAMBDA_TD,
        surface: s2_surface(),
    }
}
