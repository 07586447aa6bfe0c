//! The wrist-wrench RLS with F/T biases as unknowns, directional forgetting and a reported
//! uncertainty (`estimators::rls` module doc, `RLS.md`).
//!
//! Synthetic data come from `common`: `docs/system.md`'s rigid object moved along sums of
//! sines and the wrist wrenches that realise that motion exactly, to which this file adds
//! constant biases (world- or wrist-fixed) and, where said, white Gaussian noise at the
//! README's levels (vision 0.1 mm / 1 mrad / 0.5 mm/s and 0.5 mrad/s, F/T 0.5 N / 0.05 N·m,
//! the grasp positions with the vision position noise).

#[macro_use]
mod common;

use std::f64::consts::PI;

use ahpf_core::ConfigError;
use ahpf_core::config::paper_system;
use ahpf_core::estimators::rls::{BiasFrame, RlsSample};
use ahpf_core::estimators::{InertialEstimate, RlsConfig, RlsEstimator};
use common::*;
use nalgebra::{RealField, Vector2, Vector3};

/// White-noise standard deviations of the synthetic sensors.
#[derive(Clone, Copy, Debug)]
struct Noise {
    pos_m: f64,
    ang_rad: f64,
    vel: f64,
    /// Angular-rate noise, rad/s (the simulator uses `vel` for it too).
    rate: f64,
    ft_n: f64,
    ft_nm: f64,
}

impl Noise {
    fn none() -> Self {
        Self {
            pos_m: 0.0,
            ang_rad: 0.0,
            vel: 0.0,
            rate: 0.0,
            ft_n: 0.0,
            ft_nm: 0.0,
        }
    }

    /// The README's levels.
    fn readme() -> Self {
        Self {
            pos_m: 1e-4,
            ang_rad: 1e-3,
            vel: 5e-4,
            rate: 5e-4,
            ft_n: 0.5,
            ft_nm: 0.05,
        }
    }
}

/// Standard normals (Box–Muller over `common::Rng`).
struct Gauss(Rng);

