//! The sensor model: what a controller sees of the plant (`docs/system.md#sensors`).
//!
//! * Joint encoders: `q` with white Gaussian noise, `q̇` with its own (default zero) noise.
//! * Vision: poses `(x, y, θ)` of both end-effectors and the tool tip and their twists, with
//!   white Gaussian noise, a latency of a whole number of control periods, and dropout windows
//!   during which no new frame arrives and the last frame is held.
//! * Wrist F/T sensors: the wrench each end-effector exerts on the object (world axes, at the
//!   grasp point) plus a constant bias and white Gaussian noise. No latency.
//!
//! Noise is seeded and deterministic: the same [`SensorConfig`] and sequence of states give
//! bit-identical readings. The generator is the crate's own xoshiro256++ (`src/rng.rs`) seeded through
//! SplitMix64, with Box–Muller normals.
//!
//! [`Sensors::read`] is meant to be called exactly once per control period: latency is counted
//! in calls.

use std::collections::VecDeque;

use ahpf_core::Measurement;
use nalgebra::{Vector3, Vector6};

use crate::plant::{PlantState, SimError};
use crate::rng::Rng;

/// Sensor noise, bias, latency and dropouts. [`Default`] is exact: zero noise and bias, no
/// latency, no dropouts.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SensorConfig {
    /// Standard deviation of the vision position noise (x, y of EE1, EE2 and the tip), m.
    pub vision_pos_noise_m: f64,
    /// Standard deviation of the vision angle noise (θ of EE1, EE2 and the tip), rad.
    pub vision_angle_noise_rad: f64,
    /// Standard deviation of the vision velocity noise, m/s on linear and rad/s on angular
    /// components.
    pub vision_vel_noise: f64,
    /// Standard deviation of the F/T force noise (f_x, f_y), N.
    pub ft_force_noise_n: f64,
    /// Standard deviation of the F/T torque noise (τ_z), N·m.
    pub ft_torque_noise_nm: f64,
    /// Constant F/T bias added to each wrist wrench `(N, N, N·m)`, arm 1 then arm 2.
    pub ft_bias: [[f64; 3]; 2],
    /// Vision latency in control periods: a frame delivered at read `k` shows the state passed
    /// to read `k − N` (the first state while fewer than `N` reads have happened).
    pub vision_latency_steps: usize,
    /// Half-open time windows `[t0, t1)` (s) with no new vision frame: the last frame is held
    /// and [`Measurement::vision_fresh`] is false.
    pub vision_dropouts: Vec<(f64, f64)>,
    /// Standard deviation of the joint encoder angle noise, rad.
    pub encoder_noise_rad: f64,
    /// Standard deviation of the joint rate noise, rad/s (default 0: rates exact).
    pub encoder_rate_noise_rad_s: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            vision_pos_noise_m: 0.0,
            vision_angle_noise_rad: 0.0,
            vision_vel_noise: 0.0,
            ft_force_noise_n: 0.0,
            ft_torque_noise_nm: 0.0,
            ft_bias: [[0.0; 3]; 2],
            vision_latency_steps: 0,
            vision_dropouts: Vec::new(),
            encoder_noise_rad: 0.0,
            encoder_rate_noise_rad_s: 0.0,
            seed: 0,
        }
    }
}

impl SensorConfig {
    /// The standard sensor noise of the docs (`docs/simulator.md#sensors`): vision 0.1 mm / 1 mrad on poses and 0.5 mm/s
    /// (0.5 mrad/s) on twists, wrist F/T 0.5 N / 0.05 N·m, all white; encoders exact; no bias,
    /// latency or dropout.
    pub fn readme_noise(seed: u64) -> Self {
        SensorConfig {
            vision_pos_noise_m: 1e-4,
            vision_angle_noise_rad: 1e-3,
            vision_vel_noise: 5e-4,
            ft_force_noise_n: 0.5,
            ft_torque_noise_nm: 0.05,
            seed,
            ..SensorConfig::default()
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        let stds = [
            ("vision_pos_noise_m", self.vision_pos_noise_m),
            ("vision_angle_noise_rad", self.vision_angle_noise_rad),
            ("vision_vel_noise", self.vision_vel_noise),
            ("ft_force_noise_n", self.ft_force_noise_n),
            ("ft_torque_noise_nm", self.ft_torque_noise_nm),
            ("encoder_noise_rad", self.encoder_noise_rad),
            ("encoder_rate_noise_rad_s", self.encoder_rate_noise_rad_s),
        ];
        for (name, v) in stds {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::InvalidConfig(format!(
                    "sensor {name} must be finite and >= 0, got {v}"
                )));
            }
        }
        if self.ft_bias.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SimError::InvalidConfig(
                "sensor ft_bias must be finite".into(),
            ));
        }
        for &(t0, t1) in &self.vision_dropouts {
            if t0.is_nan() || t1.is_nan() {
                return Err(SimError::InvalidConfig(
                    "vision dropout window is NaN".into(),
                ));
            }
        }
        Ok(())
    }
}

