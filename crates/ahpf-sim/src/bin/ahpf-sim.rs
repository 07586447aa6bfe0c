//! `ahpf-sim`: runs the paper's scenarios closed-loop and prints their metrics.
//!
//! ```text
//! ahpf-sim run --scenario S1|S2|S3 --controller ahpf|chpf [OPTIONS]
//! ahpf-sim run --all [OPTIONS]
//! ```
//!
//! Exit status: 0 when every run finished, 1 when a run faulted or failed (the other runs
//! still go), 2 for bad arguments.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use ahpf_sim::limits::{MAX_DURATION_S, MAX_SUBSTEPS};
use ahpf_sim::mcap::live::DEFAULT_LIVE_ADDR;
use ahpf_sim::mcap::{LiveOptions, LiveSink, McapOptions, McapSink, McapSummary, RunInfo};
use ahpf_sim::metrics::markdown_table;
use ahpf_sim::plant::PlantLayout;
use ahpf_sim::runner::SampleSink;
use ahpf_sim::scenario::OffsetStart;
use ahpf_sim::{Metrics, Preset, RunOptions, Sample, ScenarioId, Scheme, Simulation};
use clap::{ArgGroup, Args, Parser, Subcommand};
use serde_json::json;

/// Runs the paper's scenarios closed-loop in the rapier2d simulator and prints the metrics
/// (window [5, 10] s).
#[derive(Debug, Parser)]
#[command(
    name = "ahpf-sim",
    version,
    after_help = "Exit status: 0 all runs finished, 1 a run faulted or failed, 2 bad arguments."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one scenario with one controller, or all six combinations.
    Run(RunArgs),
}

/// What `run` is asked for.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("which").required(true).args(["scenario", "all"])))]
struct RunArgs {
    /// The scenario.
    #[arg(long, value_enum, ignore_case = true, requires = "controller")]
    scenario: Option<ScenarioId>,
    /// The controller.
    #[arg(long, value_enum, ignore_case = true, requires = "scenario")]
    controller: Option<Scheme>,
    /// Run the six combinations S1..S3 x ahpf, chpf.
    #[arg(long, conflicts_with_all = ["scenario", "controller"])]
    all: bool,
    /// Write one MCAP trace per run to DIR/<scenario>_<controller>.mcap.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// One JSON object per run and line on stdout instead of a table.
    #[arg(long)]
    json: bool,
    /// Controller gains.
    #[arg(long, value_enum, ignore_case = true, default_value_t = Preset::default())]
    gains: Preset,
    /// Physics substeps per 1 ms control period, 1 to 1000 (default: the layout's, 1 in
    /// layout A, 2 in layout C).
    #[arg(long, value_name = "N", value_parser = parse_substeps)]
    substeps: Option<usize>,
    /// rapier PGS iterations per substep, 1 to 100 (default: the layout's, 24 in layout A, 8
    /// in layout C).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=100))]
    solver_iterations: Option<u16>,
    /// Joint layout of the rapier plant (default: impulse, layout A), at its own default
    /// resolution unless --substeps or --solver-iterations say otherwise.
    #[arg(long, value_enum)]
    layout: Option<PlantLayout>,
    /// Apply the trajectories' start offsets as a raw step at t = 0 (default: blended in
    /// over 1 s).
    #[arg(long)]
    raw_step: bool,
    /// Run length in seconds, (0, 3600] (default: the scenario's, 10).
    #[arg(long, value_name = "S", value_parser = parse_duration)]
    duration: Option<f64>,
    /// With --out: report on stderr every N samples handed to the MCAP writer.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    progress: Option<u64>,
    /// Serve the run's channels over the Foxglove WebSocket protocol at ADDR while it goes
    /// (default 127.0.0.1:8765; port 0: any free port). The first run waits for a client.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_LIVE_ADDR)]
    live: Option<SocketAddr>,
    /// With --live: pace the run to the wall clock (default: as fast as it goes).
    #[arg(long, requires = "live")]
    realtime: bool,
    /// With --live: wait at most this many seconds for a client before the first run
    /// (default: until one subscribes; 0: do not wait).
    #[arg(long, value_name = "S", requires = "live", value_parser = parse_wait)]
    live_wait: Option<f64>,
}

fn parse_substeps(v: &str) -> Result<usize, String> {
    let n: usize = v
        .parse()
        .map_err(|_| format!("`{v}` is not a positive integer"))?;
    if n == 0 || n > MAX_SUBSTEPS {
        return Err(format!("{n} is out of range (1 to {MAX_SUBSTEPS})"));
    }
    Ok(n)
}

fn seconds(v: &str) -> Result<f64, String> {
    v.parse()
        .map_err(|_| format!("`{v}` is not a number of seconds"))
}

fn parse_duration(v: &str) -> Result<f64, String> {
    let d = seconds(v)?;
    if !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S) {
        return Err(format!("{d} is out of range (0 to {MAX_DURATION_S} s)"));
    }
    Ok(d)
}

