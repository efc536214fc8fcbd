//! Throughput of whole runs, per system, and of the world alone (criterion;
//! the `thrpt` line is learning steps per second, or world steps).
//!
//! ```sh
//! cargo bench --bench throughput                             # 4 systems x 3,000 trials
//! CGRAIL_BENCH_TRIALS=20000 cargo bench --bench throughput   # longer runs
//! cargo bench --bench throughput -- systems/c-grail          # one system
//! ```
//!
//! `systems/<system>`: one iteration is a whole run of seed 0 (3,000
//! trials, or `CGRAIL_BENCH_TRIALS`), its throughput counted in the
//! learning steps the run takes (ns per step is the inverse). `world/step`:
//! random deltas on the left arm in one context, resetting on touch or
//! after 800 steps (FK and touch tests, no camera unless a sphere lights
//! up). Nothing is written: this is the cost of the trial loop alone (the
//! recording overhead is `benches/record.rs`, peak memory
//! `benches/memory.rs`). `cargo test --benches` runs each once.

use std::hint::black_box;
use std::time::Duration;

use cgrail::agent::System;
use cgrail::experiment::{Experiment, RunSpec};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, World};
use criterion::{BatchSize, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};

/// Trials per run: `CGRAIL_BENCH_TRIALS`, else 3,000.
fn trials() -> u64 {
    std::env::var("CGRAIL_BENCH_TRIALS")
        .map(|s| s.parse().expect("CGRAIL_BENCH_TRIALS: a number of trials"))
        .unwrap_or(3_000)
}

fn systems(c: &mut Criterion) {
    let mut g = c.benchmark_group("systems");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    for system in System::ALL {
        let spec = RunSpec {
            system,
            seed: 0,
            trials: trials(),
            config: cgrail::Config::default(),
        };
        let mut exp = Experiment::new(&spec).expect("default spec");
        let steps: u64 = (0..spec.trials)
            .map(|_| exp.step_trial().steps as u64)
            .sum();
        g.throughput(Throughput::Elements(steps));
        g.bench_function(system.name(), |b| {
            b.iter_batched(
                || Experiment::new(&spec).expect("default spec"),
                |mut exp| {
                    while exp.next_trial_index() < spec.trials {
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

fn world(c: &mut Criterion) {
    let cfg = cgrail::Config::default();
    let mut world = World::new(&cfg.world).expect("default world");
    let mut rng = Stream::new(1, StreamId::Noise);
    let max = world.max_delta();
    let context = 0b101_010_101;
    world.reset(context);
    let mut n_in_trial = 0;
    let mut g = c.benchmark_group("world");
    g.throughput(Throughput::Elements(1));
    g.bench_function("step", |b| {
        b.iter(|| {
            let d = [0, 1, 2, 3].map(|j| (2.0 * rng.uniform() - 1.0) * max[j]);
            let r = world.step(Arm::Left, d);
            n_in_trial += 1;
            if r.touch.is_some() || n_in_trial == 800 {
                world.reset(context);
                n_in_trial = 0;
            }
            black_box(r)
        })
    });
    g.finish();
}

criterion_group!(benches, systems, world);
criterion_main!(benches);
