//! The control law's contract (control_law.rs, config.rs): a consistent measurement gives a
//! finite torque; every bad input is rejected with its typed error and leaves the state
//! bit-identical; CHPF freezes every estimate while AHPF adapts all of them; projections keep
//! the estimates inside their bounds under wild inputs; the builder rejects bad settings.
//!
//! Inputs come from `common`: the paper's initial configuration (FK with the true lengths)
//! and an exact moving scenario (inverse kinematics, Newton–Euler wrist wrenches).

#[macro_use]
mod common;

use std::f64::consts::PI;

use ahpf_core::config::{Gains, Limits};
use ahpf_core::error::Input;
use ahpf_core::kinematics::DualArm;
use ahpf_core::{
    Config, ConfigBuilder, ConfigError, Controller, Measurement, Reference, Scheme, State,
    StepError, Surface,
};
use common::*;
use nalgebra::{RealField, SVector, Vector2, Vector3, Vector6};

fn controller<T: RealField + Copy>(scheme: Scheme) -> Controller<T> {
    Controller::new(ConfigBuilder::paper(scheme).build().expect("paper config"))
}

/// The paper's initial configuration, at rest: `q = (π/3, π/2, 0, −π/3, −π/2, 0)`, grasp
/// poses by FK with the true lengths, tip at `(0, y₀, 0)`; each grasp carries half the 1 kg
/// object's weight plus a 20 N squeeze (`λ_I = 20`, each gripper pushing with 20/√2 N).
/// Everything is mirror-symmetric about the y axis.
fn paper_measurement<T: RealField + Copy>() -> Measurement<T> {
    let q = v6::<T>(Q0);
    let lengths = v6::<T>([0.400, 0.285, 0.220, 0.400, 0.285, 0.220]);
    let x_e = DualArm::<T>::paper().forward_kinematics(&lengths, &q);
    let push = 20.0 * std::f64::consts::FRAC_1_SQRT_2;
    let half_weight = 0.5 * 1.0 * GRAVITY;
    Measurement {
        q,
        qd: Vector6::zeros(),
        x_e,
        xd_e: [Vector3::zeros(); 2],
        x_t: v3([0.0, Y0, 0.0]),
        xd_t: Vector3::zeros(),
        // Grasp 1 is on the +x side: pushing towards grasp 2 is −x.
        f_e: [v3([-push, half_weight, 0.0]), v3([push, half_weight, 0.0])],
        vision_fresh: true,
    }
}

/// Hold the initial pose in free space, `λ_Id` = 20 N.
fn hold_reference<T: RealField + Copy>() -> Reference<T> {
    Reference {
        x_td: v3([0.0, Y0, 0.0]),
        xd_td: Vector3::zeros(),
        xdd_td: Vector3::zeros(),
        lambda_id: t(20.0),
        lambda_td: t(15.0),
        surface: Surface::None,
    }
}

/// `after` equals `before`, by `==` and bit for bit (the Debug text tells −0 from +0).
fn assert_unchanged<T: RealField + Copy>(before: &State<T>, after: &State<T>, what: &str) {
    assert!(before == after, "{what}: state changed");
    assert_eq!(
        format!("{before:?}"),
        format!("{after:?}"),
        "{what}: state bits changed"
    );
}

/// An AHPF state after 50 successful steps of the moving contact scenario (integrals,
/// estimates and the previous-step memory all away from their initial values), and the
/// inputs of step 50.
fn warmed_up<T: RealField + Copy>() -> (Controller<T>, State<T>, Measurement<T>, Reference<T>) {
    let ctl = controller::<T>(Scheme::Ahpf);
    let mut st = ctl.initial_state();
    for k in 0..50 {
        let (m, r) = scenario_inputs::<T>(k, 1e-3, true);
        ctl.step(&mut st, &m, &r, t(1e-3)).expect("scenario step");
    }
    let (m, r) = scenario_inputs::<T>(50, 1e-3, true);
    (ctl, st, m, r)
}

// ---------------------------------------------------------------- a consistent measurement

/// The paper's initial configuration gives a finite, unsaturated torque; the measured
/// squeeze is the 20 N put in; the torque is mirror-antisymmetric (`τ₂ = −τ₁`: arm 2 is
/// arm 1's mirror image about the y axis and so is every input and initial estimate); f32
/// agrees with f64.
fn check_initial_torque<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let ctl = controller::<T>(Scheme::Ahpf);
    let mut st = ctl.initial_state();
    let cmd = ctl
        .step(&mut st, &paper_measurement(), &hold_reference(), t(1e-3))
        .expect("consistent measurement");
    let tau = to64(&cmd.tau);
    assert!(tau.iter().all(|x| x.is_finite()), "{tau:?}");
    assert!(cmd.saturated.iter().all(|s| !s), "{:?}", cmd.saturated);
    assert!(tau.amax() > 0.1, "the law does something: {tau:?}");
    let lambda_i: f64 = cmd.diagnostics.lambda_i.into();
    let mirror = (tau.fixed_rows::<3>(0) + tau.fixed_rows::<3>(3)).amax() / tau.amax();
    // Against the f64 torque.
    let ctl64 = controller::<f64>(Scheme::Ahpf);
    let mut st64 = ctl64.initial_state();
    let tau64 = ctl64
        .step(&mut st64, &paper_measurement(), &hold_reference(), 1e-3)
        .expect("f64")
        .tau;
    eprintln!(
        "{name}: τ = {:?}, mirror error {mirror:.2e}, λ_I error {:.2e}",
        tau.as_slice(),
        (lambda_i - 20.0).abs()
    );
    let err = rel_err(&tau, &tau64)
        .max(mirror)
        .max((lambda_i - 20.0).abs() / 20.0);
    check_err(name, err, tol);
}
both!(
    paper_initial_configuration_gives_finite_unsaturated_torque,
    check_initial_torque,
    1e-12,
    1e-5
);