impl Gauss {
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.0.uniform(0.0, 1.0); // (0, 1]
        let u2 = self.0.uniform(0.0, 1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// S1's free-space motion (eq. 72: a 0.1 m circle at 0.4 Hz, heading −t/60), with the
/// heading as a slow sine that matches −t/60 to within 0.02 rad over 10 s.
fn s1_like() -> Motion {
    let w = 0.8 * PI;
    let wt = 2.0 * PI / 80.0;
    Motion {
        x: Sines {
            offset: 0.0,
            terms: [(0.1, w, 0.0), (0.0, 1.0, 0.0)],
        },
        y: Sines {
            offset: Y0 - 0.1,
            terms: [(0.1, w, PI / 2.0), (0.0, 1.0, 0.0)],
        },
        th: Sines {
            offset: 0.0,
            terms: [(-1.0 / (60.0 * wt), wt, 0.0), (0.0, 1.0, 0.0)],
        },
    }
}

/// The paper-like motion without any rotation: pure translation.
fn translation_only() -> Motion {
    let mut m = Motion::paper_like();
    m.th.terms = [(0.0, 1.0, 0.0); 2];
    m
}

/// S2's ceiling normal, where the contact-force bound is evaluated.
fn s2_n() -> Vector2<f64> {
    -Vector2::new(0.5, 1.0) / 1.25f64.sqrt()
}

/// What one run produced, in f64.
#[derive(Clone, Copy, Debug)]
struct Outcome {
    theta: [f64; 10],
    mass: f64,
    com: Vector2<f64>,
    inertia: f64,
    sd_mass: f64,
    sd_com: Vector2<f64>,
    sd_inertia: f64,
    sd_theta: [f64; 10],
    /// 1σ of the bias-corrected contact force at S2's normal, N.
    sd_contact: f64,
    /// `bias_wrenches()` at the end (world axes).
    bias_world: [Vector3<f64>; 2],
    /// Largest `P_ii / P₀_ii` and trace seen over the run.
    max_var_ratio: f64,
    max_trace: f64,
    prior_trace: f64,
    /// The object angle at the end, rad.
    heading: f64,
}

fn prior_var(cfg: &RlsConfig<f64>) -> [f64; 10] {
    let (p, f, t) = (
        cfg.initial_covariance,
        cfg.bias_force_prior_n.powi(2),
        cfg.bias_torque_prior_nm.powi(2),
    );
    [p, p, p, p, f, f, t, f, f, t]
}

/// Runs the RLS at 1 kHz for `secs` on the motion, free space, with constant biases `bias`
/// (each wrist `(b_x, b_y, τ)`; in world axes for `World`, object axes for `Wrist`) and noise.
fn run<T: RealField + Copy + Into<f64>>(
    motion: &Motion,
    secs: f64,
    bias: [[f64; 3]; 2],
    noise: Noise,
    seed: u64,
    cfg64: &RlsConfig<f64>,
) -> Outcome {
    let body = Body::paper();
    let cfg = RlsConfig::<T> {
        forgetting: t(cfg64.forgetting),
        filter_tau_s: t(cfg64.filter_tau_s),
        initial_covariance: t(cfg64.initial_covariance),
        max_covariance_trace: t(cfg64.max_covariance_trace),
        settle_s: t(cfg64.settle_s),
        bias_frame: cfg64.bias_frame,
        bias_force_prior_n: t(cfg64.bias_force_prior_n),
        bias_torque_prior_nm: t(cfg64.bias_torque_prior_nm),
        force_noise_n: t(cfg64.force_noise_n),
        moment_noise_nm: t(cfg64.moment_noise_nm),
        excitation_min: t(cfg64.excitation_min),
        scale_block_s: t(cfg64.scale_block_s),
        decorrelate_moment: cfg64.decorrelate_moment,
        wrench_delay_s: t(cfg64.wrench_delay_s),
        excitation_snr: cfg64.excitation_snr.map(t),
        vision_velocity_noise: t(cfg64.vision_velocity_noise),
        torque_noise_nm: t(cfg64.torque_noise_nm),
        free_space_clearance_m: cfg64.free_space_clearance_m.map(t),
        tare: None,
    };
    assert_eq!(cfg.validate(), Ok(()));
    let p0 = prior_var(cfg64);
    let mut rls = RlsEstimator::new(
        &cfg,
        &InertialEstimate {
            mass_kg: t(0.8),
            tip_to_com_obj: v2(paper_system::TIP_TO_CENTROID_M),
            inertia_kgm2: t(0.016),
        },
    );
    let mut g = Gauss(Rng(seed));
    let dt = 1e-3;
    let steps = (secs / dt).round() as usize;
    let (mut max_var_ratio, mut max_trace) = (0.0f64, 0.0f64);
    let mut heading = 0.0;
    for k in 0..=steps {
        let s = snapshot(&body, motion, k as f64 * dt);
        let f = wrist_wrenches(&body, &s, &Vector2::zeros(), 20.0);
        let rb = match cfg64.bias_frame {
            BiasFrame::World => rot(0.0),
            BiasFrame::Wrist => rot(s.tip[0].z),
        };
        let mut f_e = [Vector3::zeros(); 2];
        for i in 0..2 {
            let bf = rb * Vector2::new(bias[i][0], bias[i][1]);
            f_e[i] = f[i]
                + Vector3::new(bf.x, bf.y, bias[i][2])
                + Vector3::new(
                    noise.ft_n * g.normal(),
                    noise.ft_n * g.normal(),
                    noise.ft_nm * g.normal(),
                );
        }
        let pose = s.tip[0]
            + Vector3::new(
                noise.pos_m * g.normal(),
                noise.pos_m * g.normal(),
                noise.ang_rad * g.normal(),
            );
        let twist = s.tip[1]
            + Vector3::new(
                noise.vel * g.normal(),
                noise.vel * g.normal(),
                noise.rate * g.normal(),
            );
        let grasp = |i: usize, g: &mut Gauss| {
            v2::<T>([
                s.grasp[i].x + noise.pos_m * g.normal(),
                s.grasp[i].y + noise.pos_m * g.normal(),
            ])
        };
        let p_e = [grasp(0, &mut g), grasp(1, &mut g)];
        let sample = RlsSample {
            x_t: from64(&Vector3::new(pose.x, pose.y, wrap(pose.z))),
            xd_t: from64(&twist),
            p_e,
            f_e: [from64(&f_e[0]), from64(&f_e[1])],
            normal: None,
        };
        rls = rls.updated(&cfg, &sample, t(GRAVITY), t(dt));
        let cov = to64(&rls.covariance());
        for (i, p) in p0.iter().enumerate() {
            max_var_ratio = max_var_ratio.max(cov[(i, i)] / p);
        }
        max_trace = max_trace.max(cov.trace());
        heading = s.tip[0].z;
    }
    let e = rls.estimate();
    let sd = rls.std_devs();
    let th = to64(rls.theta());
    let sdt = to64(&sd.theta);
    let bw = rls.bias_wrenches();
    Outcome {
        theta: core::array::from_fn(|i| th[i]),
        mass: e.mass_kg.into(),
        com: to64(&e.tip_to_com_obj),
        inertia: e.inertia_kgm2.into(),
        sd_mass: sd.mass_kg.into(),
        sd_com: to64(&sd.tip_to_com_obj_m),
        sd_inertia: sd.inertia_kgm2.into(),
        sd_theta: core::array::from_fn(|i| sdt[i]),
        sd_contact: rls
            .contact_force_std(&v2([s2_n().x, s2_n().y]), t(GRAVITY))
            .into(),
        bias_world: [to64(&bw[0]), to64(&bw[1])],
        max_var_ratio,
        max_trace,
        prior_trace: p0.iter().sum(),
        heading,
    }
}

/// The error of the bias-corrected contact-force estimate at S2's normal caused by the
/// estimates alone: `λ̂ − λ = −n·(−(B̂ − B) + (m̂ − m) g⃗)` (world force-bias sums).
fn contact_error(o: &Outcome, bias_world: [Vector2<f64>; 2]) -> f64 {
    let n = s2_n();
    let b_hat = o.bias_world[0].xy() + o.bias_world[1].xy();
    let b = bias_world[0] + bias_world[1];
    let g_vec = Vector2::new(0.0, -GRAVITY);
    -n.dot(&(-(b_hat - b) + g_vec * (o.mass - Body::paper().mass)))
}

const BIAS: [[f64; 3]; 2] = [[1.5, -2.0, 0.2], [-1.0, 1.2, -0.15]];

fn world_cfg() -> RlsConfig<f64> {
    RlsConfig::untared()
}

fn wrist_cfg() -> RlsConfig<f64> {
    RlsConfig {
        bias_frame: BiasFrame::Wrist,
        ..RlsConfig::untared()
    }
}

/// Exact wrenches with world-fixed biases on both wrists, 8 s of the rotating, accelerating
/// motion: mass, COM, inertia, both wrists' force biases and the torque-bias sum are
/// recovered; the torque-bias difference, which no data can see, stays at its prior (zero):
/// each wrist reports half the sum.
fn check_world_exact<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let o = run::<T>(
        &Motion::paper_like(),
        8.0,
        BIAS,
        Noise::none(),
        1,
        &world_cfg(),
    );
    let body = Body::paper();
    let m_err = (o.mass - body.mass).abs() / body.mass;
    let c_err = (o.com - body.tip_to_com).norm();
    let i_err = (o.inertia - body.inertia).abs() / body.inertia;
    let mut b_err = 0.0f64;
    for (est, b) in o.bias_world.iter().zip(BIAS.iter()) {
        b_err = b_err.max((est.x - b[0]).abs()).max((est.y - b[1]).abs());
    }
    let tau_sum = BIAS[0][2] + BIAS[1][2];
    let t_err = (o.bias_world[0].z + o.bias_world[1].z - tau_sum).abs();
    let t_split = (o.bias_world[0].z - o.bias_world[1].z).abs();
    eprintln!(
        "{name}: mass {m_err:.2e}, COM {c_err:.2e} m, inertia {i_err:.2e}, force biases {b_err:.2e} N, \
         torque sum {t_err:.2e} N·m, torque split {t_split:.2e} N·m"
    );
    assert!(m_err < tol && i_err < 10.0 * tol, "{name}: {o:?}");
    assert!(
        c_err < tol * 0.1 && b_err < tol * 30.0 && t_err < tol * 10.0,
        "{name}: {o:?}"
    );
    assert!(
        t_split < 10.0 * tol,
        "the unobservable torque split moved: {t_split}"
    );
}
both!(
    rls_recovers_world_biases_mass_com_inertia_from_exact_wrenches,
    check_world_exact,
    1e-4,
    1e-3
);

/// Exact wrenches with wrist-fixed biases (turning with the object): mass, COM, inertia, the
/// force-bias sum `B` (object axes) and the constant bias moment
/// `τ_b1 + τ_b2 + Σ u_i × b_i` are recovered (the split between wrists is not identifiable).
fn check_wrist_exact<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let o = run::<T>(
        &Motion::paper_like(),
        8.0,
        BIAS,
        Noise::none(),
        1,
        &wrist_cfg(),
    );
    let body = Body::paper();
    let m_err = (o.mass - body.mass).abs() / body.mass;
    let c_err = (o.com - body.tip_to_com).norm();
    let i_err = (o.inertia - body.inertia).abs() / body.inertia;
    let th = o.theta;
    let b_sum = Vector2::new(th[4] + th[7], th[5] + th[8]);
    let b_true = Vector2::new(BIAS[0][0] + BIAS[1][0], BIAS[0][1] + BIAS[1][1]);
    let moment = |b: [[f64; 3]; 2]| {
        b[0][2]
            + b[1][2]
            + cross(&body.tip_to_grasp[0], &Vector2::new(b[0][0], b[0][1]))
            + cross(&body.tip_to_grasp[1], &Vector2::new(b[1][0], b[1][1]))
    };
    let est = [[th[4], th[5], th[6]], [th[7], th[8], th[9]]];
    let b_err = (b_sum - b_true).amax();
    let c0_err = (moment(est) - moment(BIAS)).abs();
    // bias_wrenches() turns the object-axes bias to world axes at the last heading.
    let w = rot(o.heading) * Vector2::new(th[4], th[5]);
    let frame_err = (o.bias_world[0].xy() - w).amax();
    eprintln!(
        "{name}: mass {m_err:.2e}, COM {c_err:.2e} m, inertia {i_err:.2e}, force-bias sum {b_err:.2e} N, \
         bias moment {c0_err:.2e} N·m"
    );
    assert!(m_err < tol && i_err < 10.0 * tol, "{name}: {o:?}");
    assert!(
        c_err < tol * 0.1 && b_err < tol * 10.0 && c0_err < tol,
        "{name}: {o:?}"
    );
    assert!(
        frame_err < 1e-5,
        "bias_wrenches not in world axes: {frame_err}"
    );
}
both!(
    rls_recovers_wrist_bias_sum_mass_com_inertia_from_exact_wrenches,
    check_wrist_exact,
    1e-4,
    1e-3
);

