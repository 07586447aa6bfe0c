//! Monte-Carlo sweep (`docs/validation.md#monte-carlo-sweep`): plants and sensor conditions drawn from stated ranges, each
//! run with the chosen law (AHPF and CHPF) in every scenario, judged against the bars
//! ([`crate::bars`]) and the simulator's ground truth.
//!
//! * [`Ranges`]: the ranges as data, with the issue's defaults; [`Ranges::validate`] rejects
//!   an empty, inverted or non-physical range with a typed [`RangeError`].
//! * [`Draw`]: one plant and sensor condition. It is a pure function of a 64-bit seed (and the
//!   ranges): [`Draw::from_seed`]. The `i`-th draw of a sweep with master seed `S` has the
//!   seed [`draw_seed`]`(S, i)` (the `i`-th SplitMix64 output from `S`), so every draw can
//!   be replayed alone from the seed a sweep prints, on any machine and any thread count.
//! * [`run::run_draw`] runs one draw in one scenario with one controller; [`run::sweep`]
//!   runs many on the rayon pool in scope.
//!
//! The generator is the simulator's own xoshiro256++ (`src/rng.rs`), not a dependency's,
//! so a printed seed keeps replaying the same draw after a dependency upgrade (`rand`'s
//! `StdRng` makes no such promise across versions).
//!
//! # Distributions (in the order they are drawn from the draw's generator)
//!
//! Uniform on each range: object mass, object inertia scale (× the design value), the COM
//! offset uniform on the disc of radius `com_offset_max_m` (object frame), the link
//! mass/inertia scale, the contact stiffness, the vision and the F/T noise scales
//! (independently, × the README levels [`SensorConfig::readme_noise`]), each wrist's F/T
//! force bias (magnitude uniform up to `ft_bias_force_max_n`, direction uniform) and torque
//! bias (uniform in ±`ft_bias_torque_max_nm`), the vision latency (uniform integer in
//! `0..=vision_latency_max_steps` control periods), and the sensor-noise seed. Encoders stay
//! exact (the README's noise levels name none).

pub mod run;

use serde::{Deserialize, Serialize};

use crate::plant::SystemParams;
use crate::plants::{with_com_offset, with_link_masses_scaled};
use crate::rng::{Rng, splitmix64};
use crate::sensors::SensorConfig;

pub use run::{
    Coverage, DrawOutcome, McError, RunRecord, SweepOptions, run_draw, run_seeds, sweep,
    sweep_range,
};

/// A closed interval `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// Lower end.
    pub min: f64,
    /// Upper end (≥ `min`; equal: a fixed value).
    pub max: f64,
}

const fn range(min: f64, max: f64) -> Range {
    Range { min, max }
}

/// The ranges a sweep draws from. [`Default`]: the ranges of
/// `docs/validation.md#monte-carlo-sweep`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ranges {
    /// Object mass, kg (0.5–3).
    pub object_mass_kg: Range,
    /// Object inertia about its COM, × the design value (0.5–3).
    pub inertia_scale: Range,
    /// Largest distance of the COM from the design point, m (0.04).
    pub com_offset_max_m: f64,
    /// Every link's mass and inertia, × the design values (0.6–1.5).
    pub link_mass_scale: Range,
    /// Contact stiffness `K_t`, N/m (10–100 kN/m).
    pub contact_stiffness_n_per_m: Range,
    /// Vision noise, × the README's levels (0–2).
    pub vision_noise_scale: Range,
    /// F/T noise, × the README's levels (0–2).
    pub ft_noise_scale: Range,
    /// Largest magnitude of each wrist's F/T force bias, N (2).
    pub ft_bias_force_max_n: f64,
    /// Largest magnitude of each wrist's F/T torque bias, N·m (0.2).
    pub ft_bias_torque_max_nm: f64,
    /// Largest vision latency, control periods (3).
    pub vision_latency_max_steps: u32,
}

impl Default for Ranges {
    fn default() -> Self {
        Ranges {
            object_mass_kg: range(0.5, 3.0),
            inertia_scale: range(0.5, 3.0),
            com_offset_max_m: 0.04,
            link_mass_scale: range(0.6, 1.5),
            contact_stiffness_n_per_m: range(10_000.0, 100_000.0),
            vision_noise_scale: range(0.0, 2.0),
            ft_noise_scale: range(0.0, 2.0),
            ft_bias_force_max_n: 2.0,
            ft_bias_torque_max_nm: 0.2,
            vision_latency_max_steps: 3,
        }
    }
}