fn parse_wait(v: &str) -> Result<f64, String> {
    let d = seconds(v)?;
    if !(d.is_finite() && d >= 0.0) {
        return Err(format!("{d} is not a duration"));
    }
    Ok(d)
}

impl RunArgs {
    /// The (scenario, controller) pairs to run.
    fn runs(&self) -> Vec<(ScenarioId, Scheme)> {
        match (self.scenario, self.controller) {
            (Some(s), Some(c)) if !self.all => vec![(s, c)],
            _ => ScenarioId::ALL
                .into_iter()
                .flat_map(|id| [(id, Scheme::Ahpf), (id, Scheme::Chpf)])
                .collect(),
        }
    }
}

/// One run's outcome.
struct Outcome {
    metrics: Metrics,
    fault: Option<String>,
    mcap: Option<McapSummary>,
}

/// Where the samples of a run go: the MCAP file (with progress reports), the live server.
struct Sinks<'a> {
    mcap: Option<&'a mut McapSink>,
    live: Option<&'a mut LiveSink>,
    progress: Option<(u64, String)>,
    written: u64,
}

impl SampleSink for Sinks<'_> {
    fn write(&mut self, sample: &Sample) -> std::io::Result<()> {
        if let Some(live) = self.live.as_deref_mut() {
            live.write(sample)?;
        }
        if let Some(mcap) = self.mcap.as_deref_mut() {
            mcap.write(sample)?;
            self.written += 1;
            // Reported after the writer took the sample, so a watcher (the crash-safety
            // test) knows how much was handed to it.
            if let Some((every, label)) = &self.progress
                && self.written.is_multiple_of(*every)
            {
                eprintln!("progress: {label}: {} samples written", self.written);
            }
        }
        Ok(())
    }
}

fn run_one(
    args: &RunArgs,
    id: ScenarioId,
    controller: Scheme,
    live: Option<&mut LiveSink>,
) -> Result<Outcome, String> {
    let mut opts = RunOptions::new(id, controller)
        .and_then(|o| o.with_gains(args.gains))
        .map_err(|e| e.to_string())?;
    if let Some(layout) = args.layout {
        // At its own default resolution; --substeps and --solver-iterations override it.
        opts.plant.set_layout(layout);
    }
    if let Some(n) = args.substeps {
        opts.plant.substeps = n;
    }
    if let Some(n) = args.solver_iterations {
        opts.plant.solver_iterations = usize::from(n);
    }
    if args.raw_step {
        opts.scenario.offset_start = OffsetStart::Step;
    }
    if let Some(d) = args.duration {
        opts.scenario.duration_s = d;
    }
    let info = RunInfo::from_options(&opts)
        .with_option("gains", json!(args.gains.name()))
        .with_option("raw_step", json!(args.raw_step));
    let sim = Simulation::new(opts).map_err(|e| e.to_string())?;
    let label = format!("{}_{}", id.name(), controller.name());
    let path = args.out.as_ref().map(|d| d.join(format!("{label}.mcap")));
    let mut file = match &path {
        Some(p) => Some(
            McapSink::create(p, &info, McapOptions::default())
                .map_err(|e| format!("cannot create {}: {e}", p.display()))?,
        ),
        None => None,
    };
    let live = match live {
        Some(l) => {
            l.begin_run(&info).map_err(|e| e.to_string())?;
            Some(l)
        }
        None => None,
    };
    let result = if file.is_none() && live.is_none() {
        sim.run(None)
    } else {
        let mut sinks = Sinks {
            mcap: file.as_mut(),
            live,
            progress: args.progress.map(|n| (n, label)),
            written: 0,
        };
        sim.run(Some(&mut sinks))
    }
    .map_err(|e| e.to_string())?;
    let mcap = match (file, &path) {
        (Some(mut sink), Some(p)) => {
            sink.write_metrics(&result.metrics)
                .map_err(|e| format!("{}: {e}", p.display()))?;
            Some(sink.finish().map_err(|e| format!("{}: {e}", p.display()))?)
        }
        _ => None,
    };
    let fault = result
        .fault
        .map(|(t, e)| format!("controller fault at t = {t:.4} s: {e}"));
    Ok(Outcome {
        metrics: result.metrics,
        fault,
        mcap,
    })
}

fn ensure_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create directory {}: {e}", dir.display()))
}

/// Starts the live server and waits for a client as asked.
fn start_live(args: &RunArgs, addr: SocketAddr) -> Result<LiveSink, String> {
    let live = LiveSink::start(LiveOptions {
        addr,
        realtime: args.realtime,
        ..LiveOptions::default()
    })
    .map_err(|e| format!("cannot serve on {addr}: {e}"))?;
    eprintln!(
        "live: serving {} (Foxglove: Open connection → Foxglove WebSocket)",
        live.url()
    );
    let wait = args.live_wait.map(Duration::from_secs_f64);
    if wait != Some(Duration::ZERO) {
        eprintln!("live: waiting for a client to subscribe");
        if !live.wait_for_subscriber(wait) {
            eprintln!("live: no client yet; running anyway");
        }
    }
    Ok(live)
}

