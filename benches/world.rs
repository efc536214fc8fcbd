//! The cost of one world step: forward kinematics plus the touch tests, and
//! the step that lights a sphere (which also renders the camera around it).
//!
//! ```sh
//! cargo bench --bench world
//! ```
//!
//! Figures are wall-clock means over many repetitions on one core; run it
//! on an otherwise idle machine.

use std::hint::black_box;
use std::time::Instant;

use cgrail::rng::{Stream, StreamId};
use cgrail::sim::plan::{PlanOptions, plan_reach};
use cgrail::sim::{Arm, Frame, World, WorldConfig};

/// Random steps of the left arm in `context`, resetting on touch or after
/// 800 steps: ns per `World::step` (FK + touch tests; the camera only on the
/// rare lit sphere).
fn step_ns(context: u16, steps: u64) -> (f64, u64) {
    let mut world = World::new(&WorldConfig::default()).unwrap();
    let mut rng = Stream::new(1, StreamId::Noise);
    let max = world.max_delta();
    // Deltas drawn up front so the timing is the world's alone.
    let deltas: Vec<[f64; 4]> = (0..4096)
        .map(|_| std::array::from_fn(|j| (2.0 * rng.uniform() - 1.0) * max[j]))
        .collect();
    world.reset(context);
    let (mut n, mut touches) = (0, 0);
    let t0 = Instant::now();
    for i in 0..steps {
        let r = world.step(Arm::Left, deltas[(i % 4096) as usize]);
        n += 1;
        if r.touch.is_some() || n == 800 {
            touches += r.touch.is_some() as u64;
            world.reset(context);
            n = 0;
        }
    }
    (t0.elapsed().as_nanos() as f64 / steps as f64, touches)
}

/// ns per step that lights a sphere (touch + two partial renders + change map).
fn lit_step_ns(reps: usize) -> f64 {
    let mut world = World::new(&WorldConfig::default()).unwrap();
    let mut total = 0.0;
    let mut count = 0;
    for (target, arm, context) in [
        (0, Arm::Left, 0x1ffu16),
        (1, Arm::Right, 0),
        (2, Arm::Right, 0x0f0),
    ] {
        let plan = plan_reach(&world, arm, target, context, &PlanOptions::default()).unwrap();
        world.reset(context);
        let (last, before) = plan.deltas.split_last().unwrap();
        for d in before {
            world.step(arm, *d);
        }
        let mut copies: Vec<World> = (0..reps).map(|_| world.clone()).collect();
        let t0 = Instant::now();
        for w in copies.iter_mut() {
            let r = w.step(arm, *last);
            assert!(r.change.is_some());
            black_box(r);
        }
        total += t0.elapsed().as_nanos() as f64;
        count += reps;
    }
    total / count as f64
}

/// ns per full 80x60 frame.
fn render_ns(reps: usize) -> f64 {
    let mut world = World::new(&WorldConfig::default()).unwrap();
    world.reset(0x1ff);
    let mut f = Frame::new();
    let t0 = Instant::now();
    for _ in 0..reps {
        world.render(&mut f);
        black_box(&f);
    }
    t0.elapsed().as_nanos() as f64 / reps as f64
}

/// ns per forward kinematics of one arm.
fn fk_ns(reps: usize) -> f64 {
    let world = World::new(&WorldConfig::default()).unwrap();
    let model = world.arm_model(Arm::Left).clone();
    let mut q = world.start_posture();
    let t0 = Instant::now();
    for i in 0..reps {
        q[i % 4] += 1e-6;
        black_box(model.pose(black_box(&q)));
    }
    t0.elapsed().as_nanos() as f64 / reps as f64
}

fn main() {
    // `cargo bench` passes `--bench`; anything else (`cargo test --benches`) is a quick smoke run.
    let quick = !std::env::args().any(|a| a == "--bench");
    let scale = if quick { 1 } else { 10 };
    println!("world step benchmark (release build, one core)");
    println!(
        "  forward kinematics (one arm): {:>8.0} ns",
        fk_ns(200_000 * scale)
    );
    for (name, ctx) in [("no obstacles", 0u16), ("all 9 obstacles", 0x1ff)] {
        let (ns, touches) = step_ns(ctx, 400_000 * scale as u64);
        println!("  step, {name:<16} {ns:>8.0} ns  (FK + touch tests; {touches} touches)");
    }
    println!(
        "  step that lights a sphere:    {:>8.0} ns  (touch + camera + change map)",
        lit_step_ns(2_000 * scale)
    );
    println!(
        "  full 80x60 frame render:      {:>8.0} ns",
        render_ns(200 * scale)
    );
}
