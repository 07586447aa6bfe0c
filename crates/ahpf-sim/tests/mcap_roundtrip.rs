//! MCAP traces: what [`McapSink`] writes reads back with the `mcap` crate (every message,
//! schemas, the Foxglove scene) and through [`read_trace`] (bit-exact), also from a
//! truncated file and after a simulated crash.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use ahpf_sim::mcap::{
    CHANNELS, MESSAGES_PER_SAMPLE, McapOptions, McapSink, RunInfo, TOPIC_ENVIRONMENT, TOPIC_SCENE,
    TraceCompression, read_trace, read_trace_bytes, read_trace_file, time_ns,
};
use ahpf_sim::{RunOptions, Sample, Scenario, ScenarioId, Scheme, Simulation, Trace};
use foxglove::Decode;
use foxglove::messages::SceneUpdate;
use mcap::read::Options as ReadOptions;
use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ahpf-mcap-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// xorshift64*: deterministic pseudo-random numbers.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Awkward finite doubles: arbitrary bit patterns, physical magnitudes, edge values.
    fn f(&mut self) -> f64 {
        match self.next_u64() % 8 {
            0 => loop {
                let x = f64::from_bits(self.next_u64());
                if x.is_finite() {
                    break x;
                }
            },
            1 => [
                0.0,
                -0.0,
                5e-324,
                -2.2250738585072014e-308,
                f64::MAX,
                f64::MIN_POSITIVE,
                1.0 / 3.0,
                0.1,
            ][(self.next_u64() % 8) as usize],
            _ => {
                (self.next_u64() as f64 / u64::MAX as f64 - 0.5)
                    * 10f64.powi((self.next_u64() % 9) as i32 - 4)
            }
        }
    }

    fn a<const N: usize>(&mut self) -> [f64; N] {
        core::array::from_fn(|_| self.f())
    }
}

fn synthetic(rng: &mut Rng, k: usize) -> Sample {
    Sample {
        t_s: k as f64 * 1e-3,
        q: rng.a(),
        qd: rng.a(),
        tau: rng.a(),
        x_t: rng.a(),
        x_td: rng.a(),
        xd_t: rng.a(),
        xd_td: rng.a(),
        lambda_id: rng.f(),
        lambda_td: rng.f(),
        lambda_i_true: rng.f(),
        lambda_i_meas: rng.f(),
        internal_other: rng.f(),
        lambda_t_true: rng.f(),
        lambda_t_hat: rng.f(),
        penetration_m: rng.f(),
        normal: rng.a(),
        in_contact: rng.next_u64() & 1 == 0,
        com_true: rng.a(),
        centroid_true: rng.a(),
        com_eq19: rng.a(),
        com_rls: rng.a(),
        mass_rls_kg: rng.f(),
        theta_k: rng.a(),
        theta_d: rng.a(),
        theta_jod: rng.a(),
        theta_ft: rng.a(),
        theta_fi: rng.a(),
        dl_ft: rng.f(),
        dl_fi: rng.f(),
        chain_violation_m: rng.f(),
        joints_xy: core::array::from_fn(|_| rng.a()),
    }
}

fn synthetic_trace(n: usize, seed: u64) -> Trace {
    let mut rng = Rng(seed);
    let mut t = Trace::default();
    for k in 0..n {
        t.push(&synthetic(&mut rng, k));
    }
    t
}

fn info(id: ScenarioId) -> RunInfo {
    RunInfo::new(Scenario::paper(id), Scheme::Ahpf).with_option("test", Value::from(true))
}

/// Bit-exact comparison (`Debug` prints every f64 in shortest round-trip form, −0 included).
fn assert_bit_exact(a: &Trace, b: &Trace) {
    assert_eq!(a.len(), b.len());
    for k in 0..a.len() {
        let (x, y) = (a.sample(k).expect("sample"), b.sample(k).expect("sample"));
        assert_eq!(format!("{x:?}"), format!("{y:?}"), "sample {k}");
    }
}

