//! The acceptance bars as data, and the one judge that applies them, so the
//! acceptance tests (`tests/scenarios.rs`, `tests/robustness.rs`) and the Monte-Carlo sweep
//! ([`crate::montecarlo`]) cannot disagree on what "meets the bars" means.
//!
//! A bar is an upper limit on one [`Metrics`] field (by its JSON key) in the scenarios it
//! applies to. A metric a bar needs that is missing (`None`) or NaN fails it, and so does a
//! run that faulted out or recorded a non-finite value ([`Bars::judge_run`]).

use serde::{Deserialize, Serialize};

pub use crate::metrics::METRIC_KEYS;
use crate::metrics::Metrics;
use crate::runner::RunResult;
use crate::scenario::ScenarioId;

/// Which scenarios a bar applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Applies {
    /// Every scenario.
    All,
    /// Free space only (S1).
    Free,
    /// Contact scenarios only (S2, S3).
    Contact,
}

impl Applies {
    /// Whether it applies to `id`.
    pub fn to(self, id: ScenarioId) -> bool {
        match self {
            Applies::All => true,
            Applies::Free => !id.has_contact(),
            Applies::Contact => id.has_contact(),
        }
    }
}

/// One bar: `metric ≤ max` in the scenarios of `applies`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bar {
    /// The [`Metrics`] field, by its JSON key (e.g. `tip_rms_mm`).
    pub metric: String,
    /// Upper limit (inclusive), in the metric's unit.
    pub max: f64,
    /// Where it applies.
    pub applies: Applies,
}

/// A named set of bars.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bars {
    /// `baseline`, `full-wrench`, `robustness`, or a caller's own.
    pub name: String,
    /// The bars.
    pub bars: Vec<Bar>,
}

/// Why a run missed a bar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The metric (or `fault`, `finite`).
    pub metric: String,
    /// Its value (`None`: missing; for `fault` the time of the fault, s).
    pub value: Option<f64>,
    /// The bar it missed (`None` for `fault`, `finite`).
    pub max: Option<f64>,
    /// One line for people: `"contact_force_rms_n 0.73 > 0.5"`.
    pub text: String,
}

/// The metrics only a run that identifies its payload and adapts has.
const IDENTIFICATION_KEYS: [&str; 3] = [
    "com_rls_error_mm",
    "mass_rls_error_pct",
    "estimates_at_bound_s",
];

/// A bar that cannot be judged.
#[derive(Clone, Debug, PartialEq)]
pub enum BarError {
    /// The bar names no [`Metrics`] field ([`METRIC_KEYS`]).
    UnknownMetric(String),
    /// The limit is NaN, infinite or negative.
    BadLimit {
        /// The bar's metric.
        metric: String,
        /// Its limit.
        max: f64,
    },
}

impl std::fmt::Display for BarError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BarError::UnknownMetric(m) => write!(
                f,
                "bar on unknown metric `{m}` (known: {})",
                METRIC_KEYS.join(", ")
            ),
            BarError::BadLimit { metric, max } => {
                write!(f, "bar `{metric}`: max {max} must be finite and >= 0")
            }
        }
    }
}

impl std::error::Error for BarError {}

fn bar(metric: &str, max: f64, applies: Applies) -> Bar {
    Bar {
        metric: metric.into(),
        max,
        applies,
    }
}

/// The names [`Bars::named`] knows.
pub const NAMES: [&str; 3] = ["baseline", "full-wrench", "robustness"];

impl Bars {
    /// The baseline bars every AHPF preset meets on exact sensors (`tests/scenarios.rs`; the
    /// Monte-Carlo sweep's default): S1 tip RMS ≤ 0.2 mm; S2/S3 tangential tip RMS ≤ 0.5 mm,
    /// contact force RMS ≤ 0.5 N, no time out of contact; squeeze RMS ≤ 0.5 N everywhere; in
    /// S1 the RLS COM within 2 mm and mass within 2 %; the chain closed within 0.1 mm.
    pub fn baseline() -> Self {
        Bars {
            name: "baseline".into(),
            bars: vec![
                bar("tip_rms_mm", 0.2, Applies::Free),
                bar("tip_tan_rms_mm", 0.5, Applies::Contact),
                bar("internal_force_rms_n", 0.5, Applies::All),
                bar("contact_force_rms_n", 0.5, Applies::Contact),
                bar("time_out_of_contact_s", 0.0, Applies::Contact),
                bar("com_rls_error_mm", 2.0, Applies::Free),
                bar("mass_rls_error_pct", 2.0, Applies::Free),
                bar("chain_violation_mm", 0.1, Applies::All),
            ],
        }
    }

