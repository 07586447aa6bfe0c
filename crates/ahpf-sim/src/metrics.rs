//! The metrics of `docs/system.md` (§5), computed from a [`Trace`] against the simulator's ground
//! truth, never against the controller's own estimates.
//!
//! Window `[5, 10]` s for the tracking and force errors; estimates at the last sample (10 s);
//! peak torque and chain violation over the whole run; time out of contact after the first
//! contact over the whole run.

use serde::{Deserialize, Serialize};

use crate::scenario::ScenarioId;
use crate::trace::Trace;

/// Start and end of the metric window, s.
pub const WINDOW_S: (f64, f64) = (5.0, 10.0);

/// One run's metrics. JSON keys exactly as `ahpf-sim run --json` prints them; `None` (null)
/// where a metric does not apply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// `S1`, `S2` or `S3`.
    pub scenario: String,
    /// `ahpf` or `chpf`.
    pub controller: String,
    /// Tip position error RMS, mm.
    pub tip_rms_mm: Option<f64>,
    /// Tip position error max, mm.
    pub tip_max_mm: Option<f64>,
    /// Tangential tip error RMS in contact scenarios, mm.
    pub tip_tan_rms_mm: Option<f64>,
    /// Normal tip error RMS in contact scenarios, mm.
    pub tip_norm_rms_mm: Option<f64>,
    /// Heading error RMS, mrad.
    pub heading_rms_mrad: Option<f64>,
    /// Internal force error RMS `λ_Id − λ_I,true`, N.
    pub internal_force_rms_n: Option<f64>,
    /// RMS norm of the uncontrolled internal wrench (two internal moments), mixed N / N·m.
    pub internal_other_rms: Option<f64>,
    /// Contact force error RMS `λ_td − λ_t,true`, N.
    pub contact_force_rms_n: Option<f64>,
    /// Contact estimator error RMS `λ̂_t − λ_t,true`, N.
    pub contact_estimate_rms_n: Option<f64>,
    /// Distance of the eq. 19 COM estimate from the true COM at the end, mm.
    pub com_error_mm: Option<f64>,
    /// Distance of the RLS COM from the true COM at the end, mm (AHPF).
    pub com_rls_error_mm: Option<f64>,
    /// RLS mass error at the end, % of the true mass (AHPF).
    pub mass_rls_error_pct: Option<f64>,
    /// Largest |τ| over the run, N·m.
    pub peak_torque_nm: Option<f64>,
    /// Largest closed-chain constraint violation over the run, mm.
    pub chain_violation_mm: Option<f64>,
    /// Time without contact after the first contact, s (contact scenarios).
    pub time_out_of_contact_s: Option<f64>,
    /// Time any adaptive or identified estimate sat at a projection bound after t = 1 s, s
    /// (`None` when nothing adapts). "Bounded" is then not true merely by construction.
    pub estimates_at_bound_s: Option<f64>,
    /// Wall-clock time of the run, s.
    pub wall_s: Option<f64>,
}

/// Extra results that the JSON line does not carry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExtraMetrics {
    /// Distance of the eq. 19 estimate from the centroid of the contact points at the end, mm.
    pub com_to_centroid_mm: f64,
    /// Whether every recorded value is finite.
    pub all_finite: bool,
}

