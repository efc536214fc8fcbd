//! Throughput of whole runs, per system: learning steps per second, trials per
//! second, world-only step cost, and peak memory.
//!
//! ```sh
//! cargo bench --bench throughput                      # 4 systems x 3,000 trials
//! cargo bench --bench throughput -- --trials 20000    # longer runs
//! cargo bench --bench throughput -- --system c-grail --trials 50000
//! ```
//!
//! Each system runs in a child process of its own so that its peak resident
//! memory (`VmHWM` of `/proc/self/status`, Linux) is its own. Nothing is
//! written: this is the cost of the trial loop alone (the recording
//! overhead is measured by `benches/record.rs`).

use std::process::Command;
use std::time::Instant;

use cgrail::agent::System;
use cgrail::experiment::{Experiment, RunSpec};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, World};

fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// World alone: random deltas on the left arm, resetting on touch or after 800 steps.
fn world_ns_per_step(steps: u64) -> f64 {
    let cfg = cgrail::Config::default();
    let mut world = World::new(&cfg.world).expect("default world");
    let mut rng = Stream::new(1, StreamId::Noise);
    let max = world.max_delta();
    world.reset(0b101_010_101);
    let mut n_in_trial = 0;
    let t0 = Instant::now();
    for _ in 0..steps {
        let d = [0, 1, 2, 3].map(|j| (2.0 * rng.uniform() - 1.0) * max[j]);
        let r = world.step(Arm::Left, d);
        n_in_trial += 1;
        if r.touch.is_some() || n_in_trial == 800 {
            world.reset(0b101_010_101);
            n_in_trial = 0;
        }
    }
    t0.elapsed().as_nanos() as f64 / steps as f64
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
    let t0 = Instant::now();
    while exp.next_trial_index() < trials {
        steps += exp.step_trial().steps as u64;
    }
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "{:<15} {:>8} {:>12} {:>12.0} {:>10.0} {:>9.0} {:>10.1}",
        system.name(),
        trials,
        steps,
        steps as f64 / secs,
        trials as f64 / secs,
        secs * 1e9 / steps as f64,
        peak_rss_mib().unwrap_or(f64::NAN)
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
    if let Some(sys) = get("--system") {
        let system: System = sys.parse().expect("--system NAME");
        if args.iter().any(|a| a == "--child") {
            child(system, trials, seed);
            return;
        }
    }
    println!(
        "world only: {:.0} ns/step (FK + touch tests, no camera)",
        world_ns_per_step(2_000_000)
    );
    println!(
        "{:<15} {:>8} {:>12} {:>12} {:>10} {:>9} {:>10}",
        "system", "trials", "steps", "steps/s", "trials/s", "ns/step", "peak MiB"
    );
    let systems: Vec<System> = match get("--system") {
        Some(s) => vec![s.parse().expect("--system NAME")],
        None => System::ALL.to_vec(),
    };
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
