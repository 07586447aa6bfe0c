//! [`McapSink`]: writes a run to an MCAP file while it goes (see the [module docs](super)).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Write as _};
use std::path::{Path, PathBuf};

use ::mcap::records::{MessageHeader, Metadata};

use super::{
    CHANNELS, ENVIRONMENT_CHANNEL, METRICS_METADATA, McapTraceError, RUN_METADATA, RunInfo,
    channel_specs, encode_sample, fmt_err, scene,
};
use crate::metrics::Metrics;
use crate::runner::SampleSink;
use crate::trace::{Sample, Trace};

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TraceCompression {
    /// Uncompressed chunks.
    None,
    /// zstd (default level), single-threaded.
    #[default]
    Zstd,
    /// lz4 (the `lz4` feature).
    #[cfg(feature = "lz4")]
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

/// Sample time (s) to MCAP time (ns), 0 for negative or NaN times.
pub fn time_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().max(0.0) as u64
}

/// Whether sample number `k` carries a scene message.
pub(crate) fn has_scene(k: u64, scene_every: usize) -> bool {
    scene_every > 0 && k.is_multiple_of(scene_every as u64)
}

/// Writes a run to an MCAP file while it goes (see the [module docs](super)).
pub struct McapSink {
    writer: ::mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channel_ids: [u16; CHANNELS.len()],
    opts: McapOptions,
    buf: Vec<u8>,
    samples: u64,
    messages: u64,
    since_flush: usize,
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
            TraceCompression::Zstd => Some(::mcap::Compression::Zstd),
            #[cfg(feature = "lz4")]
            TraceCompression::Lz4 => Some(::mcap::Compression::Lz4),
        };
        let mut writer = ::mcap::WriteOptions::new()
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
        let mut channel_ids = [0u16; CHANNELS.len()];
        let no_metadata = BTreeMap::new();
        for (id, c) in channel_ids.iter_mut().zip(channel_specs()) {
            let sid = writer.add_schema(c.schema_name, &c.schema_encoding, &c.schema)?;
            *id = writer.add_channel(sid, c.topic, &c.message_encoding, &no_metadata)?;
        }
        writer.write_metadata(&Metadata {
            name: RUN_METADATA.to_string(),
            metadata: info.to_metadata()?,
        })?;
        let mut sink = Self {
            writer,
            path,
            channel_ids,
            opts,
            buf: Vec::with_capacity(8 * 1024),
            samples: 0,
            messages: 0,
            since_flush: 0,
        };
        let mut buf = std::mem::take(&mut sink.buf);
        scene::encode(
            &scene::environment_scene(info.scenario.surface(), 0),
            &mut buf,
        )?;
        sink.put(ENVIRONMENT_CHANNEL, 0, 0, &buf)?;
        sink.buf = buf;
        sink.flush()?;
        Ok(sink)
    }

    /// Writes one sample: one message on each data channel, and the scene (see
    /// [`McapOptions::scene_every`]).
    pub fn write_sample(&mut self, s: &Sample) -> Result<(), McapTraceError> {
        let t_ns = time_ns(s.t_s);
        let sequence = u32::try_from(self.samples).unwrap_or(u32::MAX);
        let with_scene = has_scene(self.samples, self.opts.scene_every);
        let mut buf = std::mem::take(&mut self.buf);
        let r = encode_sample(s, with_scene, &mut buf, |k, data| {
            self.put(k, sequence, t_ns, data)
        });
        self.buf = buf;
        r?;
        self.samples += 1;
        if self.opts.flush_every > 0 && self.since_flush >= self.opts.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    fn put(
        &mut self,
        k: usize,
        sequence: u32,
        t_ns: u64,
        data: &[u8],
    ) -> Result<(), McapTraceError> {
        let header = MessageHeader {
            channel_id: self.channel_ids[k],
            sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.writer.write_to_known_channel(&header, data)?;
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