// ---------------------------------------------------------------- rejected inputs

/// One rejected-input case: label, inputs, `dt`, the expected error.
type BadCase<T> = (String, Measurement<T>, Reference<T>, T, StepError);

/// NaN, +∞ or −∞ in any single field of the measurement, the reference or `dt` returns
/// `NonFinite` naming that input, and the state stays bit-identical.
fn check_non_finite_fields<T: RealField + Copy>(name: &str, _tol: f64) {
    let (ctl, warm, m0, r0) = warmed_up::<T>();
    let dt0: T = t(1e-3);
    let mut cases: Vec<BadCase<T>> = Vec::new();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let b: T = t(bad);
        let nf = StepError::NonFinite;
        for j in 0..6 {
            let mut m = m0;
            m.q[j] = b;
            cases.push((format!("q[{j}]={bad}"), m, r0, dt0, nf(Input::JointAngles)));
            let mut m = m0;
            m.qd[j] = b;
            cases.push((format!("qd[{j}]={bad}"), m, r0, dt0, nf(Input::JointRates)));
        }
        for i in 0..2 {
            let iu = i as u8;
            for j in 0..3 {
                let mut m = m0;
                m.x_e[i][j] = b;
                let e = nf(Input::EndEffectorPose(iu));
                cases.push((format!("x_e[{i}][{j}]={bad}"), m, r0, dt0, e));
                let mut m = m0;
                m.xd_e[i][j] = b;
                let e = nf(Input::EndEffectorTwist(iu));
                cases.push((format!("xd_e[{i}][{j}]={bad}"), m, r0, dt0, e));
                let mut m = m0;
                m.f_e[i][j] = b;
                let e = nf(Input::WristWrench(iu));
                cases.push((format!("f_e[{i}][{j}]={bad}"), m, r0, dt0, e));
            }
        }
        for j in 0..3 {
            let mut m = m0;
            m.x_t[j] = b;
            cases.push((format!("x_t[{j}]={bad}"), m, r0, dt0, nf(Input::TipPose)));
            let mut m = m0;
            m.xd_t[j] = b;
            cases.push((format!("xd_t[{j}]={bad}"), m, r0, dt0, nf(Input::TipTwist)));
            for (field, f) in [
                (
                    "x_td",
                    (|r: &mut Reference<T>| &mut r.x_td)
                        as fn(&mut Reference<T>) -> &mut Vector3<T>,
                ),
                ("xd_td", |r| &mut r.xd_td),
                ("xdd_td", |r| &mut r.xdd_td),
            ] {
                let mut r = r0;
                f(&mut r)[j] = b;
                cases.push((
                    format!("{field}[{j}]={bad}"),
                    m0,
                    r,
                    dt0,
                    nf(Input::Reference),
                ));
            }
        }
        let mut r = r0;
        r.lambda_id = b;
        cases.push((format!("lambda_id={bad}"), m0, r, dt0, nf(Input::Reference)));
        let mut r = r0;
        r.lambda_td = b;
        cases.push((format!("lambda_td={bad}"), m0, r, dt0, nf(Input::Reference)));
        cases.push((format!("dt={bad}"), m0, r0, b, nf(Input::TimeStep)));
    }
    assert_eq!(cases.len(), 3 * 48);
    for (what, m, r, dt, want) in &cases {
        let mut st = warm;
        let got = ctl.step(&mut st, m, r, *dt);
        assert_eq!(got, Err(*want), "{what}");
        assert_unchanged(&warm, &st, what);
    }
    // The unmodified inputs are accepted (so each rejection is due to its one field).
    let mut st = warm;
    ctl.step(&mut st, &m0, &r0, dt0).expect("clean inputs");
    eprintln!(
        "{name}: {} non-finite inputs rejected, state unchanged",
        cases.len()
    );
}
both!(
    non_finite_value_in_any_field_returns_its_typed_error_and_leaves_state_bit_identical,
    check_non_finite_fields,
    0.0,
    0.0
);

