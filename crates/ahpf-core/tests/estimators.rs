//! The estimators beside the law (`docs/law.md#estimators`): the signed contact force (eq. 15),
//! the paper's COM estimator (eq. 19) and the wrist-wrench RLS identification of mass, COM
//! and inertia.
//!
//! Synthetic data come from `common`: a rigid object (`docs/system.md`'s, true COM
//! (0.030, 0.680) off the contact-point centroid (0, 0.698594)) moved along sums of sines,
//! and the wrist wrenches that realise that motion exactly (Newton–Euler written there,
//! half the net force per grasp plus a 20 N squeeze, the moment shared equally).

#[macro_use]
mod common;

use ahpf_core::config::paper_system;
use ahpf_core::estimators::rls::RlsSample;
use ahpf_core::estimators::{
    ComEstimator, ComGains, InertialEstimate, RlsConfig, RlsEstimator, contact_force_estimate,
};
use common::*;
use nalgebra::{RealField, Vector2, Vector3};
use proptest::prelude::*;

// ---------------------------------------------------------------- contact force (eq. 15)

/// Under static balance `f₁ + f₂ + m g⃗ + λ n = 0` (any `f₁`, mass, unit normal, and `λ` of
/// either sign) the estimate is `λ` exactly, its sign included; with an acceleration `a`
/// and the balance `… = m a` passed in, likewise.
fn check_contact_exact<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        prop::array::uniform3(-60.0..60.0f64),
        0.2..3.0f64,
        -std::f64::consts::PI..std::f64::consts::PI,
        -40.0..40.0f64,
        prop::array::uniform2(-5.0..5.0f64),
        prop::bool::ANY,
    );
    run_prop(name, 1024, tol, strat, |(f1, m, ang, lambda, a, accel)| {
        let n = Vector2::new(ang.cos(), ang.sin());
        let a = if accel {
            Vector2::from(a)
        } else {
            Vector2::zeros()
        };
        let g_vec = Vector2::new(0.0, -GRAVITY);
        let f2 = (a - g_vec) * m - Vector2::new(f1[0], f1[1]) - n * lambda;
        let f_e = [
            v3::<T>(f1),
            v3::<T>([f2.x, f2.y, 3.0]), // wrist moments do not enter eq. 15
        ];
        let got: f64 = contact_force_estimate(
            &v2::<T>([n.x, n.y]),
            &f_e,
            t(m),
            t(GRAVITY),
            &v2([a.x, a.y]),
        )
        .into();
        if lambda.abs() > 1e-3 {
            assert_eq!(
                got > 0.0,
                lambda > 0.0,
                "sign of λ̂ = {got} for λ = {lambda}"
            );
        }
        (got - lambda).abs() / (1.0 + 60.0 + m * GRAVITY)
    });
}
both!(
    contact_estimate_is_exact_and_signed_under_static_balance,
    check_contact_exact,
    1e-14,
    5e-7
);

/// The paper's holding pose on the S2 ceiling: grasp wrenches that hold the 1 kg object
/// with a 20 N squeeze and a contact force `λ n` give `λ̂ = λ`, positive when pressing
/// (15 N) and negative when pulling (−5 N); a wrong mass `m̂` biases it by exactly
/// `(m̂ − m) g n_y` (`docs/system.md`: feed it an identified mass).
fn check_contact_paper_pose<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let body = Body::paper();
    let s = snapshot(&body, &Motion::still(), 0.0);
    let n = -Vector2::new(0.5, 1.0) / 1.25f64.sqrt();
    let mut err = 0.0f64;
    for lambda in [15.0, -5.0, 0.0] {
        let f = wrist_wrenches(&body, &s, &(n * lambda), 20.0);
        let f_e = [from64::<T, 3, 1>(&f[0]), from64(&f[1])];
        let est = |m: f64| -> f64 {
            contact_force_estimate(
                &v2::<T>([n.x, n.y]),
                &f_e,
                t(m),
                t(GRAVITY),
                &Vector2::zeros(),
            )
            .into()
        };
        let exact = est(1.0);
        if lambda != 0.0 {
            assert_eq!(exact > 0.0, lambda > 0.0);
        }
        err = err.max((exact - lambda).abs());
        let bias = est(0.8) - lambda;
        err = err.max((bias - (0.8 - 1.0) * GRAVITY * n.y).abs());
    }
    check_err(name, err, tol);
}
both!(
    contact_estimate_recovers_push_and_pull_at_paper_pose,
    check_contact_paper_pose,
    1e-13,
    1e-5
);

