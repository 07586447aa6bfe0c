//! `ahpf-testbed`: the checked S2 closed loop, shared by every embedded build of `ahpf-core`.
//!
//! `#![no_std]`, no allocator, no libc. It holds
//!
//! - [`plant`]: a rigid-body plant of the paper system (two 3R arms welded to one object, the
//!   tip on scenario S2's sloped ceiling through a penalty contact), always in `f64`;
//! - [`run`]: 10 000 AHPF cycles (10 s at 1 kHz) against it with pass bars ([`LOOP_BARS`]) and a
//!   printed report, generic over the controller's scalar type;
//! - [`Board`]: the little a target must provide: print a line, and call one control step
//!   while measuring its stack (and, where the target can count them, its instructions).
//!
//! Users: `firmware/` (freestanding x86_64 Linux binary) and `mcu/` (Cortex-M4F / Cortex-M7
//! under QEMU). Exit codes are [`EXIT_OK`], [`EXIT_CHECK`], [`EXIT_STEP`], [`EXIT_PLANT`],
//! [`EXIT_CONFIG`] (and 101 for a panic, by convention of the targets' panic handlers).

#![no_std]

pub mod plant;

use core::fmt;

use ahpf_core::config::Bounds;
use ahpf_core::scenario::{Rms, Window};
use ahpf_core::{
    Command, ConfigBuilder, Controller, Gains, Measurement, Reference, Scheme, State, StepError,
};
use nalgebra::{RealField, SVector};

use plant::{
    DT, LAMBDA_ID, LAMBDA_TD, Plant, PlantError, measurement_as, reference_as, s2_reference,
    torque_f64,
};

/// Control cycles per run: 10 s at 1 kHz.
pub const CYCLES: usize = 10_000;
/// Metrics are taken over t ∈ [5, 10] s (`docs/system.md#scenarios`): the scenarios' metric
/// window, [`Window::METRICS`].
pub const METRICS_WINDOW: Window = Window::METRICS;

/// Every check passed.
pub const EXIT_OK: i32 = 0;
/// A check failed (printed).
pub const EXIT_CHECK: i32 = 1;
/// The controller rejected a step.
pub const EXIT_STEP: i32 = 2;
/// The plant failed.
pub const EXIT_PLANT: i32 = 3;
/// The configuration was rejected.
pub const EXIT_CONFIG: i32 = 4;

/// Pass bars of this loop: loose enough for `f32` and for tuning changes of the core, tight
/// enough to catch a law that no longer tracks (measured values are printed next to them).
///
/// A set of its own, not the simulator's acceptance bars (`ahpf_sim::bars::Bars`): those
/// judge the rapier2d plant's `Metrics` at `f64` against the scenario's tight figures; these
/// judge this plant's 10 000-cycle loop for every scalar type and target, with limits on what
/// the simulator does not measure (tangential and normal maxima, the step's stack).
#[derive(Clone, Copy, Debug)]
pub struct LoopBars {
    /// Tangential tip error RMS over t ∈ [5, 10] s, mm (typical 0.1–0.5).
    pub tangential_rms_mm: f64,
    /// Tangential tip error max over t ∈ [5, 10] s, mm.
    pub tangential_max_mm: f64,
    /// Normal tip error max over t ∈ [5, 10] s, mm.
    pub normal_max_mm: f64,
    /// Heading error RMS over t ∈ [5, 10] s, mrad.
    pub heading_rms_mrad: f64,
    /// Contact force error RMS against the plant's true force, N.
    pub contact_force_rms_n: f64,
    /// Squeeze force error RMS, N.
    pub squeeze_rms_n: f64,
    /// Relative error of the identified object mass at the end.
    pub mass_rel_err: f64,
    /// Upper bound on the stack high-water mark of one step, bytes.
    pub stack_bytes: usize,
}