/// A range that cannot be drawn from: which field and why.
#[derive(Clone, Debug, PartialEq)]
pub struct RangeError {
    /// The field of [`Ranges`].
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

impl std::fmt::Display for RangeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "range `{}`: {}", self.field, self.reason)
    }
}

impl std::error::Error for RangeError {}

/// Largest latency a sweep accepts, control periods (the sensor buffer grows with it).
pub const MAX_LATENCY_STEPS: u32 = 100;
/// Largest COM offset a sweep accepts, m: beyond it the COM leaves the tool.
pub const MAX_COM_OFFSET_M: f64 = 0.1;

fn check(field: &'static str, r: Range, lo: f64, hi: f64, open_lo: bool) -> Result<(), RangeError> {
    let err = |reason: String| Err(RangeError { field, reason });
    if !(r.min.is_finite() && r.max.is_finite()) {
        return err(format!("[{}, {}] must be finite", r.min, r.max));
    }
    if r.min > r.max {
        return err(format!("min {} > max {}", r.min, r.max));
    }
    let below = if open_lo { r.min <= lo } else { r.min < lo };
    if below || r.max > hi {
        let l = if open_lo { "(" } else { "[" };
        return err(format!(
            "[{}, {}] must lie within {l}{lo}, {hi}]",
            r.min, r.max
        ));
    }
    Ok(())
}

impl Ranges {
    /// Checks every range: finite, `min ≤ max`, and physical (masses, scales and stiffness
    /// positive; noise and bias non-negative; the COM offset at most [`MAX_COM_OFFSET_M`], the
    /// latency at most [`MAX_LATENCY_STEPS`]).
    ///
    /// # Errors
    /// The first offending field.
    pub fn validate(&self) -> Result<(), RangeError> {
        check("object_mass_kg", self.object_mass_kg, 0.0, 100.0, true)?;
        check("inertia_scale", self.inertia_scale, 0.0, 100.0, true)?;
        check("link_mass_scale", self.link_mass_scale, 0.0, 100.0, true)?;
        check(
            "contact_stiffness_n_per_m",
            self.contact_stiffness_n_per_m,
            0.0,
            1e8,
            true,
        )?;
        check(
            "vision_noise_scale",
            self.vision_noise_scale,
            0.0,
            100.0,
            false,
        )?;
        check("ft_noise_scale", self.ft_noise_scale, 0.0, 100.0, false)?;
        let scalar = |field, v: f64, hi: f64| check(field, range(v, v), 0.0, hi, false);
        scalar("com_offset_max_m", self.com_offset_max_m, MAX_COM_OFFSET_M)?;
        scalar("ft_bias_force_max_n", self.ft_bias_force_max_n, 100.0)?;
        scalar("ft_bias_torque_max_nm", self.ft_bias_torque_max_nm, 10.0)?;
        if self.vision_latency_max_steps > MAX_LATENCY_STEPS {
            return Err(RangeError {
                field: "vision_latency_max_steps",
                reason: format!(
                    "{} must be at most {MAX_LATENCY_STEPS}",
                    self.vision_latency_max_steps
                ),
            });
        }
        Ok(())
    }
}

/// The seed of draw `index` of a sweep with master seed `master`.
pub fn draw_seed(master: u64, index: u64) -> u64 {
    splitmix64(master, index)
}

/// One plant and sensor condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Draw {
    /// The seed it was drawn from ([`Draw::from_seed`] with it gives this draw again).
    pub seed: u64,
    /// Object mass, kg.
    pub object_mass_kg: f64,
    /// Object inertia, × the design value.
    pub inertia_scale: f64,
    /// COM offset from the design point, object frame, m.
    pub com_offset_m: [f64; 2],
    /// Link masses and inertias, × the design values.
    pub link_mass_scale: f64,
    /// Contact stiffness, N/m.
    pub contact_stiffness_n_per_m: f64,
    /// Vision noise, × the README's levels.
    pub vision_noise_scale: f64,
    /// F/T noise, × the README's levels.
    pub ft_noise_scale: f64,
    /// F/T bias per wrist `(N, N, N·m)`, world axes, arm 1 first.
    pub ft_bias: [[f64; 3]; 2],
    /// Vision latency, control periods.
    pub vision_latency_steps: u32,
    /// Seed of the sensor noise.
    pub sensor_seed: u64,
}