// ---------------------------------------------------------------- COM estimator (eq. 19)

fn paper_com_gains<T: RealField + Copy>() -> ComGains<T> {
    ComGains {
        phi: t(1000.0),
        nu: t(5.0),
    }
}

/// The three points eq. 19 reads (grasp 1, grasp 2, tip) and the object angle.
fn points<T: RealField + Copy>(s: &Snapshot) -> ([Vector2<T>; 3], T) {
    (
        [
            v2([s.grasp[0].x, s.grasp[0].y]),
            v2([s.grasp[1].x, s.grasp[1].y]),
            v2([s.tip[0].x, s.tip[0].y]),
        ],
        t(s.tip[0].z),
    )
}

fn centroid(s: &Snapshot) -> Vector2<f64> {
    (s.grasp[0].xy() + s.grasp[1].xy() + s.tip[0].xy()) / 3.0
}

/// Eq. 19 with the paper's gains (φ = 1000, ν = 5) at dt = 1 ms, from a wrong start
/// (`f̂(0)` with a 0.2 m mean offset), with the object rotating and translating: after 3 s
/// the estimate is within 1e-6 m of the **centroid of the three points**, not of the true
/// COM 36 mm away (expected: eq. 19 has no information about the mass distribution, design
/// note §4). The offset decays exactly as `(1 + ν dt)⁻ⁿ` (backward Euler of `ṁ = −ν m`).
///
/// f32 tolerance 5e-6 m: every step rounds the state at ~1e-8 m, and the mean mode that
/// carries the offset is only damped by ν dt = 0.5 % per step, so rounding settles at
/// ~2e-6 m; 1e-6 m is below what this state can hold in f32 (it is held in f64).
fn check_com_converges<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let body = Body::paper();
    let motion = Motion::paper_like();
    let gains = paper_com_gains::<T>();
    let f0 = [[0.25, 0.1], [0.1, -0.05], [0.25, 0.25]];
    let mean0 = (Vector2::from(f0[0]) + Vector2::from(f0[1]) + Vector2::from(f0[2])) / 3.0;
    let mut est = ComEstimator::new(f0.map(v2::<T>));
    let dt = 1e-3;
    let n = 3000;
    let mut com = Vector2::zeros();
    let mut worst_rate = 0.0f64;
    for k in 1..=n {
        let s = snapshot(&body, &motion, k as f64 * dt);
        let (x, th) = points::<T>(&s);
        com = to64(&est.update(&gains, &x, th, t(dt)));
        // |x̂ − c| = |mean f̂| = |mean f̂(0)| (1 + ν dt)^−k.
        let want = mean0.norm() * (1.0 + 5.0 * dt).powi(-k);
        if want > 1e-3 {
            worst_rate = worst_rate.max(((com - centroid(&s)).norm() - want).abs() / want);
        }
    }
    let s = snapshot(&body, &motion, n as f64 * dt);
    let err = (com - centroid(&s)).norm();
    let off_true = (com - s.com).norm();
    eprintln!(
        "{name}: |x̂ − centroid| = {err:.3e} m, |x̂ − true COM| = {off_true:.4} m, decay-rate error {worst_rate:.2e}"
    );
    assert!(off_true > 0.035, "eq. 19 cannot find the true COM");
    let rate_tol = if std::mem::size_of::<T>() == 4 {
        5e-3
    } else {
        1e-9
    };
    assert!(worst_rate < rate_tol, "decay not at rate ν: {worst_rate}");
    check_err(name, err, tol);
}
both!(
    com_estimator_converges_to_centroid_not_true_com_from_wrong_start,
    check_com_converges,
    1e-6,
    5e-6
);

