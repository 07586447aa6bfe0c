//! MCAP traces of a run: [`McapSink`] writes every [`Sample`] while the run goes, and
//! [`read_trace`] reads a file (even a truncated one) back into a [`Trace`].
//!
//! # File layout
//!
//! Chunked, compressed (zstd by default) MCAP with JSON messages (`message_encoding = "json"`,
//! `schema encoding = "jsonschema"`), one message per channel per control period, so Foxglove
//! can plot every field and draw the scene:
//!
//! | topic        | schema                  | fields (units)                                              |
//! |--------------|-------------------------|-------------------------------------------------------------|
//! | `/joints`    | `ahpf.Joints`           | `t_s` (s), `q` (rad), `qd` (rad/s), `tau` (N·m)               |
//! | `/tip`       | `ahpf.Tip`              | `x_t`, `x_td` (m, m, rad), `xd_t`, `xd_td` (m/s, m/s, rad/s), `err_xy_mm`, `err_heading_mrad` |
//! | `/forces`    | `ahpf.Forces`           | `lambda_*` (N), `internal_other`, `penetration_m`, `normal`, `in_contact`, `dl_ft`, `dl_fi` (N·s) |
//! | `/estimates` | `ahpf.Estimates`        | `com_true`, `centroid_true`, `com_eq19`, `com_rls` (m), `mass_rls_kg`, `theta_*` |
//! | `/chain`     | `ahpf.Chain`            | `chain_violation_m` (m), `joints_xy` (m)                     |
//! | `/scene`     | `foxglove.SceneUpdate`  | entity `robot`: both arms, the object triangle grasp 1 – grasp 2 – tip, tip, desired tip, true and RLS COM |
//! | `/environment` | `foxglove.SceneUpdate` | entity `environment`: the surface (one message at t = 0; empty in S1) |
//!
//! Every per-sample message carries the sample index as its MCAP `sequence` and the sample
//! time in ns as `log_time` and `publish_time`; the data messages also carry `t_s` itself so
//! that the round trip is exact. Scene coordinates are rounded to 1 µm (display only). In
//! Foxglove, open a 3D panel with display frame `world` (the xy plane) and plot e.g.
//! `/tip.err_xy_mm[0]` or `/forces.lambda_t_true`. The field names of the data channels are those of [`Sample`].
//! A metadata record [`RUN_METADATA`] holds the scenario, the controller and the run options
//! as JSON; [`McapSink::write_metrics`] adds the metrics as [`METRICS_METADATA`].
//!
//! # Numbers
//!
//! Finite `f64` are written in Rust's shortest round-trip form and parsed back with
//! `str::parse::<f64>` (correctly rounded), so every value survives bit for bit (except the
//! payload of a NaN). JSON has no NaN or ±∞: those are written as the strings `"NaN"`,
//! `"Infinity"`, `"-Infinity"` (plots show a gap) and read back as such.
//!
//! # Crash safety
//!
//! Only closed chunks survive if the process dies. The sink closes a chunk when it exceeds
//! [`McapOptions::chunk_size`] and, at the first sample boundary after
//! [`McapOptions::flush_every`] messages, closes the chunk and flushes the file. The reader
//! reads records linearly, ignores a missing footer and stops at the first damaged record,
//! keeping every complete sample before it.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write as _};
use std::path::{Path, PathBuf};

use mcap::read::{ChunkFlattener, Options as ReadOptions};
use mcap::records::{MessageHeader, Metadata, Record};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::metrics::Metrics;
use crate::plant::Environment;
use crate::runner::{ControllerKind, RunOptions, SampleSink};
use crate::scenario::Scenario;
use crate::trace::{Sample, Trace};

/// Topic of the joint signals.
pub const TOPIC_JOINTS: &str = "/joints";
/// Topic of the tip signals.
pub const TOPIC_TIP: &str = "/tip";
/// Topic of the forces.
pub const TOPIC_FORCES: &str = "/forces";
/// Topic of the estimates.
pub const TOPIC_ESTIMATES: &str = "/estimates";
/// Topic of the chain violation and link positions.
pub const TOPIC_CHAIN: &str = "/chain";
/// Topic of the Foxglove scene (the moving parts), one message per sample.
pub const TOPIC_SCENE: &str = "/scene";
/// Topic of the static Foxglove scene (the surface), one message at the start of the file.
pub const TOPIC_ENVIRONMENT: &str = "/environment";

/// Every channel as `(topic, schema name)`: the five data channels, the scene (these six
/// are written per sample, in this order), then the environment (written once).
pub const CHANNELS: [(&str, &str); 7] = [
    (TOPIC_JOINTS, "ahpf.Joints"),
    (TOPIC_TIP, "ahpf.Tip"),
    (TOPIC_FORCES, "ahpf.Forces"),
    (TOPIC_ESTIMATES, "ahpf.Estimates"),
    (TOPIC_CHAIN, "ahpf.Chain"),
    (TOPIC_SCENE, "foxglove.SceneUpdate"),
    (TOPIC_ENVIRONMENT, "foxglove.SceneUpdate"),
];

/// Messages per sample (with [`McapOptions::scene_every`] = 1).
pub const MESSAGES_PER_SAMPLE: usize = 6;

/// Name of the metadata record holding the [`RunInfo`].
pub const RUN_METADATA: &str = "ahpf-sim.run";
/// Name of the metadata record holding the [`Metrics`].
pub const METRICS_METADATA: &str = "ahpf-sim.metrics";

/// Frame of every scene entity (the world plane, z = 0).
pub const SCENE_FRAME: &str = "world";

/// Why a trace could not be written or read.
#[derive(Debug)]
pub enum McapTraceError {
    /// File system error.
    Io(io::Error),
    /// The `mcap` crate failed.
    Mcap(mcap::McapError),
    /// The file is not an ahpf-sim trace, or a message does not parse.
    Format(String),
}

impl std::fmt::Display for McapTraceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            McapTraceError::Io(e) => write!(f, "I/O error: {e}"),
            McapTraceError::Mcap(e) => write!(f, "MCAP error: {e}"),
            McapTraceError::Format(e) => write!(f, "bad trace: {e}"),
        }
    }
}

impl std::error::Error for McapTraceError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            McapTraceError::Io(e) => Some(e),
            McapTraceError::Mcap(e) => Some(e),
            McapTraceError::Format(_) => None,
        }
    }
}

impl From<io::Error> for McapTraceError {
    fn from(e: io::Error) -> Self {
        McapTraceError::Io(e)
    }
}