/// All messages with the `mcap` crate's strict reader: topic → (log_time, sequence, data).
fn read_all(data: &[u8]) -> BTreeMap<String, Vec<(u64, u32, Vec<u8>)>> {
    let mut out: BTreeMap<String, Vec<(u64, u32, Vec<u8>)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(data).expect("stream") {
        let m = m.expect("message");
        assert_eq!(m.log_time, m.publish_time);
        out.entry(m.channel.topic.clone()).or_default().push((
            m.log_time,
            m.sequence,
            m.data.into_owned(),
        ));
    }
    out
}

#[test]
fn synthetic_trace_reads_back_exactly_with_every_message() {
    let n = 1500;
    let trace = synthetic_trace(n, 0x9e37_79b9_7f4a_7c15);
    let path = tmp("synthetic.mcap");
    let summary =
        McapSink::write_trace(&path, &info(ScenarioId::S2), McapOptions::default(), &trace)
            .expect("write");
    assert_eq!(summary.samples, n as u64);
    assert_eq!(summary.messages, (n * MESSAGES_PER_SAMPLE + 1) as u64);
    let data = std::fs::read(&path).expect("read");
    assert_eq!(summary.bytes, data.len() as u64);

    // The mcap crate: summary statistics and every message, in order, on every channel.
    let s = mcap::Summary::read(&data)
        .expect("summary")
        .expect("has a summary");
    let stats = s.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, summary.messages);
    assert_eq!(stats.channel_count as usize, CHANNELS.len());
    assert!(
        stats.chunk_count > 10,
        "chunked: {} chunks",
        stats.chunk_count
    );
    assert!(s.chunk_indexes.iter().all(|c| c.compression == "zstd"));
    let all = read_all(&data);
    assert_eq!(
        all.values().map(Vec::len).sum::<usize>(),
        n * MESSAGES_PER_SAMPLE + 1
    );
    for (topic, _) in &CHANNELS[..6] {
        let msgs = &all[*topic];
        assert_eq!(msgs.len(), n, "{topic}");
        for (k, (t, seq, _)) in msgs.iter().enumerate() {
            assert_eq!(*seq as usize, k, "{topic}");
            assert_eq!(*t, time_ns(trace.t_s[k]), "{topic}");
        }
    }
    assert_eq!(all[TOPIC_ENVIRONMENT].len(), 1);

    // Schemas and encodings: the data channels JSON with a JSON schema whose properties are
    // exactly the message's fields; the scene protobuf with the foxglove crate's schema.
    for ch in s.channels.values() {
        let schema = ch.schema.as_ref().expect("schema");
        let expected = CHANNELS
            .iter()
            .find(|(t, _)| *t == ch.topic)
            .expect("known topic")
            .1;
        assert_eq!(schema.name, expected);
        if ch.topic == TOPIC_SCENE || ch.topic == TOPIC_ENVIRONMENT {
            assert_eq!(schema.encoding, "protobuf");
            assert_eq!(ch.message_encoding, "protobuf");
            assert!(!schema.data.is_empty());
            continue;
        }
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(ch.message_encoding, "json");
        let js: Value = serde_json::from_slice(&schema.data).expect("schema is JSON");
        assert_eq!(js["title"], expected);
        assert_eq!(js["type"], "object");
        let mut props: Vec<&str> = js["properties"]
            .as_object()
            .expect("properties")
            .keys()
            .map(String::as_str)
            .collect();
        let msg: Value = serde_json::from_slice(&all[&ch.topic][0].2).expect("message is JSON");
        let mut keys: Vec<&str> = msg
            .as_object()
            .expect("object")
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        props.sort_unstable();
        assert_eq!(keys, props, "{}", ch.topic);
    }

    // read_trace: the same trace, bit for bit, and the run info.
    let back = read_trace(&path).expect("read_trace");
    assert_eq!(back, trace);
    assert_bit_exact(&back, &trace);
    let file = read_trace_file(&path).expect("read_trace_file");
    assert!(file.complete && file.stopped_by.is_none());
    assert_eq!(file.info, Some(info(ScenarioId::S2)));
    assert_eq!(file.messages, summary.messages);
}

