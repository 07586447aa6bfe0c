//! Faults in closed loop: sensor noise, a constant F/T bias, vision dropouts and
//! latency, contact loss and re-contact, and the raw-step start, each against the simulator's
//! ground truth. Every run prints its metrics JSON line (`ahpf-sim --json`'s keys); see them
//! with `cargo test --release --test faults -- --nocapture`.
//!
//! The bars compare each faulty run with the same scenario run fault-free (the "nominal"
//! run, exact sensors unless said); where a fault has an error floor of its own that no
//! controller can beat (a bias, a delay) the test states it and asserts it with a margin.

use std::sync::OnceLock;

use ahpf::core::config::ParamBounds;
use ahpf::core::error::StepError;
use ahpf::sim::metrics::{Rms, Window, Windowed, WindowedErrors};
use ahpf::sim::runner::{Preset, Retraction, RunOptions, RunResult, Scheme, Simulation};
use ahpf::sim::scenario::{OffsetStart, ScenarioId};
use ahpf::sim::sensors::SensorConfig;
use ahpf::sim::trace::Trace;

// ---------------------------------------------------------------- runs

/// The noise of the issue: vision 0.1 mm / 1 mrad on poses and 0.5 mm/s (0.5 mrad/s) on
/// twists, wrist F/T 0.5 N / 0.05 N·m, all white; encoders exact.
fn noisy(seed: u64) -> SensorConfig {
    SensorConfig::readme_noise(seed)
}

/// The paper's law: these fault figures are pinned for it (the default law is checked in
/// `tests/scenarios.rs`, `tests/robustness.rs`, `tests/soak.rs`).
fn options(id: ScenarioId, c: Scheme) -> RunOptions {
    RunOptions::new(id, c)
        .and_then(|o| o.with_gains(Preset::Paper))
        .expect("options")
}

fn run(opts: RunOptions) -> RunResult {
    Simulation::new(opts)
        .expect("simulation")
        .run(None)
        .expect("run")
}

/// Runs every option set on its own thread (the runs are independent and deterministic).
fn run_all(all: Vec<(String, RunOptions)>) -> Vec<(String, RunResult)> {
    std::thread::scope(|s| {
        let handles: Vec<_> = all
            .into_iter()
            .map(|(label, o)| s.spawn(move || (label, run(o))))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("run thread"))
            .collect()
    })
}

/// Prints a run's metrics JSON line, labelled.
fn report(label: &str, r: &RunResult) {
    println!(
        "{label}: {}",
        serde_json::to_string(&r.metrics).expect("metrics json")
    );
    if let Some((t, e)) = r.fault {
        println!("{label}: fault at t = {t:.3} s: {e:?} ({e})");
    }
}

/// The fault-free AHPF runs of S1–S3, exact sensors and with the noise above (seed 1).
struct Nominal {
    exact: Vec<RunResult>,
    noisy: Vec<RunResult>,
}

fn nominal() -> &'static Nominal {
    static N: OnceLock<Nominal> = OnceLock::new();
    N.get_or_init(|| {
        let mut all = Vec::new();
        for id in ScenarioId::ALL {
            all.push((format!("{} exact", id.name()), options(id, Scheme::Ahpf)));
            let mut o = options(id, Scheme::Ahpf);
            o.sensors = noisy(1);
            all.push((format!("{} noisy", id.name()), o));
        }
        let mut out = run_all(all).into_iter();
        let (mut exact, mut noisy) = (Vec::new(), Vec::new());
        for id in ScenarioId::ALL {
            let (le, e) = out.next().expect("exact run");
            let (ln, n) = out.next().expect("noisy run");
            report(&format!("nominal {le}"), &e);
            report(&format!("nominal {ln}"), &n);
            assert!(e.fault.is_none() && e.extra.all_finite, "{id:?} exact");
            exact.push(e);
            noisy.push(n);
        }
        Nominal { exact, noisy }
    })
}

fn index(id: ScenarioId) -> usize {
    match id {
        ScenarioId::S1 => 0,
        ScenarioId::S2 => 1,
        ScenarioId::S3 => 2,
    }
}

fn m(v: Option<f64>, what: &str) -> f64 {
    v.unwrap_or_else(|| panic!("metric {what} missing"))
}

// ---------------------------------------------------------------- trace checks

