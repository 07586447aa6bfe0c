//! The options of one simulated run (`Simulation(...)`, one entry of `sweep`), and of
//! `Scenario(...)`.

use ahpf_sim::plant::PlantLayout;
use ahpf_sim::runner::Retraction;
use ahpf_sim::scenario::OffsetStart;
use ahpf_sim::sensors::{SensorConfig, Sensors};
use ahpf_sim::{RunOptions, Scenario as SimScenario, ScenarioId};
use pyo3::prelude::*;
use serde::Deserialize;

use super::bad;
use super::controller::{
    ContactMassName, ControllerSettings, GainsDict, LimitsDict, PresetName, SchemeName, SlidingName,
};
use super::values::{Blend, Count, Finite, NameOr, PerArm3, Real, SecondsOrFalse, Seed, Vector};
use crate::errors;
use crate::run::RunSpec;

/// The longest run accepted, s (the simulator's cap).
pub const MAX_DURATION_S: f64 = 3600.0;

/// `"S1"`, `"S2"` or `"S3"` (case-insensitive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScenarioName(pub ScenarioId);

impl<'de> Deserialize<'de> for ScenarioName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        ScenarioId::parse(&s)
            .map(ScenarioName)
            .ok_or_else(|| serde::de::Error::unknown_variant(&s, &["S1", "S2", "S3"]))
    }
}

/// `"impulse"` (layout A, the default: every joint an impulse joint) or `"multibody"` (layout
/// C), case-insensitive (`docs/performance.md` compares them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayoutName(pub PlantLayout);

impl<'de> Deserialize<'de> for LayoutName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        PlantLayout::from_name(&s)
            .map(LayoutName)
            .ok_or_else(|| serde::de::Error::unknown_variant(&s, &["multibody", "impulse"]))
    }
}

/// Changes to one of the paper's scenarios.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSettings {
    /// Which scenario (default `S1`).
    pub id: Option<ScenarioName>,
    /// Start offsets blended in over this many s (default 1 s, `True`), or `False` for the
    /// raw step at t = 0.
    pub blend: Option<Blend>,
    /// Run length, s, in (0, 3600] (default: the scenario's, 10 s).
    pub duration_s: Option<Real>,
    /// Hold the desired heading constant after this time, s.
    pub hold_heading_after_s: Option<Finite>,
    /// Desired squeeze force λ_Id, N (default: the scenario's, 15 N).
    pub lambda_id: Option<Finite>,
    /// Desired contact force λ_td, N (default: the scenario's).
    pub lambda_td: Option<Finite>,
}

impl ScenarioSettings {
    /// The scenario, checked.
    pub fn build(&self) -> PyResult<SimScenario> {
        let id = self.id.map_or(ScenarioId::S1, |s| s.0);
        let mut sc = SimScenario::paper(id);
        sc.offset_start = match self.blend {
            None | Some(Blend::Default) => OffsetStart::Blend(1.0),
            Some(Blend::Step) => OffsetStart::Step,
            Some(Blend::Seconds(s)) if s.is_finite() && s > 0.0 => OffsetStart::Blend(s),
            Some(Blend::Seconds(s)) => {
                return Err(bad(
                    "blend",
                    format!(
                        "a blend length must be finite and > 0 s, got {s} (use blend=False for \
                         the raw step)"
                    ),
                ));
            }
        };
        if let Some(Real(v)) = self.duration_s {
            if !(v.is_finite() && v > 0.0 && v <= MAX_DURATION_S) {
                return Err(bad(
                    "duration_s",
                    format!("{v} s is out of range (0 to {MAX_DURATION_S} s)"),
                ));
            }
            sc.duration_s = v;
        }
        if let Some(Finite(h)) = self.hold_heading_after_s {
            sc.hold_heading_after_s = Some(h);
        }
        if let Some(Finite(l)) = self.lambda_id {
            sc.lambda_id_n = l;
        }
        if let Some(Finite(l)) = self.lambda_td {
            sc.lambda_td_n = l;
        }
        Ok(sc)
    }
}

/// Sensor noise and faults (`ahpf_sim::sensors::SensorConfig`, same names and units;
/// default: exact sensors).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSettings {
    /// Vision position noise σ, m (typical 1e-4).
    pub vision_pos_noise_m: Option<Real>,
    /// Vision angle noise σ, rad.
    pub vision_angle_noise_rad: Option<Real>,
    /// Vision velocity noise σ (m/s, rad/s).
    pub vision_vel_noise: Option<Real>,
    /// F/T force noise σ, N (typical 0.2).
    pub ft_force_noise_n: Option<Real>,
    /// F/T torque noise σ, N·m.
    pub ft_torque_noise_nm: Option<Real>,
    /// F/T bias per arm (2, 3), (N, N, N·m).
    pub ft_bias: Option<PerArm3>,
    /// Vision latency, control periods.
    pub vision_latency_steps: Option<Count>,
    /// Vision dropout windows `(t0, t1)`, s.
    pub vision_dropouts: Option<Vec<Vector<2>>>,
    /// Encoder angle noise σ, rad (typical 1e-5).
    pub encoder_noise_rad: Option<Real>,
    /// Encoder rate noise σ, rad/s.
    pub encoder_rate_noise_rad_s: Option<Real>,
    /// Seed of the noise generator.
    pub seed: Option<Seed>,
}