/// Non-finite surface parameters: `(label, surface)` for each field and bad value.
fn bad_surfaces<T: RealField + Copy>() -> Vec<(String, Surface<T>)> {
    let mut out = Vec::new();
    let flat = Surface::flat_from_line(t(0.5), t(1.0), t(Y0)).expect("line");
    let disc = Surface::Disc {
        centre: v2([0.0, Y0 + 0.43]),
        radius: t(0.4),
    };
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let b: T = t(bad);
        for j in 0..2 {
            if let Surface::Flat { point, normal } = flat {
                let mut p = point;
                p[j] = b;
                out.push((
                    format!("flat point[{j}]={bad}"),
                    Surface::Flat { point: p, normal },
                ));
                let mut n = normal;
                n[j] = b;
                out.push((
                    format!("flat normal[{j}]={bad}"),
                    Surface::Flat { point, normal: n },
                ));
            }
            let mut c: Vector2<T> = v2([0.0, Y0 + 0.43]);
            c[j] = b;
            out.push((
                format!("disc centre[{j}]={bad}"),
                Surface::Disc {
                    centre: c,
                    radius: t(0.4),
                },
            ));
        }
        if let Surface::Disc { centre, .. } = disc {
            out.push((
                format!("disc radius={bad}"),
                Surface::Disc { centre, radius: b },
            ));
        }
    }
    out
}

/// A non-finite surface parameter is rejected (today as `SurfaceUndefined`) and the state
/// stays bit-identical; so are a non-unit normal and a non-positive radius.
fn check_bad_surface<T: RealField + Copy>(_name: &str, _tol: f64) {
    let (ctl, warm, m0, r0) = warmed_up::<T>();
    let mut cases = bad_surfaces::<T>();
    cases.push((
        "flat normal (1, 1)".into(),
        Surface::Flat {
            point: Vector2::zeros(),
            normal: v2([1.0, 1.0]),
        },
    ));
    cases.push((
        "disc radius 0".into(),
        Surface::Disc {
            centre: v2([0.0, 2.0]),
            radius: T::zero(),
        },
    ));
    for (what, surface) in &cases {
        let r = Reference {
            surface: *surface,
            ..r0
        };
        let mut st = warm;
        let got = ctl.step(&mut st, &m0, &r, t(1e-3));
        assert!(
            matches!(
                got,
                Err(StepError::SurfaceUndefined) | Err(StepError::NonFinite(Input::Surface))
            ),
            "{what}: {got:?}"
        );
        assert_unchanged(&warm, &st, what);
    }
}
both!(
    invalid_surface_is_rejected_and_leaves_state_bit_identical,
    check_bad_surface,
    0.0,
    0.0
);

/// `Input::Surface` exists for a non-finite surface, but `validate` reports those as
/// `SurfaceUndefined`; the variant is never produced.
#[test]
fn non_finite_surface_parameter_returns_non_finite_surface() {
    let (ctl, warm, m0, r0) = warmed_up::<f64>();
    for (what, surface) in bad_surfaces::<f64>() {
        let r = Reference { surface, ..r0 };
        let mut st = warm;
        assert_eq!(
            ctl.step(&mut st, &m0, &r, 1e-3),
            Err(StepError::NonFinite(Input::Surface)),
            "{what}"
        );
    }
}

/// `dt ≤ 0` or `dt > dt_max` (0.01 s) is `InvalidTimeStep` with the state untouched;
/// `dt = dt_max` is accepted.
fn check_time_step<T: RealField + Copy>(_name: &str, _tol: f64) {
    let (ctl, warm, m0, r0) = warmed_up::<T>();
    let dt_max: f64 = 0.01;
    for dt in [
        0.0,
        -0.0,
        -1e-3,
        -1e-30,
        dt_max * (1.0 + 1e-6),
        0.011,
        1.0,
        1e30,
    ] {
        let mut st = warm;
        assert_eq!(
            ctl.step(&mut st, &m0, &r0, t(dt)),
            Err(StepError::InvalidTimeStep),
            "dt = {dt}"
        );
        assert_unchanged(&warm, &st, &format!("dt = {dt}"));
    }
    let mut st = warm;
    ctl.step(&mut st, &m0, &r0, t(dt_max)).expect("dt = dt_max");
    assert_eq!(st.steps(), warm.steps() + 1);
}
both!(
    time_step_not_in_zero_to_dt_max_is_invalid_and_leaves_state_unchanged,
    check_time_step,
    0.0,
    0.0
);

/// A joint beyond ±2π is `JointOutOfRange(j)` for that joint, state untouched.
fn check_joint_range<T: RealField + Copy>(_name: &str, _tol: f64) {
    let (ctl, warm, m0, r0) = warmed_up::<T>();
    for j in 0..6 {
        for q in [2.0 * PI + 1e-3, -2.0 * PI - 1e-3, 100.0] {
            let mut m = m0;
            m.q[j] = t(q);
            let mut st = warm;
            assert_eq!(
                ctl.step(&mut st, &m, &r0, t(1e-3)),
                Err(StepError::JointOutOfRange(j as u8)),
                "q[{j}] = {q}"
            );
            assert_unchanged(&warm, &st, "joint range");
        }
    }
}
both!(
    joint_out_of_range_is_rejected_per_joint,
    check_joint_range,
    0.0,
    0.0
);