    /// The `full-wrench` law's bars (`tests/scenarios.rs`, on the accurate 2-substep plant):
    /// the [baseline](Bars::baseline) ones, tightened to every internal component within
    /// 0.1 (squeeze N; the other two as `internal_other_rms`), S1 tip ≤ 0.05 mm, S2/S3
    /// tangential ≤ 0.2 mm and contact ≤ 0.1 N, and no estimate at a projection bound after
    /// 1 s.
    pub fn full_wrench() -> Self {
        Bars {
            name: "full-wrench".into(),
            bars: vec![
                bar("tip_rms_mm", 0.05, Applies::Free),
                bar("tip_tan_rms_mm", 0.2, Applies::Contact),
                bar("internal_force_rms_n", 0.1, Applies::All),
                bar("internal_other_rms", 0.1, Applies::All),
                bar("contact_force_rms_n", 0.1, Applies::Contact),
                bar("time_out_of_contact_s", 0.0, Applies::Contact),
                bar("com_rls_error_mm", 2.0, Applies::Free),
                bar("mass_rls_error_pct", 2.0, Applies::Free),
                bar("chain_violation_mm", 0.1, Applies::All),
                bar("estimates_at_bound_s", 0.0, Applies::All),
            ],
        }
    }

    /// The bars of the plants the law was not tuned on (`tests/robustness.rs`): squeeze ≤
    /// 0.2 N, other internal ≤ 0.2, tangential tip ≤ 0.3 mm, contact ≤ 0.2 N.
    pub fn robustness() -> Self {
        Bars {
            name: "robustness".into(),
            bars: vec![
                bar("internal_force_rms_n", 0.2, Applies::All),
                bar("internal_other_rms", 0.2, Applies::All),
                bar("tip_tan_rms_mm", 0.3, Applies::Contact),
                bar("contact_force_rms_n", 0.2, Applies::Contact),
            ],
        }
    }

    /// The set called `name` (one of [`NAMES`]).
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "baseline" => Some(Self::baseline()),
            "full-wrench" => Some(Self::full_wrench()),
            "robustness" => Some(Self::robustness()),
            _ => None,
        }
    }

    /// Checks that every bar names a metric [`metric`] knows and has a finite, non-negative
    /// limit.
    ///
    /// # Errors
    /// The first offending bar.
    pub fn validate(&self) -> Result<(), BarError> {
        for b in &self.bars {
            if !METRIC_KEYS.contains(&b.metric.as_str()) {
                return Err(BarError::UnknownMetric(b.metric.clone()));
            }
            if !(b.max.is_finite() && b.max >= 0.0) {
                return Err(BarError::BadLimit {
                    metric: b.metric.clone(),
                    max: b.max,
                });
            }
        }
        Ok(())
    }

    /// The bars that apply to `id`, as `(metric, max)`.
    pub fn limits(&self, id: ScenarioId) -> Vec<(&str, f64)> {
        self.bars
            .iter()
            .filter(|b| b.applies.to(id))
            .map(|b| (b.metric.as_str(), b.max))
            .collect()
    }

    /// The limit of the bar on `metric` (a JSON key) that applies to `id`, if there is one.
    pub fn limit(&self, id: ScenarioId, metric: &str) -> Option<f64> {
        self.bars
            .iter()
            .find(|b| b.metric == metric && b.applies.to(id))
            .map(|b| b.max)
    }

    /// Every bar the metrics of one run miss (empty: all met). The scenario comes from
    /// `m.scenario`; an unknown scenario name is itself a failure.
    pub fn judge(&self, m: &Metrics) -> Vec<Failure> {
        let Some(id) = ScenarioId::parse(&m.scenario) else {
            return vec![Failure {
                metric: "scenario".into(),
                value: None,
                max: None,
                text: format!("unknown scenario `{}`", m.scenario),
            }];
        };
        let mut out = Vec::new();
        // A non-adaptive run identifies nothing: its identification metrics are absent, not
        // failed (CHPF is judged on what it does).
        let identifies = m.controller != ahpf_core::Scheme::Chpf.name();
        for (key, max) in self.limits(id) {
            let v = metric(m, key);
            if !identifies && IDENTIFICATION_KEYS.contains(&key) && matches!(v, Some(None)) {
                continue;
            }
            let ok = matches!(v, Some(Some(x)) if x <= max);
            if !ok {
                let shown = v.flatten();
                out.push(Failure {
                    metric: key.into(),
                    value: shown,
                    max: Some(max),
                    text: match shown {
                        Some(x) => format!("{key} {x:.4} > {max}"),
                        None => format!("{key} missing (bar {max})"),
                    },
                });
            }
        }
        out
    }

    /// [`Self::judge`] of a whole run, plus a fault and a non-finite value as failures.
    pub fn judge_run(&self, r: &RunResult) -> Vec<Failure> {
        let mut out = Vec::new();
        if let Some((t, e)) = &r.fault {
            out.push(Failure {
                metric: "fault".into(),
                value: Some(*t),
                max: None,
                text: format!("fault at {t:.3} s: {e:?}"),
            });
        }
        if !r.extra.all_finite {
            out.push(Failure {
                metric: "finite".into(),
                value: None,
                max: None,
                text: "a recorded value is not finite".into(),
            });
        }
        out.extend(self.judge(&r.metrics));
        out
    }
}

