//! Soak: 600 s of S1 with the desired heading held after 10 s and the sensor noise
//! of `tests/faults.rs` (vision 0.1 mm / 1 mrad, 0.5 mm/s on twists, wrist F/T 0.5 N /
//! 0.05 N·m; seed 1). Checked at every one of the 6·10⁵ control periods: no fault, every
//! torque finite and within its limit, every estimate inside its projection box and the
//! identified mass inside its bounds. Then the tracking over the last 100 s, `[500, 600]` s,
//! must be within 2× that of the first steady window, `[10, 110]` s (100 s, i.e. 40 periods of
//! S1's 2.5 s circle, starting when the heading is held): tip position RMS and internal-force
//! RMS against the simulator's ground truth (heading RMS reported too).
//!
//! The samples are streamed from `Simulation::step` and the windowed metrics accumulated on
//! the fly by `metrics::Windowed`, the accumulator behind `metrics::compute` (a stored 600 s
//! trace would be ~0.6 GB). Measured in release: 18 s of wall time
//! on this 2-core machine (the simulation is ~33× faster than real time), so it runs as a
//! normal test; `cargo test --release --test soak -- --nocapture` prints the numbers (and
//! how far the estimates drift, bounded by the projection, between 110 s and 600 s).

use std::time::Instant;

use ahpf::core::config::{Bounds, ParamBounds};
use ahpf::sim::metrics::{Window, Windowed};
use ahpf::sim::runner::{Preset, RunOptions, Scheme, Simulation};
use ahpf::sim::scenario::ScenarioId;
use ahpf::sim::sensors::SensorConfig;
use ahpf::sim::trace::Sample;

const DURATION_S: f64 = 600.0;
const HOLD_S: f64 = 10.0;
const FIRST: Window = Window::new(10.0, 110.0);
const LAST: Window = Window::new(500.0, 600.0);

/// The metrics' windowed errors of one window (S1: no contact errors), accumulated on the
/// fly: (tip RMS mm, internal-force RMS N, heading RMS mrad).
fn window_rms(w: &Windowed) -> (f64, f64, f64) {
    let e = w.errors();
    let got = |v: Option<f64>| v.expect("samples in the window");
    (
        got(e.tip_rms_mm),
        got(e.internal_force_rms_n),
        got(e.heading_rms_mrad),
    )
}

fn outside<const N: usize>(v: &[f64], b: &Bounds<f64, N>) -> Option<usize> {
    v.iter()
        .zip(b.lo.iter().zip(b.hi.iter()))
        .position(|(x, (l, h))| !(l <= x && x <= h))
}

fn check_bounds(s: &Sample, b: &ParamBounds<f64>) -> Result<(), String> {
    let parts: [(&str, Option<usize>); 6] = [
        ("theta_k", outside(&s.theta_k, &b.theta_k)),
        ("theta_d[0]", outside(&s.theta_d[..9], &b.theta_d[0])),
        ("theta_d[1]", outside(&s.theta_d[9..], &b.theta_d[1])),
        ("theta_jod", outside(&s.theta_jod, &b.theta_jod)),
        ("theta_ft", outside(&s.theta_ft, &b.theta_ft)),
        ("theta_fi", outside(&s.theta_fi, &b.theta_fi)),
    ];
    for (name, bad) in parts {
        if let Some(i) = bad {
            return Err(format!("t = {}: {name}[{i}] left its bounds", s.t_s));
        }
    }
    let (lo, hi) = b.mass_kg;
    if !(lo <= s.mass_rls_kg && s.mass_rls_kg <= hi) {
        return Err(format!("t = {}: identified mass {}", s.t_s, s.mass_rls_kg));
    }
    Ok(())
}

/// Per estimate group, the largest relative change between two samples.
fn drift(a: &Sample, b: &Sample) -> Vec<(&'static str, f64)> {
    let rel = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(x, y)| (y - x).abs() / x.abs().max(1e-3))
            .fold(0.0, f64::max)
    };
    vec![
        ("theta_k", rel(&a.theta_k, &b.theta_k)),
        ("theta_d", rel(&a.theta_d, &b.theta_d)),
        ("theta_jod", rel(&a.theta_jod, &b.theta_jod)),
        ("theta_ft", rel(&a.theta_ft, &b.theta_ft)),
        ("theta_fi", rel(&a.theta_fi, &b.theta_fi)),
    ]
}