/// A wrist force above 500 N or torque above 100 N·m is `WrenchTooLarge(arm)`, state
/// untouched; 499.9 N and 99.9 N·m are accepted.
fn check_wrench_limit<T: RealField + Copy>(_name: &str, _tol: f64) {
    let (ctl, warm, m0, r0) = warmed_up::<T>();
    let d = std::f64::consts::FRAC_1_SQRT_2;
    for arm in 0..2 {
        for (f, ok) in [
            ([500.01 * d, -500.01 * d, 0.0], false),
            ([0.0, 0.0, 100.01], false),
            ([0.0, 0.0, -100.01], false),
            ([-1e6, 0.0, 0.0], false),
            ([499.9 * d, 499.9 * d, 0.0], true),
            ([0.0, 10.0, -99.9], true),
        ] {
            let mut m = m0;
            m.f_e[arm] = v3(f);
            let mut st = warm;
            let got = ctl.step(&mut st, &m, &r0, t(1e-3));
            if ok {
                assert!(got.is_ok(), "arm {arm}, {f:?}: {got:?}");
            } else {
                assert_eq!(
                    got,
                    Err(StepError::WrenchTooLarge(arm as u8)),
                    "arm {arm}, {f:?}"
                );
                assert_unchanged(&warm, &st, "wrench");
            }
        }
    }
}
both!(
    wrench_beyond_limits_is_rejected_per_arm,
    check_wrench_limit,
    0.0,
    0.0
);

/// Grasp points 0.3 ± 0.021 m apart (tolerance 0.02) are `GraspInconsistent` with the
/// measured distance; 0.3 ± 0.019 m are accepted; without a nominal distance, points closer
/// than the 0.01 m minimum are rejected.
fn check_grasp_distance<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let (ctl, warm, m0, r0) = warmed_up::<T>();
    let p1 = to64(&m0.x_e[0]).xy();
    let p2 = to64(&m0.x_e[1]).xy();
    let u = (p2 - p1).normalize();
    let mut worst = 0.0f64;
    let run = |ctl: &Controller<T>, dist: f64| {
        let mut m = m0;
        let p = p1 + u * dist;
        m.x_e[1].x = t(p.x);
        m.x_e[1].y = t(p.y);
        let mut st = warm;
        let got = ctl.step(&mut st, &m, &r0, t(1e-3));
        (got, st)
    };
    for dist in [0.321, 0.279, 0.5, 0.0] {
        let (got, st) = run(&ctl, dist);
        match got {
            Err(StepError::GraspInconsistent { distance_m }) => {
                worst = worst.max((distance_m - dist).abs());
            }
            other => panic!("distance {dist}: {other:?}"),
        }
        assert_unchanged(&warm, &st, "grasp distance");
    }
    for dist in [0.319, 0.281] {
        assert!(run(&ctl, dist).0.is_ok(), "distance {dist}");
    }
    // No nominal distance: only the minimum applies.
    let mut limits: Limits<T> = *ctl.config().limits();
    limits.grasp_distance_m = None;
    let loose = Controller::new(
        ConfigBuilder::paper(Scheme::Ahpf)
            .limits(limits)
            .build()
            .expect("config"),
    );
    for dist in [0.009, 0.0] {
        match run(&loose, dist).0 {
            Err(StepError::GraspInconsistent { distance_m }) => {
                worst = worst.max((distance_m - dist).abs());
            }
            other => panic!("distance {dist}: {other:?}"),
        }
    }
    assert!(run(&loose, 0.5).0.is_ok());
    check_err(name, worst, tol);
}
both!(
    grasp_points_inconsistent_with_grasp_are_rejected_with_their_distance,
    check_grasp_distance,
    1e-12,
    1e-6
);

/// `StepError::TipInconsistent` is documented ("the tip is farther from a grasp point than
/// the configured tolerance allows") but `validate` never checks the tip, and `Limits` has
/// no tolerance for it: a tip pose a metre away from the grasp is accepted.
#[test]
fn tip_pose_far_from_grasp_is_rejected_as_tip_inconsistent() {
    let (ctl, warm, m0, r0) = warmed_up::<f64>();
    let mut m = m0;
    m.x_t.x += 1.0;
    let mut st = warm;
    let got = ctl.step(&mut st, &m, &r0, 1e-3);
    assert!(
        matches!(got, Err(StepError::TipInconsistent { .. })),
        "{got:?}"
    );
}

// ---------------------------------------------------------------- adaptation

/// Every estimate of a state, flattened for comparison: θ̂_k, θ̂_d (both arms), θ̂_Jod, θ̂_ft,
/// θ̂_fI, the eq. 19 vectors and the RLS parameters.
fn estimate_parts<T: RealField + Copy>(st: &State<T>) -> Vec<(&'static str, Vec<T>)> {
    let e = st.estimates();
    let flat = |v: &[T]| v.to_vec();
    vec![
        ("theta_k", flat(e.theta_k.as_slice())),
        ("theta_d[0]", flat(e.theta_d[0].as_slice())),
        ("theta_d[1]", flat(e.theta_d[1].as_slice())),
        ("theta_jod", flat(e.theta_jod.as_slice())),
        ("theta_ft", flat(e.theta_ft.as_slice())),
        ("theta_fi", flat(e.theta_fi.as_slice())),
        (
            "com f_hat",
            st.com_estimator()
                .f_hat
                .iter()
                .flat_map(|v| [v.x, v.y])
                .collect(),
        ),
        ("rls theta", flat(st.rls().theta().as_slice())),
    ]
}

