//! Recording overhead: `cgrail record` against the same run with no output,
//! and the file size per trial (a hand-written harness: its figures are
//! ratios of two runs timed alternately, and file sizes, which a benchmark
//! framework's per-iteration timing does not give).
//!
//! ```sh
//! cargo bench --bench record                                   # c-grail and c-transfer, 3,000 trials
//! cargo bench --bench record -- --system c-grail --trials 20000 --reps 5
//! ```
//!
//! Each repetition runs the trial loop alone (records dropped), then the
//! same run recorded to a file (encoding, zstd chunks, flushes, checkpoints,
//! fsync and rename); the two alternate so that load from elsewhere on the
//! machine hits both, and the fastest repetition of each is compared
//! (`overhead`). On a busy machine that difference is noise-dominated, so
//! the recording work is also timed alone (`writer`): the same records and
//! checkpoint states, collected beforehand, written through the same
//! writer (state serialisation, compression, chunks, flushes, fsync);
//! `writer %` is that time over the bare run's.
//! Checkpoints are taken every 1,000 trials here (default: every 5,000), so
//! their share of the overhead is over- rather than underestimated.
//! Target: overhead under 5%.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use cgrail::agent::System;
use cgrail::experiment::{Experiment, RunSpec};
use cgrail::record::{
    self, Checkpoint, CheckpointPolicy, RecordPlan, RecordingHeader, RecordingWriter,
};

struct Args {
    systems: Vec<System>,
    trials: u64,
    reps: usize,
    every: u64,
}

fn args() -> Args {
    let mut a = Args {
        systems: vec![System::CGrail, System::CTransfer],
        trials: 3_000,
        reps: 3,
        every: 1_000,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let next = v.get(i + 1).cloned().unwrap_or_default();
        match v[i].as_str() {
            "--system" => a.systems = vec![next.parse().expect("a system name")],
            "--trials" => a.trials = next.parse().expect("a number of trials"),
            "--reps" => a.reps = next.parse().expect("a number of repetitions"),
            "--checkpoint-every" => a.every = next.parse().expect("a number of trials"),
            _ => {
                i += 1;
                continue; // e.g. cargo's --bench
            }
        }
        i += 2;
    }
    a
}

fn main() {
    let a = args();
    let dir = std::env::temp_dir().join(format!("cgrail-bench-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    println!(
        "{:<14} {:>7} {:>9} {:>11} {:>9} {:>9} {:>9} {:>12} {:>13} {:>6}",
        "system",
        "trials",
        "bare s",
        "recorded s",
        "overhead",
        "writer s",
        "writer %",
        "bytes/trial",
        "records B/tr",
        "ckpts"
    );
    for system in &a.systems {
        let spec = RunSpec {
            system: *system,
            seed: 0,
            trials: a.trials,
            config: Default::default(),
        };
        let (mut bare, mut rec) = (f64::INFINITY, f64::INFINITY);
        let mut file = Vec::new();
        for _ in 0..a.reps {
            let t0 = Instant::now();
            let mut exp = Experiment::new(&spec).unwrap();
            let mut steps = 0u64;
            while exp.next_trial_index() < spec.trials {
                steps += u64::from(std::hint::black_box(exp.step_trial()).steps);
            }
            std::hint::black_box(steps);
            bare = bare.min(t0.elapsed().as_secs_f64());

            let out = dir.join(format!("{system}.mcap"));
            let plan = RecordPlan {
                spec: spec.clone(),
                output: out.clone(),
                force: true,
                checkpoints: CheckpointPolicy {
                    every: a.every,
                    ..CheckpointPolicy::default()
                },
            };
            let t0 = Instant::now();
            record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
            rec = rec.min(t0.elapsed().as_secs_f64());
            file = std::fs::read(&out).unwrap();
        }
        let r = record::read_bytes(std::path::Path::new("bench.mcap"), &file).unwrap();
        let ckpt: usize = r.checkpoints.iter().map(|c| c.compressed.len()).sum();
        let writer = writer_alone(&spec, &r, &dir.join("alone.mcap"), a.reps);
        println!(
            "{:<14} {:>7} {:>9.3} {:>11.3} {:>8.2}% {:>9.3} {:>8.2}% {:>12.1} {:>13.1} {:>6}",
            system.to_string(),
            a.trials,
            bare,
            rec,
            100.0 * (rec - bare) / bare,
            writer,
            100.0 * writer / bare,
            file.len() as f64 / a.trials as f64,
            (file.len() - ckpt) as f64 / a.trials as f64,
            r.checkpoints.len()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Seconds to write `r`'s records and checkpoints through the recording
/// writer, including serialising each checkpointed state (fastest of `reps`).
fn writer_alone(spec: &RunSpec, r: &record::Recording, out: &std::path::Path, reps: usize) -> f64 {
    // The experiment states the checkpoints hold, to serialise again inside the timing.
    let mut states = Vec::new();
    for c in &r.checkpoints {
        let exp = Experiment::restore(spec, &c.state(out).unwrap()).unwrap();
        states.push((c.trials, exp));
    }
    let header = RecordingHeader::new(spec, r.header.checkpoints);
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        let file = std::fs::File::create(out).unwrap();
        let mut w = RecordingWriter::new(std::io::BufWriter::new(file), out, &header).unwrap();
        let mut next = states.iter().peekable();
        for rec in &r.records {
            w.write_trial(rec).unwrap();
            if let Some((_, exp)) = next.next_if(|(t, _)| *t == w.trials_written()) {
                let cp = Checkpoint {
                    trials: w.trials_written(),
                    compressed: w.compress_checkpoint(&exp.checkpoint()).unwrap(),
                    periodic: true,
                };
                w.write_checkpoint(&cp).unwrap();
            }
        }
        w.finish()
            .unwrap()
            .into_inner()
            .unwrap()
            .sync_all()
            .unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    best
}