/// Coverage over `n` seeded trials: how often the true error lies within the reported 2σ,
/// for mass, each COM component and the contact force at S2's normal; also the RMS of
/// error/σ (≈ 1 for an exact uncertainty).
fn coverage(motion: &Motion, secs: f64, n: u64, cfg: &RlsConfig<f64>) -> [(f64, f64); 5] {
    let body = Body::paper();
    let mut inside = [0usize; 5];
    let mut z2 = [0.0f64; 5];
    for seed in 0..n {
        // Biases drawn uniformly up to 2 N / 0.2 N·m per component.
        let mut r = Rng(1000 + seed);
        let bias: [[f64; 3]; 2] = core::array::from_fn(|_| {
            [
                r.uniform(-2.0, 2.0),
                r.uniform(-2.0, 2.0),
                r.uniform(-0.2, 0.2),
            ]
        });
        let o = run::<f64>(motion, secs, bias, Noise::readme(), seed, cfg);
        let bw = bias.map(|b| Vector2::new(b[0], b[1]));
        let errs = [
            (o.mass - body.mass, o.sd_mass),
            (o.com.x - body.tip_to_com.x, o.sd_com.x),
            (o.com.y - body.tip_to_com.y, o.sd_com.y),
            (contact_error(&o, bw), o.sd_contact),
            (o.inertia - body.inertia, o.sd_inertia),
        ];
        for (k, (e, sd)) in errs.iter().enumerate() {
            if e.abs() <= 2.0 * sd {
                inside[k] += 1;
            }
            z2[k] += (e / sd).powi(2);
        }
        if seed == 0 {
            eprintln!(
                "  seed 0: mass {:.4} ± {:.4} kg, COM err ({:.2}, {:.2}) ± ({:.2}, {:.2}) mm, \
                 contact-force err {:.3} ± {:.3} N",
                o.mass,
                o.sd_mass,
                errs[1].0 * 1e3,
                errs[2].0 * 1e3,
                o.sd_com.x * 1e3,
                o.sd_com.y * 1e3,
                errs[3].0,
                o.sd_contact
            );
        }
    }
    core::array::from_fn(|k| (inside[k] as f64 / n as f64, (z2[k] / n as f64).sqrt()))
}

