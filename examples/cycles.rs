//! Runs a fixed number of AHPF (or CHPF) control cycles on a recorded S2 contact window, for
//! instruction counting (`scripts/callgrind.sh`) and quick timing.
//!
//! ```text
//! cargo run --release --example cycles -- <N> [f64|f32] [ahpf|chpf] [tuned|paper|consistent|full-wrench]
//! ```
//!
//! The preset (gains and law options, [`ahpf_core::config::Preset`], built by
//! `ConfigBuilder::preset`) defaults to `tuned`; `full-wrench` is the simulator's default law.
//!
//! Setup, identical for every `N`: the S2 closed loop (the rigid-body plant of
//! `crates/ahpf-testbed/src/plant.rs`, tip in contact, every estimator running) is run with the chosen
//! scalar type and scheme for 3 s + 1000 cycles; the controller state at 3 s and the 1000
//! measurements and references after it are kept. Then `N` steps replay that window from the
//! saved state (the replay is bit-identical to the closed loop; past 1000 steps the window
//! restarts from the saved state). So `callgrind(N) − callgrind(0)` is exactly `N` steps.

use ahpf_testbed::plant;

use std::hint::black_box;
use std::time::Instant;

use ahpf_core::config::Preset;
use ahpf_core::{ConfigBuilder, Controller, Measurement, Reference, Scheme, State};
use nalgebra::RealField;

/// Cycles before the window: 3 s into S2 (in contact, sliding, estimators adapting).
const START: usize = 3000;
/// Window length.
const WINDOW: usize = 1000;

struct Fixture<T: RealField + Copy> {
    ctrl: Controller<T>,
    state: State<T>,
    window: Vec<(Measurement<T>, Reference<T>)>,
    dt: T,
}

fn fixture<T: RealField + Copy>(scheme: Scheme, preset: &str) -> Fixture<T> {
    let p = Preset::ALL
        .into_iter()
        .find(|p| p.name() == preset)
        .unwrap_or_else(|| panic!("unknown preset {preset} (tuned|paper|consistent|full-wrench)"));
    let cfg = ConfigBuilder::<T>::preset(p, scheme)
        .build()
        .expect("preset configuration is valid");
    let ctrl = Controller::new(cfg);
    let mut state = ctrl.initial_state();
    let mut plant = plant::Plant::s2_in_contact(plant::LAMBDA_TD / plant::K_T, plant::LAMBDA_ID)
        .expect("S2 start pose is reachable");
    let mut snapshot = None;
    let mut window = Vec::with_capacity(WINDOW);
    plant::closed_loop(
        &ctrl,
        &mut state,
        &mut plant,
        START + WINDOW,
        |k, m, r, s, _| {
            if k == START {
                snapshot = Some(*s);
            }
            if k >= START {
                window.push((plant::measurement_as::<T>(m), plant::reference_as::<T>(r)));
            }
        },
    )
    .expect("S2 closed loop runs");
    Fixture {
        ctrl,
        state: snapshot.expect("window recorded"),
        window,
        dt: T::from_subset(&plant::DT),
    }
}

fn run<T: RealField + Copy>(n: usize, scheme: Scheme, preset: &str, label: &str) {
    let f = fixture::<T>(scheme, preset);
    let mut state = f.state;
    let t0 = Instant::now();
    let mut acc = T::zero();
    for i in 0..n {
        let k = i % WINDOW;
        if k == 0 && i > 0 {
            state = f.state;
        }
        let (m, r) = &f.window[k];
        let cmd = f
            .ctrl
            .step(
                black_box(&mut state),
                black_box(m),
                black_box(r),
                black_box(f.dt),
            )
            .expect("recorded window steps");
        acc += cmd.tau[0];
    }
    let el = t0.elapsed();
    let per = if n > 0 {
        el.as_secs_f64() / n as f64 * 1e9
    } else {
        0.0
    };
    println!(
        "cycles: {n} {label} steps, {per:.0} ns/step wall (not a benchmark), checksum {}",
        black_box(acc)
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args
        .next()
        .map(|s| s.parse().expect("N must be an integer"))
        .unwrap_or(1000);
    let ty = args.next().unwrap_or_else(|| "f64".into());
    let scheme = match args.next().as_deref() {
        None | Some("ahpf") => Scheme::Ahpf,
        Some("chpf") => Scheme::Chpf,
        Some(s) => panic!("unknown scheme {s} (ahpf|chpf)"),
    };
    let preset = args.next().unwrap_or_else(|| "tuned".into());
    let label = format!("{ty}/{scheme:?}/{preset}");
    match ty.as_str() {
        "f64" => run::<f64>(n, scheme, &preset, &label),
        "f32" => run::<f32>(n, scheme, &preset, &label),
        t => panic!("unknown scalar type {t} (f64|f32)"),
    }
}
