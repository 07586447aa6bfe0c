//! Adversarial inputs to [`Controller::step`] (`docs/validation.md#fuzzing`): 10⁵ proptest cases per
//! scalar type (f64 and f32), each a sequence of 1–6 calls, over arbitrary measurements,
//! references, surfaces and `dt` — NaN, ±∞, ±0, subnormals, huge and tiny magnitudes of
//! either sign, arbitrary bit patterns, and plausible values near a consistent trajectory so
//! that many calls pass validation and drive the whole law. The contract:
//!
//! * `step` never panics (proptest fails the case on a panic);
//! * every `Ok` torque is finite and within the configured limit, the saturation flags are
//!   right, and every estimate stays finite and inside its projection box;
//! * every `Err` leaves the state bit-identical (compared through its `Debug` text, which tells
//!   −0 from +0 and prints NaN), so the next call starts from where the last good one left.
//!
//! Each call starts from a consistent sample of the moving scenario of `common` (exact
//! sensors, in contact on the S2-sloped line or in free space), then overrides a few scalars
//! with adversarial values (sparse), jitters every scalar (moderate), or replaces all of them
//! (dense); the surface, `dt` and how far the base trajectory advances between calls are drawn
//! too. Cases start from the initial state or from states warmed up along the trajectory.
//!
//! The seed is fixed (reproducible CI); `PROPTEST_RNG_SEED=<u64>` explores another stream.
//! Run: `cargo test --release -p ahpf-core --test adversarial -- --nocapture`.

#[macro_use]
mod common;

use std::cell::RefCell;
use std::collections::BTreeMap;

use ahpf_core::{ConfigBuilder, Controller, Measurement, Reference, Scheme, State, Surface};
use common::{from64, scenario_inputs, t};
use nalgebra::{RealField, SVector, Vector2};
use proptest::prelude::*;
use proptest::test_runner::{Config as PtConfig, RngSeed, TestCaseError, TestRunner};

/// Cases per scalar type.
const CASES: u32 = 100_000;
/// Default seed of the case stream.
const SEED: u64 = 0x00AD_5E55_A121_0006;
/// Base trajectory length, control periods of 1 ms.
const BASE_LEN: usize = 1200;
/// Start points of the cases: the initial state, or warmed up this many exact steps.
const WARM: [usize; 4] = [0, 1, 40, 400];
/// Number of scalar slots of one call: 36 in the measurement, 11 in the reference, `dt`.
const SLOTS: usize = 48;

// ---------------------------------------------------------------- values

/// Values that break naive code, f32's edges included (they become ±∞, 0 or subnormal there).
const SPECIALS: [f64; 26] = [
    f64::NAN,
    -f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    f64::EPSILON,
    f64::MAX,
    f64::MIN,
    1e154,
    -1e154,
    f32::MAX as f64,
    f32::MIN as f64,
    f32::MIN_POSITIVE as f64,
    1e-45,
    3.5e38,
    1.0,
    -1.0,
    1e-3,
    -1e-3,
    0.01 + 1e-12,
    std::f64::consts::PI,
];

/// One adversarial scalar.
fn adversarial() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => proptest::sample::select(SPECIALS.to_vec()),
        3 => proptest::num::f64::ANY,
        2 => (any::<bool>(), 3i32..=308, 1.0..10.0f64)
            .prop_map(|(neg, e, m)| if neg { -m } else { m } * 10f64.powi(e)),
        2 => (any::<bool>(), -323i32..=-3, 1.0..10.0f64)
            .prop_map(|(neg, e, m)| if neg { -m } else { m } * 10f64.powi(e)),
        1 => -1e4..1e4f64,
    ]
}

/// The typical size of each slot, for the moderate jitter.
const SCALE: [f64; SLOTS] = {
    let mut s = [0.0; SLOTS];
    let mut i = 0;
    while i < SLOTS {
        s[i] = match i {
            0..=5 => 0.1,    // q, rad
            6..=11 => 2.0,   // q̇, rad/s
            12..=17 => 0.01, // x_e, m / rad
            18..=23 => 0.5,  // ẋ_e
            24..=26 => 0.01, // x_t
            27..=29 => 0.5,  // ẋ_t
            30..=35 => 30.0, // F_e, N / N·m
            36..=38 => 0.05, // x_td
            39..=41 => 1.0,  // ẋ_td
            42..=44 => 20.0, // ẍ_td
            45..=46 => 30.0, // λ_Id, λ_td
            _ => 1e-3,       // dt
        };
        i += 1;
    }
    s
};

