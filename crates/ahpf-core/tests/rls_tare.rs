//! On synthetic data: the tare maneuver's reference, the decorrelated (GLS) RLS
//! against an independent batch generalised-least-squares solution, and excitation gating
//! over a long static hold (`estimators::rls`, `RLS.md`).
//!
//! Synthetic data come from `common`: `docs/system.md`'s rigid object moved along sums of sines
//! and the wrist wrenches that realise that motion exactly, plus world-fixed biases and white
//! Gaussian noise at the README's levels (vision 0.1 mm / 1 mrad / 0.5 mm/s, F/T 0.5 N /
//! 0.05 N·m).

#[macro_use]
mod common;

use std::f64::consts::PI;

use ahpf_core::ConfigError;
use ahpf_core::config::paper_system;
use ahpf_core::estimators::rls::{RLS_PARAMS, RlsSample, TarePlan};
use ahpf_core::estimators::{InertialEstimate, RlsConfig, RlsEstimator};
use common::*;
use nalgebra::{Matrix3, RealField, SMatrix, SVector, Vector2, Vector3};

type Theta = SVector<f64, RLS_PARAMS>;
type Info = SMatrix<f64, RLS_PARAMS, RLS_PARAMS>;

// ---------------------------------------------------------------- the tare plan

/// The plan's rate and acceleration are the derivatives of its offset (central differences,
/// an independent computation), the offset and both derivatives vanish at both ends and
/// outside, and the offset never exceeds the amplitudes.
fn check_plan<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let plan = TarePlan::<T>::standard();
    let p64 = TarePlan::<f64>::standard();
    assert_eq!(plan.validate(), Ok(()));
    let off = |t: f64| {
        let o = plan.offset(common::t(t));
        (to64(&o.x), to64(&o.xd), to64(&o.xdd))
    };
    let h = 1e-4;
    let d = p64.duration_s;
    let mut k = 0;
    while k as f64 * 0.0137 < d {
        let t = k as f64 * 0.0137 + 1e-3;
        k += 1;
        let (x, xd, xdd) = off(t);
        let (xm, xdm, _) = off(t - h);
        let (xp, xdp, _) = off(t + h);
        let v = (xp - xm) / (2.0 * h);
        let a = (xdp - xdm) / (2.0 * h);
        let scale_v = 2.0 * PI * p64.y_hz * p64.y_m;
        let scale_a = scale_v * 2.0 * PI * p64.y_hz;
        assert!(
            (v - xd).amax() <= tol * scale_v,
            "{name} t={t}: rate {xd:?} vs {v:?}"
        );
        assert!(
            (a - xdd).amax() <= tol * scale_a,
            "{name} t={t}: acceleration {xdd:?} vs {a:?}"
        );
        assert!(
            x.x.abs() <= p64.x_m * (1.0 + 1e-6)
                && x.y.abs() <= p64.y_m * (1.0 + 1e-6)
                && x.z.abs() <= p64.heading_rad * (1.0 + 1e-6),
            "{name} t={t}: {x:?}"
        );
    }
    for t in [-1.0, 0.0, d, d + 0.5] {
        let (x, xd, xdd) = off(t);
        assert!(
            x.amax() + xd.amax() + xdd.amax() == 0.0,
            "{name}: not at rest at t = {t}"
        );
    }
    // Just inside the ends everything is already tiny (quintic envelope: x ~ u³, ẍ ~ u).
    for t in [1e-4, d - 1e-4] {
        let (x, xd, xdd) = off(t);
        assert!(
            x.amax() < 1e-9 && xd.amax() < 1e-5 && xdd.amax() < 0.05,
            "{name}: jump at t = {t}"
        );
    }
}
both!(
    tare_plan_derivatives_and_rest_at_both_ends,
    check_plan,
    1e-5,
    2e-2
);