fn main() -> ExitCode {
    let Command::Run(args) = Cli::parse().command;
    if let Some(dir) = &args.out
        && let Err(e) = ensure_dir(dir)
    {
        eprintln!("ahpf-sim: {e}");
        return ExitCode::FAILURE;
    }
    let mut live = match args.live.map(|a| start_live(&args, a)).transpose() {
        Ok(l) => l,
        Err(e) => {
            eprintln!("ahpf-sim: {e}");
            return ExitCode::FAILURE;
        }
    };
    let runs = args.runs();
    let mut failed = false;
    let mut all_metrics = Vec::new();
    for &(id, c) in &runs {
        let tag = format!("{}/{}", id.name(), c.name());
        match run_one(&args, id, c, live.as_mut()) {
            Ok(o) => {
                if let Some(m) = &o.mcap {
                    eprintln!(
                        "{tag}: wrote {} ({} samples, {} messages, {} chunks, {:.2} MB)",
                        m.path.display(),
                        m.samples,
                        m.messages,
                        m.chunks,
                        m.bytes as f64 / 1e6
                    );
                }
                if let Some(f) = &o.fault {
                    eprintln!("{tag}: {f}");
                    failed = true;
                }
                if args.json {
                    match serde_json::to_string(&o.metrics) {
                        Ok(line) => println!("{line}"),
                        Err(e) => {
                            eprintln!("{tag}: cannot serialise the metrics: {e}");
                            failed = true;
                        }
                    }
                } else if runs.len() == 1 {
                    print!("{}", o.metrics.table());
                }
                all_metrics.push(o.metrics);
            }
            Err(e) => {
                eprintln!("{tag}: run failed: {e}");
                failed = true;
            }
        }
    }
    if !args.json && runs.len() > 1 {
        print!("{}", markdown_table(&all_metrics));
    }
    if let Some(l) = live {
        // Let the clients' queues drain before the connections close.
        l.stop(Duration::from_millis(500));
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::error::ErrorKind;

    fn parse(s: &str) -> Result<RunArgs, clap::Error> {
        let argv = std::iter::once("ahpf-sim").chain(s.split_whitespace());
        Cli::try_parse_from(argv).map(|c| {
            let Command::Run(a) = c.command;
            a
        })
    }

    #[test]
    fn parses_a_single_run_and_all() {
        let a = parse(
            "run --scenario s2 --controller CHPF --json --gains=paper --substeps 8 --raw-step",
        )
        .expect("parses");
        assert_eq!(a.runs(), vec![(ScenarioId::S2, Scheme::Chpf)]);
        assert!(a.json && a.raw_step);
        assert_eq!(a.gains, Preset::Paper);
        assert_eq!(a.substeps, Some(8));
        assert_eq!(a.live, None);
        let a = parse("run --all --out /tmp/x --gains consistent --duration 0.5").expect("parses");
        assert_eq!(a.runs().len(), 6);
        assert_eq!(a.out, Some(PathBuf::from("/tmp/x")));
        assert_eq!(a.gains, Preset::Consistent);
        assert_eq!(a.duration, Some(0.5));
    }

    #[test]
    fn live_takes_an_optional_address() {
        let a = parse("run --all --live").expect("parses");
        assert_eq!(a.live, Some(DEFAULT_LIVE_ADDR.parse().unwrap()));
        assert!(!a.realtime);
        let a = parse("run --all --live 127.0.0.1:0 --realtime --live-wait 2").expect("parses");
        assert_eq!(a.live, Some("127.0.0.1:0".parse().unwrap()));
        assert!(a.realtime);
        assert_eq!(a.live_wait, Some(2.0));
        assert!(
            parse("run --all --realtime").is_err(),
            "--realtime needs --live"
        );
        assert!(parse("run --all --live nowhere").is_err());
    }

    #[test]
    fn rejects_bad_arguments() {
        for bad in [
            "",
            "walk",
            "run",
            "run --scenario S4 --controller ahpf",
            "run --scenario S1 --controller pid",
            "run --scenario S1",
            "run --controller ahpf",
            "run --all --scenario S1",
            "run --all --substeps 0",
            "run --all --substeps 1001",
            "run --all --substeps x",
            "run --all --gains fast",
            "run --all --out",
            "run --all --json=yes",
            "run --all --frobnicate",
            "run --all --duration -1",
            "run --all --duration 3601",
            "run --all --progress 0",
            "run --all --layout hybrid",
            "run --all --solver-iterations 0",
            "run --all --solver-iterations 101",
        ] {
            assert!(parse(bad).is_err(), "accepted `{bad}`");
        }
        let help = parse("run --help").expect_err("help is not a run");
        assert_eq!(help.kind(), ErrorKind::DisplayHelp);
        assert!(parse("run --all --substeps 1000").is_ok());
        assert!(parse("run --all --layout impulse").is_ok());
        assert!(parse("run --all --layout multibody").is_ok());
        assert!(parse("run --all --solver-iterations 100").is_ok());
    }
}