/// Every sample's estimates inside the configuration's projection boxes and the identified
/// mass inside its bounds; `Err` names the first violation.
fn estimates_within_bounds(tr: &Trace, b: &ParamBounds<f64>) -> Result<(), String> {
    fn inside<const N: usize>(v: &[f64], bd: &ahpf::core::config::Bounds<f64, N>) -> Option<usize> {
        v.iter()
            .zip(bd.lo.iter().zip(bd.hi.iter()))
            .position(|(x, (l, h))| !(l <= x && x <= h))
    }
    for k in 0..tr.len() {
        let t = tr.t_s[k];
        let th_d = &tr.theta_d[k];
        let parts: [(&str, Option<usize>); 6] = [
            ("theta_k", inside(&tr.theta_k[k], &b.theta_k)),
            ("theta_d[0]", inside(&th_d[..9], &b.theta_d[0])),
            ("theta_d[1]", inside(&th_d[9..], &b.theta_d[1])),
            ("theta_jod", inside(&tr.theta_jod[k], &b.theta_jod)),
            ("theta_ft", inside(&tr.theta_ft[k], &b.theta_ft)),
            ("theta_fi", inside(&tr.theta_fi[k], &b.theta_fi)),
        ];
        for (name, bad) in parts {
            if let Some(i) = bad {
                return Err(format!("t = {t}: {name}[{i}] left its bounds"));
            }
        }
        let (lo, hi) = b.mass_kg;
        let mass = tr.mass_rls_kg[k];
        if !(lo <= mass && mass <= hi) {
            return Err(format!(
                "t = {t}: identified mass {mass} outside [{lo}, {hi}]"
            ));
        }
    }
    Ok(())
}

/// Every commanded torque finite and within the limit.
fn torques_finite_and_limited(tr: &Trace, tau_max: f64) -> Result<(), String> {
    for (k, tau) in tr.tau.iter().enumerate() {
        if let Some(j) = tau
            .iter()
            .position(|x| !(x.is_finite() && x.abs() <= tau_max))
        {
            return Err(format!("t = {}: τ[{j}] = {}", tr.t_s[k], tau[j]));
        }
    }
    Ok(())
}

/// RMS of `f(k)` over the samples with `t ∈ [t0, t1]` (for errors the metrics do not
/// define; theirs come from [`windowed`]).
fn window_rms(tr: &Trace, t0: f64, t1: f64, f: impl Fn(usize) -> f64) -> f64 {
    let w = Window::new(t0, t1);
    let mut r = Rms::new();
    for (k, t) in tr.t_s.iter().enumerate() {
        if w.contains(*t) {
            r.add(f(k));
        }
    }
    r.get()
        .unwrap_or_else(|| panic!("empty window [{t0}, {t1}]"))
}

/// The metrics' windowed errors of a run over `t ∈ [t0, t1]`.
fn windowed(tr: &Trace, id: ScenarioId, t0: f64, t1: f64) -> WindowedErrors {
    Windowed::of(tr, Window::new(t0, t1), id.has_contact())
}

/// Largest `|f(k)|` over the samples with `t ∈ [t0, t1]`.
fn window_max(tr: &Trace, t0: f64, t1: f64, f: impl Fn(usize) -> f64) -> f64 {
    let w = Window::new(t0, t1);
    tr.t_s
        .iter()
        .enumerate()
        .filter(|(_, t)| w.contains(**t))
        .map(|(k, _)| f(k).abs())
        .fold(0.0, f64::max)
}

fn tip_err_mm(tr: &Trace, k: usize) -> f64 {
    let (x, xd) = (tr.x_t[k], tr.x_td[k]);
    ((xd[0] - x[0]).powi(2) + (xd[1] - x[1]).powi(2)).sqrt() * 1e3
}

fn contact_err(tr: &Trace, k: usize) -> f64 {
    tr.lambda_td[k] - tr.lambda_t_true[k]
}

fn internal_err(tr: &Trace, k: usize) -> f64 {
    tr.lambda_id[k] - tr.lambda_i_true[k]
}

/// The first time the true contact force is positive, s.
fn first_contact_s(tr: &Trace) -> f64 {
    let k = tr
        .lambda_t_true
        .iter()
        .position(|l| *l > 0.0)
        .expect("the tip never touched the surface");
    tr.t_s[k]
}

/// Seconds without true contact over `t ∈ [t0, t1]`.
fn time_out_of_contact(tr: &Trace, t0: f64, t1: f64) -> f64 {
    let dt = tr.t_s[1] - tr.t_s[0];
    tr.t_s
        .iter()
        .zip(&tr.lambda_t_true)
        .filter(|(t, l)| **t >= t0 && **t <= t1 && **l <= 0.0)
        .count() as f64
        * dt
}