fn report_coverage(name: &str, c: &[(f64, f64); 5]) {
    let labels = ["mass", "COM x", "COM y", "contact force", "inertia"];
    for (l, (frac, z)) in labels.iter().zip(c.iter()) {
        eprintln!(
            "{name}: {l}: inside 2σ on {:.0} %, RMS(error/σ) {z:.2}",
            frac * 100.0
        );
    }
    for (l, (frac, _)) in labels.iter().zip(c.iter()) {
        assert!(*frac >= 0.9, "{name}: {l} inside 2σ on only {frac}");
    }
}

/// With the README's noise and random biases up to 2 N / 0.2 N·m (world-fixed) on both
/// wrists, 5 s of the rotating motion, 40 seeds: the reported 2σ covers the true mass, COM
/// and contact-force errors on at least 90 % of the trials.
#[test]
fn rls_two_sigma_covers_the_true_error_under_noise_rich_motion() {
    let c = coverage(&Motion::paper_like(), 5.0, 40, &world_cfg());
    report_coverage("rich motion, world biases", &c);
}

/// The same on S1's weakly exciting motion (10 s of the 0.1 m circle, heading −t/60): the
/// estimate is far less precise there, and the reported uncertainty says so.
#[test]
fn rls_two_sigma_covers_the_true_error_under_noise_s1_motion() {
    let c = coverage(&s1_like(), 10.0, 30, &world_cfg());
    report_coverage("S1 motion, world biases", &c);
}

