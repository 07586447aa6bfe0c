//! `ahpf-firmware`: the AHPF core in a freestanding control loop.
//!
//! `#![no_std]`, `#![no_main]`, no libc, no allocator, `panic = "abort"`, linked static and
//! non-PIE with its own `_start` (see `rt.rs`, `build.rs`, `.cargo/config.toml`). If anything
//! in `ahpf-core` pulled `std` or `alloc`, this crate would not build or link.
//!
//! It runs 10 000 AHPF cycles (10 s of scenario S2 at 1 kHz, tip in contact from the start)
//! against the rigid-body plant in `plant.rs`, once with `f64` and once with `f32`, checks
//! the result and exits with
//!
//! - 0: every check passed,
//! - 1: a check failed (printed),
//! - 2: the controller rejected a step, 3: the plant failed, 4: bad configuration,
//! - 101: panic.
//!
//! It also paints the stack before every step and reports the high-water mark of one
//! `Controller::step` call.

#![no_std]
#![no_main]

mod plant;
mod rt;

use ahpf_core::config::Bounds;
use ahpf_core::{
    Command, ConfigBuilder, Controller, Gains, Measurement, Reference, Scheme, State, StepError,
};
use nalgebra::{RealField, SVector};

use plant::{
    DT, LAMBDA_ID, LAMBDA_TD, Plant, measurement_as, reference_as, s2_reference, torque_f64,
};

/// Control cycles per run: 10 s at 1 kHz.
const CYCLES: usize = 10_000;
/// Metrics are taken over t ∈ [5, 10] s (`ahpf-planar.md` §5).
const METRICS_FROM: usize = 5_000;

/// Pass bars: loose enough for `f32` and for tuning changes of the core, tight enough to
/// catch a law that no longer tracks (measured values are printed next to them).
struct Bars {
    tangential_rms_mm: f64,
    tangential_max_mm: f64,
    normal_max_mm: f64,
    heading_rms_mrad: f64,
    contact_force_rms_n: f64,
    squeeze_rms_n: f64,
    mass_rel_err: f64,
    /// Upper bound on the stack high-water mark of one step, bytes.
    stack_bytes: usize,
}

const BARS: Bars = Bars {
    tangential_rms_mm: 2.0,
    tangential_max_mm: 5.0,
    normal_max_mm: 3.0,
    heading_rms_mrad: 10.0,
    contact_force_rms_n: 2.0,
    squeeze_rms_n: 2.0,
    mass_rel_err: 0.1,
    stack_bytes: if cfg!(debug_assertions) {
        64 * 1024
    } else {
        16 * 1024
    },
};

/// Exit codes.
const EXIT_CHECK: i32 = 1;
const EXIT_STEP: i32 = 2;
const EXIT_PLANT: i32 = 3;
const EXIT_CONFIG: i32 = 4;

struct StepArgs<'a, T: RealField + Copy> {
    ctrl: &'a Controller<T>,
    state: &'a mut State<T>,
    m: &'a Measurement<T>,
    r: &'a Reference<T>,
    dt: T,
}

/// The measured call: exactly one control step.
fn step_once<T: RealField + Copy>(a: StepArgs<'_, T>) -> Result<Command<T>, StepError> {
    a.ctrl.step(a.state, a.m, a.r, a.dt)
}

fn within<T: RealField + Copy, const N: usize>(b: &Bounds<T, N>, v: &SVector<T, N>) -> bool {
    v.iter()
        .zip(b.lo.iter().zip(b.hi.iter()))
        .all(|(x, (lo, hi))| x.is_finite() && lo <= x && x <= hi)
}

fn estimates_within<T: RealField + Copy>(ctrl: &Controller<T>, s: &State<T>) -> bool {
    let b = ctrl.config().bounds();
    let e = s.estimates();
    within(&b.theta_k, &e.theta_k)
        && within(&b.theta_d[0], &e.theta_d[0])
        && within(&b.theta_d[1], &e.theta_d[1])
        && within(&b.theta_jod, &e.theta_jod)
        && within(&b.theta_ft, &e.theta_ft)
        && within(&b.theta_fi, &e.theta_fi)
}

fn sqrt(x: f64) -> f64 {
    <f64 as nalgebra::ComplexField>::sqrt(x)
}

struct Rms {
    sum: f64,
    n: usize,
}

impl Rms {
    const fn new() -> Self {
        Self { sum: 0.0, n: 0 }
    }
    fn add(&mut self, x: f64) {
        self.sum += x * x;
        self.n += 1;
    }
    fn get(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            sqrt(self.sum / self.n as f64)
        }
    }
}