/// No fault, every recorded value finite, the whole duration run.
fn assert_clean(label: &str, r: &RunResult) {
    assert!(r.fault.is_none(), "{label}: faulted: {:?}", r.fault);
    assert!(r.extra.all_finite, "{label}: non-finite value in the trace");
    assert_eq!(r.trace.len(), 10_000, "{label}: run cut short");
}

// ---------------------------------------------------------------- (1) noise

/// The noise floor of a force loop fed a measurement of standard deviation `sigma` (N): the
/// law feeds the measured force straight back into the torque (`Δλ_I`, `Δλ_t` in eq. 44), and
/// in the rigid closed chain torque in those directions is force at once, so about half of the
/// measurement noise reaches the true force. Measured: F/T noise alone (0.5 N) leaves
/// 0.14–0.23 N RMS on the squeeze of S1–S3, below `0.5/2`.
fn noise_floor(sigma: f64) -> f64 {
    sigma / 2.0
}

/// The noise of [`noisy`], S1–S3, AHPF: no non-finite value, no fault, every estimate inside
/// its projection box at every sample, every torque finite and limited, never out of
/// contact, and the tip, squeeze and contact-force RMS within 3× the noise-free run's —
/// where the noise-free error lies below the noise floor that the measurement noise alone
/// sets ([`noise_floor`] of the squeeze measurement, σ = 0.5 N, and of the contact estimate,
/// σ = 0.5·√2 N from two sensors), 3× that floor: the current core tracks the squeeze to
/// 0.016 N without noise in S1, and no feedback of a 0.5 N-noisy measurement gets within 3×
/// of that (the ratio is printed).
#[test]
fn sensor_noise_keeps_every_scenario_finite_bounded_and_within_3x_the_noise_free_errors() {
    let n = nominal();
    let ft = noisy(1).ft_force_noise_n;
    for id in ScenarioId::ALL {
        let (e, r) = (&n.exact[index(id)], &n.noisy[index(id)]);
        let label = format!("{} noisy", id.name());
        assert_clean(&label, r);
        let cfg = options(id, Scheme::Ahpf).config;
        estimates_within_bounds(&r.trace, cfg.bounds()).unwrap_or_else(|e| panic!("{label}: {e}"));
        torques_finite_and_limited(&r.trace, cfg.limits().tau_max.amax())
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        let (a, b) = (&r.metrics, &e.metrics);
        let mut bars = vec![
            ("tip RMS mm", a.tip_rms_mm, b.tip_rms_mm, 0.0),
            (
                "internal RMS N",
                a.internal_force_rms_n,
                b.internal_force_rms_n,
                noise_floor(ft),
            ),
        ];
        if id.has_contact() {
            bars.push((
                "contact RMS N",
                a.contact_force_rms_n,
                b.contact_force_rms_n,
                noise_floor(ft * 2f64.sqrt()),
            ));
            assert_eq!(m(a.time_out_of_contact_s, "out"), 0.0, "{label}");
        }
        for (what, noisy, exact, floor) in bars {
            let (v, v0) = (m(noisy, what), m(exact, what));
            let bar = 3.0 * v0.max(floor);
            println!(
                "{label}: {what} {v:.4} vs noise-free {v0:.4} (×{:.2}), floor {floor:.3}, \
                 bar {bar:.4}",
                v / v0
            );
            assert!(v <= bar, "{label}: {what} {v} > 3 × max({v0}, {floor})");
        }
    }
}

// ---------------------------------------------------------------- (2) F/T bias

/// The S2 surface normal (out of the environment) and a tangent, and gravity.
const S2_NORMAL: [f64; 2] = [-0.447_213_595_499_958, -0.894_427_190_999_916];
const GRAVITY: [f64; 2] = [0.0, -9.81];

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The contact-estimate error a constant wrist-force bias `b` leaves on a flat surface of
/// normal `n`, once the identification has converged (N).
///
/// The bias enters eq. 15 directly, `−n·b`, and through the identified mass: in contact the
/// wrist-wrench RLS can only use the tangential and moment equations (the penalty force has
/// a known direction but an unknown size), and there a tangential bias is indistinguishable
/// from weight, `Δm̂ = −(t·b)/(t·g⃗)`; eq. 15 turns it into `−Δm̂ (n·g⃗)`. A bias along the
/// vertical cancels exactly (`b ∥ g⃗`: the RLS books it as mass and eq. 15 subtracts it again);
/// a horizontal one does not, and `1/(t·g⃗)` amplifies it on a gently sloped surface.
fn bias_floor_flat(n: [f64; 2], b: [f64; 2]) -> f64 {
    let t = [n[1], -n[0]];
    let dm = -dot(t, b) / dot(t, GRAVITY);
    (-dot(n, b) - dm * dot(n, GRAVITY)).abs()
}

