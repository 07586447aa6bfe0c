//! Runs one law of the checked loop on the host and routes chosen steps through a function of
//! their own, so that callgrind can count what exactly those steps do:
//!
//! ```sh
//! cargo build --release --example heavy_steps --manifest-path crates/ahpf-testbed/Cargo.toml
//! valgrind --tool=callgrind --toggle-collect='*marked_step*' \
//!   crates/ahpf-testbed/target/release/examples/heavy_steps f32 default 10000,10001
//! callgrind_annotate --inclusive=yes callgrind.out.<pid>
//! ```
//!
//! Arguments: scalar (`f32`/`f64`), law (`paper`/`default`), the steps to mark as a
//! comma-separated list of indices counted over the whole run (the default law's tare is
//! steps 0..10 000, its S2 cycles 10 000..20 000), or `all`. The marked steps are called
//! through `marked_step`, every other through `plain_step`; the run's own report is printed.

use ahpf_testbed::{Board, Budget, Law, Usage, exit_code, run_law};
use std::fmt::Write as _;

struct Host {
    out: String,
    calls: usize,
    marked: Vec<usize>,
    all: bool,
}

/// Marked steps so far (also keeps `marked_step` from being folded into `plain_step`).
static MARKED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

#[inline(never)]
fn marked_step<A, R>(f: fn(A) -> R, arg: A) -> R {
    MARKED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::hint::black_box(f)(arg)
}

#[inline(never)]
fn plain_step<A, R>(f: fn(A) -> R, arg: A) -> R {
    std::hint::black_box(f)(arg)
}

impl Board for Host {
    fn print(&mut self, line: std::fmt::Arguments<'_>) {
        let _ = writeln!(self.out, "{line}");
    }
    fn measure<A, R>(&mut self, f: fn(A) -> R, arg: A) -> (R, Usage) {
        let k = self.calls;
        self.calls += 1;
        let r = if self.all || self.marked.binary_search(&k).is_ok() {
            marked_step(f, arg)
        } else {
            plain_step(f, arg)
        };
        (
            r,
            Usage {
                stack_bytes: 0,
                instructions: None,
            },
        )
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scalar = args.get(1).map_or("f32", String::as_str);
    let law = match args.get(2).map_or("default", String::as_str) {
        "paper" => Law::Paper,
        _ => Law::Default,
    };
    let list = args.get(3).map_or("", String::as_str);
    let mut marked: Vec<usize> = list
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    marked.sort_unstable();
    let mut b = Host {
        out: String::new(),
        calls: 0,
        marked,
        all: list == "all",
    };
    let none = Budget::default();
    let r = if scalar == "f64" {
        run_law::<f64, _>(&mut b, "host f64", law, &none)
    } else {
        run_law::<f32, _>(&mut b, "host f32", law, &none)
    };
    print!("{}", b.out);
    std::process::exit(exit_code(&r));
}