/// Over 2000 steps of the moving contact scenario CHPF leaves every estimate (and the eq. 19
/// and RLS states) exactly at its initial value, while AHPF changes every one of them.
fn check_chpf_frozen<T: RealField + Copy>(_name: &str, _tol: f64) {
    for scheme in [Scheme::Chpf, Scheme::Ahpf] {
        let ctl = controller::<T>(scheme);
        let init = ctl.initial_state();
        let mut st = init;
        for k in 0..2000 {
            let (m, r) = scenario_inputs::<T>(k, 1e-3, true);
            ctl.step(&mut st, &m, &r, t(1e-3))
                .unwrap_or_else(|e| panic!("{scheme:?} step {k}: {e:?}"));
        }
        assert_eq!(st.steps(), 2000);
        for ((name, a), (_, b)) in estimate_parts(&init).iter().zip(estimate_parts(&st).iter()) {
            match scheme {
                Scheme::Chpf => assert!(a == b, "CHPF changed {name}"),
                Scheme::Ahpf => assert!(a != b, "AHPF left {name} at its initial value"),
            }
        }
        if scheme == Scheme::Chpf {
            assert!(init.estimates() == st.estimates());
            assert!(init.com_estimator() == st.com_estimator());
            assert!(init.rls() == st.rls());
        }
    }
}
both!(
    chpf_never_changes_any_estimate_while_ahpf_changes_every_one,
    check_chpf_frozen,
    0.0,
    0.0
);

/// Random inputs that pass validation but are physically wild: joints anywhere in ±2π, rates
/// to 20 rad/s, arbitrary poses and twists, wrenches near their limits, any reference and
/// surface, `dt` in (0.1, 10] ms.
fn wild_inputs<T: RealField + Copy>(rng: &mut Rng) -> (Measurement<T>, Reference<T>, T) {
    let mut u = |lo: f64, hi: f64| rng.uniform(lo, hi);
    let q = Vector6::from_fn(|_, _| t(u(-2.0 * PI, 2.0 * PI)));
    let qd = Vector6::from_fn(|_, _| t(u(-19.0, 19.0)));
    let p1 = Vector2::new(u(-1.0, 1.0), u(-1.0, 1.0));
    let a = u(-PI, PI);
    let p2 = p1 + Vector2::new(a.cos(), a.sin()) * u(0.2805, 0.3195);
    // The tip at a wild direction but within the grasp's tip-distance tolerance (0.29905 ± 0.02 m).
    let b = u(-PI, PI);
    let pt = (p1 + p2) / 2.0 + Vector2::new(b.cos(), b.sin()) * u(0.2800, 0.3170);
    let x_e = [v3([p1.x, p1.y, u(-PI, PI)]), v3([p2.x, p2.y, u(-PI, PI)])];
    let x_t = v3([pt.x, pt.y, u(-PI, PI)]);
    let mut twist = || v3::<T>([u(-3.5, 3.5), u(-3.5, 3.5), u(-19.0, 19.0)]);
    let xd_e = [twist(), twist()];
    let xd_t = twist();
    let mut wrench = || v3::<T>([u(-350.0, 350.0), u(-350.0, 350.0), u(-99.0, 99.0)]);
    let f_e = [wrench(), wrench()];
    let surface = match u(0.0, 3.0) as u32 {
        0 => Surface::None,
        1 => {
            let b = u(-PI, PI);
            Surface::Flat {
                point: v2([u(-1.0, 1.0), u(-1.0, 1.0)]),
                normal: v2([b.cos(), b.sin()]),
            }
        }
        _ => Surface::Disc {
            centre: v2([u(-1.0, 1.0), u(-1.0, 1.0)]),
            radius: t(u(0.05, 1.0)),
        },
    };
    let r = Reference {
        x_td: v3([u(-2.0, 2.0), u(-2.0, 2.0), u(-PI, PI)]),
        xd_td: v3([u(-10.0, 10.0), u(-10.0, 10.0), u(-10.0, 10.0)]),
        xdd_td: v3([u(-100.0, 100.0), u(-100.0, 100.0), u(-100.0, 100.0)]),
        lambda_id: t(u(-100.0, 100.0)),
        lambda_td: t(u(-100.0, 100.0)),
        surface,
    };
    let m = Measurement {
        q,
        qd,
        x_e,
        xd_e,
        x_t,
        xd_t,
        f_e,
        vision_fresh: true,
    };
    (m, r, t(u(1e-4, 1e-2)))
}

fn inside<T: RealField + Copy, const N: usize>(
    v: &SVector<T, N>,
    lo: &SVector<T, N>,
    hi: &SVector<T, N>,
) -> bool {
    v.iter()
        .zip(lo.iter().zip(hi.iter()))
        .all(|(x, (l, h))| l <= x && x <= h)
}