/// A 2 N constant bias on arm 1's wrist F/T sensor (a mis-tared or drifted sensor: the
/// other one is fine), along world x (the grasp line, i.e. the squeeze direction) and along
/// world y (gravity), S1–S3, exact sensors otherwise.
///
/// Physics of what it costs (see [`bias_floor_flat`]): the measured squeeze `λ_I = 𝓕F_e`
/// carries `u·b/√2` (u the grasp line), so the squeeze loop holds the true squeeze off by up
/// to `|b|/√2 = 1.41 N` for the x bias (0.2 N for y, u being nearly horizontal). The contact
/// estimate is off by `|−n·b − Δm̂(n·g⃗)|`: 0 for the y bias, 4.47 N for the x bias on S2's
/// slope; on S3's disc the normal turns near the vertical, `t·g⃗ → 0` and the identified mass
/// runs far (80 % in the run) — a constant bias is outside the RLS model, and this bar states
/// what that model gives. The loop tracks its (biased) estimate, so the true contact force
/// carries the same error. Asserted: no fault, finite, estimates inside their bounds, no
/// torque saturation, in contact throughout after the first contact, the tip within 3× its
/// nominal error (+0.1 mm), the squeeze within `|b|/√2 + 3×nominal + 0.1 N`, the contact
/// force within `1.25 × floor + 0.5 N` on S2 and within `4|b| = 8 N` on S3.
#[test]
fn a_2_n_wrist_force_bias_degrades_the_forces_by_what_the_estimators_cannot_see_and_nothing_else() {
    let n = nominal();
    let biases = [("x", [2.0, 0.0]), ("y", [0.0, 2.0])];
    let mut all = Vec::new();
    for id in ScenarioId::ALL {
        for (axis, b) in biases {
            let mut o = options(id, Scheme::Ahpf);
            o.sensors.ft_bias = [[b[0], b[1], 0.0], [0.0; 3]];
            all.push((format!("{} bias 2 N {axis} on wrist 1", id.name()), o));
        }
    }
    let runs = run_all(all);
    for (k, (label, r)) in runs.iter().enumerate() {
        let id = ScenarioId::ALL[k / 2];
        let b = biases[k % 2].1;
        report(label, r);
        assert_clean(label, r);
        let cfg = options(id, Scheme::Ahpf).config;
        let tau_max = cfg.limits().tau_max.amax();
        estimates_within_bounds(&r.trace, cfg.bounds()).unwrap_or_else(|e| panic!("{label}: {e}"));
        torques_finite_and_limited(&r.trace, tau_max).unwrap_or_else(|e| panic!("{label}: {e}"));
        let saturated = r
            .trace
            .tau
            .iter()
            .filter(|t| t.iter().any(|x| x.abs() >= tau_max))
            .count();
        assert_eq!(saturated, 0, "{label}: {saturated} saturated samples");
        let (a, e) = (&r.metrics, &n.exact[index(id)].metrics);
        let bn = (b[0] * b[0] + b[1] * b[1]).sqrt();
        let tip = m(a.tip_rms_mm, "tip");
        let tip_bar = 3.0 * m(e.tip_rms_mm, "tip") + 0.1;
        let int = m(a.internal_force_rms_n, "internal");
        let int_bar = bn / 2f64.sqrt() + 3.0 * m(e.internal_force_rms_n, "internal") + 0.1;
        println!(
            "{label}: tip {tip:.4} mm (bar {tip_bar:.4}), squeeze {int:.4} N (bar {int_bar:.4})"
        );
        assert!(tip <= tip_bar, "{label}: tip RMS {tip} > {tip_bar}");
        assert!(int <= int_bar, "{label}: squeeze RMS {int} > {int_bar}");
        if id.has_contact() {
            let first = first_contact_s(&r.trace);
            let out = time_out_of_contact(&r.trace, first, 10.0);
            assert_eq!(out, 0.0, "{label}: {out} s out of contact after {first} s");
            let cf = m(a.contact_force_rms_n, "contact");
            let ce = m(a.contact_estimate_rms_n, "estimate");
            let bar = match id {
                ScenarioId::S2 => 1.25 * bias_floor_flat(S2_NORMAL, b) + 0.5,
                _ => 4.0 * bn,
            };
            println!(
                "{label}: contact {cf:.4} N, estimate error {ce:.4} N, predicted floor {}, \
                 bar {bar:.3}; identified mass off by {:.1} %",
                if id == ScenarioId::S2 {
                    format!("{:.3} N", bias_floor_flat(S2_NORMAL, b))
                } else {
                    "—".into()
                },
                m(a.mass_rls_error_pct, "mass")
            );
            assert!(cf <= bar, "{label}: contact RMS {cf} > {bar}");
        }
    }
}

