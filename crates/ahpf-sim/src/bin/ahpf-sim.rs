//! `ahpf-sim`: runs the paper's scenarios closed-loop and prints their metrics.
//!
//! ```text
//! ahpf-sim run --scenario S1|S2|S3 --controller ahpf|chpf [OPTIONS]
//! ahpf-sim run --all [OPTIONS]
//! ```
//!
//! Exit status: 0 when every run finished, 1 when a run faulted or failed (the other runs
//! still go), 2 for bad arguments.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ahpf_sim::mcap_trace::{McapOptions, McapSink, McapSummary, RunInfo};
use ahpf_sim::metrics::markdown_table;
use ahpf_sim::runner::SampleSink;
use ahpf_sim::scenario::OffsetStart;
use ahpf_sim::{ControllerKind, GainSet, Metrics, RunOptions, Sample, ScenarioId, Simulation};
use serde_json::json;

const USAGE: &str = "\
Usage:
  ahpf-sim run --scenario S1|S2|S3 --controller ahpf|chpf [OPTIONS]
  ahpf-sim run --all [OPTIONS]

Runs the paper's scenarios closed-loop in the rapier2d simulator and prints the metrics
(window [5, 10] s). --all runs the six combinations S1..S3 x ahpf, chpf.

Options:
  --out DIR          write one MCAP trace per run to DIR/<scenario>_<controller>.mcap
  --json             one JSON object per run and line on stdout instead of a table
  --gains paper|tuned|consistent  controller gains (default: paper)
  --substeps N       physics substeps per 1 ms control period (default: the plant's, 4)
  --raw-step         apply the trajectories' start offsets as a raw step at t = 0
                     (default: blended in over 1 s)
  --duration S       run length in seconds (default: 10)
  --progress N       with --out: report on stderr every N samples handed to the MCAP writer
  -h, --help         this help

Exit status: 0 all runs finished, 1 a run faulted or failed, 2 bad arguments.";

/// What the command line asks for.
#[derive(Debug)]
struct Args {
    runs: Vec<(ScenarioId, ControllerKind)>,
    out: Option<PathBuf>,
    json: bool,
    gains: GainSet,
    substeps: Option<usize>,
    raw_step: bool,
    duration_s: Option<f64>,
    progress: Option<usize>,
}

enum Command {
    Help,
    Run(Args),
}

fn gains_name(g: GainSet) -> &'static str {
    g.name()
}