impl From<mcap::McapError> for McapTraceError {
    fn from(e: mcap::McapError) -> Self {
        McapTraceError::Mcap(e)
    }
}

impl From<McapTraceError> for io::Error {
    fn from(e: McapTraceError) -> Self {
        match e {
            McapTraceError::Io(e) => e,
            e => io::Error::other(e),
        }
    }
}

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TraceCompression {
    /// Uncompressed chunks.
    None,
    /// zstd (default level), single-threaded.
    #[default]
    Zstd,
    /// lz4.
    Lz4,
}

/// How the sink writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapOptions {
    /// Target uncompressed chunk size, bytes (default 64 KiB). A chunk is closed when it has
    /// grown past this.
    pub chunk_size: u64,
    /// Close the chunk and flush the file at the first sample boundary after this many
    /// messages (default 100; 0: only when a chunk is full).
    pub flush_every: usize,
    /// Chunk compression (default zstd).
    pub compression: TraceCompression,
    /// Write the `/scene` message every this many samples (default 1: at the control rate;
    /// 0: never).
    pub scene_every: usize,
}

impl Default for McapOptions {
    fn default() -> Self {
        Self {
            chunk_size: 64 * 1024,
            flush_every: 100,
            compression: TraceCompression::Zstd,
            scene_every: 1,
        }
    }
}

/// What a trace file says about its run: stored as the metadata record [`RUN_METADATA`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The scenario.
    pub scenario: Scenario,
    /// AHPF or CHPF.
    pub controller: ControllerKind,
    /// Free-form run options (a JSON object: gains, substeps, control period, …).
    pub options: Value,
}

impl RunInfo {
    /// A scenario and controller with no options.
    pub fn new(scenario: Scenario, controller: ControllerKind) -> Self {
        Self {
            scenario,
            controller,
            options: json!({}),
        }
    }

    /// From the options of a run: the control period `dt_s` (s), `substeps`,
    /// `solver_iterations`, the retraction, and the controller, sensor and plant
    /// configurations (as Rust debug strings).
    pub fn from_options(opts: &RunOptions) -> Self {
        let options = json!({
            "dt_s": opts.plant.dt_s,
            "substeps": opts.plant.substeps,
            "solver_iterations": opts.plant.solver_iterations,
            "retraction": opts.retraction,
            "controller_config": format!("{:?}", opts.config),
            "sensors": format!("{:?}", opts.sensors),
            "plant_params": format!("{:?}", opts.plant.params),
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
}

/// What [`McapSink::finish`] reports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct McapSummary {
    /// The file.
    pub path: PathBuf,
    /// Samples written.
    pub samples: u64,
    /// Messages written (all channels, including the one environment message).
    pub messages: u64,
    /// Chunks in the file.
    pub chunks: u64,
    /// File size, bytes.
    pub bytes: u64,
}

// ---------------------------------------------------------------------------------------------
// JSON output
// ---------------------------------------------------------------------------------------------

/// Appends a number: shortest round-trip form (serde_json's, i.e. ryu's), non-finite values
/// as strings.
fn push_num(out: &mut String, x: f64) {
    if x.is_finite() {
        let mut b = [0u8; 40];
        let mut c = io::Cursor::new(&mut b[..]);
        let ok = serde_json::to_writer(&mut c, &x).is_ok();
        let n = c.position() as usize;
        match std::str::from_utf8(&b[..n]) {
            Ok(t) if ok => out.push_str(t),
            _ => {
                let _ = write!(out, "{x:?}");
            }
        }
    } else if x.is_nan() {
        out.push_str("\"NaN\"");
    } else if x > 0.0 {
        out.push_str("\"Infinity\"");
    } else {
        out.push_str("\"-Infinity\"");
    }
}

fn push_nums(out: &mut String, xs: &[f64]) {
    out.push('[');
    for (i, x) in xs.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_num(out, *x);
    }
    out.push(']');
}

/// A JSON object being written into a string.
struct Obj<'a> {
    out: &'a mut String,
    first: bool,
}

impl<'a> Obj<'a> {
    fn new(out: &'a mut String) -> Self {
        out.push('{');
        Self { out, first: true }
    }

    /// Writes `"k":` and returns the string to write the value into. `k` must not need
    /// escaping.
    fn key(&mut self, k: &str) -> &mut String {
        if !self.first {
            self.out.push(',');
        }
        self.first = false;
        self.out.push('"');
        self.out.push_str(k);
        self.out.push_str("\":");
        self.out
    }

    fn num(&mut self, k: &str, x: f64) {
        push_num(self.key(k), x);
    }

    fn nums(&mut self, k: &str, xs: &[f64]) {
        push_nums(self.key(k), xs);
    }

    fn pairs(&mut self, k: &str, xs: &[[f64; 2]]) {
        let out = self.key(k);
        out.push('[');
        for (i, p) in xs.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            push_nums(out, p);
        }
        out.push(']');
    }

    fn boolean(&mut self, k: &str, b: bool) {
        self.key(k).push_str(if b { "true" } else { "false" });
    }

    fn int(&mut self, k: &str, v: u64) {
        let _ = write!(self.key(k), "{v}");
    }

    /// A string value that needs no escaping.
    fn string(&mut self, k: &str, v: &str) {
        let out = self.key(k);
        out.push('"');
        out.push_str(v);
        out.push('"');
    }

    /// A value already serialised.
    fn raw(&mut self, k: &str, v: &str) {
        self.key(k).push_str(v);
    }

    fn end(self) {
        self.out.push('}');
    }
}

fn encode_joints(out: &mut String, s: &Sample) {
    let mut o = Obj::new(out);
    o.num("t_s", s.t_s);
    o.nums("q", &s.q);
    o.nums("qd", &s.qd);
    o.nums("tau", &s.tau);
    o.end();
}

fn encode_tip(out: &mut String, s: &Sample) {
    let mut o = Obj::new(out);
    o.num("t_s", s.t_s);
    o.nums("x_t", &s.x_t);
    o.nums("x_td", &s.x_td);
    o.nums("xd_t", &s.xd_t);
    o.nums("xd_td", &s.xd_td);
    o.nums(
        "err_xy_mm",
        &[(s.x_td[0] - s.x_t[0]) * 1e3, (s.x_td[1] - s.x_t[1]) * 1e3],
    );
    o.num("err_heading_mrad", (s.x_td[2] - s.x_t[2]) * 1e3);
    o.end();
}