/// The bars every target must meet (the stack bar is 64 KiB in debug builds, 16 KiB else).
pub const LOOP_BARS: LoopBars = LoopBars {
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

/// What a measured call cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Usage {
    /// Bytes of stack used below the caller's stack pointer at the call (return address
    /// included, where there is one).
    pub stack_bytes: usize,
    /// Instructions executed by the call, if the target can count them.
    pub instructions: Option<u64>,
}

/// What a target provides to [`run`].
pub trait Board {
    /// Prints one line (no trailing newline in `line`).
    fn print(&mut self, line: fmt::Arguments<'_>);
    /// Calls `f(arg)` exactly once, through an opaque function pointer, and reports what the
    /// call cost (stack always; instructions where countable).
    fn measure<A, R>(&mut self, f: fn(A) -> R, arg: A) -> (R, Usage);
}

/// Prints a formatted line on a [`Board`].
#[macro_export]
macro_rules! say {
    ($board:expr, $($arg:tt)*) => {
        $crate::Board::print($board, format_args!($($arg)*))
    };
}

/// Width of the instruction-count histogram's bins (the resolution of the median and p99).
pub const HIST_BIN: u64 = 256;
/// Bins of the histogram (the last one collects everything from `HIST_BIN·(HIST_BINS − 1)`
/// up, 523 776 instructions).
pub const HIST_BINS: usize = 2048;

/// Instruction counts of one step over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InstructionStats {
    /// Sum over all cycles.
    pub total: u64,
    /// Fewest in one step.
    pub min: u64,
    /// Most in one step, and its cycle.
    pub max: u64,
    /// Cycle of `max`.
    pub max_at: usize,
    /// Median, to [`HIST_BIN`] instructions (upper edge of its bin).
    pub median: u64,
    /// 99th percentile, to [`HIST_BIN`] instructions (upper edge of its bin).
    pub p99: u64,
    /// Steps in histogram bins wholly above twice the median.
    pub over_twice_median: usize,
}

/// Upper edge of the bin holding the `rank`-th smallest count (0-based).
fn quantile(hist: &[u16; HIST_BINS], rank: usize) -> u64 {
    let mut seen = 0usize;
    for (b, &n) in hist.iter().enumerate() {
        seen += usize::from(n);
        if seen > rank {
            return (b as u64 + 1) * HIST_BIN;
        }
    }
    HIST_BINS as u64 * HIST_BIN
}

/// Result of a run that completed all its cycles.
#[derive(Clone, Copy, Debug)]
pub struct Summary {
    /// Whether every check passed.
    pub passed: bool,
    /// Stack high-water mark of one step, bytes, and its cycle.
    pub stack_max: usize,
    /// Cycle of `stack_max`.
    pub stack_at: usize,
    /// Instruction counts, if the board counts them.
    pub instructions: Option<InstructionStats>,
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// The configuration was rejected.
    Config,
    /// The plant could not be set up.
    PlantSetup(PlantError),
    /// The controller rejected step `k`.
    Step(usize, StepError),
    /// The plant failed after step `k`.
    Plant(usize, PlantError),
}

impl Failure {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Config => EXIT_CONFIG,
            Self::PlantSetup(_) | Self::Plant(..) => EXIT_PLANT,
            Self::Step(..) => EXIT_STEP,
        }
    }
}

/// Exit code of a run: [`EXIT_OK`], [`EXIT_CHECK`] or [`Failure::exit_code`].
pub fn exit_code(r: &Result<Summary, Failure>) -> i32 {
    match r {
        Ok(s) if s.passed => EXIT_OK,
        Ok(_) => EXIT_CHECK,
        Err(f) => f.exit_code(),
    }
}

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

