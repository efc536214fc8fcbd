//! Episodes of the Python env `cgrail/Reach-v0` computed on
//! [`cgrail::sim::World`] directly, without the Python package: the
//! reference its test compares with bit for bit
//! (`python/tests/test_env.py`).
//!
//! ```sh
//! cargo run --release --example reach_trajectory > python/tests/data/reach_trajectory.json
//! ```
//!
//! An episode as `python/src/env.rs` defines it: the context from the
//! contexts stream of the seed (`draw_context_as(world.context_draw)`) or a
//! fixed one, `World::reset`, then one `World::step` of the arm per action
//! (`delta_j = f64::from(a_j) * max_delta_j`, `a` float32) until a touch or
//! `world.max_steps` steps, with the Appendix's rewards. Each episode's
//! action is constant: the direct reach of a sphere (`plan::direct_reach`,
//! so most episodes touch something) or, every fourth episode, a random
//! command. Printed per episode: the action, the first three joint
//! vectors, the last, the FNV-1a 64 hash of the little-endian bytes of
//! every joint vector from the reset on, and how the episode ended.
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::plan::direct_reach;
use cgrail::sim::{Arm, Touch, World, WorldConfig, draw_context_as};
use serde_json::{Value, json};

/// FNV-1a, 64 bits.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn joints(&mut self, q: &[f64; 4]) {
        for x in q {
            for b in x.to_le_bytes() {
                self.0 ^= u64::from(b);
                self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
}

struct Task {
    name: &'static str,
    goal: u8,
    arm: Arm,
    context: Option<u16>,
    seed: u64,
    episodes: usize,
}

fn main() {
    let cfg = cgrail::Config::default();
    let base = World::new(&cfg.world).expect("the default world builds");
    let md = base.max_delta();
    let tasks = [
        Task {
            name: "left-left-drawn",
            goal: 0,
            arm: Arm::Left,
            context: None,
            seed: 7,
            episodes: 12,
        },
        Task {
            name: "right-centre-fixed",
            goal: 1,
            arm: Arm::Right,
            context: Some(0b000_111_000),
            seed: 3,
            episodes: 4,
        },
    ];
    let mut out = Vec::new();
    for t in &tasks {
        let reaches: Vec<[f32; 4]> = (0..3)
            .map(|s| {
                let d = direct_reach(&base, t.arm, s, 3.0).expect("every sphere is in reach")[0];
                std::array::from_fn(|j| (d[j] / md[j]) as f32)
            })
            .collect();
        let mut contexts = Stream::new(t.seed, StreamId::Contexts);
        let mut commands = Stream::new(t.seed, StreamId::Eval);
        let mut world = base.clone();
        let mut episodes = Vec::new();
        for e in 0..t.episodes {
            let context = t.context.unwrap_or_else(|| {
                draw_context_as(WorldConfig::default().context_draw, &mut contexts)
            });
            let action: [f32; 4] = if e % 4 == 3 {
                std::array::from_fn(|_| (2.0 * commands.uniform() - 1.0) as f32)
            } else {
                reaches[e % 3]
            };
            world.reset(context);
            let mut hash = Fnv::new();
            let mut q = world.joints(t.arm);
            hash.joints(&q);
            let mut first = vec![q];
            let mut steps = 0u32;
            let (reward, change, sphere, obstacle, timeout) = loop {
                let delta: [f64; 4] = std::array::from_fn(|j| f64::from(action[j]) * md[j]);
                let r = world.step(t.arm, delta);
                steps += 1;
                q = world.joints(t.arm);
                hash.joints(&q);
                if first.len() < 3 {
                    first.push(q);
                }
                let change = r.change.as_ref().map_or(0, |m| m.count());
                match r.touch {
                    Some(Touch::Sphere(i)) => {
                        let reward = if i == t.goal {
                            cfg.agent.reward_goal
                        } else {
                            cfg.agent.reward_other_sphere
                        };
                        break (reward, change, i64::from(i), -1, false);
                    }
                    Some(Touch::Obstacle(i)) => {
                        break (cfg.agent.reward_obstacle, change, -1, i64::from(i), false);
                    }
                    None if steps == cfg.world.max_steps => {
                        break (cfg.agent.reward_timeout, change, -1, -1, true);
                    }
                    None => {}
                }
            };
            episodes.push(json!({
                "context": context,
                "action": action.map(f64::from),
                "first_joints": first,
                "last_joints": q,
                "joints_fnv1a64": format!("{:016x}", hash.0),
                "steps": steps,
                "reward": reward,
                "timeout": timeout,
                "sphere": sphere,
                "obstacle": obstacle,
                "change_pixels": change,
            }));
        }
        out.push(json!({
            "name": t.name,
            "goal": t.goal,
            "arm": if t.arm == Arm::Left { "left" } else { "right" },
            "context": t.context,
            "seed": t.seed,
            "episodes": episodes,
        }));
    }
    let doc: Value = json!({
        "about": "cgrail/Reach-v0 episodes on cgrail::sim::World (default config); \
                  made by `cargo run --release --example reach_trajectory`",
        "tasks": out,
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&doc).expect("JSON of plain values")
    );
}
