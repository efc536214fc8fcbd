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
use cgrail::agent::expert::{Expert, Rbf, UNITS, kernel, overlap};
use cgrail::experiment::{Experiment, RunSpec};

fn expert_steps(n: usize) -> f64 {
    let limits = [(-1.67, 0.09), (0.0, 2.8), (-0.65, 1.75), (0.1, 1.85)];
    let rbf = Rbf::new(limits);
    let mut e = Expert::new();
    let mut y_prev = [0.0; UNITS];
    let mut y = [0.0; UNITS];
    let mut y2 = [0.0; UNITS];
    let mut q = [-0.2, 0.2, 0.4, 0.9];
    let mut f = rbf.encode(&q, &mut y);
    let mut cur = e.forward(&y);
    let mut pending = (0.0, [0.0; 4]);
    let t0 = Instant::now();
    // As `Agent::learn`: one pass adds the pending update and reads the
    // rows at the next state; the new update stays pending.
    for k in 0..n {
        for (j, qj) in q.iter_mut().enumerate() {
            *qj += 0.002 * (((k + j) % 7) as f64 - 3.0);
        }
        let f2 = rbf.encode(&q, &mut y2);
        let d = e.add_weights_and_dot(&y_prev, pending.0, pending.1, &y2);
        let delta = 0.99 * (d[0] + e.critic_bias) - cur.value;
        let ga = Expert::actor_steps(0.4, delta, &[0.7, 0.2, 0.5, 0.9], &cur.action);
        let gc = 0.02 * delta;
        e.add_biases(gc, ga);
        let p = overlap(&f, &f2);
        let mut dn = [d[0] + gc * p; 5];
        for j in 0..4 {
            dn[1 + j] = d[1 + j] + ga[j] * p;
        }
        cur = e.forward_from(dn);
        pending = (gc, ga);
        f = f2;
        std::mem::swap(&mut y_prev, &mut y);
        std::mem::swap(&mut y, &mut y2);
    }
    black_box(&e);
    n as f64 / t0.elapsed().as_secs_f64()
}

fn main() {
    let n = 2_000_000;
    expert_steps(100_000);
    println!(
        "expert learning step alone ({:?} kernel): {:.0} steps/s",
        kernel::best(),
        expert_steps(n)
    );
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
