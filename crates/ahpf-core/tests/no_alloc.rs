//! `Controller::step` is heap-free and fits a small stack.
//!
//! A counting global allocator (wrapping `System`) counts every allocation made on a thread
//! while that thread has counting switched on; the test harness's own threads are not
//! counted. The counter is first shown to see an allocation, so a zero is meaningful.

#[macro_use]
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use ahpf_core::{ConfigBuilder, Controller, Measurement, Reference, Scheme};
use common::*;
use nalgebra::RealField;

struct Counting;

/// Every allocation made while some thread was counting.
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    /// This thread's share of `ALLOCATIONS` (tests run in parallel).
    static MINE: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        MINE.with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping only reads a
// const-initialised thread-local `Cell<bool>` (no allocation, no destructor) and bumps an
// atomic.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded with the caller's pointer, layout and size.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's pointer and layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn allocations_during<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = MINE.with(Cell::get);
    let total = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    let n = MINE.with(Cell::get) - before;
    assert!(ALLOCATIONS.load(Ordering::SeqCst) - total >= n);
    (r, n)
}

/// The counter works: a `Vec` with capacity is seen.
#[test]
fn counting_allocator_sees_a_heap_allocation() {
    let (v, n) = allocations_during(|| std::hint::black_box(Vec::<u64>::with_capacity(16)));
    drop(v);
    assert!(n >= 1, "the counting allocator missed an allocation");
}

/// The inputs of 10⁴ steps (10 s at 1 kHz) of the moving scenario, free space for the
/// first half and in contact for the second, built before counting starts.
fn inputs<T: RealField + Copy>() -> Vec<(Measurement<T>, Reference<T>)> {
    (0..10_000)
        .map(|k| scenario_inputs::<T>(k, 1e-3, k >= 5_000))
        .collect()
}

/// 10⁴ successful `Controller::step` calls, AHPF and CHPF, allocate nothing.
fn check_step_allocates_nothing<T: RealField + Copy>(name: &str, _tol: f64) {
    for scheme in [Scheme::Ahpf, Scheme::Chpf] {
        let data = inputs::<T>();
        let ctl = Controller::new(ConfigBuilder::paper(scheme).build().expect("config"));
        let mut st = ctl.initial_state();
        let dt: T = t(1e-3);
        let (ok, n) = allocations_during(|| {
            let mut ok = 0usize;
            for (m, r) in &data {
                if std::hint::black_box(ctl.step(&mut st, m, r, dt)).is_ok() {
                    ok += 1;
                }
            }
            ok
        });
        eprintln!("{name} {scheme:?}: {ok} steps, {n} allocations");
        assert_eq!(ok, data.len(), "every step must succeed");
        assert_eq!(n, 0, "{scheme:?}: step allocated {n} times");
    }
}
both!(
    ten_thousand_steps_allocate_nothing,
    check_step_allocates_nothing,
    0.0,
    0.0
);

/// The stack given to the control thread: 16 KiB in release builds (the crate's target);
/// unoptimised builds keep far more temporaries on the stack, so 64 KiB there.
#[cfg(not(debug_assertions))]
const STACK_BYTES: usize = 16 * 1024;
#[cfg(debug_assertions)]
const STACK_BYTES: usize = 64 * 1024;

/// 2000 steps (free space, then contact) on a thread whose whole stack is `STACK_BYTES`;
/// controller, state and inputs live on the heap (the state built before the thread starts:
/// `initial_state` returns its 7.4 KB by value), so the stack holds `step`'s frames only.
/// An overflow aborts the test binary.
fn check_small_stack<T: RealField + Copy + Send + 'static>(name: &str, _tol: f64) {
    small_stack::<T>(name, ConfigBuilder::paper(Scheme::Ahpf));
}

/// The same with the default law, whose step also commits the joint-torque bias fit and its
/// fusion with the RLS (`estimators::grasp_bias`).
fn check_small_stack_full_wrench<T: RealField + Copy + Send + 'static>(name: &str, _tol: f64) {
    small_stack::<T>(
        name,
        ConfigBuilder::preset(ahpf_core::config::Preset::FullWrench, Scheme::Ahpf),
    );
}

fn small_stack<T: RealField + Copy + Send + 'static>(name: &str, b: ConfigBuilder<T>) {
    let data: Vec<_> = (0..2000)
        .map(|k| scenario_inputs::<T>(k, 1e-3, k >= 1000))
        .collect();
    let ctl = Box::new(Controller::new(b.build().expect("config")));
    let mut st = Box::new(ctl.initial_state());
    let handle = std::thread::Builder::new()
        .name("small-stack".into())
        .stack_size(STACK_BYTES)
        .spawn(move || {
            let dt: T = t(1e-3);
            let mut ok = 0usize;
            for (m, r) in &data {
                if ctl.step(&mut st, m, r, dt).is_ok() {
                    ok += 1;
                }
            }
            ok
        })
        .expect("spawn");
    let ok = handle.join().expect("control thread");
    eprintln!("{name}: {ok} steps on a {STACK_BYTES}-byte stack");
    assert_eq!(ok, 2000);
}
both!(
    steps_run_on_a_16_kib_stack_in_release,
    check_small_stack,
    0.0,
    0.0
);
both!(
    default_law_steps_run_on_a_16_kib_stack_in_release,
    check_small_stack_full_wrench,
    0.0,
    0.0
);