/// Each tare setting is checked by `validate` (also through `RlsConfig::validate`) with a
/// typed error naming it.
#[test]
fn tare_plan_rejects_bad_settings_by_name() {
    let base = TarePlan::<f64>::standard();
    let cases: [(TarePlan<f64>, ConfigError); 6] = [
        (
            TarePlan {
                duration_s: 0.0,
                ..base
            },
            ConfigError::NotPositive("rls.tare.duration_s"),
        ),
        (
            TarePlan {
                ramp_s: base.duration_s,
                ..base
            },
            ConfigError::OutOfRange("rls.tare.ramp_s"),
        ),
        (
            TarePlan { x_m: -1e-3, ..base },
            ConfigError::OutOfRange("rls.tare.x_m"),
        ),
        (
            TarePlan {
                heading_rad: f64::NAN,
                ..base
            },
            ConfigError::OutOfRange("rls.tare.heading_rad"),
        ),
        (
            TarePlan { y_hz: 0.0, ..base },
            ConfigError::NotPositive("rls.tare.y_hz"),
        ),
        (
            TarePlan {
                heading_hz: f64::INFINITY,
                ..base
            },
            ConfigError::NotPositive("rls.tare.heading_hz"),
        ),
    ];
    for (plan, err) in cases {
        assert_eq!(plan.validate(), Err(err));
        let cfg = RlsConfig {
            tare: Some(plan),
            ..RlsConfig::tared_by_maneuver()
        };
        assert_eq!(cfg.validate(), Err(err));
    }
    let bad = [
        (
            RlsConfig {
                torque_noise_nm: 0.0,
                ..RlsConfig::tared_by_maneuver()
            },
            ConfigError::NotPositive("rls.torque_noise_nm"),
        ),
        (
            RlsConfig {
                free_space_clearance_m: Some(-0.001),
                ..RlsConfig::tared_by_maneuver()
            },
            ConfigError::NotPositive("rls.free_space_clearance_m"),
        ),
        (
            RlsConfig {
                wrench_delay_s: -1e-4,
                ..RlsConfig::tared_by_maneuver()
            },
            ConfigError::OutOfRange("rls.wrench_delay_s"),
        ),
        (
            RlsConfig {
                excitation_snr: Some(0.0),
                ..RlsConfig::tared_by_maneuver()
            },
            ConfigError::NotPositive("rls.excitation_snr"),
        ),
    ];
    for (cfg, err) in bad {
        assert_eq!(cfg.validate(), Err(err));
    }
    assert_eq!(RlsConfig::<f64>::tared_by_maneuver().validate(), Ok(()));
}

/// The clearance rule: free-space rows (no normal) while the tip is farther than the
/// clearance from the surface, contact rows otherwise; without a clearance (the paper preset's
/// `standard()`), contact rows whenever a surface exists.
#[test]
fn contact_normal_follows_the_clearance() {
    let n = Some(Vector2::new(0.0, -1.0));
    let with = RlsConfig::<f64>::tared_by_maneuver();
    assert_eq!(with.contact_normal(n, -0.01), None);
    assert_eq!(with.contact_normal(n, -0.001), n);
    assert_eq!(with.contact_normal(n, 0.0005), n);
    assert_eq!(with.contact_normal(None, 0.0005), None);
    let without = RlsConfig::<f64>::standard();
    assert_eq!(without.contact_normal(n, -0.01), n);
}

// ---------------------------------------------------------------- synthetic runs

/// Standard normals (Box–Muller over `common::Rng`).
struct Gauss(Rng);

