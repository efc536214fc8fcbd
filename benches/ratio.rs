//! The whole `record` against a plain scalar loop of the same learning
//! step, side by side in one process (a hand-written harness: its figure is
//! a ratio of two runs timed alternately, which a benchmark framework's
//! per-iteration timing does not give).
//!
//! ```sh
//! cargo bench --bench ratio                               # C-GRAIL, 3,000 trials, 3 repetitions
//! cargo bench --bench ratio -- --system c-transfer --trials 5000 --reps 5
//! ```
//!
//! - **record**: `cgrail record` of one run (seed 0, the default config) to
//!   a temporary file: the agent, the world, the state digests, the
//!   recording writer and its checkpoints. Learning steps per second over
//!   the whole call.
//! - **plain loop**: the expert's learning step written as a student would,
//!   one scalar pass per weight row with `a * b + c` and no lanes: encode
//!   the joint state into the 625 RBF activations (the agent's own
//!   [`Rbf::encode`]); one pass over the 625 units (`+=` of plain products) that adds the previous
//!   update to the five weight rows (critic, four actor outputs) and reads
//!   the five outputs at the new state (five independent scalar sums, as
//!   the agent's kernel fuses them, but without its eight lanes, AVX2 or
//!   fused multiply-adds); the logistic outputs, the TD error and the
//!   gradient factors. No world, no noise, no recording: the least a
//!   learning step costs without the kernel's work. The joints follow a
//!   fixed slow sweep so the activations change every step.
//!
//! The two alternate, the fastest repetition of each is kept, and the
//! harness prints both rates and `record / plain`.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use cgrail::agent::System;
use cgrail::agent::expert::{JOINTS, Rbf, UNITS, logistic};
use cgrail::experiment::RunSpec;
use cgrail::record::{self, CheckpointPolicy, RecordPlan};

struct Args {
    system: System,
    trials: u64,
    reps: usize,
}

fn args() -> Args {
    let mut a = Args {
        system: System::CGrail,
        trials: 3_000,
        reps: 3,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let next = v.get(i + 1).cloned().unwrap_or_default();
        match v[i].as_str() {
            "--system" => a.system = next.parse().expect("a system name"),
            "--trials" => a.trials = next.parse().expect("a number of trials"),
            "--reps" => a.reps = next.parse().expect("a number of repetitions"),
            _ => {
                i += 1;
                continue; // e.g. cargo's --bench
            }
        }
        i += 2;
    }
    a
}

/// One plain learning step per iteration, `steps` of them; returns a value
/// that depends on every weight so nothing is optimised away.
fn plain_loop(rbf: &Rbf, limits: &[(f64, f64); JOINTS], steps: u64) -> f64 {
    let mut w = vec![[0.0f64; UNITS]; 1 + JOINTS];
    let mut bias = [0.0f64; 1 + JOINTS];
    let mut y = [0.0f64; UNITS];
    let mut y_next = [0.0f64; UNITS];
    let joints_at = |t: u64| -> [f64; JOINTS] {
        std::array::from_fn(|j| {
            let (lo, hi) = limits[j];
            let u = ((t * (j as u64 + 3)) % 4000) as f64 / 4000.0;
            lo + (hi - lo) * u
        })
    };
    rbf.encode(&joints_at(0), &mut y);
    let (mut v, mut g) = (0.0, [0.0f64; 1 + JOINTS]);
    for t in 0..steps {
        rbf.encode(&joints_at(t + 1), &mut y_next);
        // One pass over the units: add the previous step's update at the
        // current state and read the five outputs at the next state.
        let mut out = bias;
        for i in 0..UNITS {
            for r in 0..=JOINTS {
                w[r][i] += g[r] * y[i];
                out[r] += w[r][i] * y_next[i];
            }
        }
        let v_next = out[0];
        let action: [f64; JOINTS] = std::array::from_fn(|j| logistic(out[1 + j]));
        // The TD error and the gradient factors of the next update.
        let reward = if t % 800 == 799 { -0.5 } else { 0.0 };
        let delta = reward + 0.99 * v_next - v;
        g[0] = 0.02 * delta;
        for j in 0..JOINTS {
            g[1 + j] = 0.4 * delta * (0.5 - action[j]) * action[j] * (1.0 - action[j]);
        }
        for (b, gr) in bias.iter_mut().zip(g) {
            *b += gr;
        }
        std::mem::swap(&mut y, &mut y_next);
        v = v_next;
    }
    w.iter().flatten().sum::<f64>() + bias.iter().sum::<f64>()
}

fn main() {
    let a = args();
    let dir = std::env::temp_dir().join(format!("cgrail-bench-ratio-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = RunSpec {
        system: a.system,
        seed: 0,
        trials: a.trials,
        config: Default::default(),
    };
    let limits = cgrail::sim::World::new(&spec.config.world)
        .unwrap()
        .joint_limits();
    let rbf = Rbf::new(limits);
    let (mut rec_rate, mut plain_rate) = (0.0f64, 0.0f64);
    let mut steps = 0;
    for _ in 0..a.reps {
        let plan = RecordPlan {
            spec: spec.clone(),
            output: dir.join("run.mcap"),
            force: true,
            checkpoints: CheckpointPolicy::default(),
        };
        let t0 = Instant::now();
        let done = record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        rec_rate = rec_rate.max(done.steps as f64 / t0.elapsed().as_secs_f64());
        steps = done.steps;

        let t0 = Instant::now();
        std::hint::black_box(plain_loop(&rbf, &limits, steps));
        plain_rate = plain_rate.max(steps as f64 / t0.elapsed().as_secs_f64());
    }
    println!(
        "{} x {} trials ({} learning steps), best of {}:",
        a.system, a.trials, steps, a.reps
    );
    println!("  record      {:>10.0} learning steps/s", rec_rate);
    println!("  plain loop  {:>10.0} learning steps/s", plain_rate);
    println!("  record / plain = {:.2}", rec_rate / plain_rate);
    let _ = std::fs::remove_dir_all(&dir);
}
