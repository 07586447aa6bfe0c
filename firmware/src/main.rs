//! `ahpf-firmware`: the AHPF core in a freestanding control loop.
//!
//! `#![no_std]`, `#![no_main]`, no libc, no allocator, `panic = "abort"`, linked static and
//! non-PIE with its own `_start` (see `rt.rs`, `build.rs`, `.cargo/config.toml`). If anything
//! in `ahpf-core` pulled `std` or `alloc`, this crate would not build or link.
//!
//! It runs the checked S2 closed loop of `ahpf-testbed` against the testbed's rigid-body
//! plant with `f64` and with `f32`, each with the tuned paper law (10 000 AHPF cycles, 10 s
//! at 1 kHz, tip in contact from the start) and with the default law (its 10 s tare in free
//! space, then 10 000 S2 cycles from the approach), and exits with
//!
//! - 0: every check passed,
//! - 1: a check failed (printed),
//! - 2: the controller rejected a step, 3: the plant failed, 4: bad configuration,
//! - 101: panic.
//!
//! It paints the stack before every step and reports the high-water mark of one
//! `Controller::step` call (see [`rt::measure_stack`]).
//!
//! The plant and the checked loop live in `crates/ahpf-testbed` (shared with `mcu/`, the
//! benches and `examples/cycles.rs`).

#![no_std]
#![no_main]

mod rt;

use ahpf_testbed::{Board, Budget, EXIT_OK, Law, Usage, exit_code, run_law};

/// The x86_64 Linux board: stdout by `write(2)`, stack painting on the static stack; no
/// instruction counter (use `scripts/callgrind.sh` for instruction counts on the host).
struct Linux;

impl Board for Linux {
    fn print(&mut self, line: core::fmt::Arguments<'_>) {
        let mut l = rt::Line::new();
        let _ = core::fmt::Write::write_fmt(&mut l, line);
        l.flush();
    }
    fn measure<A, R>(&mut self, f: fn(A) -> R, arg: A) -> (R, Usage) {
        let (r, stack_bytes) = rt::measure_stack(f, arg);
        (
            r,
            Usage {
                stack_bytes,
                instructions: None,
            },
        )
    }
}

/// Entry from `_start`, on the static stack.
#[unsafe(no_mangle)]
extern "C" fn ahpf_main() -> ! {
    let mut b = Linux;
    let none = Budget::default();
    let runs = [
        ahpf_testbed::run::<f64, _>(&mut b, "ahpf-firmware [f64]"),
        ahpf_testbed::run::<f32, _>(&mut b, "ahpf-firmware [f32]"),
        run_law::<f64, _>(&mut b, "ahpf-firmware [f64 default]", Law::Default, &none),
        run_law::<f32, _>(&mut b, "ahpf-firmware [f32 default]", Law::Default, &none),
    ];
    let code = runs
        .iter()
        .fold(EXIT_OK, |c, r| ahpf_testbed::worse(c, exit_code(r)));
    if code == EXIT_OK {
        ahpf_testbed::say!(&mut b, "ahpf-firmware: OK");
    } else {
        ahpf_testbed::say!(&mut b, "ahpf-firmware: FAILED (exit {code})");
    }
    rt::exit(code)
}
