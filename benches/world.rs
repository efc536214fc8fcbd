//! The cost of one world step: forward kinematics plus the touch tests, and
//! the step that lights a sphere (which also renders the camera around it)
//! (criterion; `time` is per operation).
//!
//! ```sh
//! cargo bench --bench world
//! ```
//!
//! `world/fk`: forward kinematics of one arm; `world/step/<context>`:
//! random steps of the left arm, resetting on touch or after 800 steps (FK
//! and touch tests; the camera only on the rare lit sphere);
//! `world/lit_step/<sphere>`: the step that lights a sphere (touch, two
//! partial renders, change map), at the end of a planned reach;
//! `world/render`: one full 80x60 frame. Run it on an otherwise idle
//! machine; `cargo test --benches` runs each once.

use std::hint::black_box;

use cgrail::rng::{Stream, StreamId};
use cgrail::sim::plan::{PlanOptions, plan_reach};
use cgrail::sim::{Arm, Frame, World, WorldConfig};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

fn fk(c: &mut Criterion) {
    let world = World::new(&WorldConfig::default()).unwrap();
    let model = world.arm_model(Arm::Left).clone();
    let mut q = world.start_posture();
    let mut i = 0;
    c.bench_function("world/fk", |b| {
        b.iter(|| {
            q[i % 4] += 1e-6;
            i += 1;
            black_box(model.pose(black_box(&q)))
        })
    });
}

fn step(c: &mut Criterion) {
    for (name, context) in [("no_obstacles", 0u16), ("all_9_obstacles", 0x1ff)] {
        let mut world = World::new(&WorldConfig::default()).unwrap();
        let mut rng = Stream::new(1, StreamId::Noise);
        let max = world.max_delta();
        // Deltas drawn up front so the timing is the world's alone.
        let deltas: Vec<[f64; 4]> = (0..4096)
            .map(|_| std::array::from_fn(|j| (2.0 * rng.uniform() - 1.0) * max[j]))
            .collect();
        world.reset(context);
        let (mut i, mut n) = (0, 0);
        c.bench_function(&format!("world/step/{name}"), |b| {
            b.iter(|| {
                let r = world.step(Arm::Left, deltas[i % 4096]);
                i += 1;
                n += 1;
                if r.touch.is_some() || n == 800 {
                    world.reset(context);
                    n = 0;
                }
                black_box(r)
            })
        });
    }
}

fn lit_step(c: &mut Criterion) {
    for (name, target, arm, context) in [
        ("left", 0, Arm::Left, 0x1ffu16),
        ("centre", 1, Arm::Right, 0),
        ("right", 2, Arm::Right, 0x0f0),
    ] {
        let mut world = World::new(&WorldConfig::default()).unwrap();
        let plan = plan_reach(&world, arm, target, context, &PlanOptions::default()).unwrap();
        world.reset(context);
        let (last, before) = plan.deltas.split_last().unwrap();
        for d in before {
            world.step(arm, *d);
        }
        c.bench_function(&format!("world/lit_step/{name}"), |b| {
            b.iter_batched(
                || world.clone(),
                |mut w| {
                    let r = w.step(arm, *last);
                    assert!(r.change.is_some());
                    r
                },
                BatchSize::SmallInput,
            )
        });
    }
}

fn render(c: &mut Criterion) {
    let mut world = World::new(&WorldConfig::default()).unwrap();
    world.reset(0x1ff);
    let mut f = Frame::new();
    c.bench_function("world/render", |b| {
        b.iter(|| {
            world.render(&mut f);
            black_box(&f);
        })
    });
}

criterion_group!(benches, fk, step, lit_step, render);
criterion_main!(benches);
