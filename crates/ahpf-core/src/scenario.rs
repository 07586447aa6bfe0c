//! The paper's three scenarios (§5, eqs. 72–76) as `no_std` data, the one definition the
//! simulator (`ahpf-sim`'s `scenario`) and the embedded S2 testbed (`ahpf-testbed`) both use:
//! the start height [`Y0_M`], the surfaces ([`s2_flat`], [`s3_disc`]), the desired tip
//! trajectories with analytic velocity and acceleration ([`desired`]), the force set points,
//! and the metric window with its RMS accumulator ([`Window`], [`Rms`]).
//!
//! `f64` only. The sines, cosines and square roots are nalgebra's `ComplexField` ones: the
//! standard library's where nalgebra is built with `std` (the simulator), `libm`'s otherwise
//! (the testbed), so each user computes exactly what it computed before this module existed.
//!
//! The trajectories carry constant offsets (+0.05/+0.06 m in S1, +0.03 m in S2 and S3) that
//! put the desired start 78 mm and 30 mm from the actual tip; [`OffsetStart`] says whether
//! they are blended in (smoothstep `σ(u) = 3u² − 2u³`) or stepped in at t = 0.
//!
//! [`Y0_M`]: crate::scenario::Y0_M
//! [`s2_flat`]: crate::scenario::s2_flat
//! [`s3_disc`]: crate::scenario::s3_disc
//! [`desired`]: crate::scenario::desired
//! [`Window`]: crate::scenario::Window
//! [`Rms`]: crate::scenario::Rms
//! [`OffsetStart`]: crate::scenario::OffsetStart

use nalgebra::{ComplexField, Vector2};

use crate::Surface;

/// `y₀ = 0.81·√3 − 0.505`, the tip height at t = 0 (m); `√3` to the nearest `f64`.
pub const Y0_M: f64 = 0.81 * 1.732_050_807_568_877_2 - 0.505;

/// Desired squeeze force `λ_Id` of every scenario, N.
pub const LAMBDA_ID_N: f64 = 20.0;

/// Desired contact force `λ_td` of the contact scenarios (S2, S3), N.
pub const LAMBDA_TD_N: f64 = 15.0;

/// Run length of the paper's scenarios, s (one period of S2/S3, four of S1).
pub const DURATION_S: f64 = 10.0;

/// Which of the paper's scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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
        Self::ALL
            .into_iter()
            .find(|id| id.name().eq_ignore_ascii_case(s))
    }

    /// Whether the tip works on a surface.
    pub fn has_contact(self) -> bool {
        !matches!(self, ScenarioId::S1)
    }

    /// The surface: the environment the plant simulates and the controller knows
    /// (assumption 3), one value for both.
    pub fn surface(self) -> Surface<f64> {
        match self {
            ScenarioId::S1 => Surface::None,
            ScenarioId::S2 => s2_flat(),
            ScenarioId::S3 => s3_disc(),
        }
    }

    /// Desired contact force `λ_td`, N: [`LAMBDA_TD_N`] on a surface, 0 in free space.
    pub fn lambda_td_n(self) -> f64 {
        if self.has_contact() { LAMBDA_TD_N } else { 0.0 }
    }

    /// Time for the desired heading to turn 1 rad, s (`θ_td = −t/60`, S3 `−t/50`).
    pub fn heading_period_s(self) -> f64 {
        match self {
            ScenarioId::S3 => 50.0,
            _ => 60.0,
        }
    }

    /// Turning rate of the desired heading, rad/s: `1/`[`Self::heading_period_s`].
    pub fn heading_rate(self) -> f64 {
        1.0 / self.heading_period_s()
    }
}

/// Scenario S2's sloped ceiling `x/2 + y = y₀ + 0.03`: point `(0, y₀ + 0.03)`, outward normal
/// `−(0.5, 1)/√1.25` (eq. 73), the environment above it.
pub fn s2_flat() -> Surface<f64> {
    let s = ComplexField::sqrt(1.25f64);
    Surface::Flat {
        point: Vector2::new(0.0, Y0_M + 0.03),
        normal: Vector2::new(-0.5 / s, -1.0 / s),
    }
}

/// Scenario S3's disc: centre `(0, y₀ + 0.43)`, radius 0.4 m (eq. 75).
pub fn s3_disc() -> Surface<f64> {
    Surface::Disc {
        centre: Vector2::new(0.0, Y0_M + 0.43),
        radius: 0.4,
    }
}

/// How the trajectories' constant start offsets are applied.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum OffsetStart {
    /// Blended in with a smoothstep over this many seconds (default 1 s).
    Blend(f64),
    /// The paper's raw step at t = 0 (also a start on the path, as the testbed's).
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

