//! The fuzz target without libFuzzer (stable Rust): feeds inputs through the same decoder and
//! assertions as `fuzz_targets/step.rs`.
//!
//! * `replay [--seconds N] [--seed S]`: random byte strings (length 0–4096, from a seeded
//!   SplitMix64 stream) for N seconds (default 10); prints executions and `step` calls.
//! * `replay FILE|DIR...`: runs each file (a corpus entry or a libFuzzer crash artifact).
//!
//! A broken promise panics; the random mode then prints the offending input in hex first.

use std::panic;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

fn files(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect();
            entries.sort();
            out.extend(entries);
        } else {
            out.push(p.clone());
        }
    }
    out
}

fn replay(paths: &[PathBuf]) {
    let (mut calls, mut ok) = (0u64, 0u64);
    let list = files(paths);
    for f in &list {
        let data = std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        eprintln!("{}", Path::new(f).display());
        let o = ahpf_fuzz::run(&data);
        calls += o.calls;
        ok += o.ok;
    }
    println!(
        "replayed {} inputs: {calls} step calls, {ok} Ok",
        list.len()
    );
}

fn random(seconds: f64, seed: u64) {
    let mut rng = SplitMix(seed);
    let start = Instant::now();
    let limit = Duration::from_secs_f64(seconds);
    let (mut execs, mut calls, mut ok) = (0u64, 0u64, 0u64);
    let mut data = Vec::with_capacity(4096);
    while start.elapsed() < limit {
        let len = (rng.next() % 4097) as usize;
        data.clear();
        while data.len() < len {
            data.extend_from_slice(&rng.next().to_le_bytes());
        }
        data.truncate(len);
        let r = panic::catch_unwind(|| ahpf_fuzz::run(&data));
        match r {
            Ok(o) => {
                calls += o.calls;
                ok += o.ok;
            }
            Err(_) => {
                let hex: String = data.iter().map(|b| format!("{b:02x}")).collect();
                eprintln!("finding after {execs} executions, input ({len} bytes): {hex}");
                std::process::exit(1);
            }
        }
        execs += 1;
    }
    let s = start.elapsed().as_secs_f64();
    println!(
        "{execs} executions in {s:.1} s ({:.0}/s, seed {seed}): {calls} step calls, {ok} Ok, \
         no finding",
        execs as f64 / s
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut seconds, mut seed, mut paths) = (10.0, 1u64, Vec::new());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seconds" => {
                seconds = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .expect("--seconds N")
            }
            "--seed" => seed = args.next().and_then(|v| v.parse().ok()).expect("--seed S"),
            _ => paths.push(PathBuf::from(a)),
        }
    }
    if paths.is_empty() {
        random(seconds, seed);
    } else {
        replay(&paths);
    }
}