/// Pure translation (no rotation) with exact angular rate, noisy everything else, biases on:
/// the inertia (only seen through `α`) and the torque-bias split stay exactly where they
/// started, with their prior variance, and no variance ever exceeds its prior, even with an
/// aggressive forgetting factor (0.999).
fn check_no_drift<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let cfg = RlsConfig {
        forgetting: 0.999,
        ..RlsConfig::untared()
    };
    let noise = Noise {
        rate: 0.0,
        ang_rad: 0.0,
        ..Noise::readme()
    };
    let o = run::<T>(&translation_only(), 10.0, BIAS, noise, 7, &cfg);
    let ip0 = 0.016 + 0.8 * Vector2::from(paper_system::TIP_TO_CENTROID_M).norm_squared();
    let ip_err = (o.theta[3] - ip0).abs() / ip0;
    let split = (o.theta[6] - o.theta[9]).abs();
    let p0 = prior_var(&cfg);
    let sd_ip_ratio = o.sd_theta[3].powi(2) / p0[3];
    eprintln!(
        "{name}: I_P moved by {ip_err:.1e} (relative), torque split {split:.1e} N·m, \
         max P_ii/P0_ii {:.3}, max trace {:.2} (prior {:.2}), reported var(I_P)/prior {sd_ip_ratio:.3}",
        o.max_var_ratio, o.max_trace, o.prior_trace
    );
    assert!(
        ip_err < 1e-6 && split < tol,
        "{name}: unexcited parameters drifted"
    );
    assert!(
        o.max_var_ratio <= 1.0 + 1e-6 && o.max_trace <= o.prior_trace * (1.0 + 1e-6),
        "{name}: covariance grew beyond its prior"
    );
}
both!(
    rls_pure_translation_leaves_unexcited_parameters_and_bounds_covariance,
    check_no_drift,
    1e-9,
    1e-4
);

/// Pure translation with the full README noise (the angular rate is noisy, so `α` is pure
/// noise): the covariance stays bounded by the prior under forgetting 0.999, and the
/// inertia, which the motion does not excite, stays within its reported 2σ.
#[test]
fn rls_pure_translation_with_rate_noise_keeps_inertia_within_its_reported_uncertainty() {
    let cfg = RlsConfig {
        forgetting: 0.999,
        ..RlsConfig::untared()
    };
    let o = run::<f64>(&translation_only(), 10.0, BIAS, Noise::readme(), 7, &cfg);
    let ip_true = Body::paper().inertia + Body::paper().tip_to_com.norm_squared();
    let err = o.theta[3] - ip_true;
    eprintln!(
        "I_P error {err:.4} kg·m², reported σ {:.4}; max P_ii/P0_ii {:.3}, max trace {:.1} (prior {:.1})",
        o.sd_theta[3], o.max_var_ratio, o.max_trace, o.prior_trace
    );
    assert!(err.abs() <= 2.0 * o.sd_theta[3]);
    assert!(o.max_var_ratio <= 1.0 + 1e-6 && o.max_trace <= o.prior_trace * (1.0 + 1e-6));
}