/// Anti-windup must not lock the loop in saturation. Reproduced with the bias above (2 N along
/// x on wrist 1, S2) and the tuned gains with the contact-force integral weight of eq. 44 at
/// `γ_t = 150` (the tuned preset's value before `γ_t` was split from `γ`; any valid gain set
/// whose integral term alone can saturate a joint does the same): the bias makes the
/// estimator see contact 8 mm before the surface, `Δλ_Ft` grows to 2.58 N·s during the
/// approach, at impact the torque saturates, and the conditional integration — both
/// integrals frozen whenever any joint saturates, even when integrating would unwind them —
/// keeps `Δλ_Ft` at 2.5763 N·s and the torque on its limit for 7.6 s (7625 saturated
/// samples) with up to 172 N of true contact force for a 15 N set point. Asserted: after
/// 1 s, at most 0.1 s of saturated samples and the true contact force below `2 λ_td`.
#[test]
fn a_saturating_transient_does_not_lock_the_loop_in_saturation() {
    use ahpf::core::Scheme;
    use ahpf::core::config::{ConfigBuilder, Gains};
    let mut o = options(ScenarioId::S2, Scheme::Ahpf);
    o.config = ConfigBuilder::paper(Scheme::Ahpf)
        .gains(Gains {
            gamma_t: 150.0,
            ..Gains::tuned()
        })
        .build()
        .expect("config");
    o.sensors.ft_bias = [[2.0, 0.0, 0.0], [0.0; 3]];
    let tau_max = o.config.limits().tau_max.amax();
    let r = run(o);
    let label = "S2 bias 2 N x on wrist 1, gamma_t = 150";
    report(label, &r);
    let tr = &r.trace;
    let dt = tr.t_s[1] - tr.t_s[0];
    let saturated = (0..tr.len())
        .filter(|&k| tr.t_s[k] >= 1.0 && tr.tau[k].iter().any(|x| x.abs() >= tau_max))
        .count() as f64
        * dt;
    let peak = window_max(tr, 1.0, 10.0, |k| tr.lambda_t_true[k]);
    println!("{label}: {saturated:.3} s saturated after 1 s, contact force peak {peak:.1} N");
    assert!(saturated <= 0.1, "{label}: {saturated} s in saturation");
    assert!(
        peak <= 2.0 * tr.lambda_td[0],
        "{label}: contact force {peak} N"
    );
}

// ---------------------------------------------------------------- (3) vision dropout