fn rms(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn wrap(a: f64) -> f64 {
    let x = (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
    x - std::f64::consts::PI
}

/// Computes the metrics of a run. `scenario_mass_kg` is the true object mass.
pub fn compute(
    trace: &Trace,
    scenario: ScenarioId,
    controller: &str,
    adaptive: bool,
    true_mass_kg: f64,
    wall_s: Option<f64>,
) -> (Metrics, ExtraMetrics) {
    let idx: Vec<usize> = (0..trace.len())
        .filter(|&k| {
            trace
                .t_s
                .get(k)
                .is_some_and(|t| *t >= WINDOW_S.0 - 1e-9 && *t <= WINDOW_S.1 + 1e-9)
        })
        .collect();
    let contact = scenario.has_contact();
    let err = |k: usize| -> (f64, f64, f64, f64) {
        let (x, xd, n) = (trace.x_t[k], trace.x_td[k], trace.normal[k]);
        let e = [xd[0] - x[0], xd[1] - x[1]];
        let en = e[0] * n[0] + e[1] * n[1];
        let et = -e[0] * n[1] + e[1] * n[0];
        (
            (e[0] * e[0] + e[1] * e[1]).sqrt(),
            et,
            en,
            wrap(xd[2] - x[2]),
        )
    };
    let errs: Vec<(f64, f64, f64, f64)> = idx.iter().map(|&k| err(k)).collect();
    let tip_rms = rms(errs.iter().map(|e| e.0 * 1e3));
    let tip_max = errs
        .iter()
        .map(|e| e.0 * 1e3)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    let (tan, nor) = if contact {
        (
            rms(errs.iter().map(|e| e.1 * 1e3)),
            rms(errs.iter().map(|e| e.2 * 1e3)),
        )
    } else {
        (None, None)
    };
    let heading = rms(errs.iter().map(|e| e.3 * 1e3));
    let internal = rms(idx
        .iter()
        .map(|&k| trace.lambda_id[k] - trace.lambda_i_true[k]));
    let other = rms(idx.iter().map(|&k| trace.internal_other[k]));
    let (cf, ce) = if contact {
        (
            rms(idx
                .iter()
                .map(|&k| trace.lambda_td[k] - trace.lambda_t_true[k])),
            rms(idx
                .iter()
                .map(|&k| trace.lambda_t_hat[k] - trace.lambda_t_true[k])),
        )
    } else {
        (None, None)
    };
    let last = trace.len().checked_sub(1);
    let com_err = last.map(|k| dist(trace.com_eq19[k], trace.com_true[k]) * 1e3);
    let (com_rls, mass_rls) = match (adaptive, last) {
        (true, Some(k)) => (
            Some(dist(trace.com_rls[k], trace.com_true[k]) * 1e3),
            Some((trace.mass_rls_kg[k] - true_mass_kg).abs() / true_mass_kg * 100.0),
        ),
        _ => (None, None),
    };
    let peak = trace
        .tau
        .iter()
        .flat_map(|t| t.iter())
        .map(|v| v.abs())
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    let chain = trace
        .chain_violation_m
        .iter()
        .map(|v| v * 1e3)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    let out_of_contact = if contact {
        let dt = if trace.len() > 1 {
            trace.t_s[1] - trace.t_s[0]
        } else {
            0.0
        };
        let first = trace.lambda_t_true.iter().position(|&l| l > 0.0);
        Some(first.map_or(0.0, |f| {
            trace
                .lambda_t_true
                .iter()
                .skip(f)
                .filter(|&&l| l <= 0.0)
                .count() as f64
                * dt
        }))
    } else {
        None
    };
    let centroid = last.map_or(f64::NAN, |k| {
        dist(trace.com_eq19[k], trace.centroid_true[k]) * 1e3
    });
    let all_finite = trace.samples().all(|s| {
        s.q.iter()
            .chain(s.qd.iter())
            .chain(s.tau.iter())
            .chain(s.x_t.iter())
            .all(|v| v.is_finite())
            && s.lambda_t_hat.is_finite()
            && s.lambda_i_meas.is_finite()
            && s.theta_k
                .iter()
                .chain(s.theta_d.iter())
                .chain(s.theta_jod.iter())
                .all(|v| v.is_finite())
            && s.theta_ft
                .iter()
                .chain(s.theta_fi.iter())
                .all(|v| v.is_finite())
    });
    (
        Metrics {
            scenario: scenario.name().to_string(),
            controller: controller.to_string(),
            tip_rms_mm: tip_rms,
            tip_max_mm: tip_max,
            tip_tan_rms_mm: tan,
            tip_norm_rms_mm: nor,
            heading_rms_mrad: heading,
            internal_force_rms_n: internal,
            internal_other_rms: other,
            contact_force_rms_n: cf,
            contact_estimate_rms_n: ce,
            com_error_mm: com_err,
            com_rls_error_mm: com_rls,
            mass_rls_error_pct: mass_rls,
            peak_torque_nm: peak,
            chain_violation_mm: chain,
            time_out_of_contact_s: out_of_contact,
            estimates_at_bound_s: None,
            wall_s,
        },
        ExtraMetrics {
            com_to_centroid_mm: centroid,
            all_finite,
        },
    )
}

impl Metrics {
    /// A readable one-run table.
    pub fn table(&self) -> String {
        let f = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |x| format!("{x:.4}"));
        let rows: [(&str, Option<f64>); 17] = [
            ("tip RMS (mm)", self.tip_rms_mm),
            ("tip max (mm)", self.tip_max_mm),
            ("tip tangential RMS (mm)", self.tip_tan_rms_mm),
            ("tip normal RMS (mm)", self.tip_norm_rms_mm),
            ("heading RMS (mrad)", self.heading_rms_mrad),
            ("internal force RMS error (N)", self.internal_force_rms_n),
            ("internal other RMS (N, N·m)", self.internal_other_rms),
            ("contact force RMS error (N)", self.contact_force_rms_n),
            (
                "contact estimate RMS error (N)",
                self.contact_estimate_rms_n,
            ),
            ("COM eq. 19 error at 10 s (mm)", self.com_error_mm),
            ("COM RLS error at 10 s (mm)", self.com_rls_error_mm),
            ("mass RLS error at 10 s (%)", self.mass_rls_error_pct),
            ("peak |τ| (N·m)", self.peak_torque_nm),
            ("chain violation max (mm)", self.chain_violation_mm),
            ("time out of contact (s)", self.time_out_of_contact_s),
            (
                "estimates at a bound after 1 s (s)",
                self.estimates_at_bound_s,
            ),
            ("wall time (s)", self.wall_s),
        ];
        let mut s = format!("{} / {}\n", self.scenario, self.controller);
        for (name, v) in rows {
            s.push_str(&format!("  {name:<32} {}\n", f(v)));
        }
        s
    }

    /// The metric columns of the six-run table, in order: (header, value).
    pub fn columns(&self) -> Vec<(&'static str, Option<f64>)> {
        vec![
            ("tip RMS mm", self.tip_rms_mm),
            ("tip max mm", self.tip_max_mm),
            ("tan RMS mm", self.tip_tan_rms_mm),
            ("norm RMS mm", self.tip_norm_rms_mm),
            ("heading mrad", self.heading_rms_mrad),
            ("λ_I RMS N", self.internal_force_rms_n),
            ("other int.", self.internal_other_rms),
            ("λ_t RMS N", self.contact_force_rms_n),
            ("λ̂_t err N", self.contact_estimate_rms_n),
            ("COM19 mm", self.com_error_mm),
            ("COM RLS mm", self.com_rls_error_mm),
            ("mass %", self.mass_rls_error_pct),
            ("peak τ N·m", self.peak_torque_nm),
            ("chain mm", self.chain_violation_mm),
            ("no-contact s", self.time_out_of_contact_s),
            ("at bound s", self.estimates_at_bound_s),
        ]
    }
}

/// A Markdown table of several runs.
pub fn markdown_table(runs: &[Metrics]) -> String {
    let Some(first) = runs.first() else {
        return String::new();
    };
    let cols = first.columns();
    let mut s = String::from("| run |");
    for (h, _) in &cols {
        s.push_str(&format!(" {h} |"));
    }
    s.push_str("\n|---|");
    for _ in &cols {
        s.push_str("---:|");
    }
    s.push('\n');
    for m in runs {
        s.push_str(&format!(
            "| {} {} |",
            m.scenario,
            m.controller.to_uppercase()
        ));
        for (_, v) in m.columns() {
            s.push_str(&v.map_or_else(|| " — |".to_string(), |x| format!(" {} |", fmt_sig(x))));
        }
        s.push('\n');
    }
    s
}

fn fmt_sig(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 {
        format!("{x:.1e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x.abs() >= 1.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}
