//! The checked S2 loop on the host: both scalar types pass every check, and a board that
//! reports a step deeper than the stack bar makes the run fail (the checks can fail).

use ahpf_testbed::{
    Board, Budget, CYCLES, EXIT_CHECK, EXIT_OK, LOOP_BARS, Law, Limit, Limits, Usage, exit_code,
    run, run_law,
};
use std::fmt::Write as _;

/// Prints into a string; reports `stack` bytes of stack per step and 1000 instructions, or
/// 100 000 every `heavy_every` steps.
struct Host {
    out: String,
    stack: usize,
    steps: usize,
    heavy_every: usize,
}

impl Board for Host {
    fn print(&mut self, line: std::fmt::Arguments<'_>) {
        let _ = writeln!(self.out, "{line}");
    }
    fn measure<A, R>(&mut self, f: fn(A) -> R, arg: A) -> (R, Usage) {
        self.steps += 1;
        let r = std::hint::black_box(f)(arg);
        let heavy = self.heavy_every > 0 && self.steps.is_multiple_of(self.heavy_every);
        (
            r,
            Usage {
                stack_bytes: self.stack,
                instructions: Some(if heavy { 100_000 } else { 1000 }),
            },
        )
    }
}

fn host(stack: usize) -> Host {
    Host {
        out: String::new(),
        stack,
        steps: 0,
        heavy_every: 0,
    }
}

#[test]
fn s2_loop_passes_in_f64_and_f32() {
    for f32 in [false, true] {
        let mut b = host(1024);
        let r = if f32 {
            run::<f32, _>(&mut b, "host f32")
        } else {
            run::<f64, _>(&mut b, "host f64")
        };
        assert_eq!(exit_code(&r), EXIT_OK, "{}", b.out);
        assert_eq!(b.steps, CYCLES);
        let s = r.expect("completed");
        assert!(s.passed);
        let i = s.instructions.expect("counted");
        assert_eq!((i.total, i.min, i.max), (1000 * CYCLES as u64, 1000, 1000));
        assert!(
            b.out.contains("instructions per step: mean 1000"),
            "{}",
            b.out
        );
    }
}

/// The default law: its tare (10 000 steps, counted apart) then the 10 000 S2 cycles pass
/// [`ahpf_testbed::DEFAULT_LAW_BARS`] in both scalar types (the measured values are printed:
/// `--nocapture`).
#[test]
fn default_law_with_its_tare_passes_in_f64_and_f32() {
    for f32 in [false, true] {
        let mut b = host(1024);
        let none = Budget::default();
        let r = if f32 {
            run_law::<f32, _>(&mut b, "host f32", Law::Default, &none)
        } else {
            run_law::<f64, _>(&mut b, "host f64", Law::Default, &none)
        };
        eprintln!("{}", b.out);
        assert_eq!(exit_code(&r), EXIT_OK, "{}", b.out);
        let s = r.expect("completed");
        assert_eq!(s.tare_steps, CYCLES);
        assert_eq!(b.steps, 2 * CYCLES);
        let (t, i) = (
            s.tare_instructions.expect("counted"),
            s.instructions.expect("counted"),
        );
        assert_eq!((t.steps, i.steps), (CYCLES, CYCLES));
        assert!(b.out.contains("tare: instructions per step"), "{}", b.out);
    }
}

/// An enforced budget the steps miss fails the run; a reported one only prints.
#[test]
fn a_missed_budget_fails_the_run_only_where_enforced() {
    let limit = |enforced| Some(Limit { max: 999, enforced });
    for enforced in [true, false] {
        let mut b = host(1024);
        let budget = Budget {
            s2: Limits {
                median: limit(enforced),
                worst: limit(enforced),
            },
            ..Budget::default()
        };
        let r = run_law::<f64, _>(&mut b, "host", Law::Paper, &budget);
        let s = r.expect("completed");
        assert_eq!(s.passed, !enforced, "{}", b.out);
        assert_eq!(s.budget_met, !enforced, "{}", b.out);
        assert_eq!(s.budget_reported_misses, if enforced { 0 } else { 2 });
        let mark = if enforced {
            "S2: budget worst <= 999: 1000 MISSED (enforced)"
        } else {
            "S2: budget worst <= 999: 1000 NOT MET (reported, not enforced)"
        };
        assert!(b.out.contains(mark), "{}", b.out);
    }
}

#[test]
fn a_step_over_the_stack_bar_fails_the_run() {
    let mut b = host(LOOP_BARS.stack_bytes + 8);
    let r = run::<f64, _>(&mut b, "host");
    assert_eq!(exit_code(&r), EXIT_CHECK, "{}", b.out);
    assert!(b.out.contains("FAILED: stack high-water mark"), "{}", b.out);
}

/// One step in 100 at 100 000 instructions: the median stays at the light steps' bin, p99 is
/// the heavy one, 100 steps are counted over twice the median, the max names its cycle.
#[test]
fn instruction_statistics_see_rare_heavy_steps() {
    let mut b = host(1024);
    b.heavy_every = 100;
    let s = run::<f64, _>(&mut b, "host").expect("completed");
    let i = s.instructions.expect("counted");
    assert_eq!(i.total, 9900 * 1000 + 100 * 100_000);
    assert_eq!((i.min, i.max, i.max_at), (1000, 100_000, 99));
    assert_eq!(i.median, 1024);
    assert_eq!(i.p99, (100_000 / 256 + 1) * 256);
    assert_eq!(i.over_twice_median, 100);
}
