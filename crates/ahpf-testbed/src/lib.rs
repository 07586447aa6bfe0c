//! `ahpf-testbed`: the checked S2 closed loop, shared by every embedded build of `ahpf-core`.
//!
//! `#![no_std]`, no allocator, no libc. It holds
//!
//! - [`plant`]: a rigid-body plant of the paper system (two 3R arms welded to one object, the
//!   tip on scenario S2's sloped ceiling through a penalty contact), always in `f64`;
//! - [`run_law`]: 10 000 AHPF cycles (10 s at 1 kHz) of one [`Law`] against it (the default law
//!   after its 10 s tare) with pass bars ([`Law::bars`]), an optional instruction [`Budget`] and a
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

use ahpf_core::config::{Bounds, Preset};
use ahpf_core::scenario::{Rms, Window};
use ahpf_core::{
    Command, ConfigBuilder, Controller, Gains, Measurement, Reference, Scheme, State, StepError,
};
use nalgebra::{RealField, SVector, Vector2};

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
    /// Error of the identified COM against the plant's true COM at the end (and after the
    /// tare, where the law runs one), mm; `None`: not checked (the law does not identify it).
    pub com_err_mm: Option<f64>,
    /// Latest S2 time of the first step after which the plant is in contact, s (0: in
    /// contact from the start); after it the tip must never lose contact.
    pub contact_by_s: f64,
    /// Upper bound on the stack high-water mark of one step, bytes.
    pub stack_bytes: usize,
}

/// The stack bar of every law: 64 KiB in debug builds, 16 KiB else.
const STACK_BAR: usize = if cfg!(debug_assertions) {
    64 * 1024
} else {
    16 * 1024
};

/// The bars every target must meet with [`Law::Paper`] (`paper` with `Gains::tuned()`).
pub const LOOP_BARS: LoopBars = LoopBars {
    tangential_rms_mm: 2.0,
    tangential_max_mm: 5.0,
    normal_max_mm: 3.0,
    heading_rms_mrad: 10.0,
    contact_force_rms_n: 2.0,
    squeeze_rms_n: 2.0,
    mass_rel_err: 0.1,
    com_err_mm: None,
    contact_by_s: 0.0,
    stack_bytes: STACK_BAR,
};

/// The bars every target must meet with [`Law::Default`] (the default law after its tare),
/// over its S2 cycles, and for the identification at the end of the tare. Derived from what
/// the law achieves on the host (`tests/closed_loop.rs`, which prints the values), the worse
/// of `f64`/`f32`: tangential RMS 0.032 mm (max 0.072), normal max 0.502 mm (the 0.5 mm
/// penetration of 15 N into 30 kN/m is in it), heading RMS 0.136 mrad, contact force RMS
/// 0.034 N, squeeze RMS 0.023 N, mass error 3.3e-4, COM error 0.007 mm (after the tare and at
/// the end), first contact at 0.915 s. The bars are about 10× those (2× the normal maximum,
/// which is the penetration; the contact must come within the 1 s blend of the approach):
/// they catch a law that stops tracking or identifying, not the last bit of a tuning change.
pub const DEFAULT_LAW_BARS: LoopBars = LoopBars {
    tangential_rms_mm: 0.3,
    tangential_max_mm: 0.7,
    normal_max_mm: 1.0,
    heading_rms_mrad: 1.5,
    contact_force_rms_n: 0.3,
    squeeze_rms_n: 0.25,
    mass_rel_err: 0.005,
    com_err_mm: Some(0.1),
    contact_by_s: 1.0,
    stack_bytes: STACK_BAR,
};

/// The control law a run drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// `ConfigBuilder::paper(Scheme::Ahpf)` with `Gains::tuned()` (the `tuned` preset), no
    /// tare: 10 000 S2 cycles. Pinned bit for bit by `tests/law_pin.rs` (its `paper` cousin).
    Paper,
    /// The default law, `ConfigBuilder::preset(Preset::FullWrench, Scheme::Ahpf)`: the
    /// controller-owned tare first (`Controller::begin_tare` about the plant's start pose,
    /// the S2 reference's force set points and surface, 10 s = 10 000 cycles), then 10 000 S2
    /// cycles on the scenario's clock, which starts when the tare ends.
    Default,
}