/// The value of the metric with JSON key `key`: `None` for an unknown key, `Some(None)` for a
/// metric that does not apply to the run ([`Metrics::get`]).
pub fn metric(m: &Metrics, key: &str) -> Option<Option<f64>> {
    m.get(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s2(contact: f64) -> Metrics {
        Metrics {
            scenario: "S2".into(),
            controller: "ahpf".into(),
            tip_rms_mm: Some(0.5),
            tip_max_mm: Some(0.5),
            tip_tan_rms_mm: Some(0.01),
            tip_norm_rms_mm: Some(0.5),
            heading_rms_mrad: Some(0.05),
            internal_force_rms_n: Some(0.004),
            internal_other_rms: Some(0.001),
            contact_force_rms_n: Some(contact),
            contact_estimate_rms_n: Some(0.001),
            com_error_mm: Some(35.0),
            com_rls_error_mm: Some(0.04),
            mass_rls_error_pct: Some(0.02),
            peak_torque_nm: Some(17.0),
            chain_violation_mm: Some(2e-6),
            time_out_of_contact_s: Some(0.0),
            estimates_at_bound_s: Some(0.0),
            wall_s: None,
        }
    }

    #[test]
    fn a_contact_error_above_the_bar_fails_it_and_only_it() {
        assert!(Bars::baseline().judge(&s2(0.3)).is_empty());
        let f = Bars::baseline().judge(&s2(0.73));
        assert_eq!(f.len(), 1, "{f:?}");
        assert_eq!(f[0].metric, "contact_force_rms_n");
        assert_eq!(f[0].value, Some(0.73));
        assert_eq!(f[0].max, Some(0.5));
    }

    #[test]
    fn a_missing_or_nan_metric_fails_and_the_s1_only_bars_do_not_apply_to_s2() {
        let mut m = s2(0.1);
        m.internal_force_rms_n = None;
        m.tip_tan_rms_mm = Some(f64::NAN);
        // The S1 tip bar (0.2 mm) does not apply: S2's 0.5 mm tip RMS is the penetration.
        let f: Vec<String> = Bars::baseline()
            .judge(&m)
            .into_iter()
            .map(|f| f.metric)
            .collect();
        assert_eq!(f, ["tip_tan_rms_mm", "internal_force_rms_n"]);
        m.scenario = "S9".into();
        assert_eq!(Bars::baseline().judge(&m)[0].metric, "scenario");
    }

    #[test]
    fn every_named_set_validates_and_a_bad_bar_does_not() {
        for n in NAMES {
            let b = Bars::named(n).expect("named");
            assert_eq!(b.name, n);
            b.validate().expect("valid");
        }
        let mut b = Bars::baseline();
        b.bars[0].metric = "tip_rms".into();
        assert_eq!(b.validate(), Err(BarError::UnknownMetric("tip_rms".into())));
        let mut b = Bars::baseline();
        b.bars[0].max = -1.0;
        assert!(matches!(b.validate(), Err(BarError::BadLimit { max, .. }) if max == -1.0));
    }

    #[test]
    fn every_metric_key_is_a_metrics_json_key() {
        let v = serde_json::to_value(s2(0.1)).expect("json");
        for k in METRIC_KEYS {
            assert!(v.get(k).is_some(), "{k}");
            assert!(metric(&s2(0.1), k).is_some(), "{k}");
        }
        assert!(metric(&s2(0.1), "nope").is_none());
        assert!(metric(&s2(0.1), "wall_s").is_none());
        assert_eq!(
            Bars::full_wrench().limit(ScenarioId::S1, "tip_rms_mm"),
            Some(0.05)
        );
        assert_eq!(
            Bars::full_wrench().limit(ScenarioId::S2, "tip_rms_mm"),
            None
        );
    }
}
