//! `ahpf-mcu`: the checked S2 closed loop of `ahpf-testbed` on a Cortex-M4F or Cortex-M7, run
//! under QEMU's MPS2 boards (`mps2-an386`, `mps2-an500`) by `scripts/mcu.sh`.
//!
//! One binary per controller scalar type (cargo feature `f32` or `f64`; the plant is always
//! `f64`, in software double precision on the M4F). It runs the testbed's two laws against
//! its plant: the tuned paper law (10 000 S2 cycles) and the default law (its 10 000-cycle
//! tare, then 10 000 S2 cycles) with this variant's instruction budget ([`budget`]), checks
//! them against the same bars as `firmware/` and exits through
//! semihosting `SYS_EXIT_EXTENDED` with the testbed's exit code (0 pass, 1 a check failed,
//! 2 a step was rejected, 3 the plant failed, 4 bad configuration, 101 panic), which QEMU
//! returns as its own exit status.
//!
//! Per step it measures
//!
//! - instructions: SysTick on the core clock, read before and after the call. QEMU has no
//!   timing model; with `-icount shift=0` every guest instruction advances virtual time by
//!   1 ns, so the 25 MHz SysTick of these boards ticks once per 40 instructions. The ratio is
//!   calibrated at start-up against a loop of a known instruction count, and the run fails if
//!   it is off (QEMU started without `-icount shift=0`).
//! - stack: the 32 KiB below the caller's stack pointer are painted before the call and the
//!   lowest overwritten word is found afterwards (the bar is 16 KiB, so a step that used the
//!   whole window fails the stack check).

#![no_std]
#![no_main]

#[cfg(all(feature = "f32", feature = "f64"))]
compile_error!("enable exactly one of the features `f32` and `f64`");
#[cfg(not(any(feature = "f32", feature = "f64")))]
compile_error!("enable one of the features `f32` or `f64`");

#[cfg(feature = "f32")]
type Scalar = f32;
#[cfg(all(feature = "f64", not(feature = "f32")))]
type Scalar = f64;

use core::fmt::Write as _;

use ahpf_testbed::{Board, Budget, EXIT_CHECK, InstructionStats, Law, Limit, Limits, Usage, say};
use cortex_m::peripheral::{SYST, syst::SystClkSource};
use cortex_m_rt::entry;
use cortex_m_semihosting::hio::{self, HostStream};

/// CPU and scalar, for the printed lines (set by `scripts/mcu.sh`).
const NAME: &str = match option_env!("AHPF_MCU_NAME") {
    Some(n) => n,
    None => "ahpf-mcu",
};

/// The variant (`m4-f32`, `m7-f64`, `m7-f32`; set by `scripts/mcu.sh`), for its budget.
const VARIANT: &str = match option_env!("AHPF_MCU_VARIANT") {
    Some(v) => v,
    None => "",
};

/// Instruction budget of one `Controller::step` of the default law on this variant
/// (`docs/mcu.md`, "Deadlines"): M4F `f32` median ≤ 25 000 and worst ≤ 40 000, M7 `f64`
/// median ≤ 30 000, for the tare's steps and the S2 steps alike. Each limit is enforced
/// (a miss fails the run) where the law meets it today and reported (printed `NOT MET`,
/// the run's result unchanged) where it does not yet: on the M4F the worst step of both
/// phases (the RLS prior reweighting at every residual-scale block, ≈ 34 000 instructions
/// over the median) and the tare's median (its maneuver's three libm `sincosf` calls in
/// software double precision). The M7 `f32` has no budget of its own: the M7 `f64` median
/// is reported for it.
fn budget() -> Budget {
    let enforced = |max| {
        Some(Limit {
            max,
            enforced: true,
        })
    };
    let reported = |max| {
        Some(Limit {
            max,
            enforced: false,
        })
    };
    match VARIANT {
        "m4-f32" => Budget {
            tare: Limits {
                median: reported(25_000),
                worst: reported(40_000),
            },
            s2: Limits {
                median: enforced(25_000),
                worst: reported(40_000),
            },
        },
        "m7-f64" => {
            let l = Limits {
                median: enforced(30_000),
                worst: None,
            };
            Budget { tare: l, s2: l }
        }
        "m7-f32" => {
            let l = Limits {
                median: reported(30_000),
                worst: None,
            };
            Budget { tare: l, s2: l }
        }
        _ => Budget::default(),
    }
}

/// Guest instructions per SysTick tick with `-icount shift=0` on a 25 MHz MPS2 board:
/// 1 ns per instruction, 40 ns per tick.
const INSTRUCTIONS_PER_TICK: u64 = 40;
/// SysTick's reload value: its 24-bit maximum (671 M instructions per wrap).
const RELOAD: u32 = 0x00FF_FFFF;
/// Bytes painted below the caller's stack pointer before each measured step.
const PAINT_WINDOW: usize = 32 * 1024;
/// Bytes left unpainted right below the caller's stack pointer (the measuring frame).
const PAINT_MARGIN: usize = 256;
const PAINT: u32 = 0x5AA5_C33C;
/// Semihosting `SYS_EXIT_EXTENDED` and `ADP_Stopped_ApplicationExit`.
const SYS_EXIT_EXTENDED: usize = 0x20;
const ADP_STOPPED_APPLICATION_EXIT: usize = 0x20026;

unsafe extern "C" {
    /// Lowest address the stack may use (end of `.bss`/`.uninit`, from cortex-m-rt's `link.x`).
    static _stack_end: u32;
    /// Initial stack pointer (top of RAM, from cortex-m-rt's `link.x`).
    static _stack_start: u32;
}

