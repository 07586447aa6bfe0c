//! The metrics of `docs/system.md` (§5), computed from a [`Trace`] against the simulator's ground
//! truth, never against the controller's own estimates.
//!
//! The tracking and force errors over a time [`Window`] (default [`Window::METRICS`],
//! `[5, 10]` s), accumulated sample by sample by [`Windowed`], so a stored trace
//! ([`compute`], [`Windowed::of`]) and a stream of samples (the soak) measure alike; estimates
//! at the last sample (10 s); peak torque and chain violation over the whole run; time out of
//! contact after the first contact over the whole run.
//!
//! The metric fields are listed once, in [`Metrics`]'s definition below: that list makes the
//! struct (its JSON keys), [`METRIC_KEYS`], [`Metrics::get`] by key and the labels of
//! [`Metrics::table`] and [`Metrics::columns`] ([`METRIC_HEADERS`]).

use serde::{Deserialize, Serialize};

pub use ahpf_core::scenario::{Rms, Window};

use crate::scenario::ScenarioId;
use crate::trace::{Sample, Trace};

/// Start and end of the default metric window, s ([`Window::METRICS`]).
pub const WINDOW_S: (f64, f64) = (Window::METRICS.from_s, Window::METRICS.to_s);

/// Defines [`Metrics`] from one list of its numeric fields: each with its doc comment, its
/// label in the one-run [`Metrics::table`] and its header in the several-run
/// [`Metrics::columns`] / [`markdown_table`]. Also makes [`METRIC_KEYS`] and
/// [`Metrics::get`].
macro_rules! metrics {
    ($($(#[doc = $doc:literal])* $name:ident: $label:literal, $header:literal;)*) => {
        /// One run's metrics. JSON keys exactly as `ahpf-sim run --json` prints them; `None`
        /// (null) where a metric does not apply.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub struct Metrics {
            /// `S1`, `S2` or `S3`.
            pub scenario: String,
            /// `ahpf` or `chpf`.
            pub controller: String,
            $($(#[doc = $doc])* pub $name: Option<f64>,)*
            /// Wall-clock time of the run, s.
            pub wall_s: Option<f64>,
        }

        /// The metric keys (JSON keys) a bar may name: the numeric [`Metrics`] fields but the
        /// wall time, in order.
        pub const METRIC_KEYS: &[&str] = &[$(stringify!($name)),*];

        /// `(key, column header)` of every metric of [`METRIC_KEYS`], in order: the headers
        /// of [`Metrics::columns`] and [`markdown_table`] (exported to Python).
        pub const METRIC_HEADERS: &[(&str, &str)] = &[$((stringify!($name), $header)),*];

        impl Metrics {
            /// The value of the metric with JSON key `key`: `None` for an unknown key (or
            /// `wall_s`), `Some(None)` for a metric that does not apply to the run.
            pub fn get(&self, key: &str) -> Option<Option<f64>> {
                match key {
                    $(stringify!($name) => Some(self.$name),)*
                    _ => None,
                }
            }

            /// (table label, column header, value) of every metric, in order.
            fn labelled(&self) -> Vec<(&'static str, &'static str, Option<f64>)> {
                vec![$(($label, $header, self.$name)),*]
            }
        }
    };
}

metrics! {
    /// Tip position error RMS, mm.
    tip_rms_mm: "tip RMS (mm)", "tip RMS mm";
    /// Tip position error max, mm.
    tip_max_mm: "tip max (mm)", "tip max mm";
    /// Tangential tip error RMS in contact scenarios, mm.
    tip_tan_rms_mm: "tip tangential RMS (mm)", "tan RMS mm";
    /// Normal tip error RMS in contact scenarios, mm.
    tip_norm_rms_mm: "tip normal RMS (mm)", "norm RMS mm";
    /// Heading error RMS, mrad.
    heading_rms_mrad: "heading RMS (mrad)", "heading mrad";
    /// Internal force error RMS `λ_Id − λ_I,true`, N.
    internal_force_rms_n: "internal force RMS error (N)", "λ_I RMS N";
    /// RMS norm of the uncontrolled internal wrench (two internal moments), mixed N / N·m.
    internal_other_rms: "internal other RMS (N, N·m)", "other int.";
    /// Contact force error RMS `λ_td − λ_t,true`, N.
    contact_force_rms_n: "contact force RMS error (N)", "λ_t RMS N";
    /// Contact estimator error RMS `λ̂_t − λ_t,true`, N.
    contact_estimate_rms_n: "contact estimate RMS error (N)", "λ̂_t err N";
    /// Distance of the eq. 19 COM estimate from the true COM at the end, mm.
    com_error_mm: "COM eq. 19 error at 10 s (mm)", "COM19 mm";
    /// Distance of the RLS COM from the true COM at the end, mm (AHPF).
    com_rls_error_mm: "COM RLS error at 10 s (mm)", "COM RLS mm";
    /// RLS mass error at the end, % of the true mass (AHPF).
    mass_rls_error_pct: "mass RLS error at 10 s (%)", "mass %";
    /// Largest |τ| over the run, N·m.
    peak_torque_nm: "peak |τ| (N·m)", "peak τ N·m";
    /// Largest closed-chain constraint violation over the run, mm.
    chain_violation_mm: "chain violation max (mm)", "chain mm";
    /// Time without contact after the first contact, s (contact scenarios).
    time_out_of_contact_s: "time out of contact (s)", "no-contact s";
    /// Time any adaptive or identified estimate sat at a projection bound after t = 1 s, s
    /// (`None` when nothing adapts). "Bounded" is then not true merely by construction.
    estimates_at_bound_s: "estimates at a bound after 1 s (s)", "at bound s";
}

/// Extra results that the JSON line does not carry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExtraMetrics {
    /// Distance of the eq. 19 estimate from the centroid of the contact points at the end, mm.
    pub com_to_centroid_mm: f64,
    /// Whether every recorded value is finite.
    pub all_finite: bool,
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn wrap(a: f64) -> f64 {
    let x = (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
    x - std::f64::consts::PI
}

/// The windowed tracking and force errors of [`Metrics`] (the `*_rms_*`, `tip_max_mm` and
/// heading fields), accumulated one [`Sample`] at a time over a [`Window`]: from a stored
/// [`Trace`] ([`Windowed::of`], [`compute`]) or from a stream too long to store (the soak
/// test).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Windowed {
    window: Window,
    contact: bool,
    tip: Rms,
    tip_max: Option<f64>,
    tangential: Rms,
    normal: Rms,
    heading: Rms,
    internal: Rms,
    other: Rms,
    contact_force: Rms,
    contact_estimate: Rms,
}

/// The errors of [`Windowed`], each `None` when no sample fell in the window (the tangential,
/// normal and contact ones also in free space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowedErrors {
    /// [`Metrics::tip_rms_mm`].
    pub tip_rms_mm: Option<f64>,
    /// [`Metrics::tip_max_mm`].
    pub tip_max_mm: Option<f64>,
    /// [`Metrics::tip_tan_rms_mm`].
    pub tip_tan_rms_mm: Option<f64>,
    /// [`Metrics::tip_norm_rms_mm`].
    pub tip_norm_rms_mm: Option<f64>,
    /// [`Metrics::heading_rms_mrad`].
    pub heading_rms_mrad: Option<f64>,
    /// [`Metrics::internal_force_rms_n`].
    pub internal_force_rms_n: Option<f64>,
    /// [`Metrics::internal_other_rms`].
    pub internal_other_rms: Option<f64>,
    /// [`Metrics::contact_force_rms_n`].
    pub contact_force_rms_n: Option<f64>,
    /// [`Metrics::contact_estimate_rms_n`].
    pub contact_estimate_rms_n: Option<f64>,
}

impl Windowed {
    /// Nothing accumulated yet; `contact`: whether the scenario has a surface (the
    /// tangential, normal and contact errors are measured only then).
    pub fn new(window: Window, contact: bool) -> Self {
        Self {
            window,
            contact,
            tip: Rms::new(),
            tip_max: None,
            tangential: Rms::new(),
            normal: Rms::new(),
            heading: Rms::new(),
            internal: Rms::new(),
            other: Rms::new(),
            contact_force: Rms::new(),
            contact_estimate: Rms::new(),
        }
    }

    /// Adds one sample; a sample outside the window is ignored.
    pub fn add(&mut self, s: &Sample) {
        if !self.window.contains(s.t_s) {
            return;
        }
        let (x, xd, n) = (s.x_t, s.x_td, s.normal);
        let e = [xd[0] - x[0], xd[1] - x[1]];
        let tip = (e[0] * e[0] + e[1] * e[1]).sqrt() * 1e3;
        self.tip.add(tip);
        self.tip_max = Some(self.tip_max.map_or(tip, |m| m.max(tip)));
        self.heading.add(wrap(xd[2] - x[2]) * 1e3);
        self.internal.add(s.lambda_id - s.lambda_i_true);
        self.other.add(s.internal_other);
        if self.contact {
            self.tangential.add((-e[0] * n[1] + e[1] * n[0]) * 1e3);
            self.normal.add((e[0] * n[0] + e[1] * n[1]) * 1e3);
            self.contact_force.add(s.lambda_td - s.lambda_t_true);
            self.contact_estimate.add(s.lambda_t_hat - s.lambda_t_true);
        }
    }

    /// The samples that fell in the window so far.
    pub fn count(&self) -> usize {
        self.tip.count()
    }

    /// The errors so far.
    pub fn errors(&self) -> WindowedErrors {
        let contact = |r: &Rms| if self.contact { r.get() } else { None };
        WindowedErrors {
            tip_rms_mm: self.tip.get(),
            tip_max_mm: self.tip_max,
            tip_tan_rms_mm: contact(&self.tangential),
            tip_norm_rms_mm: contact(&self.normal),
            heading_rms_mrad: self.heading.get(),
            internal_force_rms_n: self.internal.get(),
            internal_other_rms: self.other.get(),
            contact_force_rms_n: contact(&self.contact_force),
            contact_estimate_rms_n: contact(&self.contact_estimate),
        }
    }

    /// The errors of `trace` over `window`.
    pub fn of(trace: &Trace, window: Window, contact: bool) -> WindowedErrors {
        let mut w = Self::new(window, contact);
        for s in trace.samples() {
            w.add(&s);
        }
        w.errors()
    }
}

/// Computes the metrics of a run, the tracking and force errors over [`Window::METRICS`]
/// ([`Windowed`] measures them over any other window). `true_mass_kg` is the true object mass.
pub fn compute(
    trace: &Trace,
    scenario: ScenarioId,
    controller: &str,
    adaptive: bool,
    true_mass_kg: f64,
    wall_s: Option<f64>,
) -> (Metrics, ExtraMetrics) {
    let contact = scenario.has_contact();
    let w = Windowed::of(trace, Window::METRICS, contact);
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
            tip_rms_mm: w.tip_rms_mm,
            tip_max_mm: w.tip_max_mm,
            tip_tan_rms_mm: w.tip_tan_rms_mm,
            tip_norm_rms_mm: w.tip_norm_rms_mm,
            heading_rms_mrad: w.heading_rms_mrad,
            internal_force_rms_n: w.internal_force_rms_n,
            internal_other_rms: w.internal_other_rms,
            contact_force_rms_n: w.contact_force_rms_n,
            contact_estimate_rms_n: w.contact_estimate_rms_n,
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
        let mut s = format!("{} / {}\n", self.scenario, self.controller);
        let rows = self.labelled().into_iter().map(|(label, _, v)| (label, v));
        for (name, v) in rows.chain([("wall time (s)", self.wall_s)]) {
            s.push_str(&format!("  {name:<32} {}\n", f(v)));
        }
        s
    }

    /// The metric columns of the six-run table, in order: (header, value).
    pub fn columns(&self) -> Vec<(&'static str, Option<f64>)> {
        self.labelled()
            .into_iter()
            .map(|(_, header, v)| (header, v))
            .collect()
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
