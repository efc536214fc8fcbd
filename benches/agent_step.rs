//! Learning-step throughput of the agent's hot path and of a whole trial loop.
//!
//! ```sh
//! cargo bench --bench agent_step
//! ```
//!
//! Prints, on one core: (1) the expert's learning step alone (RBF encoding,
//! critic at the next state, fused update + forward pass) on a fixed joint
//! trajectory; (2) whole C-GRAIL trials on the real world (agent + world +
//! bookkeeping), as learning steps per second.

use std::hint::black_box;
use std::time::Instant;

use cgrail::agent::System;
use cgrail::agent::expert::{Expert, Rbf, UNITS};
use cgrail::experiment::{Experiment, RunSpec};

fn expert_steps(n: usize) -> f64 {
    let limits = [(-1.67, 0.09), (0.0, 2.8), (-0.65, 1.75), (0.1, 1.85)];
    let rbf = Rbf::new(limits);
    let mut e = Expert::new();
    let mut y = [0.0; UNITS];
    let mut y2 = [0.0; UNITS];
    let mut q = [-0.2, 0.2, 0.4, 0.9];
    rbf.encode(&q, &mut y);
    let mut cur = e.forward(&y);
    let t0 = Instant::now();
    for k in 0..n {
        for (j, qj) in q.iter_mut().enumerate() {
            *qj += 0.002 * (((k + j) % 7) as f64 - 3.0);
        }
        rbf.encode(&q, &mut y2);
        let v = e.value(&y2);
        let delta = 0.99 * v - cur.value;
        let ga = Expert::actor_steps(0.4, delta, &[0.7, 0.2, 0.5, 0.9], &cur.action);
        cur = e.learn_and_forward(&y, 0.02 * delta, ga, &y2);
        std::mem::swap(&mut y, &mut y2);
    }
    black_box(&e);
    n as f64 / t0.elapsed().as_secs_f64()
}

fn main() {
    let n = 2_000_000;
    expert_steps(100_000);
    println!("expert learning step alone: {:.0} steps/s", expert_steps(n));
    for system in [System::CGrail, System::Bandit] {
        let spec = RunSpec {
            system,
            seed: 1,
            trials: 2_000,
            config: Default::default(),
        };
        let mut exp = Experiment::new(&spec).unwrap();
        let t0 = Instant::now();
        let mut steps = 0u64;
        for _ in 0..spec.trials {
            steps += exp.step_trial().steps as u64;
        }
        let s = t0.elapsed().as_secs_f64();
        println!(
            "{system}: {} trials, {steps} learning steps in {s:.2} s: {:.0} steps/s, {:.0} trials/s",
            spec.trials,
            steps as f64 / s,
            spec.trials as f64 / s
        );
    }
}