/// Eq. 19's fixed point for a still object: `f̂_i = φ/(φ + ν) Rᵀ(x_i − c)` (the spread),
/// mean zero, so `x̂_o` is the centroid; from `f̂(0) = 0` the estimate sits on the centroid
/// from the first step.
fn check_com_fixed_point<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let body = Body::paper();
    // Still, but turned by 0.3 rad and moved, so R ≠ I.
    let mut motion = Motion::still();
    motion.th.offset = 0.3;
    motion.x.offset = 0.02;
    let s = snapshot(&body, &motion, 0.0);
    let (x, th) = points::<T>(&s);
    let gains = paper_com_gains::<T>();
    let mut est = ComEstimator::new([Vector2::zeros(); 3]);
    let first = to64(&est.update(&gains, &x, th, t(1e-3)));
    let mut err = (first - centroid(&s)).norm();
    for _ in 0..3000 {
        est.update(&gains, &x, th, t(1e-3));
    }
    let c = centroid(&s);
    let rt = rot(s.tip[0].z).transpose();
    let pts = [s.grasp[0].xy(), s.grasp[1].xy(), s.tip[0].xy()];
    for (f, p) in est.f_hat.iter().zip(pts.iter()) {
        let want = rt * (p - c) * (1000.0 / 1005.0);
        err = err.max((to64(f) - want).amax());
    }
    check_err(name, err, tol);
}
both!(
    com_estimator_fixed_point_is_scaled_spread_about_centroid,
    check_com_fixed_point,
    1e-12,
    5e-6
);

// ---------------------------------------------------------------- RLS identification

/// How the tip meets the environment in an RLS run.
#[derive(Clone, Copy, Debug)]
enum Contact {
    /// Free space: all three rows.
    Free,
    /// S2's fixed normal `−(0.5, 1)/√1.25`.
    Flat,
    /// A normal turning with the tip around S3's disc centre `(0, y₀ + 0.43)`, here swept
    /// faster (±0.5 rad at 0.7 Hz) than in S3.
    Turning,
}

fn rls_config<T: RealField + Copy>() -> RlsConfig<T> {
    RlsConfig::standard()
}

/// Runs the RLS for `secs` at 1 kHz on exact synthetic data; returns the final estimate and
/// the final tip pose. In contact the normal force has an unknown, varying magnitude
/// `λ(t) = 15 + 6 sin(2π·0.7 t) + 3 sin(2π·2.3 t + 1)` N.
fn run_rls<T: RealField + Copy + Into<f64>>(
    contact: Contact,
    secs: f64,
    heading_offset: f64,
) -> (InertialEstimate<f64>, Vector2<f64>, Vector3<f64>) {
    let body = Body::paper();
    let mut motion = Motion::paper_like();
    motion.th.offset += heading_offset;
    let cfg = rls_config::<T>();
    let ps = paper_system::TIP_TO_CENTROID_M;
    let mut rls = RlsEstimator::new(
        &cfg,
        &InertialEstimate {
            mass_kg: t(0.8),
            tip_to_com_obj: v2(ps),
            inertia_kgm2: t(0.016),
        },
    );
    let dt = 1e-3;
    let steps = (secs / dt).round() as usize;
    let mut last = Vector3::zeros();
    for k in 0..=steps {
        let time = k as f64 * dt;
        let s = snapshot(&body, &motion, time);
        let tau = 2.0 * std::f64::consts::PI;
        let lambda = 15.0 + 6.0 * (tau * 0.7 * time).sin() + 3.0 * (tau * 2.3 * time + 1.0).sin();
        let normal = match contact {
            Contact::Free => None,
            Contact::Flat => Some(-Vector2::new(0.5, 1.0) / 1.25f64.sqrt()),
            Contact::Turning => {
                let psi = 0.5 * (tau * 0.7 * time).sin();
                Some(Vector2::new(psi.sin(), -psi.cos()))
            }
        };
        let f_t = normal.map_or(Vector2::zeros(), |n| n * lambda);
        let f = wrist_wrenches(&body, &s, &f_t, 20.0);
        // Vision reports the heading wrapped to (−π, π].
        let mut pose = s.tip[0];
        pose.z = wrap(pose.z);
        let sample = RlsSample {
            x_t: from64(&pose),
            xd_t: from64(&s.tip[1]),
            p_e: [
                v2([s.grasp[0].x, s.grasp[0].y]),
                v2([s.grasp[1].x, s.grasp[1].y]),
            ],
            f_e: [from64(&f[0]), from64(&f[1])],
            normal: normal.map(|n| v2([n.x, n.y])),
        };
        rls = rls.updated(&cfg, &sample, t(GRAVITY), t(dt));
        last = pose;
    }
    let e = rls.estimate();
    let com_world = to64(&rls.com_world(&from64(&last)));
    (
        InertialEstimate {
            mass_kg: e.mass_kg.into(),
            tip_to_com_obj: to64(&e.tip_to_com_obj),
            inertia_kgm2: e.inertia_kgm2.into(),
        },
        com_world,
        last,
    )
}