/// How one call's inputs depart from the base sample.
#[derive(Clone, Debug)]
enum Inputs {
    /// Exactly the base sample.
    Exact,
    /// A few slots overridden.
    Sparse(Vec<(usize, f64)>),
    /// Every slot moved by `u·scale`, `u ∈ [−a, a]`, then a few overridden.
    Jitter(Vec<f64>, Vec<(usize, f64)>),
    /// Every slot replaced.
    Dense(Vec<f64>),
}

/// The surface of one call.
#[derive(Clone, Debug)]
enum SurfaceSel {
    Base,
    Free,
    /// A flat surface through `(x, y)` with normal `(nx, ny)` (not necessarily unit).
    Flat(f64, f64, f64, f64),
    /// A disc; `None` centre: centred exactly on the base tip (normal undefined there).
    Disc(Option<(f64, f64)>, f64),
}

#[derive(Clone, Debug)]
struct Call {
    inputs: Inputs,
    surface: SurfaceSel,
    /// Base samples to advance before this call (0 repeats the previous sample).
    advance: usize,
}

#[derive(Clone, Debug)]
struct Case {
    scheme: Scheme,
    contact: bool,
    /// Index into [`WARM`].
    warm: usize,
    calls: Vec<Call>,
}

fn overrides() -> impl Strategy<Value = Vec<(usize, f64)>> {
    proptest::collection::vec((0..SLOTS, adversarial()), 1..=4)
}

fn inputs() -> impl Strategy<Value = Inputs> {
    prop_oneof![
        2 => Just(Inputs::Exact),
        5 => overrides().prop_map(Inputs::Sparse),
        3 => (
            proptest::collection::vec(-1.0..1.0f64, SLOTS),
            proptest::collection::vec((0..SLOTS, adversarial()), 0..=2),
        )
            .prop_map(|(j, o)| Inputs::Jitter(j, o)),
        1 => proptest::collection::vec(adversarial(), SLOTS).prop_map(Inputs::Dense),
    ]
}

fn surface() -> impl Strategy<Value = SurfaceSel> {
    let any_or = |lo: f64, hi: f64| prop_oneof![3 => lo..hi, 1 => adversarial()];
    prop_oneof![
        8 => Just(SurfaceSel::Base),
        1 => Just(SurfaceSel::Free),
        1 => (any_or(-1.0, 1.0), any_or(0.0, 2.0), any_or(-1.0, 1.0), any_or(-1.0, 1.0))
            .prop_map(|(x, y, nx, ny)| SurfaceSel::Flat(x, y, nx, ny)),
        1 => (
            proptest::option::of((any_or(-1.0, 1.0), any_or(0.0, 2.0))),
            any_or(-0.1, 1.0),
        )
            .prop_map(|(c, r)| SurfaceSel::Disc(c, r)),
    ]
}

fn call() -> impl Strategy<Value = Call> {
    (
        inputs(),
        surface(),
        prop_oneof![1 => Just(0usize), 6 => Just(1usize), 1 => 2..50usize],
    )
        .prop_map(|(inputs, surface, advance)| Call {
            inputs,
            surface,
            advance,
        })
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop_oneof![4 => Just(Scheme::Ahpf), 1 => Just(Scheme::Chpf)],
        any::<bool>(),
        0..WARM.len(),
        proptest::collection::vec(call(), 1..=6),
    )
        .prop_map(|(scheme, contact, warm, calls)| Case {
            scheme,
            contact,
            warm,
            calls,
        })
}

// ---------------------------------------------------------------- slots

fn slot_mut<'a, T: RealField + Copy>(
    m: &'a mut Measurement<T>,
    r: &'a mut Reference<T>,
    dt: &'a mut T,
    i: usize,
) -> Option<&'a mut T> {
    Some(match i {
        0..=5 => &mut m.q[i],
        6..=11 => &mut m.qd[i - 6],
        12..=14 => &mut m.x_e[0][i - 12],
        15..=17 => &mut m.x_e[1][i - 15],
        18..=20 => &mut m.xd_e[0][i - 18],
        21..=23 => &mut m.xd_e[1][i - 21],
        24..=26 => &mut m.x_t[i - 24],
        27..=29 => &mut m.xd_t[i - 27],
        30..=32 => &mut m.f_e[0][i - 30],
        33..=35 => &mut m.f_e[1][i - 33],
        36..=38 => &mut r.x_td[i - 36],
        39..=41 => &mut r.xd_td[i - 39],
        42..=44 => &mut r.xdd_td[i - 42],
        45 => &mut r.lambda_id,
        46 => &mut r.lambda_td,
        47 => dt,
        _ => return None,
    })
}