/// How many estimates sit on a bound of their box.
fn on_bounds(s: &Sample, b: &ParamBounds<f64>) -> usize {
    fn count<const N: usize>(v: &[f64], b: &Bounds<f64, N>) -> usize {
        v.iter()
            .zip(b.lo.iter().zip(b.hi.iter()))
            .filter(|(x, (l, h))| l < h && (*x == *l || *x == *h))
            .count()
    }
    count(&s.theta_k, &b.theta_k)
        + count(&s.theta_d[..9], &b.theta_d[0])
        + count(&s.theta_d[9..], &b.theta_d[1])
        + count(&s.theta_jod, &b.theta_jod)
        + count(&s.theta_ft, &b.theta_ft)
        + count(&s.theta_fi, &b.theta_fi)
}

/// The soak's measurements.
struct Soak {
    first: (f64, f64, f64),
    last: (f64, f64, f64),
    /// Largest relative change per estimate group over [0, 300] s and over [300, 600] s.
    drift_first_half: Vec<(&'static str, f64)>,
    drift_second_half: Vec<(&'static str, f64)>,
    /// Projection-bound time after 1 s, s.
    at_bound_s: f64,
}

#[test]
fn soak_600_s_of_noisy_s1_keeps_estimates_bounded_and_tracking_within_2x_the_first_window() {
    let r = soak(Preset::Paper);
    let ((tip0, int0, _), (tip1, int1, _)) = (r.first, r.last);
    assert!(
        tip1 <= 2.0 * tip0,
        "tip RMS {tip1} mm over [{}, {}] s vs {tip0} over [{}, {}] s",
        LAST.from_s,
        LAST.to_s,
        FIRST.from_s,
        FIRST.to_s
    );
    assert!(
        int1 <= 2.0 * int0,
        "internal-force RMS {int1} N over [{}, {}] s vs {int0} over [{}, {}] s",
        LAST.from_s,
        LAST.to_s,
        FIRST.from_s,
        FIRST.to_s
    );
}

/// The `full-wrench` law converges and then rests: every estimate group changes at most half as
/// much over the last 300 s as over the first 300 s, no estimate touches a projection bound
/// after 1 s, and the tracking and squeeze figures stay flat (within 1.5× of the first window,
/// or below 0.01 mm / 0.02 N of noise floor).
///
/// Measured: the second halves are 0.04–0.09 of the first (`θ̂_k` 0.0038 after 0.042, `θ̂_d`
/// 0.0059 after 0.149, `θ̂_fi` 0.0014 after 0.038). Without `σ_d`, `θ̂_fi` creeps at an almost
/// constant rate (0.0576 then 0.0621).
#[test]
fn soak_600_s_full_wrench_drift_does_not_grow() {
    full_wrench_soak_checks(soak(Preset::FullWrench), "with the README's noise");
}

/// The same law and checks with every sensor exact. It pins the regression that `σ_d`
/// ([`Gains::sigma_d`](ahpf::core::Gains)) fixed: noise-free, without it, the coupling
/// estimates of `θ̂_d` wandered where the projected `s` does not restore them (from the true
/// values too), arm 2's `l₂X₃` sat at its lower bound for 228 s (244 s for any estimate) and
/// `θ̂_fi`'s drift grew (0.046 over [0, 300] s, 0.068 over [300, 600] s); with the noise it
/// was 192 s (README, "Reliability").
#[test]
fn soak_600_s_full_wrench_without_noise_drift_does_not_grow() {
    full_wrench_soak_checks(
        soak_with(Preset::FullWrench, SensorConfig::default()),
        "noise-free",
    );
}

fn full_wrench_soak_checks(r: Soak, what: &str) {
    for ((name, a), (_, b)) in r.drift_first_half.iter().zip(&r.drift_second_half) {
        println!(
            "full-wrench soak, {what}: {name} changed {a} over [0, 300] s, {b} over [300, 600] s"
        );
        assert!(
            *b <= 0.5 * a,
            "{name}: changed {b} over [300, 600] s vs {a} over [0, 300] s"
        );
    }
    println!(
        "full-wrench soak, {what}: {} s at a bound after 1 s",
        r.at_bound_s
    );
    assert_eq!(
        r.at_bound_s, 0.0,
        "{what}: an estimate sat at a projection bound"
    );
    let ((tip0, int0, _), (tip1, int1, _)) = (r.first, r.last);
    assert!(tip1 <= (1.5 * tip0).max(0.01), "tip {tip1} vs {tip0} mm");
    assert!(int1 <= (1.5 * int0).max(0.02), "squeeze {int1} vs {int0} N");
}

fn soak(gains: Preset) -> Soak {
    soak_with(gains, SensorConfig::readme_noise(1))
}

fn soak_with(gains: Preset, sensors: SensorConfig) -> Soak {
    let mut o = RunOptions::new(ScenarioId::S1, Scheme::Ahpf)
        .and_then(|o| o.with_gains(gains))
        .expect("options");
    o.scenario.duration_s = DURATION_S;
    o.scenario.hold_heading_after_s = Some(HOLD_S);
    o.sensors = sensors;
    let bounds = *o.config.bounds();
    let tau_max = o.config.limits().tau_max;
    let mut sim = Simulation::new(o).expect("simulation");
    // 600 s of samples would be ~10⁶ trace rows: the soak keeps its own window statistics.
    sim.set_recording(false);
    let steps = sim.total_steps();
    assert_eq!(steps, 600_000);
    let (mut first, mut last) = (Windowed::new(FIRST, false), Windowed::new(LAST, false));
    let (mut at_first_end, mut at_end) = (None, None);
    let (mut at_0, mut at_half) = (None, None);
    let mut bound_at_1s = None;
    let mut peak_tau = 0.0f64;
    let start = Instant::now();
    for _ in 0..steps {
        let s = match sim.step().expect("plant") {
            Ok(s) => s,
            Err(e) => panic!("controller fault at t = {} s: {e:?}", sim.time_s()),
        };
        for (j, (t, l)) in s.tau.iter().zip(tau_max.iter()).enumerate() {
            assert!(
                t.is_finite() && t.abs() <= *l,
                "t = {}: τ[{j}] = {t}",
                s.t_s
            );
            peak_tau = peak_tau.max(t.abs());
        }
        check_bounds(&s, &bounds).unwrap_or_else(|e| panic!("{e}"));
        let t = s.t_s;
        if at_0.is_none() {
            at_0 = Some(s);
        }
        if t <= 300.0 {
            at_half = Some(s);
        }
        if t <= 1.0 {
            bound_at_1s = Some(sim.controller_state().bound_times_s().any);
        }
        first.add(&s);
        if FIRST.contains(t) {
            at_first_end = Some(s);
        }
        last.add(&s);
        at_end = Some(s);
    }
    let wall = start.elapsed().as_secs_f64();
    let at_bound_s =
        sim.controller_state().bound_times_s().any - bound_at_1s.expect("first second");
    let (s0, s300) = (at_0.expect("start"), at_half.expect("half"));
    let (a, b) = (
        at_first_end.expect("first window"),
        at_end.expect("last sample"),
    );
    let (tip0, int0, head0) = window_rms(&first);
    let (tip1, int1, head1) = window_rms(&last);
    let drift_map: serde_json::Map<String, serde_json::Value> = drift(&a, &b)
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.into()))
        .collect();
    let pinned = [on_bounds(&a, &bounds), on_bounds(&b, &bounds)];
    println!(
        "{}",
        serde_json::json!({
            "scenario": "S1", "controller": "ahpf", "duration_s": DURATION_S,
            "first_window_s": [FIRST.from_s, FIRST.to_s], "last_window_s": [LAST.from_s, LAST.to_s],
            "tip_rms_mm": [tip0, tip1], "internal_force_rms_n": [int0, int1],
            "heading_rms_mrad": [head0, head1], "peak_torque_nm": peak_tau,
            "max_relative_estimate_change_110_to_600_s": drift_map,
            "estimates_on_a_bound_at_110_and_600_s": pinned,
            "mass_rls_kg": [a.mass_rls_kg, b.mass_rls_kg], "wall_s": wall,
            "preset": gains.name(), "at_bound_after_1s_s": at_bound_s,
            "at_bound_per_estimate_s": format!("{:?}", sim.controller_state().bound_times_s()),
        })
    );
    Soak {
        first: (tip0, int0, head0),
        last: (tip1, int1, head1),
        drift_first_half: drift(&s0, &s300),
        drift_second_half: drift(&s300, &b),
        at_bound_s,
    }
}
