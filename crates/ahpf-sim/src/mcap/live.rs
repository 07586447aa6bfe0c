//! [`LiveSink`]: serves a run's channels (the same topics, schemas and messages as the MCAP
//! file) over the Foxglove WebSocket protocol while the run goes, with the foxglove crate's
//! server. Open it in Foxglove: "Open connection" → "Foxglove WebSocket" →
//! `ws://127.0.0.1:8765` (see `docs/traces.md`).

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxglove::{
    Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};

use super::writer::has_scene;
use super::{
    ENVIRONMENT_CHANNEL, McapTraceError, RunInfo, channel_specs, encode_sample, scene, time_ns,
};
use crate::runner::SampleSink;
use crate::trace::Sample;

/// The default address: loopback, Foxglove's default port.
pub const DEFAULT_LIVE_ADDR: &str = "127.0.0.1:8765";

/// The environment message is repeated every this many samples (1 s at the 1 ms control
/// period), so that a client connecting late still draws the surface.
const ENVIRONMENT_EVERY: u64 = 1000;

/// After the first subscription, how long [`LiveSink::wait_for_subscriber`] waits for the
/// client's others (a client subscribes to its channels in one go).
pub const SUBSCRIBE_SETTLE: Duration = Duration::from_millis(200);

/// How the live server runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveOptions {
    /// Address to listen on (default [`DEFAULT_LIVE_ADDR`]; port 0: any free port).
    pub addr: SocketAddr,
    /// Pace the run to the wall clock (sample time = time since the run started), or send as
    /// fast as the simulation goes (default; a slow client then drops the oldest messages).
    pub realtime: bool,
    /// Send the scene every this many samples (default 1; 0: never).
    pub scene_every: usize,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            addr: SocketAddr::from(([127, 0, 0, 1], 8765)),
            realtime: false,
            scene_every: 1,
        }
    }
}

fn live_err(e: impl std::fmt::Display) -> McapTraceError {
    McapTraceError::Io(std::io::Error::other(format!("live server: {e}")))
}

/// A Foxglove WebSocket server carrying the trace channels (see the [module docs](self)).
pub struct LiveSink {
    // Dropping the context closes the channels; kept for as long as the server runs.
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: Vec<Arc<RawChannel>>,
    opts: LiveOptions,
    buf: Vec<u8>,
    environment: Vec<u8>,
    samples: u64,
    started: Option<(Instant, f64)>,
}

impl LiveSink {
    /// Binds the server and advertises every channel.
    pub fn start(opts: LiveOptions) -> Result<Self, McapTraceError> {
        let context = Context::new();
        let mut channels = Vec::new();
        for c in channel_specs() {
            let schema = Schema::new(c.schema_name, c.schema_encoding, c.schema);
            let ch = context
                .channel_builder(c.topic)
                .message_encoding(c.message_encoding)
                .schema(schema)
                .build_raw()
                .map_err(live_err)?;
            channels.push(ch);
        }
        let server = WebSocketServer::new()
            .name(concat!("ahpf-sim ", env!("CARGO_PKG_VERSION")))
            .bind(opts.addr.ip().to_string(), opts.addr.port())
            .context(&context)
            .start_blocking()
            .map_err(live_err)?;
        Ok(Self {
            _context: context,
            server: Some(server),
            channels,
            opts,
            buf: Vec::with_capacity(8 * 1024),
            environment: Vec::new(),
            samples: 0,
            started: None,
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, WebSocketServerHandle::port)
    }

    /// The address to give Foxglove, `ws://host:port`.
    pub fn url(&self) -> String {
        format!("ws://{}:{}", self.opts.addr.ip(), self.port())
    }

    /// Whether a client subscribes to at least one channel.
    pub fn has_subscriber(&self) -> bool {
        self.channels.iter().any(|c| c.has_sinks())
    }

    /// Waits until a client subscribes to a channel, at most `timeout` (forever: `None`),
    /// then [`SUBSCRIBE_SETTLE`] more for its other subscriptions. Returns whether one did.
    pub fn wait_for_subscriber(&self, timeout: Option<Duration>) -> bool {
        let start = Instant::now();
        while !self.has_subscriber() {
            if timeout.is_some_and(|t| start.elapsed() >= t) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(SUBSCRIBE_SETTLE);
        true
    }

    /// Starts a new run on the same channels: tells the clients to reset (the sample time
    /// starts again at 0) and sends the run's environment.
    pub fn begin_run(&mut self, info: &RunInfo) -> Result<(), McapTraceError> {
        if let Some(s) = &self.server
            && self.samples > 0
        {
            s.clear_session(None);
        }
        self.samples = 0;
        self.started = None;
        scene::encode(
            &scene::environment_scene(info.scenario.surface(), 0),
            &mut self.environment,
        )?;
        self.channels[ENVIRONMENT_CHANNEL]
            .log_with_meta(&self.environment, PartialMetadata::with_log_time(0u64));
        Ok(())
    }

    /// Sends one sample (pacing it first with [`LiveOptions::realtime`]).
    pub fn write_sample(&mut self, s: &Sample) -> Result<(), McapTraceError> {
        if self.opts.realtime && s.t_s.is_finite() {
            let (start, t0) = *self.started.get_or_insert((Instant::now(), s.t_s));
            let due = Duration::from_secs_f64((s.t_s - t0).max(0.0));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        let t_ns = time_ns(s.t_s);
        let meta = PartialMetadata::with_log_time(t_ns);
        let with_scene = has_scene(self.samples, self.opts.scene_every);
        let channels = &self.channels;
        encode_sample(s, with_scene, &mut self.buf, |k, data| {
            channels[k].log_with_meta(data, meta);
            Ok::<(), McapTraceError>(())
        })?;
        if self.samples.is_multiple_of(ENVIRONMENT_EVERY) && !self.environment.is_empty() {
            self.channels[ENVIRONMENT_CHANNEL].log_with_meta(&self.environment, meta);
        }
        self.samples += 1;
        Ok(())
    }

    /// Samples sent in the current run.
    pub fn samples_written(&self) -> u64 {
        self.samples
    }

    /// Stops the server, waiting up to `grace` first for the clients' queues to drain.
    pub fn stop(mut self, grace: Duration) {
        std::thread::sleep(grace);
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}

impl SampleSink for LiveSink {
    fn write(&mut self, sample: &Sample) -> std::io::Result<()> {
        self.write_sample(sample).map_err(std::io::Error::from)
    }
}
