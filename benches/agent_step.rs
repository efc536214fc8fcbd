//! Learning-step throughput of the agent's hot path and of a whole trial loop
//! (criterion; the `thrpt` line is learning steps per second).
//!
//! ```sh
//! cargo bench --bench agent_step
//! ```
//!
//! On one core: (1) `expert/learning_step`: the expert's learning step
//! alone (RBF encoding, critic at the next state, fused update + forward
//! pass) on a fixed joint trajectory, one step per iteration; (2)
//! `trials/<system>`: 2,000 whole trials of seed 1 on the real world
//! (agent + world + state digest) per iteration, its throughput counted in
//! the learning steps those trials take (so trials per second is 2,000 over
//! the `time` line). `cargo test --benches` runs each once as a smoke test.

use std::hint::black_box;
use std::time::Duration;

use cgrail::agent::System;
use cgrail::agent::expert::{Expert, Factors, Forward, Rbf, UNITS, kernel, overlap};
use cgrail::experiment::{Experiment, RunSpec};
use criterion::{BatchSize, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};

/// The state of the expert-step loop, as `Agent::learn` keeps it: one pass
/// adds the pending update and reads the rows at the next state; the new
/// update stays pending.
struct ExpertLoop {
    rbf: Rbf,
    e: Expert,
    y_prev: Box<[f64; UNITS]>,
    y: Box<[f64; UNITS]>,
    y2: Box<[f64; UNITS]>,
    q: [f64; 4],
    f: Factors,
    cur: Forward,
    pending: (f64, [f64; 4]),
    k: usize,
}

impl ExpertLoop {
    fn new() -> Self {
        let limits = [(-1.67, 0.09), (0.0, 2.8), (-0.65, 1.75), (0.1, 1.85)];
        let rbf = Rbf::new(limits);
        let e = Expert::new();
        let mut y = Box::new([0.0; UNITS]);
        let q = [-0.2, 0.2, 0.4, 0.9];
        let f = rbf.encode(&q, &mut y);
        let cur = e.forward(&y);
        ExpertLoop {
            rbf,
            e,
            y_prev: Box::new([0.0; UNITS]),
            y,
            y2: Box::new([0.0; UNITS]),
            q,
            f,
            cur,
            pending: (0.0, [0.0; 4]),
            k: 0,
        }
    }

    fn step(&mut self) {
        let k = self.k;
        self.k += 1;
        for (j, qj) in self.q.iter_mut().enumerate() {
            *qj += 0.002 * (((k + j) % 7) as f64 - 3.0);
        }
        let f2 = self.rbf.encode(&self.q, &mut self.y2);
        let e = &mut self.e;
        let d = e.add_weights_and_dot(&self.y_prev, self.pending.0, self.pending.1, &self.y2);
        let delta = 0.99 * (d[0] + e.critic_bias) - self.cur.value;
        let ga = Expert::actor_steps(0.4, delta, &[0.7, 0.2, 0.5, 0.9], &self.cur.action);
        let gc = 0.02 * delta;
        e.add_biases(gc, ga);
        let p = overlap(&self.f, &f2);
        let mut dn = [d[0] + gc * p; 5];
        for (dn, (d, g)) in dn[1..].iter_mut().zip(d[1..].iter().zip(ga)) {
            *dn = d + g * p;
        }
        self.cur = e.forward_from(dn);
        self.pending = (gc, ga);
        self.f = f2;
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y2);
    }
}

fn expert_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("expert");
    g.throughput(Throughput::Elements(1));
    let mut state = ExpertLoop::new();
    g.bench_function(
        format!("learning_step ({:?} kernel)", kernel::best()),
        |b| {
            b.iter(|| {
                state.step();
                black_box(&state.cur);
            })
        },
    );
    g.finish();
}

/// Learning steps of `spec`'s trials (the same for every run of it).
fn steps_of(spec: &RunSpec) -> u64 {
    let mut exp = Experiment::new(spec).unwrap();
    (0..spec.trials)
        .map(|_| exp.step_trial().steps as u64)
        .sum()
}

fn whole_trials(c: &mut Criterion) {
    let mut g = c.benchmark_group("trials");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(15));
    for system in [System::CGrail, System::Bandit] {
        let spec = RunSpec {
            system,
            seed: 1,
            trials: 2_000,
            config: Default::default(),
        };
        g.throughput(Throughput::Elements(steps_of(&spec)));
        g.bench_function(system.name(), |b| {
            b.iter_batched(
                || Experiment::new(&spec).unwrap(),
                |mut exp| {
                    for _ in 0..spec.trials {
                        black_box(exp.step_trial());
                    }
                    exp
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, expert_step, whole_trials);
criterion_main!(benches);