#[test]
fn non_finite_values_survive_and_the_scene_skips_them() {
    let mut rng = Rng(7);
    let mut s = synthetic(&mut rng, 0);
    s.lambda_i_true = f64::NAN;
    s.q[2] = f64::INFINITY;
    s.theta_d[17] = f64::NEG_INFINITY;
    s.joints_xy[5] = [f64::NAN, 0.0];
    s.com_rls = [f64::NAN, f64::NAN];
    s.x_t = [0.1, 0.2, 0.0];
    let mut trace = Trace::default();
    trace.push(&s);
    let path = tmp("nonfinite.mcap");
    McapSink::write_trace(&path, &info(ScenarioId::S1), McapOptions::default(), &trace)
        .expect("write");
    let back = read_trace(&path)
        .expect("read")
        .sample(0)
        .expect("one sample");
    assert!(back.lambda_i_true.is_nan());
    assert_eq!(back.q[2], f64::INFINITY);
    assert_eq!(back.theta_d[17], f64::NEG_INFINITY);
    assert!(back.joints_xy[5][0].is_nan() && back.com_rls[0].is_nan());
    assert_eq!(
        format!("{:?}", back.theta_jod),
        format!("{:?}", s.theta_jod)
    );
    let all = read_all(&std::fs::read(&path).expect("read"));
    for (topic, msgs) in &all {
        if topic == TOPIC_SCENE || topic == TOPIC_ENVIRONMENT {
            continue;
        }
        for (_, _, d) in msgs {
            let v: Value = serde_json::from_slice(d).unwrap_or_else(|e| panic!("{topic}: {e}"));
            assert!(v.is_object());
        }
    }
    let forces: Value = serde_json::from_slice(&all["/forces"][0].2).expect("forces");
    assert_eq!(forces["lambda_i_true"], "NaN");
    let scene = SceneUpdate::decode(&all[TOPIC_SCENE][0].2[..]).expect("scene");
    // Arm 2 has a NaN joint: its line is left out; arm 1 and the object remain.
    assert_eq!(scene.entities[0].lines.len(), 2);
}

fn short_run(id: ScenarioId, controller: Scheme, duration_s: f64, path: &PathBuf) -> (Trace, u64) {
    let mut opts = RunOptions::new(id, controller).expect("options");
    opts.scenario.duration_s = duration_s;
    let info = RunInfo::from_options(&opts);
    let mut sink = McapSink::create(path, &info, McapOptions::default()).expect("create");
    let result = Simulation::new(opts)
        .expect("simulation")
        .run(Some(&mut sink))
        .expect("run");
    assert!(result.fault.is_none(), "{:?}", result.fault);
    sink.write_metrics(&result.metrics).expect("metrics");
    let summary = sink.finish().expect("finish");
    assert_eq!(summary.samples as usize, result.trace.len());
    (result.trace, summary.messages)
}