/// 10⁴ AHPF steps on wild random inputs: after every step every projected estimate lies in
/// its configured box, the mass the law uses in its bounds, every torque finite and within
/// its limit, and a rejected step leaves the state unchanged. Most steps must succeed.
fn check_bounds_hold<T: RealField + Copy>(name: &str, _tol: f64) {
    let ctl = controller::<T>(Scheme::Ahpf);
    let cfg: &Config<T> = ctl.config();
    let b = cfg.bounds();
    let tau_max = cfg.limits().tau_max;
    let mut st = ctl.initial_state();
    let mut rng = Rng(0x5eed_0001);
    let (mut ok, mut rejected) = (0u32, std::collections::BTreeMap::<String, u32>::new());
    let mut at_bound = 0usize;
    let mut last = None;
    for k in 0..10_000 {
        let (m, r, dt) = wild_inputs::<T>(&mut rng);
        let before = st;
        match ctl.step(&mut st, &m, &r, dt) {
            Ok(cmd) => {
                ok += 1;
                last = Some(cmd.diagnostics);
                assert!(
                    cmd.tau
                        .iter()
                        .zip(tau_max.iter())
                        .all(|(x, l)| x.is_finite() && x.abs() <= *l),
                    "step {k}: τ {:?}",
                    cmd.tau
                );
            }
            Err(e) => {
                *rejected.entry(format!("{e:?}")).or_default() += 1;
                assert_unchanged(&before, &st, &format!("step {k} ({e:?})"));
            }
        }
        let e = st.estimates();
        let checks = [
            ("theta_k", inside(&e.theta_k, &b.theta_k.lo, &b.theta_k.hi)),
            (
                "theta_d[0]",
                inside(&e.theta_d[0], &b.theta_d[0].lo, &b.theta_d[0].hi),
            ),
            (
                "theta_d[1]",
                inside(&e.theta_d[1], &b.theta_d[1].lo, &b.theta_d[1].hi),
            ),
            (
                "theta_jod",
                inside(&e.theta_jod, &b.theta_jod.lo, &b.theta_jod.hi),
            ),
            (
                "theta_ft",
                inside(&e.theta_ft, &b.theta_ft.lo, &b.theta_ft.hi),
            ),
            (
                "theta_fi",
                inside(&e.theta_fi, &b.theta_fi.lo, &b.theta_fi.hi),
            ),
        ];
        for (what, within) in checks {
            assert!(within, "step {k}: {what} left its bounds: {e:?}");
        }
        // Components pressed against a bound (projection active), frozen ones excluded.
        let pressed = |v: &[T], lo: &[T], hi: &[T]| {
            v.iter()
                .zip(lo.iter().zip(hi.iter()))
                .filter(|(x, (l, h))| l < h && (x == l || x == h))
                .count()
        };
        let now = pressed(
            e.theta_k.as_slice(),
            b.theta_k.lo.as_slice(),
            b.theta_k.hi.as_slice(),
        ) + (0..2)
            .map(|a| {
                pressed(
                    e.theta_d[a].as_slice(),
                    b.theta_d[a].lo.as_slice(),
                    b.theta_d[a].hi.as_slice(),
                )
            })
            .sum::<usize>()
            + pressed(
                e.theta_jod.as_slice(),
                b.theta_jod.lo.as_slice(),
                b.theta_jod.hi.as_slice(),
            )
            + pressed(
                e.theta_ft.as_slice(),
                b.theta_ft.lo.as_slice(),
                b.theta_ft.hi.as_slice(),
            )
            + pressed(
                e.theta_fi.as_slice(),
                b.theta_fi.lo.as_slice(),
                b.theta_fi.hi.as_slice(),
            );
        at_bound = at_bound.max(now);
        let Some(d) = last else { continue };
        let (mlo, mhi) = b.mass_kg;
        assert!(
            mlo <= d.mass_rls_kg
                && d.mass_rls_kg <= mhi
                && mlo <= d.mass_contact_kg
                && d.mass_contact_kg <= mhi,
            "step {k}: mass {:?} / {:?}",
            d.mass_rls_kg,
            d.mass_contact_kg
        );
    }
    eprintln!(
        "{name}: {ok} steps accepted, rejected: {rejected:?}; up to {at_bound} of 50 adaptive \
         components held at a bound"
    );
    // The inputs are wild enough to drive estimates onto their bounds.
    assert!(at_bound >= 40, "projection hardly exercised: {at_bound}");
    assert!(
        ok >= 9_000,
        "only {ok} of 10⁴ wild steps accepted: {rejected:?}"
    );
}
both!(
    estimates_never_leave_config_bounds_under_wild_random_inputs,
    check_bounds_hold,
    0.0,
    0.0
);

