//! The paper's three scenarios (§5, eqs. 72, 73, 75) as a run's settings: which one, its
//! duration, force set points, offset start and heading hold. The trajectories, surfaces and
//! set points themselves are [`ahpf_core::scenario`]'s, the one definition the embedded
//! testbed uses too.
//!
//! The trajectories carry constant offsets (+0.05/+0.06 m in S1, +0.03 m in S2 and S3) that
//! put the desired start 78 mm and 30 mm from the actual tip. By default they are blended in
//! with a smoothstep `σ(u) = 3u² − 2u³` over the first second (`docs/system.md`); the raw step
//! of the paper is an option.

use ahpf_core::Surface;
use ahpf_core::scenario as core_scenario;

pub use ahpf_core::scenario::{Desired, OffsetStart, ScenarioId};

/// One scenario, fully specified.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scenario {
    /// Which one.
    pub id: ScenarioId,
    /// Run length, s (10: one period of S2/S3, four of S1).
    pub duration_s: f64,
    /// Desired squeeze force `λ_Id`, N.
    pub lambda_id_n: f64,
    /// Desired contact force `λ_td`, N (S2, S3).
    pub lambda_td_n: f64,
    /// Offset start.
    pub offset_start: OffsetStart,
    /// If set, the desired heading stops turning at this time, s (soak runs: S2/S3 leave the
    /// workspace soon after 12 s otherwise).
    pub hold_heading_after_s: Option<f64>,
}

impl Scenario {
    /// The paper's scenario with the default blended start and 10 s duration.
    pub fn paper(id: ScenarioId) -> Self {
        Self {
            id,
            duration_s: core_scenario::DURATION_S,
            lambda_id_n: core_scenario::LAMBDA_ID_N,
            lambda_td_n: id.lambda_td_n(),
            offset_start: OffsetStart::Blend(1.0),
            hold_heading_after_s: None,
        }
    }

    /// The surface of the scenario: the environment the plant simulates and the controller
    /// knows (assumption 3), one value for both.
    pub fn surface(&self) -> Surface<f64> {
        self.id.surface()
    }

    /// Desired tip motion at time `t` (s): eqs. 72, 73, 75 with the offset start applied
    /// ([`core_scenario::desired`]).
    pub fn desired(&self, t: f64) -> Desired {
        core_scenario::desired(self.id, t, self.offset_start, self.hold_heading_after_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::{self, y0};

    fn fd(s: &Scenario, t: f64) -> ([f64; 3], [f64; 3]) {
        let h = 1e-5;
        let a = s.desired(t - h);
        let b = s.desired(t + h);
        let v = core::array::from_fn(|i| (b.x[i] - a.x[i]) / (2.0 * h));
        let acc = core::array::from_fn(|i| (b.xd[i] - a.xd[i]) / (2.0 * h));
        (v, acc)
    }

    #[test]
    fn desired_velocity_and_acceleration_match_finite_differences() {
        for id in ScenarioId::ALL {
            let s = Scenario::paper(id);
            for &t in &[0.3, 0.77, 1.5, 4.2, 9.9] {
                let d = s.desired(t);
                let (v, a) = fd(&s, t);
                for i in 0..3 {
                    assert!((d.xd[i] - v[i]).abs() < 1e-6, "{id:?} t={t} xd[{i}]");
                    assert!((d.xdd[i] - a[i]).abs() < 1e-4, "{id:?} t={t} xdd[{i}]");
                }
            }
        }
    }

    #[test]
    fn blended_start_begins_at_the_initial_tip_and_raw_start_does_not() {
        for id in ScenarioId::ALL {
            let d = Scenario::paper(id).desired(0.0);
            assert!(
                (d.x[0]).abs() < 1e-12 && (d.x[1] - y0()).abs() < 1e-12,
                "{id:?}"
            );
            let raw = Scenario {
                offset_start: OffsetStart::Step,
                ..Scenario::paper(id)
            }
            .desired(0.0);
            let off = (raw.x[0].powi(2) + (raw.x[1] - y0()).powi(2)).sqrt();
            let expect = if id == ScenarioId::S1 {
                (0.05f64.powi(2) + 0.06f64.powi(2)).sqrt()
            } else {
                0.03
            };
            assert!((off - expect).abs() < 1e-12, "{id:?} {off}");
        }
    }

    #[test]
    fn contact_paths_lie_on_their_surfaces_after_the_blend() {
        for id in [ScenarioId::S2, ScenarioId::S3] {
            let s = Scenario::paper(id);
            let env = s.surface();
            for k in 10..100 {
                let t = k as f64 * 0.1;
                let d = s.desired(t);
                let (pen, _) = environment::penetration(&env, [d.x[0], d.x[1]]);
                assert!(pen.abs() < 1e-12, "{id:?} t={t} pen={pen}");
            }
        }
    }
}