impl NoiseSettings {
    /// The sensor configuration, validated by `Sensors::new`.
    pub fn build(&self) -> PyResult<SensorConfig> {
        let mut c = SensorConfig::default();
        for (slot, v) in [
            (&mut c.vision_pos_noise_m, self.vision_pos_noise_m),
            (&mut c.vision_angle_noise_rad, self.vision_angle_noise_rad),
            (&mut c.vision_vel_noise, self.vision_vel_noise),
            (&mut c.ft_force_noise_n, self.ft_force_noise_n),
            (&mut c.ft_torque_noise_nm, self.ft_torque_noise_nm),
            (&mut c.encoder_noise_rad, self.encoder_noise_rad),
            (
                &mut c.encoder_rate_noise_rad_s,
                self.encoder_rate_noise_rad_s,
            ),
        ] {
            if let Some(Real(x)) = v {
                *slot = x;
            }
        }
        if let Some(PerArm3(b)) = self.ft_bias {
            c.ft_bias = b;
        }
        if let Some(Count(n)) = self.vision_latency_steps {
            c.vision_latency_steps =
                usize::try_from(n).map_err(|_| bad("noise.vision_latency_steps", "too large"))?;
        }
        if let Some(w) = &self.vision_dropouts {
            c.vision_dropouts = w.iter().map(|Vector([a, b])| (*a, *b)).collect();
        }
        if let Some(Seed(s)) = self.seed {
            c.seed = s;
        }
        Sensors::new(c.clone()).map_err(|e| bad("noise", e))?;
        Ok(c)
    }
}

/// Changes to the simulated plant (`ahpf_sim::plant::SystemParams`, same names and units).
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSettings {
    /// Object mass, kg, > 0 (paper 1.0).
    pub object_mass_kg: Option<Finite>,
    /// Object inertia about its COM, kg·m², > 0 (paper 0.02).
    pub object_inertia_kgm2: Option<Finite>,
    /// Link masses of each arm, kg, > 0 (paper 2.0, 1.5, 1.0).
    pub link_masses_kg: Option<Vector<3>>,
    /// Link inertias of each arm, kg·m², > 0.
    pub link_inertias_kgm2: Option<Vector<3>>,
    /// Link COM distances from each joint, m.
    pub link_com_m: Option<Vector<3>>,
    /// Penalty contact stiffness K_t, N/m, ≥ 0 (default 30 000).
    pub contact_stiffness_n_per_m: Option<Finite>,
    /// Gravity, m/s², ≥ 0 (default 9.81).
    pub gravity_mps2: Option<Finite>,
}

fn finite_all(name: &str, a: [f64; 3], positive: bool) -> PyResult<[f64; 3]> {
    for x in a {
        if !x.is_finite() {
            return Err(bad(name, format!("must be finite, got {x}")));
        }
        if positive && x <= 0.0 {
            return Err(bad(name, format!("must be > 0, got {x}")));
        }
    }
    Ok(a)
}

impl PlantSettings {
    fn apply(&self, opts: &mut RunOptions) -> PyResult<()> {
        let p = &mut opts.plant.params;
        let check = |name: &str, v: Finite, positive: bool| -> PyResult<f64> {
            match (positive, v.0) {
                (true, x) if x <= 0.0 => Err(bad(name, format!("must be > 0, got {x}"))),
                (false, x) if x < 0.0 => Err(bad(name, format!("must be >= 0, got {x}"))),
                (_, x) => Ok(x),
            }
        };
        if let Some(v) = self.object_mass_kg {
            p.object_mass_kg = check("plant.object_mass_kg", v, true)?;
        }
        if let Some(v) = self.object_inertia_kgm2 {
            p.object_inertia_kgm2 = check("plant.object_inertia_kgm2", v, true)?;
        }
        if let Some(v) = self.contact_stiffness_n_per_m {
            p.contact_stiffness_n_per_m = check("plant.contact_stiffness_n_per_m", v, false)?;
        }
        if let Some(v) = self.gravity_mps2 {
            p.gravity_mps2 = check("plant.gravity_mps2", v, false)?;
        }
        if let Some(Vector(a)) = self.link_masses_kg {
            p.link_masses_kg = finite_all("plant.link_masses_kg", a, true)?;
        }
        if let Some(Vector(a)) = self.link_inertias_kgm2 {
            p.link_inertias_kgm2 = finite_all("plant.link_inertias_kgm2", a, true)?;
        }
        if let Some(Vector(a)) = self.link_com_m {
            p.link_com_m = finite_all("plant.link_com_m", a, false)?;
        }
        Ok(())
    }
}