/// 50 ms without a vision frame mid-run in S2 (`[5.00, 5.05)` s, the last frame held by the
/// sensor, bitwise repeated, so the controller's filter predicts with the held twist), with the
/// noise of (1). The loop survives and stays in contact; the errors during the dropout and the
/// 0.45 s after it stay within 2× the noisy nominal run's largest over the same window (+0.1
/// mm, +0.5 N), and over `[5.5, 10]` s they are back within 1.5× the nominal's RMS there.
#[test]
fn a_50_ms_vision_dropout_in_s2_keeps_contact_and_the_errors_recover() {
    let nom = &nominal().noisy[index(ScenarioId::S2)];
    let mut o = options(ScenarioId::S2, Scheme::Ahpf);
    o.sensors = SensorConfig {
        vision_dropouts: vec![(5.0, 5.05)],
        ..noisy(1)
    };
    let cfg = o.config;
    let r = run(o);
    let label = "S2 vision dropout [5.00, 5.05) s, noisy";
    report(label, &r);
    assert_clean(label, &r);
    estimates_within_bounds(&r.trace, cfg.bounds()).unwrap_or_else(|e| panic!("{label}: {e}"));
    torques_finite_and_limited(&r.trace, cfg.limits().tau_max.amax())
        .unwrap_or_else(|e| panic!("{label}: {e}"));
    let (tr, nt) = (&r.trace, &nom.trace);
    let first = first_contact_s(tr);
    assert_eq!(
        time_out_of_contact(tr, first, 10.0),
        0.0,
        "{label}: lost contact"
    );
    type Err = fn(&Trace, usize) -> f64;
    type Rms = fn(&WindowedErrors) -> Option<f64>;
    let errs: [(&str, Err, Rms, f64); 3] = [
        ("tip mm", tip_err_mm, |w| w.tip_rms_mm, 0.1),
        ("contact N", contact_err, |w| w.contact_force_rms_n, 0.5),
        ("internal N", internal_err, |w| w.internal_force_rms_n, 0.5),
    ];
    let (w, w_nom) = (
        windowed(tr, ScenarioId::S2, 5.5, 10.0),
        windowed(nt, ScenarioId::S2, 5.5, 10.0),
    );
    for (what, f, rms, slack) in errs {
        let during = window_max(tr, 5.0, 5.5, |k| f(tr, k));
        let during_nom = window_max(nt, 5.0, 5.5, |k| f(nt, k));
        let after = rms(&w).expect("samples after the dropout");
        let after_nom = rms(&w_nom).expect("nominal samples");
        println!(
            "{label}: {what}: max over [5, 5.5] {during:.4} (nominal {during_nom:.4}), \
             RMS over [5.5, 10] {after:.4} (nominal {after_nom:.4})"
        );
        assert!(
            during <= 2.0 * during_nom + slack,
            "{label}: {what} max {during} during the dropout vs nominal {during_nom}"
        );
        assert!(
            after <= 1.5 * after_nom,
            "{label}: {what} RMS {after} after the dropout vs nominal {after_nom}"
        );
    }
}

// ---------------------------------------------------------------- (4) vision latency

/// Vision frames 2 control periods (2 ms) late, S1–S3, exact sensors otherwise. The
/// controller does not know the delay, so it tracks where the tip was 2 ms ago: the true tip
/// leads the reference by `|ẋ_td|·2 ms` (0.50 mm on S1's 0.25 m/s circle), a floor no
/// delay-unaware law can beat. Asserted: no fault, finite, bounded, in contact; the tip error
/// against the reference 2 ms ahead (the lag removed) within 3× the nominal tip RMS, the raw
/// tip RMS within 3× nominal + the floor's RMS, and the internal and contact force RMS
/// within 3× nominal.
#[test]
fn a_2_period_vision_latency_costs_only_the_lag_of_the_tip() {
    const LAG: usize = 2;
    let n = nominal();
    let mut all = Vec::new();
    for id in ScenarioId::ALL {
        let mut o = options(id, Scheme::Ahpf);
        o.sensors.vision_latency_steps = LAG;
        all.push((format!("{} vision latency {LAG} periods", id.name()), o));
    }
    for (k, (label, r)) in run_all(all).iter().enumerate() {
        let id = ScenarioId::ALL[k];
        report(label, r);
        assert_clean(label, r);
        let cfg = options(id, Scheme::Ahpf).config;
        estimates_within_bounds(&r.trace, cfg.bounds()).unwrap_or_else(|e| panic!("{label}: {e}"));
        torques_finite_and_limited(&r.trace, cfg.limits().tau_max.amax())
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        let tr = &r.trace;
        let dt = tr.t_s[1] - tr.t_s[0];
        let (a, e) = (&r.metrics, &n.exact[index(id)].metrics);
        let nominal_tip = m(e.tip_rms_mm, "tip");
        let ahead = window_rms(tr, 5.0, 10.0, |k| {
            let j = (k + LAG).min(tr.len() - 1);
            let (x, xd) = (tr.x_t[k], tr.x_td[j]);
            ((xd[0] - x[0]).powi(2) + (xd[1] - x[1]).powi(2)).sqrt() * 1e3
        });
        let floor = window_rms(tr, 5.0, 10.0, |k| {
            tr.xd_td[k][0].hypot(tr.xd_td[k][1]) * LAG as f64 * dt * 1e3
        });
        let tip = m(a.tip_rms_mm, "tip");
        println!(
            "{label}: tip RMS {tip:.4} mm = lag floor {floor:.4} + rest; against the reference \
             {LAG} periods ahead {ahead:.4} (nominal {nominal_tip:.4})"
        );
        assert!(ahead <= 3.0 * nominal_tip, "{label}: lag-free tip {ahead}");
        assert!(tip <= 3.0 * nominal_tip + floor, "{label}: tip {tip}");
        let mut bars = vec![(
            "internal RMS",
            a.internal_force_rms_n,
            e.internal_force_rms_n,
        )];
        if id.has_contact() {
            bars.push(("contact RMS", a.contact_force_rms_n, e.contact_force_rms_n));
            assert_eq!(m(a.time_out_of_contact_s, "out"), 0.0, "{label}");
        }
        for (what, v, v0) in bars {
            let (v, v0) = (m(v, what), m(v0, what));
            println!("{label}: {what} {v:.4} vs nominal {v0:.4} (×{:.2})", v / v0);
            assert!(v <= 3.0 * v0, "{label}: {what} {v} > 3 × {v0}");
        }
    }
}