/// The inputs of one call of `c` at base sample `(m, r)`.
fn apply<T: RealField + Copy>(
    c: &Call,
    base: &(Measurement<T>, Reference<T>),
) -> (Measurement<T>, Reference<T>, T) {
    let (mut m, mut r) = *base;
    let mut dt: T = t(1e-3);
    let set = |m: &mut Measurement<T>, r: &mut Reference<T>, dt: &mut T, i: usize, v: f64| {
        if let Some(s) = slot_mut(m, r, dt, i) {
            *s = t(v);
        }
    };
    match &c.inputs {
        Inputs::Exact => {}
        Inputs::Sparse(o) => {
            for &(i, v) in o {
                set(&mut m, &mut r, &mut dt, i, v);
            }
        }
        Inputs::Jitter(j, o) => {
            for (i, u) in j.iter().enumerate() {
                if let Some(s) = slot_mut(&mut m, &mut r, &mut dt, i) {
                    *s += t::<T>(u * SCALE[i]);
                }
            }
            for &(i, v) in o {
                set(&mut m, &mut r, &mut dt, i, v);
            }
        }
        Inputs::Dense(all) => {
            for (i, v) in all.iter().enumerate() {
                set(&mut m, &mut r, &mut dt, i, *v);
            }
        }
    }
    r.surface = match c.surface {
        SurfaceSel::Base => base.1.surface,
        SurfaceSel::Free => Surface::None,
        SurfaceSel::Flat(x, y, nx, ny) => Surface::Flat {
            point: Vector2::new(t(x), t(y)),
            normal: Vector2::new(t(nx), t(ny)),
        },
        SurfaceSel::Disc(centre, radius) => Surface::Disc {
            centre: match centre {
                Some((x, y)) => Vector2::new(t(x), t(y)),
                None => base.0.x_t.xy(),
            },
            radius: t(radius),
        },
    };
    (m, r, dt)
}

// ---------------------------------------------------------------- the property

fn inside<T: RealField + Copy, const N: usize>(
    v: &SVector<T, N>,
    b: &ahpf_core::config::Bounds<T, N>,
) -> bool {
    v.iter()
        .zip(b.lo.iter().zip(b.hi.iter()))
        .all(|(x, (l, h))| x.is_finite() && l <= x && x <= h)
}

/// Inputs along the base trajectory and the warm-start states, per scheme and contact flag.
struct Fixture<T: RealField + Copy> {
    controllers: [Controller<T>; 2],
    base: [Vec<(Measurement<T>, Reference<T>)>; 2],
    /// `warm[scheme][contact][w]`.
    warm: [[Vec<State<T>>; 2]; 2],
}

fn scheme_index(s: Scheme) -> usize {
    match s {
        Scheme::Ahpf => 0,
        Scheme::Chpf => 1,
    }
}

impl<T: RealField + Copy> Fixture<T> {
    fn new() -> Self {
        let controllers = [Scheme::Ahpf, Scheme::Chpf]
            .map(|s| Controller::new(ConfigBuilder::paper(s).build().expect("paper config")));
        let base = [false, true].map(|contact| {
            (0..BASE_LEN)
                .map(|k| {
                    let (m, r) = scenario_inputs::<f64>(k, 1e-3, contact);
                    let m = Measurement {
                        q: from64(&m.q),
                        qd: from64(&m.qd),
                        x_e: [from64(&m.x_e[0]), from64(&m.x_e[1])],
                        xd_e: [from64(&m.xd_e[0]), from64(&m.xd_e[1])],
                        x_t: from64(&m.x_t),
                        xd_t: from64(&m.xd_t),
                        f_e: [from64(&m.f_e[0]), from64(&m.f_e[1])],
                        vision_fresh: true,
                    };
                    let surface = match r.surface {
                        Surface::Flat { point, normal } => Surface::Flat {
                            point: from64(&point),
                            normal: from64(&normal),
                        },
                        _ => Surface::None,
                    };
                    let r = Reference {
                        x_td: from64(&r.x_td),
                        xd_td: from64(&r.xd_td),
                        xdd_td: from64(&r.xdd_td),
                        lambda_id: t(r.lambda_id),
                        lambda_td: t(r.lambda_td),
                        surface,
                    };
                    (m, r)
                })
                .collect::<Vec<_>>()
        });
        let warm = [0, 1].map(|s| {
            [0, 1].map(|c| {
                let ctl = &controllers[s];
                let mut st = ctl.initial_state();
                let mut out = Vec::new();
                let mut k = 0;
                for &w in &WARM {
                    while k < w {
                        let (m, r) = &base[c][k];
                        ctl.step(&mut st, m, r, t(1e-3)).expect("warm-up step");
                        k += 1;
                    }
                    out.push(st);
                }
                out
            })
        });
        Self {
            controllers,
            base,
            warm,
        }
    }
}