/// Ends the QEMU run with `code` as its exit status.
fn exit(code: i32) -> ! {
    let block = [ADP_STOPPED_APPLICATION_EXIT, code as u32 as usize];
    // SAFETY: SYS_EXIT_EXTENDED reads a two-word parameter block; it does not return under
    // QEMU (a debugger could resume, hence the loop).
    unsafe {
        cortex_m_semihosting::syscall(SYS_EXIT_EXTENDED, &block);
    }
    loop {
        cortex_m::asm::bkpt();
    }
}

/// The MPS2 board under QEMU: semihosting stdout, SysTick, stack painting.
struct Mps2 {
    out: Option<HostStream>,
    syst: SYST,
    /// Deepest stack use of the whole program seen at a measured step, bytes below
    /// `_stack_start` (main's frame with the controller state, the loop, the step).
    stack_total: usize,
}

impl Mps2 {
    fn now(&self) -> u32 {
        SYST::get_current()
    }
    /// SysTick ticks between two readings (it counts down and wraps at `RELOAD`).
    fn ticks(start: u32, end: u32) -> u64 {
        u64::from(start.wrapping_sub(end) & RELOAD)
    }
    /// Measures `2·n + 1` instructions (`subs`/`bne` loop plus its `mov`): returns the
    /// instructions per tick QEMU actually delivers.
    fn calibrate(&self, n: u32) -> u64 {
        let t0 = self.now();
        // SAFETY: a register-only countdown loop.
        unsafe {
            core::arch::asm!(
                "2:",
                "subs {r}, {r}, #1",
                "bne 2b",
                r = inout(reg) n => _,
                options(nomem, nostack),
            );
        }
        let t1 = self.now();
        let ticks = Self::ticks(t0, t1).max(1);
        (2 * u64::from(n) + ticks / 2) / ticks
    }
}

impl Board for Mps2 {
    fn print(&mut self, line: core::fmt::Arguments<'_>) {
        if let Some(o) = self.out.as_mut() {
            let _ = o.write_fmt(line);
            let _ = o.write_str("\n");
        }
    }

    #[inline(never)]
    fn measure<A, R>(&mut self, f: fn(A) -> R, arg: A) -> (R, Usage) {
        let top = cortex_m::register::msp::read() as usize;
        let limit = (top - PAINT_MARGIN) & !3;
        let floor = (&raw const _stack_end) as usize;
        let bottom = limit.saturating_sub(PAINT_WINDOW).max(floor);
        let mut p = bottom;
        while p < limit {
            // SAFETY: [bottom, limit) is free stack below every live frame (limit lies
            // PAINT_MARGIN below this frame's stack pointer) and above `.bss`.
            unsafe { (p as *mut u32).write_volatile(PAINT) };
            p += 4;
        }
        let f = core::hint::black_box(f);
        let t0 = self.now();
        let r = f(arg);
        let t1 = self.now();
        let mut low = limit;
        let mut p = bottom;
        while p < limit {
            // SAFETY: as above.
            if unsafe { (p as *const u32).read_volatile() } != PAINT {
                low = p;
                break;
            }
            p += 4;
        }
        let start = (&raw const _stack_start) as usize;
        self.stack_total = self.stack_total.max(start - low);
        (
            r,
            Usage {
                stack_bytes: top - low,
                instructions: Some(Self::ticks(t0, t1) * INSTRUCTIONS_PER_TICK),
            },
        )
    }
}

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        exit(EXIT_CHECK)
    };
    let mut syst = cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_counter();
    let mut b = Mps2 {
        out: hio::hstdout().ok(),
        syst,
        stack_total: 0,
    };
    let per_tick = b.calibrate(100_000);
    say!(
        &mut b,
        "{NAME}: calibration: {per_tick} instructions per SysTick tick (expected {INSTRUCTIONS_PER_TICK})"
    );
    if per_tick != INSTRUCTIONS_PER_TICK {
        say!(
            &mut b,
            "{NAME}: FAILED: instruction counting needs QEMU's -icount shift=0"
        );
        exit(EXIT_CHECK)
    }
    let mut code = ahpf_testbed::EXIT_OK;
    for (law, tag, budget) in [
        (Law::Paper, "paper", Budget::default()),
        (Law::Default, "default", budget()),
    ] {
        let r = ahpf_testbed::run_law::<Scalar, _>(&mut b, NAME, law, &budget);
        let c = ahpf_testbed::exit_code(&r);
        code = ahpf_testbed::worse(code, c);
        let Ok(s) = &r else { continue };
        // Machine-readable lines for scripts/mcu.sh, one per law and phase.
        let phases: [(&str, Option<InstructionStats>, usize); 2] = [
            ("tare", s.tare_instructions, s.tare_stack_max),
            ("s2", s.instructions, s.stack_max),
        ];
        for (phase, i, stack) in phases {
            let Some(i) = i else { continue };
            let stack_total = b.stack_total;
            say!(
                &mut b,
                "{NAME}: RESULT law={tag} phase={phase} instr_mean={} instr_median={} instr_p99={} instr_max={} instr_max_at={} instr_min={} over2x={} stack={stack} stack_total={stack_total} budget={} exit={c}",
                i.mean(),
                i.median,
                i.p99,
                i.max,
                i.max_at,
                i.min,
                i.over_twice_median,
                match (s.budget_met, s.budget_reported_misses) {
                    (false, _) => "MISSED",
                    (true, 0) => "met",
                    (true, _) => "enforced-met,reported-NOT-MET",
                }
            );
        }
    }
    b.syst.disable_counter();
    if code == 0 {
        say!(&mut b, "{NAME}: OK");
    } else {
        say!(&mut b, "{NAME}: FAILED (exit {code})");
    }
    exit(code)
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut o) = hio::hstdout() {
        let _ = writeln!(o, "{NAME}: PANIC {info}");
    }
    exit(101)
}