// ---------------------------------------------------------------- (5) contact loss

const RETRACTION_LABEL: &str = "S2 retraction 5 mm [5.0, 5.5) s";

/// S2 with its surface retracted 5 mm along the normal for `[5.0, 5.5)` s, then snapped
/// back; the controller is not told. Run once, shared by the two tests below.
fn retraction_run() -> &'static (RunResult, ahpf::core::Config<f64>) {
    static R: OnceLock<(RunResult, ahpf::core::Config<f64>)> = OnceLock::new();
    R.get_or_init(|| {
        let mut o = options(ScenarioId::S2, Scheme::Ahpf);
        o.retraction = Some(Retraction {
            t0_s: 5.0,
            t1_s: 5.5,
            distance_m: 0.005,
        });
        let cfg = o.config;
        let r = run(o);
        report(RETRACTION_LABEL, &r);
        (r, cfg)
    })
}

/// Contact loss and re-contact: the loop survives (no fault, finite, bounded estimates and
/// torques); the contact estimator shows the loss — over the samples without true contact in
/// `[5, 6.5]` s at least 90 % have `λ̂_t` below the contact threshold, `λ̂_t` falls below it
/// within 20 ms of the retraction and goes negative (the sign of eq. 15 kept: the tip is
/// pulling away); and after the surface returns into the tip (a 5 mm step of penetration,
/// ≈150 N peak with the plant's 30 kN/m) the contact force is back within 1 N of `λ_td` for
/// `t > 6.5` s (1 s after the return), never losing contact after 6 s.
#[test]
fn contact_loss_shows_in_the_contact_estimate_and_the_force_recovers_within_1_s_of_recontact() {
    let (r, cfg) = retraction_run();
    let label = RETRACTION_LABEL;
    let threshold = cfg.limits().contact_threshold_n;
    assert_clean(label, r);
    estimates_within_bounds(&r.trace, cfg.bounds()).unwrap_or_else(|e| panic!("{label}: {e}"));
    torques_finite_and_limited(&r.trace, cfg.limits().tau_max.amax())
        .unwrap_or_else(|e| panic!("{label}: {e}"));
    let tr = &r.trace;
    let window: Vec<usize> = (0..tr.len())
        .filter(|&k| tr.t_s[k] >= 5.0 && tr.t_s[k] <= 6.5)
        .collect();
    let lost: Vec<usize> = window
        .iter()
        .copied()
        .filter(|&k| tr.lambda_t_true[k] <= 0.0)
        .collect();
    let below = lost
        .iter()
        .filter(|&&k| tr.lambda_t_hat[k] < threshold)
        .count();
    let min_hat = lost
        .iter()
        .map(|&k| tr.lambda_t_hat[k])
        .fold(f64::INFINITY, f64::min);
    let first_below = window
        .iter()
        .find(|&&k| tr.lambda_t_hat[k] < threshold)
        .map(|&k| tr.t_s[k])
        .expect("λ̂_t never fell below the threshold");
    println!(
        "{label}: {} ms without contact in [5, 6.5] s; λ̂_t < {threshold} N on {below} of them \
         (min {min_hat:.3} N); first below at {first_below:.3} s",
        lost.len()
    );
    assert!(
        !lost.is_empty(),
        "{label}: the retraction never lost contact"
    );
    assert!(
        below * 10 >= lost.len() * 9,
        "{label}: λ̂_t stayed above the threshold on {} of {} samples without contact",
        lost.len() - below,
        lost.len()
    );
    assert!(
        first_below <= 5.02,
        "{label}: λ̂_t below threshold only at {first_below}"
    );
    assert!(min_hat < 0.0, "{label}: λ̂_t never negative without contact");
    let peak = window_max(tr, 5.0, 6.5, |k| tr.lambda_t_true[k]);
    let late = window_max(tr, 6.5, 10.0, |k| contact_err(tr, k));
    let out_late = time_out_of_contact(tr, 6.0, 10.0);
    println!(
        "{label}: true contact force peak {peak:.1} N; max |λ_td − λ_t| over [6.5, 10] s \
         {late:.4} N; out of contact after 6 s: {out_late} s"
    );
    assert!(
        late < 1.0,
        "{label}: contact force off by {late} N after 6.5 s"
    );
    assert_eq!(out_late, 0.0, "{label}: out of contact after 6 s");
}