fn encode_forces(out: &mut String, s: &Sample) {
    let mut o = Obj::new(out);
    o.num("t_s", s.t_s);
    o.num("lambda_id", s.lambda_id);
    o.num("lambda_td", s.lambda_td);
    o.num("lambda_i_true", s.lambda_i_true);
    o.num("lambda_i_meas", s.lambda_i_meas);
    o.num("internal_other", s.internal_other);
    o.num("lambda_t_true", s.lambda_t_true);
    o.num("lambda_t_hat", s.lambda_t_hat);
    o.num("penetration_m", s.penetration_m);
    o.nums("normal", &s.normal);
    o.boolean("in_contact", s.in_contact);
    o.num("dl_ft", s.dl_ft);
    o.num("dl_fi", s.dl_fi);
    o.end();
}

fn encode_estimates(out: &mut String, s: &Sample) {
    let mut o = Obj::new(out);
    o.num("t_s", s.t_s);
    o.nums("com_true", &s.com_true);
    o.nums("centroid_true", &s.centroid_true);
    o.nums("com_eq19", &s.com_eq19);
    o.nums("com_rls", &s.com_rls);
    o.num("mass_rls_kg", s.mass_rls_kg);
    o.nums("theta_k", &s.theta_k);
    o.nums("theta_d", &s.theta_d);
    o.nums("theta_jod", &s.theta_jod);
    o.nums("theta_ft", &s.theta_ft);
    o.nums("theta_fi", &s.theta_fi);
    o.end();
}

fn encode_chain(out: &mut String, s: &Sample) {
    let mut o = Obj::new(out);
    o.num("t_s", s.t_s);
    o.num("chain_violation_m", s.chain_violation_m);
    o.pairs("joints_xy", &s.joints_xy);
    o.end();
}

// ---------------------------------------------------------------------------------------------
// Foxglove scene
// ---------------------------------------------------------------------------------------------

const IDENTITY_POSE: &str =
    r#"{"position":{"x":0,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}}"#;
const ZERO_DURATION: &str = r#"{"sec":0,"nsec":0}"#;

/// RGBA in `[0, 1]`.
type Rgba = [f64; 4];
const ARM1: Rgba = [0.12, 0.47, 0.71, 1.0];
const ARM2: Rgba = [1.0, 0.5, 0.05, 1.0];
const OBJECT: Rgba = [0.17, 0.63, 0.17, 1.0];
const JOINT: Rgba = [0.2, 0.2, 0.2, 1.0];
const TIP: Rgba = [0.84, 0.15, 0.16, 1.0];
const TIP_DESIRED: Rgba = [0.95, 0.85, 0.1, 0.8];
const COM_TRUE: Rgba = [0.0, 0.0, 0.0, 1.0];
const COM_RLS: Rgba = [0.58, 0.4, 0.74, 0.9];
const SURFACE: Rgba = [0.5, 0.5, 0.5, 1.0];

/// A finite display value, rounded to 1e-6 (m for coordinates); magnitudes of 1e6 and more
/// (nothing the scene can show) in the exact form.
fn push_fixed(out: &mut String, x: f64) {
    if x.abs() < 1e6 {
        push_num(out, (x * 1e6).round() / 1e6);
    } else {
        push_num(out, x);
    }
}

fn push_color(out: &mut String, c: Rgba) {
    let mut o = Obj::new(out);
    o.num("r", c[0]);
    o.num("g", c[1]);
    o.num("b", c[2]);
    o.num("a", c[3]);
    o.end();
}

