//! Crash safety of the MCAP traces: a process killed by SIGKILL while it writes
//! leaves a file from which every sample older than the flush interval is recovered.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use ahpf_sim::mcap::{MESSAGES_PER_SAMPLE, McapOptions, read_trace_file};

#[test]
fn a_sigkilled_writer_loses_at_most_the_flush_interval() {
    let dir = std::env::temp_dir().join(format!("ahpf-sigkill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ahpf-sim"))
        .args([
            "run",
            "--scenario",
            "S2",
            "--controller",
            "ahpf",
            "--progress",
            "250",
            "--out",
        ])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn ahpf-sim");
    let stderr = child.stderr.take().expect("stderr");
    let mut reported = 0usize;
    for line in BufReader::new(stderr).lines() {
        let line = line.expect("stderr line");
        if let Some(n) = line
            .strip_prefix("progress: S2_ahpf: ")
            .and_then(|r| r.strip_suffix(" samples written"))
            .and_then(|n| n.parse::<usize>().ok())
        {
            reported = n;
            if n >= 2000 {
                // `Child::kill` is SIGKILL on Unix: no destructor, no footer, no final flush.
                child.kill().expect("SIGKILL");
                break;
            }
        }
    }
    let status = child.wait().expect("wait");
    assert!(
        !status.success(),
        "the writer must have been killed, not finished ({status:?})"
    );
    assert!(
        reported >= 2000,
        "the writer reported only {reported} samples before dying"
    );

    let path = dir.join("S2_ahpf.mcap");
    let file = read_trace_file(&path).expect("a killed writer's file still reads");
    assert!(
        !file.complete,
        "a killed writer cannot have written the footer"
    );
    // The sink closes a chunk and flushes at the first sample boundary after `flush_every`
    // messages, so at most that many messages (plus the sample in flight) can be lost.
    let flush_samples = McapOptions::default()
        .flush_every
        .div_ceil(MESSAGES_PER_SAMPLE)
        + 1;
    let got = file.trace.len();
    eprintln!(
        "reported {reported} samples written, recovered {got} (bound: lose ≤ {flush_samples})"
    );
    assert!(
        got + flush_samples >= reported,
        "recovered {got} samples, {reported} were handed to the writer"
    );
    // What is recovered is the run's exact prefix: consecutive periods from t = 0.
    for (k, t) in file.trace.t_s.iter().enumerate() {
        assert!((t - k as f64 * 1e-3).abs() < 1e-9, "sample {k} at t = {t}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