/// The contact-force integral must not wind up while contact is lost: `|Δλ_Ft|` over
/// `[5, 6.5]` s may exceed its largest in-contact value over `[4, 5]` s by at most what the
/// detection latency allows, `λ_td × 50 ms` (λ̂_t falls below the threshold ~7 ms after the
/// loss). It integrates the full `λ_td` instead for the whole retraction (0.94 → 6.1 N·s,
/// bounded only by the 20 N·s clamp): the controller's contact band, meant to keep the tip
/// pressing when the adaptation holds it on the surface path, is one-sided, so a tip 5 mm
/// *inside* the surface it knows (where it should feel 150 N but measures nothing) counts as
/// "near the surface".
#[test]
fn contact_loss_does_not_wind_up_the_contact_integral() {
    let (r, cfg) = retraction_run();
    let label = RETRACTION_LABEL;
    let clamp = cfg.limits().max_force_integral_ns;
    let tr = &r.trace;
    let before = window_max(tr, 4.0, 5.0, |k| tr.dl_ft[k]);
    let during = window_max(tr, 5.0, 6.5, |k| tr.dl_ft[k]);
    let allowed = before + tr.lambda_td[0] * 0.05;
    println!(
        "{label}: |Δλ_Ft| max {before:.4} N·s over [4, 5] s, {during:.4} over [5, 6.5] s \
         (allowed {allowed:.4}, clamp {clamp})"
    );
    assert!(
        during <= allowed,
        "{label}: contact integral wound up to {during} N·s (was {before} in contact)"
    );
}

// ---------------------------------------------------------------- (6) raw step

/// The paper's raw step start (the offsets applied at t = 0: 78 mm in S1, 30 mm in S2, S3),
/// every scenario × both controllers, pinned to what the paper law does: S1's 78 mm step
/// asks for a wrist wrench beyond the limit in the first period, so both controllers stop
/// at 1 ms with the typed `WrenchTooLarge(0)` (the runner applies no torque after it); S2 and
/// S3 run their 10 s to the end with every value finite. No torque ever commanded is
/// non-finite or beyond the limit.
#[test]
fn raw_step_start_faults_s1_at_1_ms_and_s2_s3_run_to_the_end() {
    let mut all = Vec::new();
    for id in ScenarioId::ALL {
        for c in [Scheme::Ahpf, Scheme::Chpf] {
            let mut o = options(id, c);
            o.scenario.offset_start = OffsetStart::Step;
            all.push((format!("{} {} raw step", id.name(), c.name()), o));
        }
    }
    for (label, r) in run_all(all) {
        report(&label, &r);
        let tau_max = options(ScenarioId::S1, Scheme::Ahpf)
            .config
            .limits()
            .tau_max
            .amax();
        torques_finite_and_limited(&r.trace, tau_max).unwrap_or_else(|e| panic!("{label}: {e}"));
        let s1 = label.starts_with("S1");
        match r.fault {
            None => {
                assert!(!s1, "{label}: the 78 mm step no longer faults");
                assert_clean(&label, &r);
            }
            Some((t, e)) => {
                assert!(s1, "{label}: faulted at {t} s with {e:?}");
                assert_eq!(e, StepError::WrenchTooLarge(0), "{label}");
                assert!(
                    (t - 1e-3).abs() < 1e-12,
                    "{label}: fault at {t} s, not 1 ms"
                );
                assert_eq!(
                    r.trace.len(),
                    1,
                    "{label}: the trace must stop at the fault"
                );
                println!("{label}: faulted out cleanly at {t:.3} s with {e:?}: {e}");
            }
        }
    }
}