/// Checks an RLS run against the true object: mass (relative), COM (m, object frame and
/// world) and inertia about the COM (relative) errors within `tol`.
fn check_rls_run<T: RealField + Copy + Into<f64>>(
    name: &str,
    contact: Contact,
    heading_offset: f64,
    tol: [f64; 3],
) {
    let body = Body::paper();
    let (e, com_world, tip) = run_rls::<T>(contact, 5.0, heading_offset);
    let true_com_world = tip.xy() + rot(tip.z) * body.tip_to_com;
    let m_err = (e.mass_kg - body.mass).abs() / body.mass;
    let c_err = (e.tip_to_com_obj - body.tip_to_com)
        .norm()
        .max((com_world - true_com_world).norm());
    let i_err = (e.inertia_kgm2 - body.inertia).abs() / body.inertia;
    // f32: the ten-parameter covariance (payload and both wrists' biases) rounds at ~1e-7 of
    // its largest entries, which leaves ~2e-5 m of COM; the COM bound is 5× looser there.
    let mut tol = tol;
    if std::mem::size_of::<T>() == 4 {
        tol[1] *= 5.0;
    }
    eprintln!(
        "{name}: mass error {:.3e} (tol {:.0e}), COM error {:.3e} m (tol {:.0e}), inertia error {:.3e} (tol {:.0e})",
        m_err, tol[0], c_err, tol[1], i_err, tol[2]
    );
    assert!(
        m_err <= tol[0] && c_err <= tol[1] && i_err <= tol[2],
        "{name}: {e:?}"
    );
}

/// The issue asks for mass within 0.5 %, COM within 1 mm and inertia within 5 % after 5 s;
/// with exact data the estimator does far better, and these tighter bounds are what the
/// tests hold it to (the O(dt) midpoint bias this file found was 0.17 mm and 0.4 %).
const RLS_TOL: [f64; 3] = [1e-4, 1e-5, 1e-3];

/// Free space, 5 s at 1 kHz of rotating, accelerating motion from the centroid guess (COM
/// 36 mm off, 0.8 m, 0.8 I): the true off-centroid COM, mass and inertia.
fn check_rls_free<T: RealField + Copy + Into<f64>>(name: &str, _tol: f64) {
    check_rls_run::<T>(name, Contact::Free, 0.0, RLS_TOL);
}
both!(
    rls_identifies_off_centroid_com_mass_inertia_in_free_space,
    check_rls_free,
    0.0,
    0.0
);

/// In contact with a frictionless normal force of unknown, varying magnitude along S2's
/// known fixed normal: the tangential and moment rows alone give the same accuracy.
fn check_rls_flat<T: RealField + Copy + Into<f64>>(name: &str, _tol: f64) {
    check_rls_run::<T>(name, Contact::Flat, 0.0, RLS_TOL);
}
both!(
    rls_identifies_com_mass_inertia_under_unknown_force_along_fixed_normal,
    check_rls_flat,
    0.0,
    0.0
);

/// The same along a turning normal (a curved surface): the normal force must not leak into
/// the tangential row (before the fix: 0.11 m of COM error).
fn check_rls_turning<T: RealField + Copy + Into<f64>>(name: &str, _tol: f64) {
    check_rls_run::<T>(name, Contact::Turning, 0.0, RLS_TOL);
}
both!(
    rls_identifies_com_mass_inertia_under_unknown_force_along_turning_normal,
    check_rls_turning,
    0.0,
    0.0
);

/// The object turned so its heading crosses ±π, reported wrapped: same accuracy (the
/// midpoint angle must unwrap the jump).
fn check_rls_wrapped<T: RealField + Copy + Into<f64>>(name: &str, _tol: f64) {
    check_rls_run::<T>(name, Contact::Flat, std::f64::consts::PI - 0.1, RLS_TOL);
}
both!(
    rls_is_unaffected_by_heading_wrapping_through_pi,
    check_rls_wrapped,
    0.0,
    0.0
);
