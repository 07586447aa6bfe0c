//! Criterion benchmarks of one control cycle and of its pieces.
//!
//! Inputs come from a recorded S2 window, in contact, every estimator running: the closed
//! loop of the controller with the rigid-body plant of `crates/ahpf-testbed/src/plant.rs` (the same
//! plant the firmware carries; no rapier; `Preset::Tuned` for `ahpf_step`/`chpf_step` and the
//! pieces, `Preset::Paper` and `Preset::FullWrench` (the simulator's default law) as named),
//! 3 s into S2, then 1000 cycles. Each bench iteration takes the next sample of the window,
//! so the finite-difference terms and the estimators see a realistic, moving sequence; the
//! step benches restart from the state saved at 3 s when the window wraps (a state copy every
//! 1000 iterations).
//!
//! Full run (report these numbers, never assert them):
//! `cargo bench --bench control_cycle -- --warm-up-time 1 --measurement-time 3`.
//! CI smoke test: `cargo bench -- --test`.

use ahpf_testbed::plant;

use std::hint::black_box;

use ahpf_core::config::Preset;
use ahpf_core::estimators::contact_force_estimate;
use ahpf_core::estimators::rls::RlsSample;
use ahpf_core::grasp::GraspGeometry;
use ahpf_core::pinv::damped_pinv3;
use ahpf_core::regressors::{arm_dynamics_regressor, object_regressor};
use ahpf_core::{
    ConfigBuilder, Controller, Diagnostics, GRAVITY_M_PER_S2, Measurement, Reference, Scheme, State,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{RealField, Vector2, Vector3};

/// Cycles before the window (3 s into S2).
const START: usize = 3000;
/// Window length.
const WINDOW: usize = 1000;

struct Fixture<T: RealField + Copy> {
    ctrl: Controller<T>,
    /// State before window sample 0.
    state: State<T>,
    /// Measurement, reference and the state *before* each window sample (for the pieces).
    window: Vec<(Measurement<T>, Reference<T>, State<T>)>,
    /// The diagnostics each window sample's step returned.
    diagnostics: Vec<Diagnostics<T>>,
    dt: T,
}

fn fixture<T: RealField + Copy>(scheme: Scheme, preset: Preset) -> Fixture<T> {
    let cfg = ConfigBuilder::<T>::preset(preset, scheme)
        .build()
        .expect("preset configuration is valid");
    let ctrl = Controller::new(cfg);
    let mut state = ctrl.initial_state();
    let mut plant = plant::Plant::s2_in_contact(plant::LAMBDA_TD / plant::K_T, plant::LAMBDA_ID)
        .expect("S2 start pose is reachable");
    let mut window = Vec::with_capacity(WINDOW);
    let mut diagnostics = Vec::with_capacity(WINDOW);
    plant::closed_loop(
        &ctrl,
        &mut state,
        &mut plant,
        START + WINDOW,
        |k, m, r, s, cmd| {
            if k >= START {
                window.push((
                    plant::measurement_as::<T>(m),
                    plant::reference_as::<T>(r),
                    *s,
                ));
                diagnostics.push(cmd.diagnostics);
            }
        },
    )
    .expect("S2 closed loop runs");
    assert!(
        diagnostics.iter().all(|d| d.in_contact),
        "the bench window must be in contact"
    );
    Fixture {
        ctrl,
        state: window[0].2,
        window,
        diagnostics,
        dt: T::from_subset(&plant::DT),
    }
}

/// One full control step per iteration, walking the window.
fn bench_step<T: RealField + Copy>(
    c: &mut Criterion,
    group: &str,
    id: &str,
    scheme: Scheme,
    preset: Preset,
) {
    let f = fixture::<T>(scheme, preset);
    let mut g = c.benchmark_group(group);
    let mut state = f.state;
    let mut k = 0usize;
    g.bench_function(id, |b| {
        b.iter(|| {
            if k == WINDOW {
                k = 0;
                state = f.state;
            }
            let (m, r, _) = &f.window[k];
            k += 1;
            f.ctrl.step(
                black_box(&mut state),
                black_box(m),
                black_box(r),
                black_box(f.dt),
            )
        })
    });
    g.finish();
}

/// A piece bench with the id `group/f64`, like the step benches.
fn f64_bench<R>(c: &mut Criterion, group: &str, mut f: impl FnMut() -> R) {
    let mut g = c.benchmark_group(group);
    g.bench_function("f64", |b| b.iter(&mut f));
    g.finish();
}

fn steps(c: &mut Criterion) {
    bench_step::<f64>(c, "ahpf_step", "f64", Scheme::Ahpf, Preset::Tuned);
    bench_step::<f32>(c, "ahpf_step", "f32", Scheme::Ahpf, Preset::Tuned);
    bench_step::<f64>(c, "chpf_step", "f64", Scheme::Chpf, Preset::Tuned);
    // The paper's law as published, and the simulator's default law.
    bench_step::<f64>(c, "ahpf_step_paper", "f64", Scheme::Ahpf, Preset::Paper);
    bench_step::<f32>(c, "ahpf_step_paper", "f32", Scheme::Ahpf, Preset::Paper);
    bench_step::<f64>(
        c,
        "ahpf_step_full_wrench",
        "f64",
        Scheme::Ahpf,
        Preset::FullWrench,
    );
    bench_step::<f32>(
        c,
        "ahpf_step_full_wrench",
        "f32",
        Scheme::Ahpf,
        Preset::FullWrench,
    );
}

/// Geometry of a window sample as the step builds it (COM from the eq. 19 state).
fn geometry(m: &Measurement<f64>, s: &State<f64>) -> GraspGeometry<f64> {
    let xy = |v: &Vector3<f64>| Vector2::new(v.x, v.y);
    let pts = [xy(&m.x_e[0]), xy(&m.x_e[1]), xy(&m.x_t)];
    let x_o = s.com_estimator().com(&pts, m.x_t.z);
    GraspGeometry::new(&pts[0], &pts[1], &pts[2], &x_o).expect("grasp points are apart")
}

fn pieces(c: &mut Criterion) {
    let f = fixture::<f64>(Scheme::Ahpf, Preset::Tuned);
    let cfg = *f.ctrl.config();
    let arm = *cfg.arm();
    let gains = *cfg.gains();
    let g = GRAVITY_M_PER_S2;
    let n = f.window.len();

    // Both arm Jacobian blocks of every sample, estimated lengths.
    let jac: Vec<_> = f
        .window
        .iter()
        .flat_map(|(m, _, s)| arm.jacobian(&s.estimates().theta_k, &m.q))
        .collect();
    let mut k = 0usize;
    f64_bench(c, "pinv", || {
        k = (k + 1) % jac.len();
        damped_pinv3(black_box(&jac[k]), black_box(&gains.damping))
    });

    // Arm 1's dynamics regressor with the step's q̇_r and a finite-difference q̈_r.
    let arm_in: Vec<_> = (0..n)
        .map(|i| {
            let (m, _, _) = &f.window[i];
            let qd_r = f.diagnostics[i].qd_r;
            let qdd_r = (qd_r - f.diagnostics[(i + n - 1) % n].qd_r) / plant::DT;
            let h = |v: &nalgebra::Vector6<f64>| Vector3::new(v[0], v[1], v[2]);
            (h(&m.q), h(&m.qd), h(&qd_r), h(&qdd_r))
        })
        .collect();
    let beta = arm.bases[0].beta;
    let mut k = 0usize;
    f64_bench(c, "regressor_arm", || {
        k = (k + 1) % n;
        let (q, qd, qd_r, qdd_r) = &arm_in[k];
        arm_dynamics_regressor(
            black_box(beta),
            black_box(q),
            black_box(qd),
            black_box(qd_r),
            black_box(qdd_r),
            g,
        )
    });

    // Object regressor with the sample's geometry and the reference acceleration mapped to
    // the COM.
    let obj_in: Vec<_> = f
        .window
        .iter()
        .map(|(m, r, s)| {
            let geom = geometry(m, s);
            (m.q, geom.p, geom.tip_map * r.xdd_td)
        })
        .collect();
    let mut k = 0usize;
    f64_bench(c, "regressor_object", || {
        k = (k + 1) % n;
        let (q, p, xdd_or) = &obj_in[k];
        object_regressor(
            black_box(&arm),
            black_box(q),
            black_box(p),
            black_box(xdd_or),
            g,
        )
    });

    // Eq. 19: one update and the COM it gives, as in the step.
    let com_in: Vec<_> = f
        .window
        .iter()
        .map(|(m, _, s)| {
            let xy = |v: &Vector3<f64>| Vector2::new(v.x, v.y);
            (
                *s.com_estimator(),
                [xy(&m.x_e[0]), xy(&m.x_e[1]), xy(&m.x_t)],
                m.x_t.z,
            )
        })
        .collect();
    let mut k = 0usize;
    f64_bench(c, "com_estimator", || {
        k = (k + 1) % n;
        let (est, pts, th) = &com_in[k];
        let next = black_box(est).updated(&gains.com, black_box(pts), *th, f.dt);
        next.com(pts, *th)
    });

    // Wrist-wrench RLS: one sample in contact (tangential and moment rows).
    let normal = match f.window[0]
        .1
        .surface
        .at(&Vector2::new(f.window[0].0.x_t.x, f.window[0].0.x_t.y))
    {
        Some(sp) => sp.normal,
        None => panic!("S2 surface defined at the tip"),
    };
    let rls_in: Vec<_> = f
        .window
        .iter()
        .map(|(m, _, s)| {
            let sample = RlsSample {
                x_t: m.x_t,
                xd_t: m.xd_t,
                p_e: [
                    Vector2::new(m.x_e[0].x, m.x_e[0].y),
                    Vector2::new(m.x_e[1].x, m.x_e[1].y),
                ],
                f_e: m.f_e,
                normal: Some(normal),
            };
            (*s.rls(), sample)
        })
        .collect();
    let rls_cfg = *cfg.rls();
    let mut k = 0usize;
    f64_bench(c, "rls_estimator", || {
        k = (k + 1) % n;
        let (est, sample) = &rls_in[k];
        black_box(est).updated(&rls_cfg, black_box(sample), g, f.dt)
    });

    // Eq. 15 with the identified mass.
    let contact_in: Vec<_> = f
        .window
        .iter()
        .zip(&f.diagnostics)
        .map(|((m, _, _), d)| (m.f_e, d.mass_rls_kg))
        .collect();
    let zero = Vector2::zeros();
    let mut k = 0usize;
    f64_bench(c, "contact_estimator", || {
        k = (k + 1) % n;
        let (f_e, mass) = &contact_in[k];
        contact_force_estimate(
            black_box(&normal),
            black_box(f_e),
            black_box(*mass),
            g,
            black_box(&zero),
        )
    });
}

criterion_group!(benches, steps, pieces);
criterion_main!(benches);