impl Law {
    /// Short name for the printed lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "tuned paper law",
            Self::Default => "default law",
        }
    }
    /// Its bars.
    pub fn bars(self) -> &'static LoopBars {
        match self {
            Self::Paper => &LOOP_BARS,
            Self::Default => &DEFAULT_LAW_BARS,
        }
    }
    fn builder<T: RealField + Copy>(self) -> ConfigBuilder<T> {
        match self {
            Self::Paper => ConfigBuilder::<T>::paper(Scheme::Ahpf).gains(Gains::tuned()),
            Self::Default => ConfigBuilder::<T>::preset(Preset::FullWrench, Scheme::Ahpf),
        }
    }
}

/// One instruction limit of a [`Budget`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    /// Instructions per `Controller::step`.
    pub max: u64,
    /// Whether a miss fails the run (`false`: the miss is printed as `NOT MET (reported)`,
    /// the run's result is unchanged: a budget the law does not meet yet).
    pub enforced: bool,
}

/// The limits of a [`Budget`] on one phase of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Limits {
    /// Limit on the median step.
    pub median: Option<Limit>,
    /// Limit on the heaviest step.
    pub worst: Option<Limit>,
}

/// The instruction budget of one `Controller::step` on a target, per phase: the deadline is
/// the same during the tare, but a target may meet it in one phase and not yet in the other,
/// so each limit says whether it is enforced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Budget {
    /// Limits on the tare's steps.
    pub tare: Limits,
    /// Limits on the S2 steps.
    pub s2: Limits,
}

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
/// Heaviest steps a run records (instructions, cycle and what the step did).
pub const HEAVIEST: usize = 24;

/// One of the heaviest steps of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HeavyStep {
    /// Instructions of the step.
    pub instructions: u64,
    /// Its cycle (within its phase).
    pub cycle: usize,
    /// The contact detector's verdict of the step (`Diagnostics::in_contact`).
    pub in_contact: bool,
    /// Whether the contact-force terms acted (`Diagnostics::force_terms_active`).
    pub force_terms: bool,
    /// Whether a joint torque was clipped.
    pub saturated: bool,
}

/// Instruction counts of one step over a phase of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InstructionStats {
    /// Steps counted.
    pub steps: usize,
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
    /// The heaviest steps, heaviest first (`instructions == 0`: unused slot).
    pub heaviest: [HeavyStep; HEAVIEST],
}

