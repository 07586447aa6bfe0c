//! The paper's three scenarios (§5, eqs. 72, 73, 75) as data: desired tip trajectories with
//! analytic velocity and acceleration, the environment, and the force set points.
//!
//! The trajectories carry constant offsets (+0.05/+0.06 m in S1, +0.03 m in S2 and S3) that
//! put the desired start 78 mm and 30 mm from the actual tip. By default they are blended in
//! with a smoothstep `σ(u) = 3u² − 2u³` over the first second (`docs/system.md`); the raw step
//! of the paper is an option.

use ahpf_core::Surface;

use crate::environment::{self, y0};

/// Which of the paper's scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ScenarioId {
    /// Free-space tracking (eq. 72).
    S1,
    /// Flat sloped ceiling (eqs. 73–74).
    S2,
    /// Curved surface, a disc of radius 0.4 m (eqs. 75–76).
    S3,
}

impl ScenarioId {
    /// All three, in order.
    pub const ALL: [ScenarioId; 3] = [ScenarioId::S1, ScenarioId::S2, ScenarioId::S3];

    /// `"S1"`, `"S2"`, `"S3"`.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioId::S1 => "S1",
            ScenarioId::S2 => "S2",
            ScenarioId::S3 => "S3",
        }
    }

    /// Parses `S1`/`s1` etc.
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_uppercase().as_str() {
            "S1" => Some(ScenarioId::S1),
            "S2" => Some(ScenarioId::S2),
            "S3" => Some(ScenarioId::S3),
            _ => None,
        }
    }

    /// Whether the tip works on a surface.
    pub fn has_contact(self) -> bool {
        !matches!(self, ScenarioId::S1)
    }
}

/// How the trajectories' constant start offsets are applied.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum OffsetStart {
    /// Blended in with a smoothstep over this many seconds (default 1 s).
    Blend(f64),
    /// The paper's raw step at t = 0.
    Step,
}

/// Desired tip motion at one instant: pose, twist, acceleration, each `(x, y, θ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    /// `x_td`, (m, m, rad).
    pub x: [f64; 3],
    /// `ẋ_td`.
    pub xd: [f64; 3],
    /// `ẍ_td`.
    pub xdd: [f64; 3],
}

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

/// Smoothstep `σ(u)` and its first two derivatives with respect to time for a blend of
/// length `t_blend`.
fn smoothstep(t: f64, t_blend: f64) -> (f64, f64, f64) {
    if t <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if t >= t_blend {
        return (1.0, 0.0, 0.0);
    }
    let u = t / t_blend;
    (
        3.0 * u * u - 2.0 * u * u * u,
        (6.0 * u - 6.0 * u * u) / t_blend,
        (6.0 - 12.0 * u) / (t_blend * t_blend),
    )
}

impl Scenario {
    /// The paper's scenario with the default blended start and 10 s duration.
    pub fn paper(id: ScenarioId) -> Self {
        Self {
            id,
            duration_s: 10.0,
            lambda_id_n: 20.0,
            lambda_td_n: if id.has_contact() { 15.0 } else { 0.0 },
            offset_start: OffsetStart::Blend(1.0),
            hold_heading_after_s: None,
        }
    }

    /// The surface of the scenario: the environment the plant simulates and the controller
    /// knows (assumption 3), one value for both.
    pub fn surface(&self) -> Surface<f64> {
        match self.id {
            ScenarioId::S1 => Surface::None,
            ScenarioId::S2 => environment::s2_flat(),
            ScenarioId::S3 => environment::s3_disc(),
        }
    }

    /// Desired tip motion at time `t` (s): eqs. 72, 73, 75 with the offset start applied.
    pub fn desired(&self, t: f64) -> Desired {
        use std::f64::consts::PI;
        let y0 = y0();
        let (sg, sgd, sgdd) = match self.offset_start {
            OffsetStart::Blend(tb) if tb > 0.0 => smoothstep(t, tb),
            _ => (1.0, 0.0, 0.0),
        };
        // Heading: θ_td = −t/T, held after `hold_heading_after_s`.
        let rate = match self.id {
            ScenarioId::S3 => 1.0 / 50.0,
            _ => 1.0 / 60.0,
        };
        let (th, thd) = match self.hold_heading_after_s {
            Some(th_hold) if t > th_hold => (-th_hold * rate, 0.0),
            _ => (-t * rate, -rate),
        };
        let (x, xd, xdd, y, yd, ydd) = match self.id {
            ScenarioId::S1 => {
                let w = 0.8 * PI;
                let (s, c) = (w * t).sin_cos();
                let (ox, oy) = (0.05, 0.06);
                (
                    ox * sg + 0.1 * s,
                    ox * sgd + 0.1 * w * c,
                    ox * sgdd - 0.1 * w * w * s,
                    y0 - 0.1 * (1.0 - c) + oy * sg,
                    -0.1 * w * s + oy * sgd,
                    -0.1 * w * w * c + oy * sgdd,
                )
            }
            ScenarioId::S2 => {
                let w = 0.2 * PI;
                let (s, c) = (w * t).sin_cos();
                let oy = 0.03;
                (
                    0.08 * c - 0.08,
                    -0.08 * w * s,
                    -0.08 * w * w * c,
                    y0 + 0.04 * (1.0 - c) + oy * sg,
                    0.04 * w * s + oy * sgd,
                    0.04 * w * w * c + oy * sgdd,
                )
            }
            ScenarioId::S3 => {
                // ψ = 0.12π sin(0.2πt); x = −0.4 sin ψ; y = y₀ + 0.4(1 − cos ψ) + 0.03.
                let w = 0.2 * PI;
                let a = 0.12 * PI;
                let (s, c) = (w * t).sin_cos();
                let psi = a * s;
                let psid = a * w * c;
                let psidd = -a * w * w * s;
                let (sp, cp) = psi.sin_cos();
                let oy = 0.03;
                (
                    -0.4 * sp,
                    -0.4 * cp * psid,
                    -0.4 * (cp * psidd - sp * psid * psid),
                    y0 + 0.4 * (1.0 - cp) + oy * sg,
                    0.4 * sp * psid + oy * sgd,
                    0.4 * (sp * psidd + cp * psid * psid) + oy * sgdd,
                )
            }
        };
        Desired {
            x: [x, y, th],
            xd: [xd, yd, thd],
            xdd: [xdd, ydd, 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