#[test]
fn a_short_run_reads_back_with_every_message_and_the_scene_is_foxglove() {
    let path = tmp("s2_ahpf.mcap");
    let (trace, messages) = short_run(ScenarioId::S2, Scheme::Ahpf, 0.5, &path);
    let n = trace.len();
    assert_eq!(n, 500);
    assert_eq!(messages as usize, n * MESSAGES_PER_SAMPLE + 1);
    let data = std::fs::read(&path).expect("read");
    let all = read_all(&data);
    assert_eq!(
        all.values().map(Vec::len).sum::<usize>(),
        n * MESSAGES_PER_SAMPLE + 1
    );
    for (topic, _) in &CHANNELS[..6] {
        assert_eq!(all[*topic].len(), n, "{topic}");
    }

    let file = read_trace_file(&path).expect("read");
    assert_eq!(file.trace, trace);
    assert_bit_exact(&file.trace, &trace);
    assert!(file.complete);
    let info = file.info.expect("run info");
    assert_eq!(info.scenario.id, ScenarioId::S2);
    assert_eq!(info.scenario.duration_s, 0.5);
    assert_eq!(info.controller, Scheme::Ahpf);
    assert!(info.options["dt_s"].as_f64().is_some());
    let m = file.metrics.expect("metrics");
    assert_eq!(m.scenario, "S2");

    // The scene: foxglove.SceneUpdate (protobuf), geometry matching the trace exactly.
    for (k, (t_ns, _, d)) in all[TOPIC_SCENE].iter().enumerate() {
        let v = SceneUpdate::decode(&d[..]).expect("scene protobuf");
        assert!(v.deletions.is_empty());
        assert_eq!(v.entities.len(), 1);
        let e = &v.entities[0];
        assert_eq!((e.frame_id.as_str(), e.id.as_str()), ("world", "robot"));
        let ts = e.timestamp.expect("timestamp");
        assert_eq!(
            u64::from(ts.sec()) * 1_000_000_000 + u64::from(ts.nsec()),
            *t_ns
        );
        assert!(!e.frame_locked && e.lifetime.is_none());
        assert_eq!(e.lines.len(), 3, "arm 1, arm 2, object");
        for (li, line) in e.lines.iter().enumerate() {
            assert!(line.r#type <= 2 && line.thickness > 0.0 && !line.scale_invariant);
            let c = line.color.expect("colour");
            for x in [c.r, c.g, c.b, c.a] {
                assert!((0.0..=1.0).contains(&x));
            }
            let expect: Vec<[f64; 2]> = match li {
                0 => trace.joints_xy[k][0..4].to_vec(),
                1 => trace.joints_xy[k][4..8].to_vec(),
                _ => vec![
                    trace.joints_xy[k][3],
                    trace.joints_xy[k][7],
                    [trace.x_t[k][0], trace.x_t[k][1]],
                ],
            };
            let got: Vec<[f64; 2]> = line.points.iter().map(|p| [p.x, p.y]).collect();
            assert_eq!(got, expect);
            assert!(line.points.iter().all(|p| p.z == 0.0));
        }
        assert_eq!(e.spheres.len(), 12, "8 joints, tip, desired tip, two COMs");
        assert!(e.spheres.iter().all(|sp| sp.size.expect("size").x > 0.0));
        assert!(e.arrows.is_empty() && e.cubes.is_empty() && e.texts.is_empty());
    }
    let env = SceneUpdate::decode(&all[TOPIC_ENVIRONMENT][0].2[..]).expect("environment");
    let e = &env.entities[0];
    assert_eq!(e.id, "environment");
    assert!(!e.lines.is_empty() && e.lines[0].points.len() >= 2);
}

/// Messages in the chunks that end at or before `cut`, and the largest chunk's count.
fn messages_in_complete_chunks(full: &[u8], cut: usize) -> (usize, usize, usize) {
    let s = mcap::Summary::read(full)
        .expect("summary")
        .expect("has a summary");
    let (mut complete, mut started, mut largest) = (0, 0, 0);
    for idx in &s.chunk_indexes {
        let count = s.stream_chunk(full, idx).expect("chunk").count();
        largest = largest.max(count);
        if idx.chunk_start_offset < cut as u64 {
            started += count;
        }
        if idx.chunk_start_offset + idx.chunk_length <= cut as u64 {
            complete += count;
        }
    }
    (complete, started, largest)
}

#[test]
fn a_truncated_file_yields_every_complete_chunk() {
    let n = 3000;
    let trace = synthetic_trace(n, 42);
    let path = tmp("full.mcap");
    McapSink::write_trace(&path, &info(ScenarioId::S3), McapOptions::default(), &trace)
        .expect("write");
    let full = std::fs::read(&path).expect("read");
    let cut = full.len() * 6 / 10;
    let cut_data = &full[..cut];
    let (complete, started, largest) = messages_in_complete_chunks(&full, cut);

    // The strict reader fails on the truncated file; IgnoreEndMagic yields every message of
    // the complete chunks before the error.
    assert!(
        mcap::MessageStream::new(cut_data)
            .expect("stream")
            .any(|m| m.is_err())
    );
    let mut got = 0;
    for m in mcap::MessageStream::new_with_options(cut_data, ReadOptions::IgnoreEndMagic.into())
        .expect("stream")
    {
        match m {
            Ok(_) => got += 1,
            Err(_) => break,
        }
    }
    println!(
        "cut at {cut} of {} bytes: {got} messages read, {complete} in complete chunks, {started} in chunks started",
        full.len()
    );
    assert!(got >= complete, "{got} < {complete}");
    assert!(got + largest >= started, "{got} + {largest} < {started}");

    // read_trace: a bit-exact prefix holding every sample of the complete chunks.
    let file = read_trace_bytes(cut_data).expect("read truncated");
    assert!(!file.complete && file.stopped_by.is_some());
    let k = file.trace.len();
    assert!(
        k >= (complete - 1) / MESSAGES_PER_SAMPLE,
        "{k} samples from {complete} messages"
    );
    assert!(k < n);
    let mut prefix = Trace::default();
    for s in trace.samples().take(k) {
        prefix.push(&s);
    }
    assert_bit_exact(&file.trace, &prefix);
    assert!(file.info.is_some());
    std::fs::write(tmp("cut.mcap"), cut_data).expect("write cut");
    assert_eq!(
        read_trace(tmp("cut.mcap")).expect("read_trace on the cut file"),
        prefix
    );
}

#[test]
fn a_crashed_writer_loses_at_most_the_last_flush_interval() {
    let n = 2000;
    let trace = synthetic_trace(n, 3);
    let path = tmp("crashed.mcap");
    let opts = McapOptions::default();
    let mut sink = McapSink::create(&path, &info(ScenarioId::S1), opts).expect("create");
    for s in trace.samples() {
        sink.write_sample(&s).expect("write");
    }
    // Simulate a kill: neither the summary nor the buffered tail is written.
    std::mem::forget(sink);
    let file = read_trace_file(&path).expect("read");
    assert!(!file.complete);
    let lost = n - file.trace.len();
    println!("crash: {} of {n} samples recovered", file.trace.len());
    assert!(
        lost <= opts.flush_every / MESSAGES_PER_SAMPLE + 1,
        "lost {lost} samples"
    );
    let mut prefix = Trace::default();
    for s in trace.samples().take(file.trace.len()) {
        prefix.push(&s);
    }
    assert_eq!(file.trace, prefix);
}

#[test]
fn other_compressions_and_no_scene_read_back() {
    let trace = synthetic_trace(300, 11);
    for (compression, scene_every) in [(TraceCompression::Lz4, 10), (TraceCompression::None, 0)] {
        let path = tmp(&format!("{compression:?}.mcap"));
        let opts = McapOptions {
            compression,
            scene_every,
            flush_every: 0,
            ..McapOptions::default()
        };
        let sum = McapSink::write_trace(&path, &info(ScenarioId::S2), opts, &trace).expect("write");
        let scenes = if scene_every == 0 {
            0
        } else {
            300usize.div_ceil(scene_every)
        };
        assert_eq!(sum.messages as usize, 300 * 5 + scenes + 1);
        assert_eq!(read_trace(&path).expect("read"), trace);
    }
}

/// Sizes and write rates for a 10 s run (release: `cargo test --release -p ahpf-sim --test
/// mcap_roundtrip -- --ignored --nocapture`).
#[test]
#[ignore = "diagnostics: a full 10 s run"]
fn sizes_and_write_rate_of_a_10_s_run() {
    let mut opts = RunOptions::new(ScenarioId::S3, Scheme::Ahpf).expect("options");
    opts.scenario.duration_s = 10.0;
    let result = Simulation::new(opts.clone())
        .expect("sim")
        .run(None)
        .expect("run");
    let info = RunInfo::from_options(&opts);
    println!(
        "sim alone: {:.3} s wall for {} samples",
        result.metrics.wall_s.unwrap_or(f64::NAN),
        result.trace.len()
    );
    for (name, o) in [
        ("default (zstd, 64 KiB, flush 100)", McapOptions::default()),
        (
            "zstd, no scene",
            McapOptions {
                scene_every: 0,
                ..McapOptions::default()
            },
        ),
        (
            "zstd, 1 MiB chunks, no flush",
            McapOptions {
                chunk_size: 1 << 20,
                flush_every: 0,
                ..McapOptions::default()
            },
        ),
        (
            "lz4",
            McapOptions {
                compression: TraceCompression::Lz4,
                ..McapOptions::default()
            },
        ),
        (
            "uncompressed",
            McapOptions {
                compression: TraceCompression::None,
                ..McapOptions::default()
            },
        ),
    ] {
        let path = tmp("diag.mcap");
        let t0 = Instant::now();
        let s = McapSink::write_trace(&path, &info, o, &result.trace).expect("write");
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "{name:<36} {:>7.2} MB {:>5} chunks  {:.3} s  {:>7.0} msg/s  {:>6.0} samples/s",
            s.bytes as f64 / 1e6,
            s.chunks,
            dt,
            s.messages as f64 / dt,
            s.samples as f64 / dt
        );
        let t0 = Instant::now();
        let back = read_trace(&path).expect("read");
        println!(
            "{:<36} read back in {:.3} s",
            "",
            t0.elapsed().as_secs_f64()
        );
        assert_eq!(back, result.trace);
    }
}