/// One 10 s closed-loop run of S2 with `Controller<T>` (`ConfigBuilder::paper(Scheme::Ahpf)`
/// with `Gains::tuned()`), every line printed on `board` prefixed by `name`.
///
/// Checks: every step committed; every torque finite and within `tau_max`; every estimate
/// inside its projection bounds after every step; the tip never lost contact; the tracking,
/// force, identification and stack bars of [`LOOP_BARS`].
pub fn run<T: RealField + Copy, B: Board>(board: &mut B, name: &str) -> Result<Summary, Failure> {
    let cfg = match ConfigBuilder::<T>::paper(Scheme::Ahpf)
        .gains(Gains::tuned())
        .build()
    {
        Ok(c) => c,
        Err(e) => {
            say!(board, "{name}: configuration rejected: {e}");
            return Err(Failure::Config);
        }
    };
    let ctrl = Controller::new(cfg);
    let mut state = ctrl.initial_state();
    let mut plant = match Plant::s2_in_contact(LAMBDA_TD / plant::K_T, LAMBDA_ID) {
        Ok(p) => p,
        Err(e) => {
            say!(board, "{name}: plant setup failed: {e:?}");
            return Err(Failure::PlantSetup(e));
        }
    };
    let dt = T::from_subset(&DT);
    let tau_max = ctrl.config().limits().tau_max;

    let mut ok = true;
    let mut stack_max = 0usize;
    let mut stack_at = 0usize;
    let mut stack_steady = 0usize;
    let mut instr: Option<InstructionStats> = None;
    let mut hist = [0u16; HIST_BINS];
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

    let mut mass_rls_kg = T::from_subset(&f64::NAN);
    for k in 0..CYCLES {
        let t = plant.time_s();
        let m64 = plant.measurement();
        let r64 = s2_reference(t);
        let m = measurement_as::<T>(&m64);
        let r = reference_as::<T>(&r64);
        let args = StepArgs {
            ctrl: &ctrl,
            state: &mut state,
            m: &m,
            r: &r,
            dt,
        };
        let (res, used) = board.measure(step_once::<T>, args);
        if used.stack_bytes > stack_max {
            stack_max = used.stack_bytes;
            stack_at = k;
        }
        if k > 0 {
            stack_steady = stack_steady.max(used.stack_bytes);
        }
        if let Some(i) = used.instructions {
            let s = instr.get_or_insert(InstructionStats {
                min: u64::MAX,
                ..InstructionStats::default()
            });
            let bin = usize::try_from(i / HIST_BIN).map_or(HIST_BINS - 1, |b| b.min(HIST_BINS - 1));
            if let Some(h) = hist.get_mut(bin) {
                *h = h.saturating_add(1);
            }
            s.total += i;
            s.min = s.min.min(i);
            if i > s.max {
                s.max = i;
                s.max_at = k;
            }
        }
        let cmd = match res {
            Ok(c) => c,
            Err(e) => {
                say!(board, "{name}: step {k} rejected: {e}");
                return Err(Failure::Step(k, e));
            }
        };
        let finite = cmd.tau.iter().all(|v| v.is_finite());
        let bounded = cmd
            .tau
            .iter()
            .zip(tau_max.iter())
            .all(|(t, l)| t.abs() <= *l);
        if !(finite && bounded) {
            say!(
                board,
                "{name}: step {k}: torque not finite or beyond tau_max"
            );
            ok = false;
        }
        if cmd.saturated.iter().any(|s| *s) {
            saturated += 1;
        }
        if !estimates_within(&ctrl, &state) {
            bad_estimates += 1;
        }
        mass_rls_kg = cmd.diagnostics.mass_rls_kg;
        let tau = torque_f64(&cmd.tau);
        tau_peak = tau.iter().fold(tau_peak, |a, t| a.max(t.abs()));
        if let Err(e) = plant.step(&tau, DT) {
            say!(board, "{name}: plant failed after step {k}: {e:?}");
            return Err(Failure::Plant(k, e));
        }
        if plant.contact_force_n() <= 0.0 {
            out_of_contact += 1;
        }
        if METRICS_WINDOW.contains(t) {
            // Errors of the pose the step just acted on.
            let e = r64.x_td - m64.x_t;
            let e2 = nalgebra::Vector2::new(e.x, e.y);
            let et = t_dir.dot(&e2) * 1e3;
            tangential.add(et);
            tangential_max = tangential_max.max(et.abs());
            normal_max = normal_max.max((n.dot(&e2) * 1e3).abs());
            heading.add(e.z * 1e3);
            contact.add(plant.contact_force_n() - LAMBDA_TD);
            let lambda_i = cmd.diagnostics.lambda_i.to_subset().unwrap_or(f64::NAN);
            squeeze.add(lambda_i - LAMBDA_ID);
        }
    }

    let mass = mass_rls_kg.to_subset().unwrap_or(f64::NAN);
    let mass_err = (mass - plant::OBJECT_MASS_KG).abs() / plant::OBJECT_MASS_KG;
    say!(
        board,
        "{name}: {CYCLES} cycles, {} steps committed, peak |tau| {tau_peak:.2} N*m, \
         {saturated} saturated, {out_of_contact} out of contact",
        state.steps()
    );
    say!(
        board,
        "{name}: t in [5,10] s: tangential err rms {:.3} mm (max {tangential_max:.3}), \
         normal err max {normal_max:.3} mm, heading rms {:.3} mrad, contact force err rms {:.3} N, \
         squeeze err rms {:.3} N; mass {mass:.4} kg",
        tangential.get().unwrap_or(0.0),
        heading.get().unwrap_or(0.0),
        contact.get().unwrap_or(0.0),
        squeeze.get().unwrap_or(0.0)
    );
    say!(
        board,
        "{name}: memory: Controller {} B (read-only), State {} B",
        core::mem::size_of::<Controller<T>>(),
        core::mem::size_of::<State<T>>()
    );
    say!(
        board,
        "{name}: stack high-water mark of one step: {stack_max} B (cycle {stack_at}); \
         cycles >= 1: {stack_steady} B"
    );
    if let Some(s) = instr.as_mut() {
        s.median = quantile(&hist, CYCLES / 2);
        s.p99 = quantile(&hist, CYCLES * 99 / 100);
        let half = usize::try_from(s.median / HIST_BIN).unwrap_or(HIST_BINS);
        // Bins wholly above twice the median's bin edge.
        s.over_twice_median = hist
            .iter()
            .skip((2 * half + 1).min(HIST_BINS))
            .map(|&n| usize::from(n))
            .sum();
        say!(
            board,
            "{name}: instructions per step: mean {} (total {} / {CYCLES}), median {} and p99 {} \
             (to {HIST_BIN}), min {}, max {} (cycle {}), {} steps over twice the median",
            s.total / CYCLES as u64,
            s.total,
            s.median,
            s.p99,
            s.min,
            s.max,
            s.max_at,
            s.over_twice_median
        );
    }

    let checks: [(bool, &str); 11] = [
        (state.steps() == CYCLES as u64, "every step committed"),
        (
            bad_estimates == 0,
            "estimates within their projection bounds",
        ),
        (out_of_contact == 0, "tip never lost contact"),
        (
            tangential.get().unwrap_or(0.0) <= LOOP_BARS.tangential_rms_mm,
            "tangential error rms",
        ),
        (
            tangential_max <= LOOP_BARS.tangential_max_mm,
            "tangential error max",
        ),
        (normal_max <= LOOP_BARS.normal_max_mm, "normal error max"),
        (
            heading.get().unwrap_or(0.0) <= LOOP_BARS.heading_rms_mrad,
            "heading error rms",
        ),
        (
            contact.get().unwrap_or(0.0) <= LOOP_BARS.contact_force_rms_n,
            "contact force error rms",
        ),
        (
            squeeze.get().unwrap_or(0.0) <= LOOP_BARS.squeeze_rms_n,
            "squeeze force error rms",
        ),
        (mass_err <= LOOP_BARS.mass_rel_err, "identified mass"),
        (stack_max <= LOOP_BARS.stack_bytes, "stack high-water mark"),
    ];
    for (pass, what) in checks {
        if !pass {
            say!(board, "{name}: FAILED: {what}");
            ok = false;
        }
    }
    Ok(Summary {
        passed: ok,
        stack_max,
        stack_at,
        instructions: instr,
    })
}
