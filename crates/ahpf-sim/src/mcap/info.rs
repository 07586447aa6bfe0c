//! [`RunInfo`]: what a trace file says about its run (the metadata record
//! [`RUN_METADATA`](super::RUN_METADATA)), serialised with serde.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::{McapTraceError, fmt_err};
use crate::runner::{RunOptions, Scheme};
use crate::scenario::Scenario;

/// What a trace file says about its run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The scenario.
    pub scenario: Scenario,
    /// AHPF or CHPF.
    pub controller: Scheme,
    /// Run options (a JSON object: gains, substeps, control period, configurations, …).
    pub options: Value,
}

/// A configuration as JSON (serde; a value serde cannot represent is recorded as the error).
fn to_json<T: Serialize>(x: &T) -> Value {
    serde_json::to_value(x).unwrap_or_else(|e| Value::String(format!("not serialisable: {e}")))
}

impl RunInfo {
    /// A scenario and controller with no options.
    pub fn new(scenario: Scenario, controller: Scheme) -> Self {
        Self {
            scenario,
            controller,
            options: json!({}),
        }
    }

    /// From the options of a run: the control period `dt_s` (s), `substeps`,
    /// `solver_iterations`, the joint layout `plant_layout`, the retraction, and the controller, sensor and plant
    /// configurations as JSON objects (`controller_config`: the core's `Config` through its
    /// `serde` feature; `sensors`, `plant_params`). Files written before these were
    /// serialised carry `Debug` strings there; they still read (`options` is any JSON).
    pub fn from_options(opts: &RunOptions) -> Self {
        let options = json!({
            "dt_s": opts.plant.dt_s,
            "substeps": opts.plant.substeps,
            "solver_iterations": opts.plant.solver_iterations,
            "plant_layout": opts.plant.layout.name(),
            "retraction": opts.retraction,
            "controller_config": to_json(&opts.config),
            "sensors": to_json(&opts.sensors),
            "plant_params": to_json(&opts.plant.params),
        });
        Self {
            scenario: opts.scenario,
            controller: opts.controller,
            options,
        }
    }

    /// Adds or replaces one option.
    pub fn with_option(mut self, key: &str, value: Value) -> Self {
        if !self.options.is_object() {
            self.options = json!({});
        }
        if let Value::Object(m) = &mut self.options {
            m.insert(key.to_string(), value);
        }
        self
    }

    /// The metadata record's entries: `scenario` and `options` as JSON, `controller` by
    /// name (`ahpf`/`chpf`), `writer`.
    pub(crate) fn to_metadata(&self) -> Result<BTreeMap<String, String>, McapTraceError> {
        let mut meta = BTreeMap::new();
        meta.insert(
            "scenario".to_string(),
            serde_json::to_string(&self.scenario).map_err(fmt_err)?,
        );
        meta.insert("controller".to_string(), self.controller.name().to_string());
        meta.insert("options".to_string(), self.options.to_string());
        meta.insert(
            "writer".to_string(),
            concat!("ahpf-sim ", env!("CARGO_PKG_VERSION")).to_string(),
        );
        Ok(meta)
    }

    /// Back from [`RunInfo::to_metadata`]'s entries.
    pub(crate) fn from_metadata(m: &BTreeMap<String, String>) -> Result<Self, McapTraceError> {
        let get = |k: &str| {
            m.get(k)
                .ok_or_else(|| McapTraceError::Format(format!("run metadata lacks `{k}`")))
        };
        let controller = Scheme::parse(get("controller")?).ok_or_else(|| {
            McapTraceError::Format("unknown controller in the run metadata".into())
        })?;
        Ok(Self {
            scenario: serde_json::from_str(get("scenario")?).map_err(fmt_err)?,
            controller,
            options: serde_json::from_str(get("options")?).map_err(fmt_err)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ScenarioId;

    #[test]
    fn options_are_json_and_the_record_round_trips() {
        let opts = RunOptions::new(ScenarioId::S2, Scheme::Chpf).unwrap();
        let info = RunInfo::from_options(&opts).with_option("gains", json!("paper"));
        let o = &info.options;
        assert_eq!(o["substeps"], json!(opts.plant.substeps));
        assert_eq!(o["dt_s"], json!(opts.plant.dt_s));
        assert_eq!(o["gains"], "paper");
        let back = RunInfo::from_metadata(&info.to_metadata().unwrap()).unwrap();
        assert_eq!(back, info);
        let mut bad = info.to_metadata().unwrap();
        bad.insert("controller".into(), "pid".into());
        assert!(RunInfo::from_metadata(&bad).is_err());
    }

    #[test]
    fn configurations_are_recorded_as_json_objects_with_their_values() {
        let mut opts = RunOptions::new(ScenarioId::S3, Scheme::Ahpf).unwrap();
        opts.sensors.ft_bias = [[2.0, 0.0, 0.2], [0.0, -1.0, 0.0]];
        let o = RunInfo::from_options(&opts).options;
        let c = &o["controller_config"];
        assert_eq!(c["scheme"], json!("Ahpf"));
        assert_eq!(c["gains"]["k_p"], json!(opts.config.gains().k_p));
        assert_eq!(c["gravity"], json!(opts.config.gravity()));
        assert!(c["bounds"].is_object() && c["rls"].is_object(), "{c}");
        assert_eq!(
            o["sensors"]["ft_bias"],
            json!([[2.0, 0.0, 0.2], [0.0, -1.0, 0.0]])
        );
        assert_eq!(
            o["plant_params"]["object_mass_kg"],
            json!(opts.plant.params.object_mass_kg)
        );
    }
}