impl Draw {
    /// The draw made from `seed` with `ranges` (validate them first: an invalid range draws
    /// garbage, e.g. a negative mass that [`crate::plant::Plant::new`] then rejects).
    pub fn from_seed(ranges: &Ranges, seed: u64) -> Draw {
        let mut g = Rng::new(seed);
        let mut u = |r: Range| g.uniform(r.min, r.max);
        let object_mass_kg = u(ranges.object_mass_kg);
        let inertia_scale = u(ranges.inertia_scale);
        let com_r = ranges.com_offset_max_m * u(range(0.0, 1.0)).sqrt();
        let com_a = u(range(0.0, std::f64::consts::TAU));
        let link_mass_scale = u(ranges.link_mass_scale);
        let contact_stiffness_n_per_m = u(ranges.contact_stiffness_n_per_m);
        let vision_noise_scale = u(ranges.vision_noise_scale);
        let ft_noise_scale = u(ranges.ft_noise_scale);
        let mut ft_bias = [[0.0; 3]; 2];
        for b in ft_bias.iter_mut() {
            let mag = u(range(0.0, ranges.ft_bias_force_max_n));
            let dir = u(range(0.0, std::f64::consts::TAU));
            let tq = ranges.ft_bias_torque_max_nm;
            *b = [mag * dir.cos(), mag * dir.sin(), u(range(-tq, tq))];
        }
        let vision_latency_steps = g.integer(0, u64::from(ranges.vision_latency_max_steps)) as u32;
        let sensor_seed = g.next_u64();
        Draw {
            seed,
            object_mass_kg,
            inertia_scale,
            com_offset_m: [com_r * com_a.cos(), com_r * com_a.sin()],
            link_mass_scale,
            contact_stiffness_n_per_m,
            vision_noise_scale,
            ft_noise_scale,
            ft_bias,
            vision_latency_steps,
            sensor_seed,
        }
    }

    /// Draw `index` of the sweep with master seed `master`.
    pub fn of_sweep(ranges: &Ranges, master: u64, index: u64) -> Draw {
        Draw::from_seed(ranges, draw_seed(master, index))
    }

    /// The plant: the design plant with this draw's object, COM, links and contact.
    pub fn params(&self) -> SystemParams {
        let base = SystemParams::default();
        let p = SystemParams {
            object_mass_kg: self.object_mass_kg,
            object_inertia_kgm2: base.object_inertia_kgm2 * self.inertia_scale,
            contact_stiffness_n_per_m: self.contact_stiffness_n_per_m,
            ..base
        };
        let p = with_com_offset(p, self.com_offset_m[0], self.com_offset_m[1]);
        with_link_masses_scaled(p, self.link_mass_scale)
    }

    /// The sensors: the README's noise levels scaled, the biases, the latency, the seed.
    pub fn sensors(&self) -> SensorConfig {
        let r = SensorConfig::readme_noise(self.sensor_seed);
        let (v, f) = (self.vision_noise_scale, self.ft_noise_scale);
        SensorConfig {
            vision_pos_noise_m: r.vision_pos_noise_m * v,
            vision_angle_noise_rad: r.vision_angle_noise_rad * v,
            vision_vel_noise: r.vision_vel_noise * v,
            ft_force_noise_n: r.ft_force_noise_n * f,
            ft_torque_noise_nm: r.ft_torque_noise_nm * f,
            ft_bias: self.ft_bias,
            vision_latency_steps: self.vision_latency_steps as usize,
            ..r
        }
    }

    /// The largest force bias of the two wrists, N.
    pub fn max_bias_force_n(&self) -> f64 {
        self.ft_bias
            .iter()
            .map(|b| b[0].hypot(b[1]))
            .fold(0.0, f64::max)
    }

