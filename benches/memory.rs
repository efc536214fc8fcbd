//! Peak memory of whole runs, per system (a hand-written harness: a
//! benchmark framework times code, it does not measure a process's peak
//! resident memory).
//!
//! ```sh
//! cargo bench --bench memory                       # 4 systems x 3,000 trials
//! cargo bench --bench memory -- --trials 20000
//! cargo bench --bench memory -- --system c-transfer --trials 50000
//! ```
//!
//! Each system runs in a child process of its own so that its peak resident
//! memory (`VmHWM` of `/proc/self/status`, Linux) is its own. Nothing is
//! written (the run's speed is `benches/throughput.rs`).

use std::process::Command;

use cgrail::agent::System;
use cgrail::experiment::{Experiment, RunSpec};

fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn child(system: System, trials: u64, seed: u64) {
    let spec = RunSpec {
        system,
        seed,
        trials,
        config: cgrail::Config::default(),
    };
    let mut exp = Experiment::new(&spec).expect("default spec");
    let mut steps: u64 = 0;
    while exp.next_trial_index() < trials {
        steps += exp.step_trial().steps as u64;
    }
    println!(
        "{:<15} {:>8} {:>12} {:>10.1} {:>9}",
        system.name(),
        trials,
        steps,
        peak_rss_mib().unwrap_or(f64::NAN),
        exp.agent().experts().len()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let trials: u64 = get("--trials")
        .map(|s| s.parse().expect("--trials N"))
        .unwrap_or(3000);
    let seed: u64 = get("--seed")
        .map(|s| s.parse().expect("--seed N"))
        .unwrap_or(0);
    let systems: Vec<System> = match get("--system") {
        Some(s) => vec![s.parse().expect("--system NAME")],
        None => System::ALL.to_vec(),
    };
    if args.iter().any(|a| a == "--child") {
        child(systems[0], trials, seed);
        return;
    }
    // `cargo test --benches` runs benches without `--bench`: a quick smoke run.
    let trials = if args.iter().any(|a| a == "--bench") {
        trials
    } else {
        trials.min(100)
    };
    println!(
        "{:<15} {:>8} {:>12} {:>10} {:>9}",
        "system", "trials", "steps", "peak MiB", "experts"
    );
    let exe = std::env::current_exe().expect("own path");
    for system in systems {
        let status = Command::new(&exe)
            .args([
                "--child",
                "--system",
                system.name(),
                "--trials",
                &trials.to_string(),
                "--seed",
                &seed.to_string(),
            ])
            .status()
            .expect("spawn child");
        assert!(status.success(), "{system} failed");
    }
}