/// Regression: `ParamBounds::max_tip_to_com_m` ("largest identified tip→COM distance") was
/// validated by the builder but never applied, and the COM the RLS reports wandered off under
/// wild inputs. It is a projection, so it holds to rounding.
#[test]
fn identified_com_stays_within_max_tip_to_com_distance() {
    let ctl = controller::<f64>(Scheme::Ahpf);
    let max = ctl.config().bounds().max_tip_to_com_m;
    let mut st = ctl.initial_state();
    let mut rng = Rng(0x5eed_0001);
    for k in 0..10_000 {
        let (m, r, dt) = wild_inputs::<f64>(&mut rng);
        if let Ok(cmd) = ctl.step(&mut st, &m, &r, dt) {
            // The RLS works on the filtered tip pose (the vision filter's), not the raw one.
            let tip = st.vision_filter().pose[2].xy();
            let d = (cmd.diagnostics.com_rls - tip).norm();
            assert!(
                d <= max * (1.0 + 1e-12),
                "step {k}: identified COM {d} m from the tip"
            );
        }
    }
}

// ---------------------------------------------------------------- configuration

type GainRef<T> = fn(&mut Gains<T>) -> &mut T;
type GainFields<T> = Vec<(&'static str, GainRef<T>)>;

/// The gains that must be > 0 and those that must be ≥ 0, with their error names.
fn gain_fields<T: RealField + Copy>() -> (GainFields<T>, GainFields<T>) {
    let positive: GainFields<T> = vec![
        ("k_p", |g| &mut g.k_p),
        ("alpha", |g| &mut g.alpha),
        ("k", |g| &mut g.k),
        ("damping.lambda_max", |g| &mut g.damping.lambda_max),
        ("damping.epsilon", |g| &mut g.damping.epsilon),
    ];
    let non_negative: GainFields<T> = vec![
        ("gamma", |g| &mut g.gamma),
        ("beta", |g| &mut g.beta),
        ("kappa", |g| &mut g.kappa),
        ("l_k", |g| &mut g.l_k),
        ("l_d", |g| &mut g.l_d),
        ("l_ft", |g| &mut g.l_ft),
        ("l_fi", |g| &mut g.l_fi),
        ("l_jod", |g| &mut g.l_jod),
        ("com.phi", |g| &mut g.com.phi),
        ("com.nu", |g| &mut g.com.nu),
        ("sigma", |g| &mut g.sigma),
    ];
    (positive, non_negative)
}

fn build_with_gains<T: RealField + Copy>(g: Gains<T>) -> Result<Config<T>, ConfigError> {
    ConfigBuilder::paper(Scheme::Ahpf).gains(g).build()
}

/// The paper and tuned presets build for both schemes; every gain rejects NaN and ±∞ as
/// `NonFinite(name)`; a negative value is `NotPositive(name)` or `Negative(name)` by kind;
/// zero is rejected for the positive gains and accepted for the others.
fn check_config_gains<T: RealField + Copy>(_name: &str, _tol: f64) {
    for scheme in [Scheme::Ahpf, Scheme::Chpf] {
        ConfigBuilder::<T>::paper(scheme).build().expect("paper");
        ConfigBuilder::<T>::paper(scheme)
            .gains(Gains::tuned())
            .build()
            .expect("tuned");
    }
    let (positive, non_negative) = gain_fields::<T>();
    for (kind_positive, fields) in [(true, positive), (false, non_negative)] {
        for (name, field) in fields {
            let with = |v: f64| {
                let mut g = Gains::<T>::paper();
                *field(&mut g) = t(v);
                build_with_gains(g)
            };
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert_eq!(
                    with(bad).err(),
                    Some(ConfigError::NonFinite(name)),
                    "{name} = {bad}"
                );
            }
            let neg = if kind_positive {
                ConfigError::NotPositive(name)
            } else {
                ConfigError::Negative(name)
            };
            assert_eq!(with(-1.0).err(), Some(neg), "{name} = −1");
            assert_eq!(with(-1e-30).err(), Some(neg), "{name} = −1e-30");
            if kind_positive {
                assert_eq!(
                    with(0.0).err(),
                    Some(ConfigError::NotPositive(name)),
                    "{name} = 0"
                );
            } else {
                assert!(with(0.0).is_ok(), "{name} = 0 must be accepted");
            }
            assert!(with(0.5).is_ok(), "{name} = 0.5");
        }
    }
}
both!(
    config_builder_rejects_non_finite_and_negative_gains_by_name,
    check_config_gains,
    0.0,
    0.0
);

/// The RLS forgetting factor must lie in (0, 1]: 0, negatives, values above 1 and
/// non-finite ones are `OutOfRange("rls.forgetting")`; 1 and 0.5 are accepted. The covariance
/// settings are checked too.
fn check_config_rls<T: RealField + Copy>(_name: &str, _tol: f64) {
    let base = *ConfigBuilder::<T>::paper(Scheme::Ahpf)
        .build()
        .expect("paper")
        .rls();
    let with = |f: &dyn Fn(&mut ahpf_core::estimators::RlsConfig<T>)| {
        let mut r = base;
        f(&mut r);
        ConfigBuilder::paper(Scheme::Ahpf).rls(r).build()
    };
    let out = Some(ConfigError::OutOfRange("rls.forgetting"));
    for v in [0.0, -0.0, -0.5, 1.0 + 1e-6, 2.0, f64::NAN, f64::INFINITY] {
        assert_eq!(with(&|r| r.forgetting = t(v)).err(), out, "forgetting {v}");
    }
    for v in [1.0, 0.5, 1e-6] {
        assert!(with(&|r| r.forgetting = t(v)).is_ok(), "forgetting {v}");
    }
    assert_eq!(
        with(&|r| r.initial_covariance = t(0.0)).err(),
        Some(ConfigError::NotPositive("rls.initial_covariance"))
    );
    assert_eq!(
        with(&|r| r.max_covariance_trace = t(50.0)).err(),
        Some(ConfigError::OutOfRange("rls.max_covariance_trace"))
    );
    assert_eq!(
        with(&|r| r.filter_tau_s = t(f64::NAN)).err(),
        Some(ConfigError::NonFinite("rls.filter_tau_s"))
    );
    assert_eq!(
        with(&|r| r.filter_tau_s = t(-0.01)).err(),
        Some(ConfigError::NotPositive("rls.filter_tau_s"))
    );
}
both!(
    config_builder_rejects_forgetting_outside_zero_one_and_bad_covariance,
    check_config_rls,
    0.0,
    0.0
);