impl InstructionStats {
    /// Mean instructions per step.
    pub fn mean(&self) -> u64 {
        self.total / (self.steps.max(1) as u64)
    }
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
    /// Stack high-water mark of one step, bytes, and its cycle (S2 cycles; the tare's steps
    /// are in `tare_stack_max`).
    pub stack_max: usize,
    /// Cycle of `stack_max`.
    pub stack_at: usize,
    /// Instruction counts of the S2 cycles, if the board counts them.
    pub instructions: Option<InstructionStats>,
    /// Steps of the tare (0: none ran).
    pub tare_steps: usize,
    /// Stack high-water mark of one tare step, bytes.
    pub tare_stack_max: usize,
    /// Instruction counts of the tare's steps, if it ran and the board counts them.
    pub tare_instructions: Option<InstructionStats>,
    /// Whether every enforced budget was met (`true` without a budget).
    pub budget_met: bool,
    /// Reported (not enforced) limits the run did not meet.
    pub budget_reported_misses: usize,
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

/// The worse of two exit codes (a failure to complete over a failed check over a pass).
pub fn worse(a: i32, b: i32) -> i32 {
    match (a, b) {
        (EXIT_OK, x) | (x, EXIT_OK) => x,
        (EXIT_CHECK, x) | (x, EXIT_CHECK) => x,
        (x, _) => x,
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

/// Per-phase accumulators: stack, instruction histogram, heaviest steps.
struct Phase {
    stack_max: usize,
    stack_at: usize,
    stack_steady: usize,
    instr: Option<InstructionStats>,
    hist: [u16; HIST_BINS],
}

impl Phase {
    fn new() -> Self {
        Self {
            stack_max: 0,
            stack_at: 0,
            stack_steady: 0,
            instr: None,
            hist: [0u16; HIST_BINS],
        }
    }

    fn add(&mut self, k: usize, used: &Usage, heavy: HeavyStep) {
        if used.stack_bytes > self.stack_max {
            self.stack_max = used.stack_bytes;
            self.stack_at = k;
        }
        if k > 0 {
            self.stack_steady = self.stack_steady.max(used.stack_bytes);
        }
        let Some(i) = used.instructions else {
            return;
        };
        let s = self.instr.get_or_insert(InstructionStats {
            min: u64::MAX,
            ..InstructionStats::default()
        });
        let bin = usize::try_from(i / HIST_BIN).map_or(HIST_BINS - 1, |b| b.min(HIST_BINS - 1));
        if let Some(h) = self.hist.get_mut(bin) {
            *h = h.saturating_add(1);
        }
        s.steps += 1;
        s.total += i;
        s.min = s.min.min(i);
        if i > s.max {
            s.max = i;
            s.max_at = k;
        }
        // Insert into the heaviest list (sorted, heaviest first; ties keep the earlier cycle).
        if let Some(pos) = s.heaviest.iter().position(|h| h.instructions < i) {
            s.heaviest.copy_within(pos..HEAVIEST - 1, pos + 1);
            s.heaviest[pos] = HeavyStep {
                instructions: i,
                cycle: k,
                ..heavy
            };
        }
    }

    /// Finishes the statistics and prints them.
    fn finish<B: Board>(&mut self, board: &mut B, name: &str, what: &str) {
        say!(
            board,
            "{name}: {what}: stack high-water mark of one step: {} B (cycle {}); cycles >= 1: {} B",
            self.stack_max,
            self.stack_at,
            self.stack_steady
        );
        let Some(s) = self.instr.as_mut() else {
            return;
        };
        let n = s.steps.max(1);
        s.median = quantile(&self.hist, n / 2);
        s.p99 = quantile(&self.hist, n * 99 / 100);
        let half = usize::try_from(s.median / HIST_BIN).unwrap_or(HIST_BINS);
        // Bins wholly above twice the median's bin edge.
        s.over_twice_median = self
            .hist
            .iter()
            .skip((2 * half + 1).min(HIST_BINS))
            .map(|&n| usize::from(n))
            .sum();
        say!(
            board,
            "{name}: {what}: instructions per step: mean {} (total {} / {}), median {} and p99 {} \
             (to {HIST_BIN}), min {}, max {} (cycle {}), {} steps over twice the median",
            s.mean(),
            s.total,
            s.steps,
            s.median,
            s.p99,
            s.min,
            s.max,
            s.max_at,
            s.over_twice_median
        );
        let mut line = Line::new();
        for h in s.heaviest.iter().filter(|h| h.instructions > 0) {
            let _ = fmt::write(
                &mut line,
                format_args!(
                    " {}:{}{}{}{}",
                    h.cycle,
                    h.instructions,
                    if h.in_contact { "" } else { "/free" },
                    if h.force_terms { "" } else { "/noforce" },
                    if h.saturated { "/sat" } else { "" }
                ),
            );
        }
        say!(
            board,
            "{name}: {what}: heaviest steps (cycle:instructions):{}",
            line.as_str()
        );
    }
}

/// A fixed line buffer for the heaviest-steps list (truncates silently).
struct Line {
    buf: [u8; 640],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Self {
            buf: [0; 640],
            len: 0,
        }
    }
    fn as_str(&self) -> &str {
        core::str::from_utf8(&self.buf[..self.len]).unwrap_or("")
    }
}

impl fmt::Write for Line {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.buf.len() - self.len;
        if s.len() > room {
            return Err(fmt::Error);
        }
        self.buf[self.len..self.len + s.len()].copy_from_slice(s.as_bytes());
        self.len += s.len();
        Ok(())
    }
}

/// Distance of the identified COM from the plant's, mm.
/// Every torque of `cmd` finite and within `tau_max` (N·m).
fn torque_ok<T: RealField + Copy>(cmd: &Command<T>, tau_max: &nalgebra::Vector6<T>) -> bool {
    let finite = cmd.tau.iter().all(|v| v.is_finite());
    finite
        && cmd
            .tau
            .iter()
            .zip(tau_max.iter())
            .all(|(t, l)| t.abs() <= *l)
}

/// What a step did, for the heaviest-steps record.
fn heavy_step<T: RealField + Copy>(cmd: &Command<T>, saturated: bool) -> HeavyStep {
    HeavyStep {
        in_contact: cmd.diagnostics.in_contact,
        force_terms: cmd.diagnostics.force_terms_active,
        saturated,
        ..HeavyStep::default()
    }
}

fn com_err_mm<T: RealField + Copy>(com: &Vector2<T>, plant: &Plant) -> f64 {
    let c = Vector2::new(
        com.x.to_subset().unwrap_or(f64::NAN),
        com.y.to_subset().unwrap_or(f64::NAN),
    );
    (c - plant.com()).norm() * 1e3
}

/// Checks one budget against one phase's statistics; returns whether every enforced limit
/// was met, and how many reported limits were not.
fn check_budget<B: Board>(
    board: &mut B,
    name: &str,
    what: &str,
    budget: &Limits,
    s: &InstructionStats,
) -> (bool, usize) {
    let mut met = true;
    let mut reported = 0;
    for (label, limit, got) in [
        ("median", budget.median, s.median),
        ("worst", budget.worst, s.max),
    ] {
        let Some(l) = limit else { continue };
        let ok = got <= l.max;
        let verdict = match (ok, l.enforced) {
            (true, true) => "met",
            (true, false) => "met (reported, not enforced)",
            (false, true) => "MISSED (enforced)",
            (false, false) => "NOT MET (reported, not enforced)",
        };
        say!(
            board,
            "{name}: {what}: budget {label} <= {}: {got} {verdict}",
            l.max
        );
        if !ok && l.enforced {
            met = false;
        }
        if !ok && !l.enforced {
            reported += 1;
        }
    }
    (met, reported)
}

/// One 10 s closed-loop run of S2 with `Controller<T>` and [`Law::Paper`], no budget: see
/// [`run_law`].
pub fn run<T: RealField + Copy, B: Board>(board: &mut B, name: &str) -> Result<Summary, Failure> {
    run_law::<T, B>(board, name, Law::Paper, &Budget::default())
}

/// One closed-loop run of S2 with `Controller<T>` and `law` (for [`Law::Default`] its tare
/// first), every line printed on `board` prefixed by `name`.
///
/// Checks: every step committed; every torque finite and within `tau_max`; every estimate
/// inside its projection bounds after every step; the tip never lost contact; the tracking,
/// force, identification and stack bars of [`Law::bars`] over the S2 cycles (the tare's
/// steps: committed, finite, bounded, in bounds, stack, and the identified mass and COM when
/// it ends); the enforced limits of `budget` on the tare's steps and on the S2 steps, each
/// phase on its own (a board that counts no instructions checks no budget).
pub fn run_law<T: RealField + Copy, B: Board>(
    board: &mut B,
    name: &str,
    law: Law,
    budget: &Budget,
) -> Result<Summary, Failure> {
    let bars = law.bars();
    let cfg = match law.builder::<T>().build() {
        Ok(c) => c,
        Err(e) => {
            say!(board, "{name}: configuration rejected: {e}");
            return Err(Failure::Config);
        }
    };
    let ctrl = Controller::new(cfg);
    let mut state = ctrl.initial_state();
    let setup = match law {
        Law::Paper => Plant::s2_in_contact(LAMBDA_TD / plant::K_T, LAMBDA_ID),
        Law::Default => Plant::s2_free(LAMBDA_ID),
    };
    let reference = match law {
        Law::Paper => s2_reference,
        Law::Default => plant::s2_reference_from_free,
    };
    let mut plant = match setup {
        Ok(p) => p,
        Err(e) => {
            say!(board, "{name}: plant setup failed: {e:?}");
            return Err(Failure::PlantSetup(e));
        }
    };
    let dt = T::from_subset(&DT);
    let tau_max = ctrl.config().limits().tau_max;
    say!(board, "{name}: {}", law.name());

    let mut ok = true;
    let mut tau_peak = 0.0f64;
    let mut saturated = 0usize;
    let mut bad_estimates = 0usize;

    // The tare: about the plant's start pose, the S2 force set points and surface.
    let mut tare = Phase::new();
    let mut tare_steps = 0usize;
    let mut tare_ok = true;
    if law == Law::Default {
        let Some(plan) = ctrl.tare_plan().copied() else {
            say!(board, "{name}: the default law has no tare plan");
            return Err(Failure::Config);
        };
        let x_t = plant.measurement().x_t;
        let start = x_t.map(|x| T::from_subset(&x));
        if let Err(e) = ctrl.begin_tare(&mut state, Some(&start)) {
            say!(board, "{name}: tare refused: {e:?}");
            return Err(Failure::Config);
        }
        let r = reference_as::<T>(&reference(0.0));
        let dur = plan.duration_s.to_subset().unwrap_or(f64::NAN);
        let expected = (dur / DT + 0.5) as usize;
        let mut tare_out_of_contact = 0usize;
        let mut tare_active = 0usize;
        let mut last = ctrl.initial_diagnostics();
        while state.tare().is_some() && tare_steps <= 2 * expected {
            let k = tare_steps;
            let m = measurement_as::<T>(&plant.measurement());
            let args = StepArgs {
                ctrl: &ctrl,
                state: &mut state,
                m: &m,
                r: &r,
                dt,
            };
            let (res, used) = board.measure(step_once::<T>, args);
            let cmd = match res {
                Ok(c) => c,
                Err(e) => {
                    say!(board, "{name}: tare step {k} rejected: {e}");
                    return Err(Failure::Step(k, e));
                }
            };
            tare_steps += 1;
            last = cmd.diagnostics;
            if cmd.diagnostics.tare.active {
                tare_active += 1;
            }
            let sat = cmd.saturated.iter().any(|s| *s);
            tare.add(k, &used, heavy_step(&cmd, sat));
            if !torque_ok(&cmd, &tau_max) {
                say!(
                    board,
                    "{name}: tare step {k}: torque not finite or beyond tau_max"
                );
                ok = false;
            }
            if sat {
                saturated += 1;
            }
            if !estimates_within(&ctrl, &state) {
                bad_estimates += 1;
            }
            let tau = torque_f64(&cmd.tau);
            tau_peak = tau.iter().fold(tau_peak, |a, t| a.max(t.abs()));
            if let Err(e) = plant.step(&tau, DT) {
                say!(board, "{name}: plant failed after tare step {k}: {e:?}");
                return Err(Failure::Plant(k, e));
            }
            if plant.contact_force_n() <= 0.0 {
                tare_out_of_contact += 1;
            }
        }
        let d = last;
        let mass = d.mass_rls_kg.to_subset().unwrap_or(f64::NAN);
        let mass_err = (mass - plant::OBJECT_MASS_KG).abs() / plant::OBJECT_MASS_KG;
        let com_err = com_err_mm(&d.com_rls, &plant);
        say!(
            board,
            "{name}: tare: {tare_steps} steps ({tare_active} reported active), \
             {tare_out_of_contact} out of contact; identified mass {mass:.4} kg (true {:.4}, \
             rel err {mass_err:.2e}), COM error {com_err:.3} mm",
            plant::OBJECT_MASS_KG
        );
        tare.finish(board, name, "tare");
        let checks: [(bool, &str); 4] = [
            (
                tare_steps == expected && state.tare().is_none(),
                "tare ran its plan's duration and ended",
            ),
            (
                mass_err <= bars.mass_rel_err,
                "identified mass after the tare",
            ),
            (
                bars.com_err_mm.is_none_or(|b| com_err <= b),
                "identified COM after the tare",
            ),
            (
                tare.stack_max <= bars.stack_bytes,
                "tare stack high-water mark",
            ),
        ];
        for (pass, what) in checks {
            if !pass {
                say!(board, "{name}: FAILED: {what}");
                tare_ok = false;
            }
        }
    }
    // The scenario's clock starts when the tare ends.
    let t0 = plant.time_s();

    let mut s2 = Phase::new();
    let mut out_of_contact = 0usize;
    let mut first_contact_s: Option<f64> = None;
    let mut tangential = Rms::new();
    let mut tangential_max = 0.0f64;
    let mut normal_max = 0.0f64;
    let mut heading = Rms::new();
    let mut contact = Rms::new();
    let mut squeeze = Rms::new();
    let (n, t_dir) = plant.normal_tangent();
    let steps_before = state.steps();

    let mut mass_rls_kg = T::from_subset(&f64::NAN);
    let mut com_rls = Vector2::<T>::zeros();
    for k in 0..CYCLES {
        let t = if law == Law::Paper {
            plant.time_s()
        } else {
            plant.time_s() - t0
        };
        let m64 = plant.measurement();
        let r64 = reference(t);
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
        let cmd = match res {
            Ok(c) => c,
            Err(e) => {
                say!(board, "{name}: step {k} rejected: {e}");
                return Err(Failure::Step(k, e));
            }
        };
        let sat = cmd.saturated.iter().any(|s| *s);
        s2.add(k, &used, heavy_step(&cmd, sat));
        if !torque_ok(&cmd, &tau_max) {
            say!(
                board,
                "{name}: step {k}: torque not finite or beyond tau_max"
            );
            ok = false;
        }
        if sat {
            saturated += 1;
        }
        if !estimates_within(&ctrl, &state) {
            bad_estimates += 1;
        }
        mass_rls_kg = cmd.diagnostics.mass_rls_kg;
        com_rls = cmd.diagnostics.com_rls;
        let tau = torque_f64(&cmd.tau);
        tau_peak = tau.iter().fold(tau_peak, |a, t| a.max(t.abs()));
        if let Err(e) = plant.step(&tau, DT) {
            say!(board, "{name}: plant failed after step {k}: {e:?}");
            return Err(Failure::Plant(k, e));
        }
        if plant.contact_force_n() <= 0.0 {
            if first_contact_s.is_some() {
                out_of_contact += 1;
            }
        } else if first_contact_s.is_none() {
            first_contact_s = Some(t);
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
    let com_err = com_err_mm(&com_rls, &plant);
    say!(
        board,
        "{name}: {CYCLES} cycles, {} steps committed, peak |tau| {tau_peak:.2} N*m, \
         {saturated} saturated, in contact from t = {:.3} s, {out_of_contact} out of contact \
         after",
        state.steps() - steps_before,
        first_contact_s.unwrap_or(f64::NAN)
    );
    say!(
        board,
        "{name}: t in [5,10] s: tangential err rms {:.3} mm (max {tangential_max:.3}), \
         normal err max {normal_max:.3} mm, heading rms {:.3} mrad, contact force err rms {:.3} N, \
         squeeze err rms {:.3} N; mass {mass:.4} kg{}",
        tangential.get().unwrap_or(0.0),
        heading.get().unwrap_or(0.0),
        contact.get().unwrap_or(0.0),
        squeeze.get().unwrap_or(0.0),
        ComLine(bars.com_err_mm.map(|_| com_err))
    );
    say!(
        board,
        "{name}: memory: Controller {} B (read-only), State {} B",
        core::mem::size_of::<Controller<T>>(),
        core::mem::size_of::<State<T>>()
    );
    s2.finish(board, name, "S2");

    let checks: [(bool, &str); 13] = [
        (
            state.steps() - steps_before == CYCLES as u64,
            "every step committed",
        ),
        (
            bad_estimates == 0,
            "estimates within their projection bounds",
        ),
        (
            first_contact_s.is_some_and(|t| t <= bars.contact_by_s) && out_of_contact == 0,
            "tip in contact in time and never lost it",
        ),
        (
            tangential.get().unwrap_or(0.0) <= bars.tangential_rms_mm,
            "tangential error rms",
        ),
        (
            tangential_max <= bars.tangential_max_mm,
            "tangential error max",
        ),
        (normal_max <= bars.normal_max_mm, "normal error max"),
        (
            heading.get().unwrap_or(0.0) <= bars.heading_rms_mrad,
            "heading error rms",
        ),
        (
            contact.get().unwrap_or(0.0) <= bars.contact_force_rms_n,
            "contact force error rms",
        ),
        (
            squeeze.get().unwrap_or(0.0) <= bars.squeeze_rms_n,
            "squeeze force error rms",
        ),
        (mass_err <= bars.mass_rel_err, "identified mass"),
        (
            bars.com_err_mm.is_none_or(|b| com_err <= b),
            "identified COM",
        ),
        (s2.stack_max <= bars.stack_bytes, "stack high-water mark"),
        (tare_ok, "tare"),
    ];
    for (pass, what) in checks {
        if !pass {
            say!(board, "{name}: FAILED: {what}");
            ok = false;
        }
    }
    let mut budget_met = true;
    let mut budget_reported_misses = 0;
    for (what, limits, stats) in [
        ("tare", &budget.tare, tare.instr.as_ref()),
        ("S2", &budget.s2, s2.instr.as_ref()),
    ] {
        if let Some(s) = stats {
            let (met, reported) = check_budget(board, name, what, limits, s);
            budget_met &= met;
            budget_reported_misses += reported;
        }
    }
    if !budget_met {
        say!(board, "{name}: FAILED: instruction budget");
        ok = false;
    }
    Ok(Summary {
        passed: ok,
        stack_max: s2.stack_max,
        stack_at: s2.stack_at,
        instructions: s2.instr,
        tare_steps,
        tare_stack_max: tare.stack_max,
        tare_instructions: tare.instr,
        budget_met,
        budget_reported_misses,
    })
}

/// `, COM error X mm` where the law identifies it.
struct ComLine(Option<f64>);

impl fmt::Display for ComLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(e) => write!(f, ", COM error {e:.3} mm"),
            None => Ok(()),
        }
    }
}