/// One vision frame: poses and twists of EE1, EE2, tip.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Frame {
    x_e: [[f64; 3]; 2],
    xd_e: [[f64; 3]; 2],
    x_t: [f64; 3],
    xd_t: [f64; 3],
}

impl Frame {
    fn of(s: &PlantState) -> Frame {
        Frame {
            x_e: s.x_e,
            xd_e: s.xd_e,
            x_t: s.x_t,
            xd_t: s.xd_t,
        }
    }
}

/// The stateful sensor suite (generator, latency buffer, held frame).
#[derive(Clone, Debug)]
pub struct Sensors {
    cfg: SensorConfig,
    rng: Rng,
    /// Past vision frames, newest last, at most `latency + 1` long.
    buffer: VecDeque<Frame>,
    /// The last delivered (noisy) frame.
    held: Option<Frame>,
}

impl Sensors {
    /// Builds the sensors, rejecting negative or non-finite noise levels, non-finite biases and
    /// NaN dropout bounds (validated once here, so [`Sensors::read`] cannot fail).
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] naming the offending field.
    pub fn new(cfg: SensorConfig) -> Result<Self, SimError> {
        cfg.validate()?;
        Ok(Sensors {
            rng: Rng::new(cfg.seed),
            buffer: VecDeque::with_capacity(cfg.vision_latency_steps + 1),
            held: None,
            cfg,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    fn in_dropout(&self, t_s: f64) -> bool {
        self.cfg
            .vision_dropouts
            .iter()
            .any(|&(t0, t1)| t_s >= t0 && t_s < t1)
    }

    /// Samples every sensor at time `t_s` (s) from the true state `s`: the controller's
    /// [`Measurement`], with [`Measurement::vision_fresh`] false over a dropout. Call once per
    /// control period.
    pub fn read(&mut self, t_s: f64, s: &PlantState) -> Measurement<f64> {
        let c = &self.cfg;
        let mut q = s.q;
        let mut qd = s.qd;
        for i in 0..6 {
            q[i] = self.rng.noisy(q[i], c.encoder_noise_rad);
            qd[i] = self.rng.noisy(qd[i], c.encoder_rate_noise_rad_s);
        }
        let mut f_e = s.f_e;
        for (i, w) in f_e.iter_mut().enumerate() {
            for (k, v) in w.iter_mut().enumerate() {
                let sigma = if k < 2 {
                    c.ft_force_noise_n
                } else {
                    c.ft_torque_noise_nm
                };
                *v = self.rng.noisy(*v + c.ft_bias[i][k], sigma);
            }
        }

        // Vision: push the current true frame, deliver the one `latency` reads old.
        self.buffer.push_back(Frame::of(s));
        while self.buffer.len() > c.vision_latency_steps + 1 {
            self.buffer.pop_front();
        }
        let dropout = self.in_dropout(t_s);
        let (frame, fresh) = match (dropout, self.held) {
            (true, Some(h)) => (h, false),
            _ => {
                // No frame was ever delivered (dropout from the start) or a new one is due.
                let base = self.buffer.front().copied().unwrap_or_else(|| Frame::of(s));
                let f = self.noisy_frame(base);
                self.held = Some(f);
                (f, !dropout)
            }
        };
        let v3 = |a: &[f64; 3]| Vector3::from_column_slice(a);
        Measurement {
            q: Vector6::from_column_slice(&q),
            qd: Vector6::from_column_slice(&qd),
            x_e: [v3(&frame.x_e[0]), v3(&frame.x_e[1])],
            xd_e: [v3(&frame.xd_e[0]), v3(&frame.xd_e[1])],
            x_t: v3(&frame.x_t),
            xd_t: v3(&frame.xd_t),
            f_e: [v3(&f_e[0]), v3(&f_e[1])],
            vision_fresh: fresh,
        }
    }

    fn noisy_frame(&mut self, f: Frame) -> Frame {
        let (sp, sa, sv) = (
            self.cfg.vision_pos_noise_m,
            self.cfg.vision_angle_noise_rad,
            self.cfg.vision_vel_noise,
        );
        let pose = |p: [f64; 3], rng: &mut Rng| {
            [
                rng.noisy(p[0], sp),
                rng.noisy(p[1], sp),
                rng.noisy(p[2], sa),
            ]
        };
        let x_e = [pose(f.x_e[0], &mut self.rng), pose(f.x_e[1], &mut self.rng)];
        let x_t = pose(f.x_t, &mut self.rng);
        let twist = |v: [f64; 3], rng: &mut Rng| {
            [
                rng.noisy(v[0], sv),
                rng.noisy(v[1], sv),
                rng.noisy(v[2], sv),
            ]
        };
        let xd_e = [
            twist(f.xd_e[0], &mut self.rng),
            twist(f.xd_e[1], &mut self.rng),
        ];
        let xd_t = twist(f.xd_t, &mut self.rng);
        Frame {
            x_e,
            xd_e,
            x_t,
            xd_t,
        }
    }
}