#[derive(Default)]
struct Stats {
    calls: u64,
    ok: u64,
    saturated: u64,
    errors: BTreeMap<String, u64>,
}

/// Runs one case; `Err` describes the first broken promise.
fn check_case<T: RealField + Copy>(
    fx: &Fixture<T>,
    case: &Case,
    strict: bool,
    stats: &mut Stats,
) -> Result<(), String> {
    let s = scheme_index(case.scheme);
    let c = usize::from(case.contact);
    let ctl = &fx.controllers[s];
    let cfg = ctl.config();
    let b = cfg.bounds();
    let tau_max = cfg.limits().tau_max;
    let mut st = fx.warm[s][c][case.warm];
    let mut k = WARM[case.warm];
    for (n, call) in case.calls.iter().enumerate() {
        k = (k + call.advance).min(BASE_LEN - 1);
        let (m, r, dt) = apply(call, &fx.base[c][k]);
        let before = st;
        stats.calls += 1;
        match ctl.step(&mut st, &m, &r, dt) {
            Ok(cmd) => {
                stats.ok += 1;
                for (j, (x, l)) in cmd.tau.iter().zip(tau_max.iter()).enumerate() {
                    if !(x.is_finite() && x.abs() <= *l) {
                        return Err(format!("call {n}: τ[{j}] = {x:?} (limit {l:?})"));
                    }
                    if cmd.saturated[j] && x.abs() != *l {
                        return Err(format!("call {n}: saturation flag {j} wrong for {x:?}"));
                    }
                }
                if cmd.saturated.iter().any(|f| *f) {
                    stats.saturated += 1;
                }
                let e = st.estimates();
                let within = [
                    ("theta_k", inside(&e.theta_k, &b.theta_k)),
                    ("theta_d[0]", inside(&e.theta_d[0], &b.theta_d[0])),
                    ("theta_d[1]", inside(&e.theta_d[1], &b.theta_d[1])),
                    ("theta_jod", inside(&e.theta_jod, &b.theta_jod)),
                    ("theta_ft", inside(&e.theta_ft, &b.theta_ft)),
                    ("theta_fi", inside(&e.theta_fi, &b.theta_fi)),
                ];
                if let Some((what, _)) = within.iter().find(|(_, ok)| !ok) {
                    return Err(format!("call {n}: {what} left its bounds: {e:?}"));
                }
                // Strict: nothing non-finite may enter the committed state (estimator states,
                // integrals, the previous-step memory) or the step's diagnostics; the
                // estimates are checked above in either mode.
                if strict {
                    let text = format!("{st:?} {:?}", cmd.diagnostics);
                    if text.contains("NaN") || text.contains("inf") {
                        return Err(format!("call {n}: non-finite value committed: {text}"));
                    }
                }
                let d = &cmd.diagnostics;
                let (lo, hi) = b.mass_kg;
                if !(lo <= d.mass_contact_kg && d.mass_contact_kg <= hi) {
                    return Err(format!("call {n}: contact mass {:?}", d.mass_contact_kg));
                }
            }
            Err(e) => {
                let kind = format!("{e:?}");
                let kind = kind.split(" {").next().unwrap_or_default().to_string();
                *stats.errors.entry(kind).or_default() += 1;
                // `==` first (cheap); the Debug text also catches a changed sign of zero and a
                // NaN that `==` cannot compare.
                let (b, a) = (format!("{before:?}"), format!("{st:?}"));
                if b != a {
                    return Err(format!(
                        "call {n}: {e:?} changed the state:\n before {b}\n after  {a}"
                    ));
                }
            }
        }
    }
    Ok(())
}

fn check_adversarial<T: RealField + Copy>(name: &str, _tol: f64) {
    run_adversarial::<T>(name, false);
}

fn check_adversarial_strict<T: RealField + Copy>(name: &str, _tol: f64) {
    run_adversarial::<T>(name, true);
}