/// One 10 s closed-loop run; returns whether every check passed.
fn run<T: RealField + Copy>(label: &str) -> bool {
    let cfg = match ConfigBuilder::<T>::paper(Scheme::Ahpf)
        .gains(Gains::tuned())
        .build()
    {
        Ok(c) => c,
        Err(e) => {
            say!("ahpf-firmware [{label}]: configuration rejected: {e}");
            rt::exit(EXIT_CONFIG)
        }
    };
    let ctrl = Controller::new(cfg);
    let mut state = ctrl.initial_state();
    let mut plant = match Plant::s2_in_contact(LAMBDA_TD / plant::K_T, LAMBDA_ID) {
        Ok(p) => p,
        Err(e) => {
            say!("ahpf-firmware [{label}]: plant setup failed: {e:?}");
            rt::exit(EXIT_PLANT)
        }
    };
    let dt = T::from_subset(&DT);
    let tau_max = ctrl.config().limits().tau_max;

    let mut ok = true;
    let mut stack_max = 0usize;
    let mut stack_at = 0usize;
    let mut stack_steady = 0usize;
    let mut tau_peak = 0.0f64;
    let mut saturated = 0usize;
    let mut out_of_contact = 0usize;
    let mut bad_estimates = 0usize;
    let mut tangential = Rms::new();
    let mut tangential_max = 0.0f64;
    let mut normal_max = 0.0f64;
    let mut heading = Rms::new();
    let mut contact = Rms::new();
    let mut squeeze = Rms::new();
    let (n, t_dir) = plant.normal_tangent();

    for k in 0..CYCLES {
        let m64 = plant.measurement();
        let r64 = s2_reference(plant.time_s());
        let m = measurement_as::<T>(&m64);
        let r = reference_as::<T>(&r64);
        let args = StepArgs {
            ctrl: &ctrl,
            state: &mut state,
            m: &m,
            r: &r,
            dt,
        };
        let (res, used) = rt::measure_stack(step_once::<T>, args);
        if used > stack_max {
            stack_max = used;
            stack_at = k;
        }
        if k > 0 {
            stack_steady = stack_steady.max(used);
        }
        let cmd = match res {
            Ok(c) => c,
            Err(e) => {
                say!("ahpf-firmware [{label}]: step {k} rejected: {e}");
                rt::exit(EXIT_STEP)
            }
        };
        let finite = cmd.tau.iter().all(|v| v.is_finite());
        let bounded = cmd
            .tau
            .iter()
            .zip(tau_max.iter())
            .all(|(t, l)| t.abs() <= *l);
        if !(finite && bounded) {
            say!("ahpf-firmware [{label}]: step {k}: torque not finite or beyond tau_max");
            ok = false;
        }
        if cmd.saturated.iter().any(|s| *s) {
            saturated += 1;
        }
        if !estimates_within(&ctrl, &state) {
            bad_estimates += 1;
        }
        let tau = torque_f64(&cmd.tau);
        tau_peak = tau.iter().fold(tau_peak, |a, t| a.max(t.abs()));
        if let Err(e) = plant.step(&tau, DT) {
            say!("ahpf-firmware [{label}]: plant failed after step {k}: {e:?}");
            rt::exit(EXIT_PLANT)
        }
        if plant.contact_force_n() <= 0.0 {
            out_of_contact += 1;
        }
        if k >= METRICS_FROM {
            // Errors of the pose the step just acted on.
            let e = r64.x_td - m64.x_t;
            let e2 = nalgebra::Vector2::new(e.x, e.y);
            let et = t_dir.dot(&e2) * 1e3;
            tangential.add(et);
            tangential_max = tangential_max.max(et.abs());
            normal_max = normal_max.max((n.dot(&e2) * 1e3).abs());
            heading.add(e.z * 1e3);
            contact.add(plant.contact_force_n() - LAMBDA_TD);
            let lambda_i = state.diagnostics().lambda_i.to_subset().unwrap_or(f64::NAN);
            squeeze.add(lambda_i - LAMBDA_ID);
        }
    }

    let mass = state
        .diagnostics()
        .mass_rls_kg
        .to_subset()
        .unwrap_or(f64::NAN);
    let mass_err = (mass - plant::OBJECT_MASS_KG).abs() / plant::OBJECT_MASS_KG;
    say!(
        "ahpf-firmware [{label}]: {CYCLES} cycles, {} steps committed, peak |tau| {tau_peak:.2} N*m, \
         {saturated} saturated, {out_of_contact} out of contact",
        state.steps()
    );
    say!(
        "ahpf-firmware [{label}]: t in [5,10] s: tangential err rms {:.3} mm (max {tangential_max:.3}), \
         normal err max {normal_max:.3} mm, heading rms {:.3} mrad, contact force err rms {:.3} N, \
         squeeze err rms {:.3} N; mass {mass:.4} kg",
        tangential.get(),
        heading.get(),
        contact.get(),
        squeeze.get()
    );
    say!(
        "ahpf-firmware [{label}]: memory: Controller {} B (read-only), State {} B",
        core::mem::size_of::<Controller<T>>(),
        core::mem::size_of::<State<T>>()
    );
    say!(
        "ahpf-firmware [{label}]: stack high-water mark of one step: {stack_max} B (cycle {stack_at}); \
         cycles >= 1: {stack_steady} B"
    );

    let checks: [(bool, &str); 11] = [
        (state.steps() == CYCLES as u64, "every step committed"),
        (
            bad_estimates == 0,
            "estimates within their projection bounds",
        ),
        (out_of_contact == 0, "tip never lost contact"),
        (
            tangential.get() <= BARS.tangential_rms_mm,
            "tangential error rms",
        ),
        (
            tangential_max <= BARS.tangential_max_mm,
            "tangential error max",
        ),
        (normal_max <= BARS.normal_max_mm, "normal error max"),
        (heading.get() <= BARS.heading_rms_mrad, "heading error rms"),
        (
            contact.get() <= BARS.contact_force_rms_n,
            "contact force error rms",
        ),
        (
            squeeze.get() <= BARS.squeeze_rms_n,
            "squeeze force error rms",
        ),
        (mass_err <= BARS.mass_rel_err, "identified mass"),
        (stack_max <= BARS.stack_bytes, "stack high-water mark"),
    ];
    for (pass, what) in checks {
        if !pass {
            say!("ahpf-firmware [{label}]: FAILED: {what}");
            ok = false;
        }
    }
    ok
}

/// Entry from `_start`, on the static stack.
#[unsafe(no_mangle)]
extern "C" fn ahpf_main() -> ! {
    let a = run::<f64>("f64");
    let b = run::<f32>("f32");
    if a && b {
        say!("ahpf-firmware: OK");
        rt::exit(0)
    }
    say!("ahpf-firmware: FAILED");
    rt::exit(EXIT_CHECK)
}