impl Gauss {
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.0.uniform(0.0, 1.0);
        let u2 = self.0.uniform(0.0, 1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// World-fixed biases on both wrists `(b_x N, b_y N, τ N·m)`.
const BIAS: [[f64; 3]; 2] = [[1.5, -2.0, 0.2], [-1.0, 1.2, -0.15]];

/// README noise levels: F/T force and torque per wrist, vision position, angle, velocity
/// (and rate).
const FT_N: f64 = 0.5;
const FT_NM: f64 = 0.05;
const POS_M: f64 = 1e-4;
const ANG_RAD: f64 = 1e-3;
const VEL: f64 = 5e-4;

/// A tare-like motion: the standard plan's three sines at full amplitude (no envelope) plus
/// a slow heading swing.
fn tare_like() -> Motion {
    let p = TarePlan::<f64>::standard();
    let tau = 2.0 * PI;
    Motion {
        x: Sines {
            offset: 0.0,
            terms: [(p.x_m, tau * p.x_hz, 0.0), (0.0, 1.0, 0.0)],
        },
        y: Sines {
            offset: Y0,
            terms: [(p.y_m, tau * p.y_hz, 0.0), (0.0, 1.0, 0.0)],
        },
        th: Sines {
            offset: 0.0,
            terms: [
                (p.heading_rad, tau * p.heading_hz, 0.0),
                (0.1, tau * 0.2, 0.0),
            ],
        },
    }
}

/// The RLS's initial guess (the controller's: 0.8 m, COM at the contact centroid).
fn guess() -> InertialEstimate<f64> {
    InertialEstimate {
        mass_kg: 0.8,
        tip_to_com_obj: Vector2::from(paper_system::TIP_TO_CENTROID_M),
        inertia_kgm2: 0.016,
    }
}

/// The same guess as a parameter vector, and the prior variances of `cfg`.
fn prior(cfg: &RlsConfig<f64>) -> (Theta, Theta) {
    let g = guess();
    let c = g.tip_to_com_obj;
    let m = g.mass_kg;
    let mut th = Theta::zeros();
    th[0] = m;
    th[1] = m * c.x;
    th[2] = m * c.y;
    th[3] = g.inertia_kgm2 + m * c.norm_squared();
    let (p, f, t) = (
        cfg.initial_covariance,
        cfg.bias_force_prior_n.powi(2),
        cfg.bias_torque_prior_nm.powi(2),
    );
    (
        th,
        Theta::from_column_slice(&[p, p, p, p, f, f, t, f, f, t]),
    )
}

/// The model's rows at one instant, derived here from the Newton–Euler equations of the
/// object about the tip (independently of the estimator's code): with `a' = a_P − g⃗`,
///
/// - force: `f₁ + f₂ = m a' + (α S − ω²) R (m c) + b₁ + b₂`,
/// - moment about the tip: `Σ τᵢ + rᵢ × fᵢ = I_P α + (R m c) × a' + τ₁ + τ₂ + Σ rᵢ × bᵢ`.
fn model_rows(s: &Snapshot) -> SMatrix<f64, 3, RLS_PARAMS> {
    let th = s.tip[0].z;
    let (w, al) = (s.tip[1].z, s.tip[2].z);
    let r = rot(th);
    let ap = Vector2::new(s.tip[2].x, s.tip[2].y + GRAVITY);
    let sm = nalgebra::Matrix2::new(0.0, -1.0, 1.0, 0.0);
    let m = (sm * al - nalgebra::Matrix2::identity() * (w * w)) * r;
    let tip = Vector2::new(s.tip[0].x, s.tip[0].y);
    let lever = |i: usize| Vector2::new(s.grasp[i].x, s.grasp[i].y) - tip;
    let (r1, r2) = (lever(0), lever(1));
    let mcx = r[(0, 0)] * ap.y - r[(1, 0)] * ap.x;
    let mcy = r[(0, 1)] * ap.y - r[(1, 1)] * ap.x;
    #[rustfmt::skip]
    let h = SMatrix::<f64, 3, RLS_PARAMS>::from_row_slice(&[
        ap.x, m[(0, 0)], m[(0, 1)], 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0,
        ap.y, m[(1, 0)], m[(1, 1)], 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0,
        0.0, mcx, mcy, al, -r1.y, r1.x, 1.0, -r2.y, r2.x, 1.0,
    ]);
    h
}

/// The measured side: net force and net moment about the tip of the (noisy) wrenches.
fn measured_rows(s: &Snapshot, f: &[Vector3<f64>; 2]) -> Vector3<f64> {
    let tip = Vector2::new(s.tip[0].x, s.tip[0].y);
    let mut y = Vector3::zeros();
    for (i, fi) in f.iter().enumerate() {
        let r = Vector2::new(s.grasp[i].x, s.grasp[i].y) - tip;
        y += Vector3::new(fi.x, fi.y, fi.z + cross(&r, &fi.xy()));
    }
    y
}

/// The rows' noise covariance for independent wrist noises `σ_f` (per force axis) and `σ_τ`:
/// the moment about the tip carries `Σ rᵢ × nᵢ`, correlated with the force noise `Σ nᵢ`.
fn row_noise(s: &Snapshot) -> Matrix3<f64> {
    let tip = Vector2::new(s.tip[0].x, s.tip[0].y);
    let (f2, t2) = (FT_N * FT_N, FT_NM * FT_NM);
    let mut c = Matrix3::zeros();
    for i in 0..2 {
        let r = Vector2::new(s.grasp[i].x, s.grasp[i].y) - tip;
        // n_M = τ + r_x n_y − r_y n_x.
        c[(0, 0)] += f2;
        c[(1, 1)] += f2;
        c[(0, 2)] += -r.y * f2;
        c[(1, 2)] += r.x * f2;
        c[(2, 2)] += t2 + r.norm_squared() * f2;
    }
    c[(2, 0)] = c[(0, 2)];
    c[(2, 1)] = c[(1, 2)];
    c
}

struct Run {
    rls: RlsEstimator<f64>,
    /// The batch GLS posterior mean and covariance (same prior).
    batch: Theta,
    batch_cov: Info,
    max_var_ratio: f64,
    max_trace: f64,
}

/// Runs the RLS on `secs` of the motion at 1 kHz with noise (scaled by `noise`) and the
/// biases, and solves the same problem as one batch GLS on the exact kinematics with the
/// full 3×3 row covariance: `θ = (P₀⁻¹ + Σ Hᵀ Σ⁻¹ H)⁻¹ (P₀⁻¹ θ₀ + Σ Hᵀ Σ⁻¹ y)`.
fn run(motion: &Motion, secs: f64, noise: f64, seed: u64, cfg: &RlsConfig<f64>) -> Run {
    let body = Body::paper();
    let mut rls = RlsEstimator::new(cfg, &guess());
    let (th0, p0) = prior(cfg);
    let p0_inv = Info::from_diagonal(&p0.map(|v| 1.0 / v));
    let mut info = p0_inv;
    let mut rhs = p0_inv * th0;
    let mut g = Gauss(Rng(seed));
    let dt = 1e-3;
    let steps = (secs / dt).round() as usize;
    let (mut max_var_ratio, mut max_trace) = (0.0f64, 0.0f64);
    for k in 0..=steps {
        let s = snapshot(&body, motion, k as f64 * dt);
        let f = wrist_wrenches(&body, &s, &Vector2::zeros(), 20.0);
        let mut f_e = [Vector3::zeros(); 2];
        for i in 0..2 {
            f_e[i] = f[i]
                + Vector3::from(BIAS[i])
                + Vector3::new(g.normal(), g.normal(), 0.0) * (FT_N * noise)
                + Vector3::new(0.0, 0.0, g.normal()) * (FT_NM * noise);
        }
        let mut nz = |sd: f64| g.normal() * sd * noise;
        let pose = s.tip[0] + Vector3::new(nz(POS_M), nz(POS_M), nz(ANG_RAD));
        let twist = s.tip[1] + Vector3::new(nz(VEL), nz(VEL), nz(VEL));
        let p_e = [0, 1].map(|i| Vector2::new(s.grasp[i].x + nz(POS_M), s.grasp[i].y + nz(POS_M)));
        let sample = RlsSample {
            x_t: Vector3::new(pose.x, pose.y, wrap(pose.z)),
            xd_t: twist,
            p_e,
            f_e,
            normal: None,
        };
        rls = rls.updated(cfg, &sample, GRAVITY, dt);
        let cov = rls.covariance();
        for (i, p) in p0.iter().enumerate() {
            max_var_ratio = max_var_ratio.max(cov[(i, i)] / p);
        }
        max_trace = max_trace.max(cov.trace());
        // Batch: skip the RLS's settling time, as it does.
        if k as f64 * dt >= cfg.settle_s {
            let h = model_rows(&s);
            let w = row_noise(&s).try_inverse().expect("row covariance");
            info += h.transpose() * w * h;
            rhs += h.transpose() * w * measured_rows(&s, &f_e);
        }
    }
    let batch_cov = info.try_inverse().expect("information");
    Run {
        rls,
        batch: batch_cov * rhs,
        batch_cov,
        max_var_ratio,
        max_trace,
    }
}

/// Mass and tip→COM from `θ`, and their 1σ from a covariance (delta method).
fn physical(th: &Theta, cov: &Info) -> ([f64; 3], [f64; 3]) {
    let m = th[0];
    let g = |i: usize| {
        let mut v = Theta::zeros();
        v[0] = -th[i] / (m * m);
        v[i] = 1.0 / m;
        v
    };
    let sd = |v: &Theta| v.dot(&(cov * v)).sqrt();
    let mut gm = Theta::zeros();
    gm[0] = 1.0;
    ([m, th[1] / m, th[2] / m], [sd(&gm), sd(&g(1)), sd(&g(2))])
}

/// The decorrelated RLS (`tared_by_maneuver`, forgetting off so both solve the same problem)
/// agrees with the independent batch GLS on the tare-like motion with README noise and
/// world biases, over eight seeds: mass, COM and the force-bias sums within 0.5 batch σ
/// (the RLS filters its rows, so the two estimates differ by a fraction of σ), and the RLS's
/// reported σ between 0.8 and 1.75 times the batch's: the 10 ms row filter attenuates the
/// 6.1 Hz excitation by |H| = 0.94 while the batch-means scale measures the noise at low
/// frequency, so the report is high by up to 1/|H| = 1.07, times the scale's own sampling
/// spread (30 blocks × 3 rows, partly correlated: up to e^{±0.5} at 2σ in variance) and the
/// Student widening (measured: 0.96–1.41).
/// The batch itself is within 3σ of the truth.
#[test]
fn decorrelated_rls_agrees_with_an_independent_batch_gls() {
    let cfg = RlsConfig {
        forgetting: 1.0,
        ..RlsConfig::tared_by_maneuver()
    };
    let body = Body::paper();
    let truth = [body.mass, body.tip_to_com.x, body.tip_to_com.y];
    for seed in 1..=8 {
        let r = run(&tare_like(), 6.0, 1.0, seed, &cfg);
        let (bp, bsd) = physical(&r.batch, &r.batch_cov);
        let e = r.rls.estimate();
        let sd = r.rls.std_devs();
        let rp = [e.mass_kg, e.tip_to_com_obj.x, e.tip_to_com_obj.y];
        let rsd = [sd.mass_kg, sd.tip_to_com_obj_m.x, sd.tip_to_com_obj_m.y];
        // Force-bias sums (x, y): raw parameters 4 + 7, 5 + 8.
        let rc = r.rls.covariance();
        let bias_sum = |th: &Theta, i: usize| th[i] + th[i + 3];
        let sum_sd =
            |c: &Info, i: usize| (c[(i, i)] + c[(i + 3, i + 3)] + 2.0 * c[(i, i + 3)]).sqrt();
        for (k, name) in ["mass", "COM x", "COM y"].iter().enumerate() {
            let d = (rp[k] - bp[k]) / bsd[k];
            let ratio = rsd[k] / bsd[k];
            let z = (bp[k] - truth[k]) / bsd[k];
            eprintln!(
                "seed {seed} {name}: RLS − batch = {d:+.2} σ, σ_RLS/σ_batch = {ratio:.2}, batch − truth = {z:+.2} σ (σ_batch {:.2e})",
                bsd[k]
            );
            assert!(d.abs() <= 0.5, "seed {seed} {name}: {d} σ apart");
            assert!(
                (0.9..=1.6).contains(&ratio),
                "seed {seed} {name}: σ ratio {ratio}"
            );
            assert!(
                z.abs() <= 3.0,
                "seed {seed} {name}: batch {z} σ from the truth"
            );
        }
        for i in [4, 5] {
            let th = r.rls.theta();
            let d = (bias_sum(th, i) - bias_sum(&r.batch, i)) / sum_sd(&r.batch_cov, i);
            let true_sum = BIAS[0][i - 4] + BIAS[1][i - 4];
            eprintln!(
                "seed {seed} bias sum {}: RLS − batch = {d:+.2} σ, RLS {:+.4} (true {true_sum:+.2}) ± {:.4} N",
                i - 4,
                bias_sum(th, i),
                sum_sd(&rc, i)
            );
            assert!(d.abs() <= 0.5, "seed {seed} bias sum {i}: {d} σ apart");
        }
    }
}

/// With exact sensors the decorrelated RLS recovers mass, COM and the force-bias sums on the
/// tare-like motion (the transformation of the moment row is exact algebra, not a noise
/// approximation), to the sampling error of 1 kHz at the tare's 6.1 Hz: the mean of two wrench
/// samples and the difference of two velocity samples see a sine at the interval's middle
/// with gains `cos(ωΔt/2)` and `sinc(ωΔt/2)`, a relative mismatch of `(ωΔt)²/12` = 1.2e-4
/// in `m a` (bars: twice that for the mass, and for the force-bias sums as `m g` times it).
#[test]
fn decorrelated_rls_is_exact_with_exact_sensors() {
    let r = run(&tare_like(), 4.0, 0.0, 1, &RlsConfig::tared_by_maneuver());
    let body = Body::paper();
    let e = r.rls.estimate();
    let th = r.rls.theta();
    let me = (e.mass_kg - body.mass).abs() / body.mass;
    let ce = (e.tip_to_com_obj - body.tip_to_com).norm();
    let be = (th[4] + th[7] - BIAS[0][0] - BIAS[1][0]).abs()
        + (th[5] + th[8] - BIAS[0][1] - BIAS[1][1]).abs();
    eprintln!("exact: mass {me:.1e} (relative), COM {ce:.1e} m, bias sums {be:.1e} N");
    let w_dt = 2.0 * PI * TarePlan::<f64>::standard().y_hz * 1e-3;
    let bar = 2.0 * w_dt * w_dt / 12.0;
    assert!(
        me < bar && ce < 1e-5 && be < bar * body.mass * GRAVITY,
        "{me} {ce} {be} (bar {bar:.1e})"
    );
}

/// Excitation gating over a long static hold (60 s, README noise, biases, forgetting 0.999,
/// i.e. a 1 s memory that would wind the covariance up by e⁶⁰ along every unexcited
/// direction under plain exponential forgetting): no variance exceeds its prior by more than
/// 1e-4 relative (see the bar), the
/// trace stays below the prior's, the combination a static hold does see (the contact force,
/// `B − m g⃗`) is pinned, and the mass, which it cannot see, keeps a large reported σ that
/// covers its error.
#[test]
fn static_hold_keeps_the_covariance_bounded_and_says_the_mass_is_unknown() {
    let cfg = RlsConfig {
        forgetting: 0.999,
        ..RlsConfig::tared_by_maneuver()
    };
    let r = run(&Motion::still(), 60.0, 1.0, 5, &cfg);
    let (_, p0) = prior(&cfg);
    let sd = r.rls.std_devs();
    let e = r.rls.estimate();
    let n = Vector2::new(-0.5, -1.0) / 1.25f64.sqrt();
    let sd_contact = r.rls.contact_force_std(&n, GRAVITY);
    eprintln!(
        "static 60 s: max P_ii/P0_ii {:.3}, max trace {:.1} (prior {:.1}), σ_m {:.3} kg (error {:+.3}), \
         contact-force σ {sd_contact:.4} N",
        r.max_var_ratio,
        r.max_trace,
        p0.sum(),
        sd.mass_kg,
        e.mass_kg - 1.0
    );
    // Forgetting is applied only while every variance is within its prior, but it forgets
    // along `h` whatever that information was, the prior's included; when the residual scale
    // later falls, the prior's re-weighting (module doc, "Uncertainty") then lifts such a
    // direction slightly above its prior: 1.6e-5 relative here (at samples 49 650 and 50 050,
    // scale 1.157 → 1.132 and 1.120 → 1.080). Plain exponential forgetting would wind up by
    // e⁶⁰; the bar is on windup, with that overshoot inside it.
    assert!(
        r.max_var_ratio <= 1.0 + 1e-4,
        "variance above its prior: {:e}",
        r.max_var_ratio - 1.0
    );
    assert!(
        r.max_trace <= p0.sum() * (1.0 + 1e-6),
        "trace above the prior's"
    );
    assert!(sd_contact < 0.05, "contact force not pinned: {sd_contact}");
    assert!(
        sd.mass_kg > 0.1,
        "a static hold cannot know the mass: {}",
        sd.mass_kg
    );
    assert!((e.mass_kg - 1.0).abs() <= 2.0 * sd.mass_kg);
}