fn push_point(out: &mut String, p: [f64; 2]) {
    out.push_str(r#"{"x":"#);
    push_fixed(out, p[0]);
    out.push_str(r#","y":"#);
    push_fixed(out, p[1]);
    out.push_str(r#","z":0}"#);
}

/// Line types of `foxglove.LinePrimitive`.
const LINE_STRIP: u64 = 0;
const LINE_LOOP: u64 = 1;

/// A `foxglove.LinePrimitive` (thickness in m); nothing if a point is not finite.
fn push_line(
    list: &mut Vec<String>,
    kind: u64,
    thickness_m: f64,
    points: &[[f64; 2]],
    color: Rgba,
) {
    if points
        .iter()
        .any(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return;
    }
    let mut s = String::with_capacity(96 + 48 * points.len());
    let mut o = Obj::new(&mut s);
    o.int("type", kind);
    o.raw("pose", IDENTITY_POSE);
    push_fixed(o.key("thickness"), thickness_m);
    o.boolean("scale_invariant", false);
    {
        let out = o.key("points");
        out.push('[');
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            push_point(out, *p);
        }
        out.push(']');
    }
    push_color(o.key("color"), color);
    o.raw("colors", "[]");
    o.raw("indices", "[]");
    o.end();
    list.push(s);
}

/// A `foxglove.SpherePrimitive` of diameter `d` (m); nothing if the centre is not finite.
fn push_sphere(list: &mut Vec<String>, p: [f64; 2], d: f64, color: Rgba) {
    if !(p[0].is_finite() && p[1].is_finite()) {
        return;
    }
    let mut s = String::with_capacity(200);
    let mut o = Obj::new(&mut s);
    {
        let out = o.key("pose");
        let mut pose = Obj::new(out);
        push_point(pose.key("position"), p);
        pose.raw("orientation", r#"{"x":0,"y":0,"z":0,"w":1}"#);
        pose.end();
    }
    {
        let out = o.key("size");
        out.push_str(r#"{"x":"#);
        push_fixed(out, d);
        out.push_str(r#","y":"#);
        push_fixed(out, d);
        out.push_str(r#","z":"#);
        push_fixed(out, d);
        out.push('}');
    }
    push_color(o.key("color"), color);
    o.end();
    list.push(s);
}

fn push_list(out: &mut String, items: &[String]) {
    out.push('[');
    for (i, it) in items.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(it);
    }
    out.push(']');
}

/// A `foxglove.SceneEntity` with the given spheres and lines.
fn push_entity(out: &mut String, t_ns: u64, id: &str, spheres: &[String], lines: &[String]) {
    let mut o = Obj::new(out);
    {
        let mut ts = Obj::new(o.key("timestamp"));
        ts.int("sec", t_ns / 1_000_000_000);
        ts.int("nsec", t_ns % 1_000_000_000);
        ts.end();
    }
    o.string("frame_id", SCENE_FRAME);
    o.string("id", id);
    o.raw("lifetime", ZERO_DURATION);
    o.boolean("frame_locked", false);
    o.raw("metadata", "[]");
    o.raw("arrows", "[]");
    o.raw("cubes", "[]");
    push_list(o.key("spheres"), spheres);
    o.raw("cylinders", "[]");
    push_list(o.key("lines"), lines);
    o.raw("triangles", "[]");
    o.raw("texts", "[]");
    o.raw("models", "[]");
    o.end();
}

/// The surface as line primitives.
fn environment_lines(env: Environment) -> Vec<String> {
    let mut lines = Vec::new();
    match env {
        Environment::None => {}
        Environment::Flat { point, normal } => {
            let t = [-normal[1], normal[0]];
            let half = 0.6;
            let seg = |off: f64| {
                let o = [point[0] - off * normal[0], point[1] - off * normal[1]];
                [
                    [o[0] - half * t[0], o[1] - half * t[1]],
                    [o[0] + half * t[0], o[1] + half * t[1]],
                ]
            };
            push_line(&mut lines, LINE_STRIP, 0.006, &seg(0.0), SURFACE);
            // A lighter parallel line inside the environment shows which side is solid.
            push_line(
                &mut lines,
                LINE_STRIP,
                0.003,
                &seg(0.02),
                [0.5, 0.5, 0.5, 0.4],
            );
        }
        Environment::Disc { centre, radius } => {
            let n = 96;
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
                })
                .collect();
            push_line(&mut lines, LINE_LOOP, 0.006, &pts, SURFACE);
        }
    }
    lines
}

/// One `foxglove.SceneUpdate` with entity `robot`: arms, object, tip, desired tip, COMs.
fn encode_scene(out: &mut String, s: &Sample, t_ns: u64) {
    let j = &s.joints_xy;
    let mut lines = Vec::with_capacity(3);
    push_line(&mut lines, LINE_STRIP, 0.012, &j[0..4], ARM1);
    push_line(&mut lines, LINE_STRIP, 0.012, &j[4..8], ARM2);
    let tip = [s.x_t[0], s.x_t[1]];
    push_line(&mut lines, LINE_LOOP, 0.008, &[j[3], j[7], tip], OBJECT);
    let mut spheres = Vec::with_capacity(13);
    for p in j {
        push_sphere(&mut spheres, *p, 0.025, JOINT);
    }
    push_sphere(&mut spheres, tip, 0.018, TIP);
    push_sphere(&mut spheres, [s.x_td[0], s.x_td[1]], 0.014, TIP_DESIRED);
    push_sphere(&mut spheres, s.com_true, 0.016, COM_TRUE);
    push_sphere(&mut spheres, s.com_rls, 0.012, COM_RLS);
    let mut o = Obj::new(out);
    o.raw("deletions", "[]");
    {
        let list = o.key("entities");
        list.push('[');
        push_entity(list, t_ns, "robot", &spheres, &lines);
        list.push(']');
    }
    o.end();
}

/// The `foxglove.SceneUpdate` with entity `environment` (no primitives in free space).
fn encode_environment(out: &mut String, env: Environment, t_ns: u64) {
    let lines = environment_lines(env);
    let mut o = Obj::new(out);
    o.raw("deletions", "[]");
    {
        let list = o.key("entities");
        list.push('[');
        push_entity(list, t_ns, "environment", &[], &lines);
        list.push(']');
    }
    o.end();
}

// ---------------------------------------------------------------------------------------------
// Schemas
// ---------------------------------------------------------------------------------------------

fn num_s(desc: &str) -> Value {
    json!({ "type": "number", "description": desc })
}

fn arr_s(n: usize, desc: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number" }, "minItems": n, "maxItems": n, "description": desc })
}

fn schema(title: &str, desc: &str, props: Vec<(&str, Value)>) -> Vec<u8> {
    let mut p = serde_json::Map::new();
    let mut required = Vec::new();
    for (k, v) in props {
        required.push(Value::String(k.to_string()));
        p.insert(k.to_string(), v);
    }
    let v = json!({
        "title": title,
        "description": format!("{desc} Non-finite numbers are written as the strings \"NaN\", \"Infinity\", \"-Infinity\"."),
        "type": "object",
        "properties": Value::Object(p),
        "required": required,
    });
    v.to_string().into_bytes()
}

fn t_s_schema() -> (&'static str, Value) {
    ("t_s", num_s("Sample time, s"))
}

/// The JSON schema of each channel, in [`CHANNELS`] order.
fn schemas() -> [Vec<u8>; 7] {
    let xyz = "(x m, y m, θ rad)";
    let twist = "(ẋ m/s, ẏ m/s, θ̇ rad/s)";
    [
        schema(
            "ahpf.Joints",
            "Joint signals of both arms (arm 1 joints 1-3, then arm 2).",
            vec![
                t_s_schema(),
                ("q", arr_s(6, "True joint angles, rad")),
                ("qd", arr_s(6, "True joint rates, rad/s")),
                ("tau", arr_s(6, "Commanded (saturated) joint torques, N·m")),
            ],
        ),
        schema(
            "ahpf.Tip",
            "Tool tip pose and twist, true and desired.",
            vec![
                t_s_schema(),
                ("x_t", arr_s(3, &format!("True tip pose {xyz}"))),
                ("x_td", arr_s(3, &format!("Desired tip pose {xyz}"))),
                ("xd_t", arr_s(3, &format!("True tip twist {twist}"))),
                ("xd_td", arr_s(3, &format!("Desired tip twist {twist}"))),
                ("err_xy_mm", arr_s(2, "Tip position error x_td − x_t, mm")),
                (
                    "err_heading_mrad",
                    num_s("Tip heading error θ_td − θ_t, mrad"),
                ),
            ],
        ),
        schema(
            "ahpf.Forces",
            "Internal and contact forces, true and as the controller saw them.",
            vec![
                t_s_schema(),
                ("lambda_id", num_s("Desired squeeze force λ_Id, N")),
                (
                    "lambda_td",
                    num_s("Desired contact force λ_td, N (0 in free space)"),
                ),
                ("lambda_i_true", num_s("True internal (squeeze) force, N")),
                (
                    "lambda_i_meas",
                    num_s("Internal force from the controller's F/T readings, N"),
                ),
                (
                    "internal_other",
                    num_s(
                        "Norm of the true internal wrench outside the squeeze direction, N / N·m",
                    ),
                ),
                ("lambda_t_true", num_s("True contact force, N")),
                (
                    "lambda_t_hat",
                    num_s("Contact force estimated by the controller (eq. 15), N"),
                ),
                (
                    "penetration_m",
                    num_s("True tip penetration, m (≤ 0 outside)"),
                ),
                (
                    "normal",
                    arr_s(
                        2,
                        "True unit surface normal at the tip (zero in free space)",
                    ),
                ),
                (
                    "in_contact",
                    json!({ "type": "boolean", "description": "Controller's contact flag" }),
                ),
                ("dl_ft", num_s("Contact-force error integral Δλ_Ft, N·s")),
                ("dl_fi", num_s("Internal-force error integral Δλ_FI, N·s")),
            ],
        ),
        schema(
            "ahpf.Estimates",
            "Object COM and mass, true and estimated, and the adaptive parameters.",
            vec![
                t_s_schema(),
                ("com_true", arr_s(2, "True object COM, m")),
                (
                    "centroid_true",
                    arr_s(2, "Centroid of the true grasp points and tip, m"),
                ),
                ("com_eq19", arr_s(2, "COM estimate of eq. 19, m")),
                (
                    "com_rls",
                    arr_s(2, "COM identified by the wrist-wrench RLS, m"),
                ),
                (
                    "mass_rls_kg",
                    num_s("Object mass identified by the RLS, kg"),
                ),
                ("theta_k", arr_s(6, "θ̂_k, m")),
                ("theta_d", arr_s(18, "θ̂_d, arm 1 then arm 2")),
                ("theta_jod", arr_s(14, "θ̂_Jod")),
                ("theta_ft", arr_s(7, "θ̂_ft")),
                ("theta_fi", arr_s(7, "θ̂_fI")),
            ],
        ),
        schema(
            "ahpf.Chain",
            "Closed-chain constraint violation and link positions.",
            vec![
                t_s_schema(),
                (
                    "chain_violation_m",
                    num_s("Closed-chain constraint violation, m"),
                ),
                (
                    "joints_xy",
                    json!({
                        "type": "array",
                        "minItems": 8,
                        "maxItems": 8,
                        "items": arr_s(2, "(x, y), m"),
                        "description": "Arm 1 base, joints 2-3 and end-effector, then arm 2; (x, y) m"
                    }),
                ),
            ],
        ),
        scene_schema(),
        scene_schema(),
    ]
}

/// The subset of `foxglove.SceneUpdate` this writer uses (entities with spheres and lines),
/// with the field names and types of the Foxglove schema.
fn scene_schema() -> Vec<u8> {
    let number = json!({ "type": "number" });
    let vec3 = json!({ "type": "object", "properties": { "x": number, "y": number, "z": number } });
    let quat = json!({ "type": "object", "properties": { "x": number, "y": number, "z": number, "w": number } });
    let pose = json!({ "title": "foxglove.Pose", "type": "object", "properties": { "position": vec3, "orientation": quat } });
    let color = json!({ "title": "foxglove.Color", "type": "object", "properties": { "r": number, "g": number, "b": number, "a": number } });
    let time = json!({ "type": "object", "title": "time", "properties": {
        "sec": { "type": "integer", "minimum": 0 }, "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 } } });
    let duration = json!({ "type": "object", "title": "duration", "properties": {
        "sec": { "type": "integer" }, "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 } } });
    let line = json!({
        "title": "foxglove.LinePrimitive",
        "type": "object",
        "properties": {
            "type": { "title": "foxglove.LineType", "oneOf": [
                { "title": "LINE_STRIP", "const": 0 }, { "title": "LINE_LOOP", "const": 1 }, { "title": "LINE_LIST", "const": 2 } ] },
            "pose": pose,
            "thickness": number,
            "scale_invariant": { "type": "boolean" },
            "points": { "type": "array", "items": { "title": "foxglove.Point3", "type": "object", "properties": { "x": number, "y": number, "z": number } } },
            "color": color,
            "colors": { "type": "array", "items": color },
            "indices": { "type": "array", "items": { "type": "integer", "minimum": 0 } }
        }
    });
    let sphere = json!({
        "title": "foxglove.SpherePrimitive",
        "type": "object",
        "properties": { "pose": pose, "size": vec3, "color": color }
    });
    let empty = json!({ "type": "array", "items": { "type": "object" } });
    let v = json!({
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene (subset of the Foxglove schema used by ahpf-sim)",
        "type": "object",
        "properties": {
            "deletions": empty,
            "entities": { "type": "array", "items": {
                "title": "foxglove.SceneEntity",
                "type": "object",
                "properties": {
                    "timestamp": time,
                    "frame_id": { "type": "string" },
                    "id": { "type": "string" },
                    "lifetime": duration,
                    "frame_locked": { "type": "boolean" },
                    "metadata": { "type": "array", "items": { "type": "object", "properties": {
                        "key": { "type": "string" }, "value": { "type": "string" } } } },
                    "arrows": empty, "cubes": empty,
                    "spheres": { "type": "array", "items": sphere },
                    "cylinders": empty,
                    "lines": { "type": "array", "items": line },
                    "triangles": empty, "texts": empty, "models": empty
                }
            } }
        }
    });
    v.to_string().into_bytes()
}

// ---------------------------------------------------------------------------------------------
// Writer
// ---------------------------------------------------------------------------------------------

/// Writes a run to an MCAP file while it goes (see the [module docs](self)).
pub struct McapSink {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channel_ids: [u16; 7],
    opts: McapOptions,
    buf: String,
    samples: u64,
    messages: u64,
    since_flush: usize,
}

/// Sample time (s) to MCAP time (ns), 0 for negative or NaN times.
pub fn time_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().max(0.0) as u64
}

impl McapSink {
    /// Creates (truncates) `path`, writes the header, the channels, the [`RunInfo`] and the
    /// environment scene, and flushes them to disk.
    pub fn create(
        path: impl AsRef<Path>,
        info: &RunInfo,
        opts: McapOptions,
    ) -> Result<Self, McapTraceError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path)?;
        let compression = match opts.compression {
            TraceCompression::None => None,
            TraceCompression::Zstd => Some(mcap::Compression::Zstd),
            TraceCompression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let mut writer = mcap::WriteOptions::new()
            .profile("")
            .library(concat!(
                "ahpf-sim/",
                env!("CARGO_PKG_VERSION"),
                " mcap-rust/0.26"
            ))
            .compression(compression)
            .compression_threads(0)
            .chunk_size(Some(opts.chunk_size.max(1)))
            .create(BufWriter::with_capacity(256 * 1024, file))?;
        let mut channel_ids = [0u16; 7];
        let no_metadata = BTreeMap::new();
        for (k, ((topic, name), data)) in CHANNELS.iter().zip(schemas()).enumerate() {
            let sid = writer.add_schema(name, "jsonschema", &data)?;
            channel_ids[k] = writer.add_channel(sid, topic, "json", &no_metadata)?;
        }
        let mut meta = BTreeMap::new();
        meta.insert(
            "scenario".to_string(),
            serde_json::to_string(&info.scenario).map_err(fmt_err)?,
        );
        meta.insert("controller".to_string(), info.controller.name().to_string());
        meta.insert("options".to_string(), info.options.to_string());
        meta.insert(
            "writer".to_string(),
            concat!("ahpf-sim ", env!("CARGO_PKG_VERSION")).to_string(),
        );
        writer.write_metadata(&Metadata {
            name: RUN_METADATA.to_string(),
            metadata: meta,
        })?;
        let mut sink = Self {
            writer,
            path,
            channel_ids,
            opts,
            buf: String::with_capacity(8 * 1024),
            samples: 0,
            messages: 0,
            since_flush: 0,
        };
        encode_environment(&mut sink.buf, info.scenario.environment(), 0);
        sink.put(6, 0, 0)?;
        sink.flush()?;
        Ok(sink)
    }

    /// Writes one sample: one message on each data channel, and the scene (see
    /// [`McapOptions::scene_every`]).
    pub fn write_sample(&mut self, s: &Sample) -> Result<(), McapTraceError> {
        let t_ns = time_ns(s.t_s);
        let sequence = u32::try_from(self.samples).unwrap_or(u32::MAX);
        let encoders: [fn(&mut String, &Sample); 5] = [
            encode_joints,
            encode_tip,
            encode_forces,
            encode_estimates,
            encode_chain,
        ];
        for (k, enc) in encoders.iter().enumerate() {
            self.buf.clear();
            enc(&mut self.buf, s);
            self.put(k, sequence, t_ns)?;
        }
        let every = self.opts.scene_every;
        if every > 0 && self.samples.is_multiple_of(every as u64) {
            self.buf.clear();
            encode_scene(&mut self.buf, s, t_ns);
            self.put(5, sequence, t_ns)?;
        }
        self.samples += 1;
        if self.opts.flush_every > 0 && self.since_flush >= self.opts.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    fn put(&mut self, k: usize, sequence: u32, t_ns: u64) -> Result<(), McapTraceError> {
        let header = MessageHeader {
            channel_id: self.channel_ids[k],
            sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.writer
            .write_to_known_channel(&header, self.buf.as_bytes())?;
        self.messages += 1;
        self.since_flush += 1;
        Ok(())
    }

    /// Closes the current chunk and flushes the file to the operating system.
    pub fn flush(&mut self) -> Result<(), McapTraceError> {
        self.writer.flush()?;
        self.since_flush = 0;
        Ok(())
    }

    /// Stores the run's metrics as the metadata record [`METRICS_METADATA`] (key `json`).
    pub fn write_metrics(&mut self, m: &Metrics) -> Result<(), McapTraceError> {
        let mut meta = BTreeMap::new();
        meta.insert(
            "json".to_string(),
            serde_json::to_string(m).map_err(fmt_err)?,
        );
        self.writer.write_metadata(&Metadata {
            name: METRICS_METADATA.to_string(),
            metadata: meta,
        })?;
        Ok(())
    }

    /// Samples written so far.
    pub fn samples_written(&self) -> u64 {
        self.samples
    }

    /// Messages written so far (all channels, including the environment message).
    pub fn messages_written(&self) -> u64 {
        self.messages
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the summary section and footer and closes the file. (Dropping the sink without
    /// calling this also finishes the file, silently ignoring errors.)
    pub fn finish(mut self) -> Result<McapSummary, McapTraceError> {
        let summary = self.writer.finish()?;
        let chunks = summary
            .stats
            .as_ref()
            .map_or(summary.chunk_indexes.len() as u64, |s| {
                u64::from(s.chunk_count)
            });
        let mut inner = self.writer.into_inner();
        inner.flush()?;
        let file = inner
            .into_inner()
            .map_err(|e| McapTraceError::Io(e.into_error()))?;
        let bytes = file.metadata()?.len();
        Ok(McapSummary {
            path: self.path,
            samples: self.samples,
            messages: self.messages,
            chunks,
            bytes,
        })
    }

    /// Writes a whole trace to `path` in one go.
    pub fn write_trace(
        path: impl AsRef<Path>,
        info: &RunInfo,
        opts: McapOptions,
        trace: &Trace,
    ) -> Result<McapSummary, McapTraceError> {
        let mut sink = Self::create(path, info, opts)?;
        for s in trace.samples() {
            sink.write_sample(&s)?;
        }
        sink.finish()
    }
}

impl SampleSink for McapSink {
    fn write(&mut self, sample: &Sample) -> io::Result<()> {
        self.write_sample(sample).map_err(io::Error::from)
    }
}

fn fmt_err(e: impl std::fmt::Display) -> McapTraceError {
    McapTraceError::Format(e.to_string())
}

// ---------------------------------------------------------------------------------------------
// JSON input: a small parser that keeps numbers exact (`str::parse::<f64>`).
// ---------------------------------------------------------------------------------------------

#[derive(Debug)]
enum J<'a> {
    Num(f64),
    Str(&'a str),
    Bool(bool),
    Null,
    Arr(Vec<J<'a>>),
    Obj(Vec<(&'a str, J<'a>)>),
}

struct Parser<'a> {
    s: &'a str,
    i: usize,
}

impl<'a> Parser<'a> {
    fn err(&self, what: &str) -> McapTraceError {
        McapTraceError::Format(format!("JSON: {what} at byte {}", self.i))
    }

    fn ws(&mut self) {
        let b = self.s.as_bytes();
        while self.i < b.len() && matches!(b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.s.as_bytes().get(self.i).copied()
    }

    fn expect(&mut self, c: u8) -> Result<(), McapTraceError> {
        self.ws();
        if self.peek() == Some(c) {
            self.i += 1;
            Ok(())
        } else {
            Err(self.err(&format!("expected '{}'", c as char)))
        }
    }

    /// A string's raw contents (escapes are kept as written: only our keys and the
    /// non-finite markers are ever looked at).
    fn string(&mut self) -> Result<&'a str, McapTraceError> {
        self.expect(b'"')?;
        let b = self.s.as_bytes();
        let start = self.i;
        while self.i < b.len() {
            match b[self.i] {
                b'"' => {
                    let v = &self.s[start..self.i];
                    self.i += 1;
                    return Ok(v);
                }
                b'\\' => self.i += 2,
                _ => self.i += 1,
            }
        }
        Err(self.err("unterminated string"))
    }

    fn literal(&mut self, word: &str, v: J<'a>) -> Result<J<'a>, McapTraceError> {
        if self.s[self.i..].starts_with(word) {
            self.i += word.len();
            Ok(v)
        } else {
            Err(self.err("bad literal"))
        }
    }

    fn value(&mut self) -> Result<J<'a>, McapTraceError> {
        self.ws();
        match self.peek() {
            Some(b'{') => {
                self.i += 1;
                let mut fields = Vec::new();
                self.ws();
                if self.peek() == Some(b'}') {
                    self.i += 1;
                    return Ok(J::Obj(fields));
                }
                loop {
                    self.ws();
                    let k = self.string()?;
                    self.expect(b':')?;
                    fields.push((k, self.value()?));
                    self.ws();
                    match self.peek() {
                        Some(b',') => self.i += 1,
                        Some(b'}') => {
                            self.i += 1;
                            return Ok(J::Obj(fields));
                        }
                        _ => return Err(self.err("expected ',' or '}'")),
                    }
                }
            }
            Some(b'[') => {
                self.i += 1;
                let mut items = Vec::new();
                self.ws();
                if self.peek() == Some(b']') {
                    self.i += 1;
                    return Ok(J::Arr(items));
                }
                loop {
                    items.push(self.value()?);
                    self.ws();
                    match self.peek() {
                        Some(b',') => self.i += 1,
                        Some(b']') => {
                            self.i += 1;
                            return Ok(J::Arr(items));
                        }
                        _ => return Err(self.err("expected ',' or ']'")),
                    }
                }
            }
            Some(b'"') => Ok(J::Str(self.string()?)),
            Some(b't') => self.literal("true", J::Bool(true)),
            Some(b'f') => self.literal("false", J::Bool(false)),
            Some(b'n') => self.literal("null", J::Null),
            Some(c) if c == b'-' || c.is_ascii_digit() => {
                let b = self.s.as_bytes();
                let start = self.i;
                while self.i < b.len()
                    && matches!(b[self.i], b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E')
                {
                    self.i += 1;
                }
                self.s[start..self.i]
                    .parse::<f64>()
                    .map(J::Num)
                    .map_err(|_| self.err("bad number"))
            }
            _ => Err(self.err("unexpected character")),
        }
    }
}

fn parse_object(data: &[u8]) -> Result<Vec<(&str, J<'_>)>, McapTraceError> {
    let s = std::str::from_utf8(data)
        .map_err(|e| McapTraceError::Format(format!("message is not UTF-8: {e}")))?;
    let mut p = Parser { s, i: 0 };
    let v = p.value()?;
    p.ws();
    if p.i != s.len() {
        return Err(p.err("trailing characters"));
    }
    match v {
        J::Obj(f) => Ok(f),
        _ => Err(McapTraceError::Format(
            "message is not a JSON object".into(),
        )),
    }
}

fn field<'o, 'a>(obj: &'o [(&'a str, J<'a>)], key: &str) -> Result<&'o J<'a>, McapTraceError> {
    obj.iter()
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
        .ok_or_else(|| McapTraceError::Format(format!("missing field `{key}`")))
}

fn as_f64(v: &J<'_>, key: &str) -> Result<f64, McapTraceError> {
    match v {
        J::Num(x) => Ok(*x),
        J::Str("NaN") | J::Null => Ok(f64::NAN),
        J::Str("Infinity") => Ok(f64::INFINITY),
        J::Str("-Infinity") => Ok(f64::NEG_INFINITY),
        _ => Err(McapTraceError::Format(format!(
            "field `{key}` is not a number"
        ))),
    }
}

fn get_f64(obj: &[(&str, J<'_>)], key: &str) -> Result<f64, McapTraceError> {
    as_f64(field(obj, key)?, key)
}

fn as_arr<const N: usize>(v: &J<'_>, key: &str) -> Result<[f64; N], McapTraceError> {
    match v {
        J::Arr(items) if items.len() == N => {
            let mut out = [0.0; N];
            for (o, it) in out.iter_mut().zip(items) {
                *o = as_f64(it, key)?;
            }
            Ok(out)
        }
        _ => Err(McapTraceError::Format(format!(
            "field `{key}` is not an array of {N} numbers"
        ))),
    }
}

fn get_arr<const N: usize>(obj: &[(&str, J<'_>)], key: &str) -> Result<[f64; N], McapTraceError> {
    as_arr(field(obj, key)?, key)
}

fn get_pairs<const N: usize>(
    obj: &[(&str, J<'_>)],
    key: &str,
) -> Result<[[f64; 2]; N], McapTraceError> {
    match field(obj, key)? {
        J::Arr(items) if items.len() == N => {
            let mut out = [[0.0; 2]; N];
            for (o, it) in out.iter_mut().zip(items) {
                *o = as_arr::<2>(it, key)?;
            }
            Ok(out)
        }
        _ => Err(McapTraceError::Format(format!(
            "field `{key}` is not an array of {N} pairs"
        ))),
    }
}

fn get_bool(obj: &[(&str, J<'_>)], key: &str) -> Result<bool, McapTraceError> {
    match field(obj, key)? {
        J::Bool(b) => Ok(*b),
        _ => Err(McapTraceError::Format(format!(
            "field `{key}` is not a boolean"
        ))),
    }
}

/// Fills the fields carried by data channel `k` (index into [`CHANNELS`]).
fn decode_into(k: usize, data: &[u8], s: &mut Sample) -> Result<(), McapTraceError> {
    let o = parse_object(data)?;
    let o = o.as_slice();
    match k {
        0 => {
            s.t_s = get_f64(o, "t_s")?;
            s.q = get_arr(o, "q")?;
            s.qd = get_arr(o, "qd")?;
            s.tau = get_arr(o, "tau")?;
        }
        1 => {
            s.x_t = get_arr(o, "x_t")?;
            s.x_td = get_arr(o, "x_td")?;
            s.xd_t = get_arr(o, "xd_t")?;
            s.xd_td = get_arr(o, "xd_td")?;
        }
        2 => {
            s.lambda_id = get_f64(o, "lambda_id")?;
            s.lambda_td = get_f64(o, "lambda_td")?;
            s.lambda_i_true = get_f64(o, "lambda_i_true")?;
            s.lambda_i_meas = get_f64(o, "lambda_i_meas")?;
            s.internal_other = get_f64(o, "internal_other")?;
            s.lambda_t_true = get_f64(o, "lambda_t_true")?;
            s.lambda_t_hat = get_f64(o, "lambda_t_hat")?;
            s.penetration_m = get_f64(o, "penetration_m")?;
            s.normal = get_arr(o, "normal")?;
            s.in_contact = get_bool(o, "in_contact")?;
            s.dl_ft = get_f64(o, "dl_ft")?;
            s.dl_fi = get_f64(o, "dl_fi")?;
        }
        3 => {
            s.com_true = get_arr(o, "com_true")?;
            s.centroid_true = get_arr(o, "centroid_true")?;
            s.com_eq19 = get_arr(o, "com_eq19")?;
            s.com_rls = get_arr(o, "com_rls")?;
            s.mass_rls_kg = get_f64(o, "mass_rls_kg")?;
            s.theta_k = get_arr(o, "theta_k")?;
            s.theta_d = get_arr(o, "theta_d")?;
            s.theta_jod = get_arr(o, "theta_jod")?;
            s.theta_ft = get_arr(o, "theta_ft")?;
            s.theta_fi = get_arr(o, "theta_fi")?;
        }
        4 => {
            s.chain_violation_m = get_f64(o, "chain_violation_m")?;
            s.joints_xy = get_pairs(o, "joints_xy")?;
        }
        _ => {}
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Reader
// ---------------------------------------------------------------------------------------------

/// A trace file read back.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceFile {
    /// The run's description, if the metadata record was read.
    pub info: Option<RunInfo>,
    /// The run's metrics, if they were stored.
    pub metrics: Option<Metrics>,
    /// Every complete sample (all five data channels present), from the first on.
    pub trace: Trace,
    /// Messages read, on every channel.
    pub messages: u64,
    /// Messages read per topic.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// Whether the data section was read to its end (false for a truncated or damaged file).
    pub complete: bool,
    /// What stopped the reading early, if anything.
    pub stopped_by: Option<String>,
}

/// Reads a trace written by [`McapSink`] into a [`Trace`]. Tolerates a truncated file: every
/// sample whose messages all lie in complete chunks is recovered.
pub fn read_trace(path: impl AsRef<Path>) -> Result<Trace, McapTraceError> {
    Ok(read_trace_file(path)?.trace)
}

/// Like [`read_trace`], with the metadata and what the reader saw.
pub fn read_trace_file(path: impl AsRef<Path>) -> Result<TraceFile, McapTraceError> {
    let data = std::fs::read(path)?;
    read_trace_bytes(&data)
}

/// [`read_trace_file`] on a file already in memory.
pub fn read_trace_bytes(data: &[u8]) -> Result<TraceFile, McapTraceError> {
    if data.len() < mcap::MAGIC.len() || &data[..mcap::MAGIC.len()] != mcap::MAGIC {
        return Err(McapTraceError::Format(
            "not an MCAP file (bad start magic)".into(),
        ));
    }
    let records = ChunkFlattener::new_with_options(data, ReadOptions::IgnoreEndMagic.into())?;
    // channel id → index into CHANNELS (None: unknown topic)
    let mut channels: BTreeMap<u16, Option<usize>> = BTreeMap::new();
    let mut partial: BTreeMap<u32, (Sample, u8)> = BTreeMap::new();
    let mut info = None;
    let mut metrics = None;
    let mut messages = 0u64;
    let mut per_topic: BTreeMap<String, u64> = BTreeMap::new();
    let mut complete = false;
    let mut stopped_by = None;
    for rec in records {
        let rec = match rec {
            Ok(r) => r,
            Err(e) => {
                stopped_by = Some(e.to_string());
                break;
            }
        };
        match rec {
            Record::Channel(c) => {
                let k = CHANNELS.iter().position(|(t, _)| *t == c.topic);
                channels.insert(c.id, k);
            }
            Record::Message { header, data } => {
                messages += 1;
                let Some(&k) = channels.get(&header.channel_id) else {
                    return Err(McapTraceError::Format(format!(
                        "message on unknown channel {}",
                        header.channel_id
                    )));
                };
                if let Some(k) = k {
                    *per_topic.entry(CHANNELS[k].0.to_string()).or_insert(0) += 1;
                    if k < 5 {
                        let entry = partial
                            .entry(header.sequence)
                            .or_insert_with(|| (Sample::default(), 0));
                        decode_into(k, &data, &mut entry.0)?;
                        entry.1 |= 1 << k;
                    }
                } else {
                    *per_topic
                        .entry(format!("channel {}", header.channel_id))
                        .or_insert(0) += 1;
                }
            }
            Record::Metadata(m) if m.name == RUN_METADATA => {
                let get = |k: &str| {
                    m.metadata
                        .get(k)
                        .ok_or_else(|| McapTraceError::Format(format!("run metadata lacks `{k}`")))
                };
                let scenario: Scenario = serde_json::from_str(get("scenario")?).map_err(fmt_err)?;
                let controller = ControllerKind::parse(get("controller")?).ok_or_else(|| {
                    McapTraceError::Format("unknown controller in the run metadata".into())
                })?;
                let options: Value = serde_json::from_str(get("options")?).map_err(fmt_err)?;
                info = Some(RunInfo {
                    scenario,
                    controller,
                    options,
                });
            }
            Record::Metadata(m) if m.name == METRICS_METADATA => {
                if let Some(j) = m.metadata.get("json") {
                    metrics = Some(serde_json::from_str(j).map_err(fmt_err)?);
                }
            }
            Record::DataEnd(_) => {
                complete = true;
                break;
            }
            _ => {}
        }
    }
    let mut trace = Trace::default();
    for (expected, (seq, (s, mask))) in partial.iter().enumerate() {
        if *seq as usize != expected || *mask != 0b1_1111 {
            break;
        }
        trace.push(s);
    }
    Ok(TraceFile {
        info,
        metrics,
        trace,
        messages,
        messages_per_topic: per_topic,
        complete,
        stopped_by,
    })
}