/// Smoothstep `σ(u)` and its first two derivatives with respect to time for a blend of
/// length `t_blend`.
pub fn smoothstep(t: f64, t_blend: f64) -> (f64, f64, f64) {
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

fn sin_cos(x: f64) -> (f64, f64) {
    (ComplexField::sin(x), ComplexField::cos(x))
}

/// Desired tip motion of scenario `id` at time `t` (s): eqs. 72, 73, 75 with the offset
/// start applied; the heading `θ_td = −t·rate` ([`ScenarioId::heading_rate`]) stops turning
/// at `hold_heading_after_s` if given (soak runs: S2/S3 leave the workspace soon after 12 s
/// otherwise).
pub fn desired(
    id: ScenarioId,
    t: f64,
    offset_start: OffsetStart,
    hold_heading_after_s: Option<f64>,
) -> Desired {
    use core::f64::consts::PI;
    let y0 = Y0_M;
    let (sg, sgd, sgdd) = match offset_start {
        OffsetStart::Blend(tb) if tb > 0.0 => smoothstep(t, tb),
        _ => (1.0, 0.0, 0.0),
    };
    let rate = id.heading_rate();
    let (th, thd) = match hold_heading_after_s {
        Some(th_hold) if t > th_hold => (-th_hold * rate, 0.0),
        _ => (-t * rate, -rate),
    };
    let (x, xd, xdd, y, yd, ydd) = match id {
        ScenarioId::S1 => {
            let w = 0.8 * PI;
            let (s, c) = sin_cos(w * t);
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
            let (s, c) = sin_cos(w * t);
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
            let (s, c) = sin_cos(w * t);
            let psi = a * s;
            let psid = a * w * c;
            let psidd = -a * w * w * s;
            let (sp, cp) = sin_cos(psi);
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

/// A time window `[from_s, to_s]`, both ends included to 1 ns (sample times are sums of the
/// control period, so `5.0` may be `4.999 999 999 999 9`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Window {
    /// Start, s.
    pub from_s: f64,
    /// End, s.
    pub to_s: f64,
}

impl Window {
    /// The metric window of the scenarios, `[5, 10]` s: the second half of the run, after
    /// the start transient (`docs/system.md#metrics`).
    pub const METRICS: Window = Window::new(5.0, DURATION_S);

    /// `[from_s, to_s]`.
    pub const fn new(from_s: f64, to_s: f64) -> Self {
        Self { from_s, to_s }
    }

    /// Whether `t` lies in the window (to 1 ns).
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from_s - 1e-9 && t <= self.to_s + 1e-9
    }
}

/// Root mean square of a stream of values: `√(Σx²/n)`, summed in order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rms {
    sum_sq: f64,
    n: usize,
}

impl Rms {
    /// No values yet.
    pub const fn new() -> Self {
        Self { sum_sq: 0.0, n: 0 }
    }

    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.sum_sq += x * x;
        self.n += 1;
    }

    /// How many values were added.
    pub fn count(&self) -> usize {
        self.n
    }

    /// The RMS, `None` before the first value.
    pub fn get(&self) -> Option<f64> {
        (self.n > 0).then(|| ComplexField::sqrt(self.sum_sq / self.n as f64))
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;

    #[test]
    fn names_parse_back_in_either_case() {
        for id in ScenarioId::ALL {
            assert_eq!(ScenarioId::parse(id.name()), Some(id));
            assert_eq!(ScenarioId::parse(&id.name().to_ascii_lowercase()), Some(id));
        }
        assert_eq!(ScenarioId::parse("S4"), None);
        assert_eq!(ScenarioId::parse(""), None);
    }

    #[test]
    fn y0_is_the_start_height_and_the_surfaces_are_30_mm_away() {
        assert_eq!(Y0_M.to_bits(), (0.81 * 3f64.sqrt() - 0.505).to_bits());
        let tip = Vector2::new(0.0, Y0_M);
        for (id, d) in [
            (ScenarioId::S2, 0.03 / 1.25f64.sqrt()),
            (ScenarioId::S3, 0.03),
        ] {
            let p = id.surface().at(&tip);
            assert!(
                p.is_some_and(|p| (p.penetration_m + d).abs() < 1e-12),
                "{id:?}"
            );
        }
    }

    #[test]
    fn contact_paths_lie_on_their_surfaces_after_the_blend() {
        for id in [ScenarioId::S2, ScenarioId::S3] {
            for k in 10..100 {
                let t = f64::from(k) * 0.1;
                let d = desired(id, t, OffsetStart::Blend(1.0), None);
                let p = id.surface().at(&Vector2::new(d.x[0], d.x[1]));
                assert!(
                    p.is_some_and(|p| p.penetration_m.abs() < 1e-12),
                    "{id:?} t={t}"
                );
            }
        }
    }

    #[test]
    fn rms_of_nothing_is_none_and_of_values_their_rms() {
        let mut r = Rms::new();
        assert_eq!(r.get(), None);
        for x in [3.0, -4.0] {
            r.add(x);
        }
        assert_eq!((r.count(), r.get()), (2, Some(12.5f64.sqrt())));
        assert!(Window::METRICS.contains(5.0 - 1e-12) && !Window::METRICS.contains(4.999));
        assert!(Window::METRICS.contains(10.0) && !Window::METRICS.contains(10.001));
    }
}