    /// One line for people.
    pub fn describe(&self) -> String {
        let b = |i: usize| {
            let w = self.ft_bias[i];
            format!("({:+.2}, {:+.2} N, {:+.3} N·m)", w[0], w[1], w[2])
        };
        format!(
            "m_o {:.3} kg, I_o ×{:.2}, COM ({:+.1}, {:+.1}) mm, links ×{:.2}, K_t {:.1} kN/m, \
             noise vision ×{:.2} F/T ×{:.2}, bias {} {}, latency {}",
            self.object_mass_kg,
            self.inertia_scale,
            self.com_offset_m[0] * 1e3,
            self.com_offset_m[1] * 1e3,
            self.link_mass_scale,
            self.contact_stiffness_n_per_m / 1e3,
            self.vision_noise_scale,
            self.ft_noise_scale,
            b(0),
            b(1),
            self.vision_latency_steps
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_a_function_of_their_seed_and_stay_inside_the_ranges() {
        let r = Ranges::default();
        r.validate().expect("default ranges");
        let mut latencies = [0usize; 4];
        for i in 0..500 {
            let d = Draw::of_sweep(&r, 7, i);
            assert_eq!(d, Draw::from_seed(&r, d.seed));
            assert_eq!(d.seed, draw_seed(7, i));
            assert!((0.5..=3.0).contains(&d.object_mass_kg), "{d:?}");
            assert!((0.5..=3.0).contains(&d.inertia_scale), "{d:?}");
            assert!(d.com_offset_m[0].hypot(d.com_offset_m[1]) <= 0.04, "{d:?}");
            assert!((0.6..=1.5).contains(&d.link_mass_scale), "{d:?}");
            assert!((1e4..=1e5).contains(&d.contact_stiffness_n_per_m), "{d:?}");
            assert!((0.0..=2.0).contains(&d.vision_noise_scale), "{d:?}");
            assert!((0.0..=2.0).contains(&d.ft_noise_scale), "{d:?}");
            assert!(d.max_bias_force_n() <= 2.0, "{d:?}");
            assert!(d.ft_bias.iter().all(|b| b[2].abs() <= 0.2), "{d:?}");
            latencies[d.vision_latency_steps as usize] += 1;
        }
        // Every latency 0..=3 occurs, roughly equally (125 expected of each).
        assert!(
            latencies.iter().all(|&n| (80..=170).contains(&n)),
            "{latencies:?}"
        );
        assert_ne!(Draw::of_sweep(&r, 7, 0), Draw::of_sweep(&r, 8, 0));
    }

    #[test]
    fn a_draw_makes_the_plant_and_sensors_it_names() {
        let d = Draw::of_sweep(&Ranges::default(), 1, 3);
        let (p, base) = (d.params(), SystemParams::default());
        assert_eq!(p.object_mass_kg, d.object_mass_kg);
        assert_eq!(p.tip_m[0], base.tip_m[0] - d.com_offset_m[0]);
        assert_eq!(
            p.link_masses_kg[1],
            base.link_masses_kg[1] * d.link_mass_scale
        );
        let s = d.sensors();
        assert_eq!(s.ft_bias, d.ft_bias);
        assert_eq!(s.ft_force_noise_n, 0.5 * d.ft_noise_scale);
        assert_eq!(s.vision_pos_noise_m, 1e-4 * d.vision_noise_scale);
        assert_eq!(s.vision_latency_steps, d.vision_latency_steps as usize);
        assert_eq!(s.encoder_noise_rad, 0.0);
    }

    #[test]
    fn bad_ranges_are_rejected_naming_the_field() {
        let bad = |f: fn(&mut Ranges), field: &str| {
            let mut r = Ranges::default();
            f(&mut r);
            let e = r.validate().expect_err(field);
            assert_eq!(e.field, field, "{e}");
        };
        bad(|r| r.object_mass_kg = range(3.0, 0.5), "object_mass_kg");
        bad(|r| r.object_mass_kg = range(0.0, 1.0), "object_mass_kg");
        bad(|r| r.inertia_scale.max = f64::NAN, "inertia_scale");
        bad(|r| r.link_mass_scale = range(-1.0, 1.0), "link_mass_scale");
        bad(
            |r| r.contact_stiffness_n_per_m.max = f64::INFINITY,
            "contact_stiffness_n_per_m",
        );
        bad(|r| r.vision_noise_scale.min = -0.1, "vision_noise_scale");
        bad(|r| r.com_offset_max_m = 0.5, "com_offset_max_m");
        bad(|r| r.ft_bias_force_max_n = -2.0, "ft_bias_force_max_n");
        bad(
            |r| r.vision_latency_max_steps = 1000,
            "vision_latency_max_steps",
        );
        // A fixed value is a valid range.
        let r = Ranges {
            object_mass_kg: range(1.0, 1.0),
            ..Ranges::default()
        };
        r.validate().expect("fixed value");
        assert_eq!(Draw::from_seed(&r, 5).object_mass_kg, 1.0);
    }

    #[test]
    fn ranges_read_from_json_with_defaults_and_reject_unknown_keys() {
        let r: Ranges = serde_json::from_str(r#"{"ft_bias_force_max_n": 0}"#).expect("json");
        assert_eq!(r.ft_bias_force_max_n, 0.0);
        assert_eq!(r.object_mass_kg, Ranges::default().object_mass_kg);
        assert!(serde_json::from_str::<Ranges>(r#"{"mass": 1}"#).is_err());
    }
}