/// The command line: `--out` writes a trace that reads back, `--json` prints exactly the
/// metric keys, bad arguments exit with 2.
#[test]
fn the_command_line_writes_traces_and_rejects_bad_arguments() {
    let exe = env!("CARGO_BIN_EXE_ahpf-sim");
    let dir = tmp("cli");
    let out = std::process::Command::new(exe)
        .args([
            "run",
            "--scenario",
            "S2",
            "--controller",
            "chpf",
            "--duration",
            "0.2",
            "--json",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("run ahpf-sim");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    let v: Value = serde_json::from_str(lines[0]).expect("JSON line");
    let keys: Vec<&str> = v
        .as_object()
        .expect("object")
        .keys()
        .map(String::as_str)
        .collect();
    let mut keys = keys;
    keys.sort_unstable();
    let mut expect = vec![
        "scenario",
        "controller",
        "tip_rms_mm",
        "tip_max_mm",
        "tip_tan_rms_mm",
        "tip_norm_rms_mm",
        "heading_rms_mrad",
        "internal_force_rms_n",
        "internal_other_rms",
        "contact_force_rms_n",
        "contact_estimate_rms_n",
        "com_error_mm",
        "com_rls_error_mm",
        "mass_rls_error_pct",
        "peak_torque_nm",
        "chain_violation_mm",
        "time_out_of_contact_s",
        "estimates_at_bound_s",
        "wall_s",
    ];
    expect.sort_unstable();
    assert_eq!(keys, expect);
    assert_eq!(v["scenario"], "S2");
    assert_eq!(v["controller"], "chpf");
    let file = read_trace_file(dir.join("S2_chpf.mcap")).expect("trace");
    assert_eq!(file.trace.len(), 200);
    assert!(file.complete);
    let info = file.info.expect("info");
    assert_eq!(
        info.options["gains"], "full-wrench",
        "the CLI defaults to the full-wrench law"
    );
    assert_eq!(file.metrics.expect("metrics").scenario, "S2");

    for bad in [
        vec!["run", "--scenario", "S9", "--controller", "ahpf"],
        vec!["run", "--scenario", "S1"],
        vec!["run", "--all", "--substeps", "0"],
        vec!["run", "--all", "--substeps", "1001"],
        vec!["run", "--all", "--duration", "3601"],
        vec!["fly"],
        vec![],
    ] {
        let out = std::process::Command::new(exe)
            .args(&bad)
            .output()
            .expect("run ahpf-sim");
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            (err.contains("error:") || err.contains("Usage:")) && !err.contains("panicked"),
            "{err}"
        );
    }
}