/// Everything a run takes: the keyword arguments of `Simulation(...)` (with `scenario` and
/// `controller`), one dict of `sweep`.
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// `"S1"` (default), `"S2"` or `"S3"`.
    pub scenario: Option<ScenarioName>,
    /// `"ahpf"` (default) or `"chpf"`.
    pub controller: Option<SchemeName>,
    /// See [`ControllerSettings::gains`].
    pub gains: Option<NameOr<PresetName, GainsDict>>,
    /// See [`ControllerSettings::sliding`].
    pub sliding: Option<SlidingName>,
    /// See [`ControllerSettings::contact_mass`].
    pub contact_mass: Option<ContactMassName>,
    /// See [`ControllerSettings::limits`].
    pub limits: Option<LimitsDict>,
    /// See [`ControllerSettings::vision_filter`].
    pub vision_filter: Option<SecondsOrFalse>,
    /// Physics substeps per control period, 1 to 1000 (default: the layout's, 1 in layout A,
    /// 2 in layout C).
    pub substeps: Option<Count>,
    /// Rapier solver iterations per substep, 1 to 100 (default: the layout's, 24 in layout A,
    /// 8 in layout C).
    pub solver_iterations: Option<Count>,
    /// The plant's joint layout (default `"impulse"`, layout A), at its own default resolution
    /// unless `substeps` or `solver_iterations` say otherwise.
    pub layout: Option<LayoutName>,
    /// Control period, s, in (0, 0.1] (default 0.001).
    pub dt_s: Option<Real>,
    /// See [`ScenarioSettings::blend`].
    pub blend: Option<Blend>,
    /// See [`ScenarioSettings::duration_s`].
    pub duration_s: Option<Real>,
    /// See [`ScenarioSettings::hold_heading_after_s`].
    pub hold_heading_after_s: Option<Finite>,
    /// See [`ScenarioSettings::lambda_id`].
    pub lambda_id: Option<Finite>,
    /// See [`ScenarioSettings::lambda_td`].
    pub lambda_td: Option<Finite>,
    /// Sensor noise.
    pub noise: Option<NoiseSettings>,
    /// Plant changes.
    pub plant: Option<PlantSettings>,
    /// Tip retraction `(t0 s, t1 s, distance m)`.
    pub retraction: Option<Vector<3>>,
    /// Write the run's MCAP trace to this path.
    pub mcap: Option<String>,
}

fn count_in(name: &str, v: Count, lo: u64, hi: u64) -> PyResult<usize> {
    if (lo..=hi).contains(&v.0) {
        usize::try_from(v.0).map_err(|_| bad(name, "too large"))
    } else {
        Err(bad(name, format!("{} is out of range ({lo} to {hi})", v.0)))
    }
}

impl RunSettings {
    /// The resolved run.
    pub fn spec(self) -> PyResult<RunSpec> {
        let id = self.scenario.map_or(ScenarioId::S1, |s| s.0);
        let scheme = self.controller.unwrap_or(SchemeName::Ahpf);
        let cfg = ControllerSettings {
            scheme: Some(scheme),
            gains: self.gains,
            sliding: self.sliding,
            contact_mass: self.contact_mass,
            limits: self.limits,
            vision_filter: self.vision_filter,
        }
        .build()?;
        let gains_name = cfg.gains_name();
        let mut opts = RunOptions::new(id, scheme.kind()).map_err(|e| errors::run_error(&e))?;
        opts.config = cfg.config;
        opts.scenario = ScenarioSettings {
            id: Some(ScenarioName(id)),
            blend: self.blend,
            duration_s: self.duration_s,
            hold_heading_after_s: self.hold_heading_after_s,
            lambda_id: self.lambda_id,
            lambda_td: self.lambda_td,
        }
        .build()?;
        if let Some(LayoutName(layout)) = self.layout {
            // At its own default resolution; `substeps` and `solver_iterations` override it.
            opts.plant.set_layout(layout);
        }
        if let Some(n) = self.substeps {
            opts.plant.substeps = count_in("substeps", n, 1, 1000)?;
        }
        if let Some(n) = self.solver_iterations {
            opts.plant.solver_iterations = count_in("solver_iterations", n, 1, 100)?;
        }
        if let Some(Real(dt)) = self.dt_s {
            if !(dt.is_finite() && dt > 0.0 && dt <= 0.1) {
                return Err(bad("dt_s", format!("{dt} s is out of range (0 to 0.1 s)")));
            }
            opts.plant.dt_s = dt;
        }
        if let Some(n) = &self.noise {
            opts.sensors = n.build()?;
        }
        if let Some(p) = &self.plant {
            p.apply(&mut opts)?;
        }
        if let Some(Vector(r)) = self.retraction {
            if let Some(x) = r.iter().find(|x| !x.is_finite()) {
                return Err(bad("retraction", format!("must be finite, got {x}")));
            }
            let [t0_s, t1_s, distance_m] = r;
            opts.retraction = Some(Retraction {
                t0_s,
                t1_s,
                distance_m,
            });
        }
        Ok(RunSpec {
            opts,
            gains_name,
            overrides: cfg.overrides,
            mcap: self.mcap.map(Into::into),
        })
    }
}