/// Limits: inverted (or empty) joint ranges are `Bounds`, non-positive or non-finite limits
/// `NotPositive`/`NonFinite` by name, a bad nominal grasp distance and bad `R_t` settings
/// are rejected by name.
fn check_config_limits<T: RealField + Copy>(_name: &str, _tol: f64) {
    let base = *ConfigBuilder::<T>::paper(Scheme::Ahpf)
        .build()
        .expect("paper")
        .limits();
    let with = |f: &dyn Fn(&mut Limits<T>)| {
        let mut l = base;
        f(&mut l);
        ConfigBuilder::paper(Scheme::Ahpf).limits(l).build()
    };
    let jb = Some(ConfigError::Bounds("limits.joint_lo/joint_hi"));
    for j in 0..6 {
        assert_eq!(
            with(&|l| std::mem::swap(&mut l.joint_lo[j], &mut l.joint_hi[j])).err(),
            jb
        );
        assert_eq!(with(&|l| l.joint_lo[j] = l.joint_hi[j]).err(), jb);
        assert_eq!(with(&|l| l.joint_hi[j] = t(f64::NAN)).err(), jb);
    }
    type LimRef<T> = fn(&mut Limits<T>) -> &mut T;
    let fields: [(&'static str, LimRef<T>); 11] = [
        ("limits.dt_max_s", |l| &mut l.dt_max_s),
        ("limits.max_wrist_force_n", |l| &mut l.max_wrist_force_n),
        ("limits.max_wrist_torque_nm", |l| &mut l.max_wrist_torque_nm),
        ("limits.min_grasp_distance_m", |l| {
            &mut l.min_grasp_distance_m
        }),
        ("limits.max_force_integral_ns", |l| {
            &mut l.max_force_integral_ns
        }),
        ("limits.contact_integral_leak_per_s", |l| {
            &mut l.contact_integral_leak_per_s
        }),
        ("limits.contact_threshold_n", |l| &mut l.contact_threshold_n),
        ("limits.approach_speed_m_s", |l| &mut l.approach_speed_m_s),
        ("limits.max_joint_rate_rad_s", |l| {
            &mut l.max_joint_rate_rad_s
        }),
        ("limits.max_vision_speed_m_s", |l| {
            &mut l.max_vision_speed_m_s
        }),
        ("limits.max_vision_rate_rad_s", |l| {
            &mut l.max_vision_rate_rad_s
        }),
    ];
    for (name, field) in fields {
        assert_eq!(
            with(&|l| *field(l) = t(f64::NAN)).err(),
            Some(ConfigError::NonFinite(name))
        );
        assert_eq!(
            with(&|l| *field(l) = t(f64::INFINITY)).err(),
            Some(ConfigError::NonFinite(name))
        );
        assert_eq!(
            with(&|l| *field(l) = t(0.0)).err(),
            Some(ConfigError::NotPositive(name))
        );
        assert_eq!(
            with(&|l| *field(l) = t(-1.0)).err(),
            Some(ConfigError::NotPositive(name))
        );
    }
    for j in 0..6 {
        assert_eq!(
            with(&|l| l.tau_max[j] = t(-1.0)).err(),
            Some(ConfigError::NotPositive("limits.tau_max"))
        );
    }
    assert_eq!(
        with(&|l| l.grasp_distance_m = Some((t(0.3), t(0.0)))).err(),
        Some(ConfigError::NotPositive("limits.grasp_distance_m"))
    );
}
both!(
    config_builder_rejects_inverted_joint_bounds_and_bad_limits_by_name,
    check_config_limits,
    0.0,
    0.0
);

/// A non-finite torque limit is reported as `NotPositive`, unlike every other non-finite
/// setting (`NonFinite(name)`).
#[test]
fn non_finite_torque_limit_is_non_finite_error() {
    let mut l = *ConfigBuilder::<f64>::paper(Scheme::Ahpf)
        .build()
        .expect("paper")
        .limits();
    l.tau_max[0] = f64::NAN;
    assert_eq!(
        ConfigBuilder::paper(Scheme::Ahpf).limits(l).build().err(),
        Some(ConfigError::NonFinite("limits.tau_max"))
    );
}