fn run_adversarial<T: RealField + Copy>(name: &str, strict: bool) {
    let fx = Fixture::<T>::new();
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    let mut runner = TestRunner::new(PtConfig {
        cases: CASES,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        max_shrink_iters: 2_000,
        ..PtConfig::default()
    });
    let stats = RefCell::new(Stats::default());
    let start = std::time::Instant::now();
    let result = runner.run(&case(), |case| {
        check_case(&fx, &case, strict, &mut stats.borrow_mut()).map_err(TestCaseError::fail)
    });
    let st = stats.into_inner();
    eprintln!(
        "{name}: {CASES} cases (seed {seed:#x}), {} calls in {:.1} s: {} Ok ({} saturated), \
         errors {:?}",
        st.calls,
        start.elapsed().as_secs_f64(),
        st.ok,
        st.saturated,
        st.errors
    );
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    // The cases must drive the law, not only its input checks.
    assert!(
        st.ok * 5 >= st.calls,
        "{name}: only {} of {} calls reached the law",
        st.ok,
        st.calls
    );
}
both!(
    step_never_panics_outputs_finite_limited_torques_and_errors_leave_the_state_unchanged,
    check_adversarial,
    0.0,
    0.0
);

/// The committed state must stay finite too: the same 10⁵ cases, also asserting that no NaN or
/// ±∞ reaches any part of the state an `Ok` step commits. Fails: a finite but absurd input
/// (the shrunk case: a tip angular rate `ẋ_t.z = 4.9·10¹⁹ rad/s`, one call, then an exact
/// sample) is accepted, the wrist-wrench RLS differentiates it into `±∞` regressor rows
/// (`h_filt`), and `step` returns `Ok` with a finite torque while committing the poisoned RLS
/// state; see [`a_huge_finite_twist_must_not_poison_the_identification`].
mod committed_state_stays_finite {
    #[test]
    fn f64() {
        super::check_adversarial_strict::<f64>("committed_state_stays_finite::f64", 0.0);
    }
    #[test]
    fn f32() {
        super::check_adversarial_strict::<f32>("committed_state_stays_finite::f32", 0.0);
    }
}

/// The shrunk reproduction of the strict property, over magnitudes: one call with a huge but
/// finite tip angular rate, then exact samples. Prints, per scalar type, the smallest power of
/// ten that leaves a non-finite value in the committed state, and whether 1000 exact steps
/// later the state is still poisoned.
fn check_huge_twist<T: RealField + Copy>(name: &str, _tol: f64) {
    let ctl = Controller::new(
        ConfigBuilder::<T>::paper(Scheme::Ahpf)
            .build()
            .expect("config"),
    );
    let poisoned = |st: &State<T>| {
        let text = format!("{st:?}");
        text.contains("NaN") || text.contains("inf")
    };
    let (m0, r0) = scenario_inputs::<T>(0, 1e-3, false);
    let mut first = None;
    let values = (0..=300).flat_map(|e| [1.0, 2.0, 4.87, 7.0].map(|k| (k, e)));
    for (k, e) in values {
        let v = k * 10f64.powi(e);
        if !t::<T>(v).is_finite() {
            break;
        }
        let mut st = ctl.initial_state();
        let mut m = m0;
        m.xd_t.z = t(v);
        let r1 = ctl.step(&mut st, &m, &r0, t(1e-3));
        let r2 = ctl.step(&mut st, &m0, &r0, t(1e-3));
        if poisoned(&st) {
            let mut still = true;
            for _ in 0..1000 {
                let _ = ctl.step(&mut st, &m0, &r0, t(1e-3));
                still = poisoned(&st);
            }
            eprintln!(
                "{name}: ẋ_t.z = {v:e} rad/s: step → {:?}, next exact step → {:?}; state \
                 non-finite, still after 1000 exact steps: {still}",
                r1.map(|c| c.saturated),
                r2.map(|c| c.saturated)
            );
            first = Some(v);
            break;
        }
    }
    assert!(
        first.is_none(),
        "{name}: a finite tip rate of {:e} rad/s poisons the committed state",
        first.unwrap_or_default()
    );
}

mod a_huge_finite_twist_must_not_poison_the_identification {
    #[test]
    fn f64() {
        super::check_huge_twist::<f64>(
            "a_huge_finite_twist_must_not_poison_the_identification::f64",
            0.0,
        );
    }
    #[test]
    fn f32() {
        super::check_huge_twist::<f32>(
            "a_huge_finite_twist_must_not_poison_the_identification::f32",
            0.0,
        );
    }
}
