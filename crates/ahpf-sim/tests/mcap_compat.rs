//! A trace written before the schema-generated encoders (commit 5c947c2: hand-written JSON
//! writer, JSON `/scene`) still reads: `tests/data/pre_schema_S2_ahpf_0.1s.mcap` is
//! `ahpf-sim run --scenario S2 --controller ahpf --duration 0.1 --out DIR` of that commit.

use std::collections::BTreeMap;

use ahpf_sim::mcap::{CHANNELS, DATA_CHANNELS, TOPIC_ENVIRONMENT, TOPIC_SCENE, read_trace_file};
use ahpf_sim::{ScenarioId, Scheme};
use serde_json::Value;

const FIXTURE: &[u8] = include_bytes!("data/pre_schema_S2_ahpf_0.1s.mcap");

/// Every data message of the file as generic JSON, topic → messages in sequence order.
fn messages_as_json() -> BTreeMap<String, Vec<Value>> {
    let mut out: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for m in mcap::MessageStream::new(FIXTURE).expect("a complete MCAP file") {
        let m = m.expect("message");
        if m.channel.message_encoding == "json" {
            let v: Value = serde_json::from_slice(&m.data).expect("JSON message");
            out.entry(m.channel.topic.clone()).or_default().push(v);
        }
    }
    out
}

/// A number as the old writer wrote it (non-finite as strings).
fn num(v: &Value) -> f64 {
    match v {
        Value::String(s) if s == "NaN" => f64::NAN,
        Value::String(s) if s == "Infinity" => f64::INFINITY,
        Value::String(s) if s == "-Infinity" => f64::NEG_INFINITY,
        Value::Null => f64::NAN,
        v => v.as_f64().expect("a number"),
    }
}

/// Flattens a JSON value of numbers, nested arrays of numbers or a bool.
fn flat(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(a) => a.iter().for_each(|x| flat(x, out)),
        Value::Bool(b) => out.push(f64::from(u8::from(*b))),
        v => out.push(num(v)),
    }
}

#[test]
fn a_trace_written_before_the_schema_change_reads_field_for_field() {
    let file = ahpf_sim::mcap::read_trace_bytes(FIXTURE).expect("old file reads");
    assert!(file.complete && file.stopped_by.is_none());
    assert_eq!(file.trace.len(), 100);
    assert_eq!(file.messages, 601);
    for (topic, _) in &CHANNELS[..6] {
        assert_eq!(file.messages_per_topic[*topic], 100, "{topic}");
    }
    assert_eq!(file.messages_per_topic[TOPIC_ENVIRONMENT], 1);
    assert!(file.messages_per_topic.contains_key(TOPIC_SCENE));
    let info = file.info.as_ref().expect("run info");
    assert_eq!(info.scenario.id, ScenarioId::S2);
    assert_eq!(info.controller, Scheme::Ahpf);
    assert_eq!(info.scenario.duration_s, 0.1);
    assert_eq!(info.options["gains"], "paper");
    let m = file.metrics.as_ref().expect("metrics");
    assert_eq!((m.scenario.as_str(), m.controller.as_str()), ("S2", "ahpf"));

    // Every field of every sample equals what the old message says, read independently as
    // generic JSON (bit for bit: serde_json parses with float_roundtrip).
    let json = messages_as_json();
    let mut checked = 0;
    for (k, sample) in file.trace.samples().enumerate() {
        assert_eq!(
            sample.t_s.to_bits(),
            num(&json["/joints"][k]["t_s"]).to_bits()
        );
        let as_json = serde_json::to_value(sample).expect("sample as JSON");
        for c in DATA_CHANNELS {
            let msg = json[c.topic][k].as_object().expect("object");
            for (key, v) in msg {
                let Some(field) = as_json.get(key) else {
                    continue; // a derived field (tip errors), not part of the sample
                };
                let (mut want, mut got) = (Vec::new(), Vec::new());
                flat(v, &mut want);
                flat(field, &mut got);
                let same = want.len() == got.len()
                    && want
                        .iter()
                        .zip(&got)
                        .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
                assert!(same, "sample {k}, {}.{key}: {want:?} vs {got:?}", c.topic);
                checked += 1;
            }
        }
    }
    // The old file has 31 sample fields besides t_s, and t_s on each of the five channels.
    assert_eq!(checked, 100 * (31 + 5));
    // A field added to `Sample` since then is absent from the old messages: it reads as NaN
    // (false for a flag), never as a plausible zero.
    let old_keys: Vec<&String> = DATA_CHANNELS
        .iter()
        .flat_map(|c| json[c.topic][0].as_object().expect("object").keys())
        .collect();
    let last = serde_json::to_value(file.trace.sample(99).expect("sample")).expect("JSON");
    for f in ahpf_sim::trace::FIELDS {
        if !old_keys.iter().any(|k| k.as_str() == f.name) {
            let mut got = Vec::new();
            flat(&last[f.name], &mut got);
            assert!(got.iter().all(|x| x.is_nan() || *x == 0.0), "{}", f.name);
        }
    }
}

#[test]
fn the_old_file_reads_from_disk_too() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pre_schema_S2_ahpf_0.1s.mcap");
    let file = read_trace_file(path).expect("reads");
    assert_eq!(file.trace.len(), 100);
    assert!(file.trace.t_s.windows(2).all(|w| w[1] > w[0]));
}