/// Every new setting is checked by `validate` with a typed error naming it.
#[test]
fn rls_config_rejects_bad_new_settings_by_name() {
    let base = RlsConfig::<f64>::standard();
    assert_eq!(base.validate(), Ok(()));
    assert_eq!(RlsConfig::<f64>::untared().validate(), Ok(()));
    type Edit = dyn Fn(&mut RlsConfig<f64>);
    let cases: [(&Edit, ConfigError); 6] = [
        (
            &|r| r.bias_force_prior_n = 0.0,
            ConfigError::NotPositive("rls.bias_force_prior_n"),
        ),
        (
            &|r| r.bias_torque_prior_nm = f64::NAN,
            ConfigError::NotPositive("rls.bias_torque_prior_nm"),
        ),
        (
            &|r| r.force_noise_n = -1.0,
            ConfigError::NotPositive("rls.force_noise_n"),
        ),
        (
            &|r| r.moment_noise_nm = f64::INFINITY,
            ConfigError::NotPositive("rls.moment_noise_nm"),
        ),
        (
            &|r| r.excitation_min = 1.0,
            ConfigError::OutOfRange("rls.excitation_min"),
        ),
        (
            &|r| r.scale_block_s = 0.0,
            ConfigError::NotPositive("rls.scale_block_s"),
        ),
    ];
    for (f, want) in cases {
        let mut r = base;
        f(&mut r);
        assert_eq!(r.validate(), Err(want));
    }
}

/// The two tare recipes of the module doc on synthetic data with the README's noise and
/// world-fixed biases. A 2 s static hold pins the contact force (the force rows see
/// `B − m g⃗` directly) but not the mass, and the reported σ says which; a 5 s free-space
/// shake (10 mm vertical at 3 Hz, 0.2 rad of heading at 2 Hz) separates the mass and COM
/// from the biases. Every error lies within its reported 2σ.
#[test]
fn rls_tare_recipes_static_hold_pins_the_contact_force_and_a_shake_the_mass() {
    let body = Body::paper();
    let tau = 2.0 * PI;
    let shake = Motion {
        x: Sines {
            offset: 0.0,
            terms: [(0.0, 1.0, 0.0); 2],
        },
        y: Sines {
            offset: Y0,
            terms: [(0.01, tau * 3.0, 0.0), (0.0, 1.0, 0.0)],
        },
        th: Sines {
            offset: 0.0,
            terms: [(0.2, tau * 2.0, 0.0), (0.0, 1.0, 0.0)],
        },
    };
    for (name, motion, secs) in [("hold", Motion::still(), 2.0), ("shake", shake, 5.0)] {
        let o = run::<f64>(&motion, secs, BIAS, Noise::readme(), 3, &world_cfg());
        let bw = BIAS.map(|b| Vector2::new(b[0], b[1]));
        let ce = contact_error(&o, bw);
        let me = o.mass - body.mass;
        let c = o.com - body.tip_to_com;
        eprintln!(
            "tare {name} {secs} s: mass err {me:+.4} ± {:.4} kg, COM err ({:+.2}, {:+.2}) ± ({:.2}, {:.2}) mm, \
             contact-force err {ce:+.3} ± {:.3} N",
            o.sd_mass,
            c.x * 1e3,
            c.y * 1e3,
            o.sd_com.x * 1e3,
            o.sd_com.y * 1e3,
            o.sd_contact
        );
        assert!(
            ce.abs() <= 2.0 * o.sd_contact && me.abs() <= 2.0 * o.sd_mass,
            "{name}"
        );
        assert!(
            c.x.abs() <= 2.0 * o.sd_com.x && c.y.abs() <= 2.0 * o.sd_com.y,
            "{name}"
        );
        assert!(o.sd_contact < 0.1, "{name}: contact force not pinned");
        if name == "hold" {
            assert!(
                o.sd_mass > 0.1,
                "a static hold cannot know the mass: {}",
                o.sd_mass
            );
        } else {
            assert!(
                o.sd_mass < 0.02,
                "the shake did not pin the mass: {}",
                o.sd_mass
            );
        }
    }
}