fn parse_args(argv: &[String]) -> Result<Command, String> {
    let mut it = argv.iter();
    match it.next().map(String::as_str) {
        None => return Err("missing command (expected `run`)".into()),
        Some("-h" | "--help" | "help") => return Ok(Command::Help),
        Some("run") => {}
        Some(other) => return Err(format!("unknown command `{other}` (expected `run`)")),
    }
    let mut scenario = None;
    let mut controller = None;
    let mut all = false;
    let mut args = Args {
        runs: Vec::new(),
        out: None,
        json: false,
        gains: GainSet::Paper,
        substeps: None,
        raw_step: false,
        duration_s: None,
        progress: None,
    };
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v.to_string())),
            _ => (arg.as_str(), None),
        };
        if inline.is_some() && matches!(flag, "--all" | "--json" | "--raw-step" | "--help") {
            return Err(format!("{flag} takes no value"));
        }
        let mut value = |name: &str| -> Result<String, String> {
            match &inline {
                Some(v) => Ok(v.clone()),
                None => it
                    .next()
                    .cloned()
                    .ok_or_else(|| format!("{name} needs a value")),
            }
        };
        match flag {
            "-h" | "--help" => return Ok(Command::Help),
            "--scenario" => {
                let v = value(flag)?;
                scenario =
                    Some(ScenarioId::parse(&v).ok_or_else(|| {
                        format!("unknown scenario `{v}` (expected S1, S2 or S3)")
                    })?);
            }
            "--controller" => {
                let v = value(flag)?;
                controller =
                    Some(ControllerKind::parse(&v).ok_or_else(|| {
                        format!("unknown controller `{v}` (expected ahpf or chpf)")
                    })?);
            }
            "--all" => all = true,
            "--out" => args.out = Some(PathBuf::from(value(flag)?)),
            "--json" => args.json = true,
            "--raw-step" => args.raw_step = true,
            "--progress" => {
                let v = value(flag)?;
                let n: usize = v.parse().ok().filter(|n| *n > 0).ok_or_else(|| {
                    format!("--progress takes a positive whole number, got `{v}`")
                })?;
                args.progress = Some(n);
            }
            "--gains" => {
                let v = value(flag)?;
                args.gains = GainSet::parse(&v).ok_or_else(|| {
                    format!("unknown gain set `{v}` (expected paper, tuned or consistent)")
                })?;
            }
            "--substeps" => {
                let v = value(flag)?;
                let n: usize = v
                    .parse()
                    .map_err(|_| format!("--substeps: `{v}` is not a positive integer"))?;
                if n == 0 || n > 10_000 {
                    return Err(format!("--substeps: {n} is out of range (1 to 10000)"));
                }
                args.substeps = Some(n);
            }
            "--duration" => {
                let v = value(flag)?;
                let d: f64 = v
                    .parse()
                    .map_err(|_| format!("--duration: `{v}` is not a number of seconds"))?;
                if !(d.is_finite() && d > 0.0 && d <= 3600.0) {
                    return Err(format!("--duration: {d} is out of range (0 to 3600 s)"));
                }
                args.duration_s = Some(d);
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    if all {
        if scenario.is_some() || controller.is_some() {
            return Err(
                "--all runs every scenario and controller; drop --scenario/--controller".into(),
            );
        }
        for id in ScenarioId::ALL {
            for c in [ControllerKind::Ahpf, ControllerKind::Chpf] {
                args.runs.push((id, c));
            }
        }
    } else {
        match (scenario, controller) {
            (Some(s), Some(c)) => args.runs.push((s, c)),
            (None, _) => return Err("missing --scenario S1|S2|S3 (or --all)".into()),
            (_, None) => return Err("missing --controller ahpf|chpf (or --all)".into()),
        }
    }
    Ok(Command::Run(args))
}

/// One run's outcome.
struct Outcome {
    metrics: Metrics,
    fault: Option<String>,
    mcap: Option<McapSummary>,
}

fn run_one(args: &Args, id: ScenarioId, controller: ControllerKind) -> Result<Outcome, String> {
    let mut opts = RunOptions::new(id, controller)
        .and_then(|o| o.with_gains(args.gains))
        .map_err(|e| e.to_string())?;
    if let Some(n) = args.substeps {
        opts.plant.substeps = n;
    }
    if args.raw_step {
        opts.scenario.offset_start = OffsetStart::Step;
    }
    if let Some(d) = args.duration_s {
        opts.scenario.duration_s = d;
    }
    let info = RunInfo::from_options(&opts)
        .with_option("gains", json!(gains_name(args.gains)))
        .with_option("raw_step", json!(args.raw_step));
    let sim = Simulation::new(opts).map_err(|e| e.to_string())?;
    let (result, mcap) = match &args.out {
        Some(dir) => {
            let path = dir.join(format!("{}_{}.mcap", id.name(), controller.name()));
            let mut sink = McapSink::create(&path, &info, McapOptions::default())
                .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
            let result = match args.progress {
                Some(every) => {
                    let label = format!("{}_{}", id.name(), controller.name());
                    let mut p = Progress {
                        inner: &mut sink,
                        every,
                        written: 0,
                        label,
                    };
                    sim.run(Some(&mut p))
                }
                None => sim.run(Some(&mut sink)),
            }
            .map_err(|e| e.to_string())?;
            sink.write_metrics(&result.metrics)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let summary = sink
                .finish()
                .map_err(|e| format!("{}: {e}", path.display()))?;
            (result, Some(summary))
        }
        None => (sim.run(None).map_err(|e| e.to_string())?, None),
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

/// Forwards samples to the MCAP writer and reports every `every` samples on stderr, so that a
/// watcher (the crash-safety test) knows how much was handed to the writer.
struct Progress<'a> {
    inner: &'a mut McapSink,
    every: usize,
    written: usize,
    label: String,
}

impl SampleSink for Progress<'_> {
    fn write(&mut self, sample: &Sample) -> std::io::Result<()> {
        self.inner.write(sample)?;
        self.written += 1;
        if self.written.is_multiple_of(self.every) {
            eprintln!("progress: {}: {} samples written", self.label, self.written);
        }
        Ok(())
    }
}

fn ensure_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create directory {}: {e}", dir.display()))
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let args = match parse_args(&argv) {
        Ok(Command::Help) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Ok(Command::Run(a)) => a,
        Err(e) => {
            eprintln!("ahpf-sim: {e}\n\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    if let Some(dir) = &args.out
        && let Err(e) = ensure_dir(dir)
    {
        eprintln!("ahpf-sim: {e}");
        return ExitCode::FAILURE;
    }
    let mut failed = false;
    let mut all_metrics = Vec::new();
    for &(id, c) in &args.runs {
        let tag = format!("{}/{}", id.name(), c.name());
        match run_one(&args, id, c) {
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
                } else if args.runs.len() == 1 {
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
    if !args.json && args.runs.len() > 1 {
        print!("{}", markdown_table(&all_metrics));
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

    fn parse(s: &str) -> Result<Command, String> {
        let v: Vec<String> = s.split_whitespace().map(String::from).collect();
        parse_args(&v)
    }

    #[test]
    fn parses_a_single_run_and_all() {
        let Ok(Command::Run(a)) = parse(
            "run --scenario s2 --controller CHPF --json --gains=paper --substeps 8 --raw-step",
        ) else {
            panic!("did not parse");
        };
        assert_eq!(a.runs, vec![(ScenarioId::S2, ControllerKind::Chpf)]);
        assert!(a.json && a.raw_step);
        assert_eq!(a.gains, GainSet::Paper);
        assert_eq!(a.substeps, Some(8));
        let Ok(Command::Run(a)) = parse("run --all --out /tmp/x") else {
            panic!("did not parse")
        };
        assert_eq!(a.runs.len(), 6);
        assert_eq!(a.out, Some(PathBuf::from("/tmp/x")));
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
            "run --all --scenario S1",
            "run --all --substeps 0",
            "run --all --substeps x",
            "run --all --gains fast",
            "run --all --out",
            "run --all --json=yes",
            "run --all --frobnicate",
            "run --all --duration -1",
        ] {
            assert!(parse(bad).is_err(), "accepted `{bad}`");
        }
        assert!(matches!(parse("run --help"), Ok(Command::Help)));
    }
}
