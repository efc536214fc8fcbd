//! An agent of your own, written in Rust, in cgrail's open-ended experiment
//! and recorded as cgrail records its own (docs/agents.md).
//!
//! ```sh
//! cargo run --release --example outside_agent -- wander.mcap 2000
//! cgrail replay wander.mcap          # re-simulates every trial from its commands
//! cgrail summarize wander.mcap       # the paper's metric for each declared goal
//! ```
//!
//! The agent is deliberately simple: each episode it declares the goal
//! (sphere) it has succeeded at least often, moves one arm with a smooth,
//! seeded random command held for 20 steps at a time, and keeps the
//! command that last touched each sphere as its own field (written to the
//! recording with the trial). It implements [`cgrail::open::Policy`];
//! [`cgrail::record::outside::record`] runs and records it.
use cgrail::config::Config;
use cgrail::open::{Commands, End, Policy, Reset, Step};
use cgrail::record::outside::record;
use cgrail::sim::{Touch, World};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

struct Wander {
    rng: ChaCha8Rng,
    arm: usize,
    goal: u8,
    held: [f64; 4],
    successes: [u32; 3],
}

impl Policy for Wander {
    fn begin(&mut self, _episode: u64) -> Reset {
        // The goal it is least good at, the arm on that side.
        self.goal = (0..3u8)
            .min_by_key(|&g| self.successes[usize::from(g)])
            .unwrap_or(0);
        self.arm = if self.goal == 0 { 0 } else { 1 };
        Reset {
            context: None,
            goal: Some(self.goal),
        }
    }

    fn act(&mut self, _world: &World, steps: u32) -> Commands {
        if steps.is_multiple_of(20) {
            self.held = std::array::from_fn(|_| {
                (self.rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            });
        }
        let mut c = [[0.0; 4]; 2];
        c[self.arm] = self.held;
        c
    }

    fn observe(&mut self, step: &Step) {
        if let Some(End::Touch(_, Touch::Sphere(s))) = step.end
            && s == self.goal
        {
            self.successes[usize::from(s)] += 1;
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "wander.mcap".into());
    let episodes: u64 = args
        .next()
        .map_or(2000, |n| n.parse().expect("episodes: a number"));
    let mut agent = Wander {
        rng: ChaCha8Rng::seed_from_u64(7),
        arm: 0,
        goal: 0,
        held: [0.0; 4],
        successes: [0; 3],
    };
    let n = record(
        std::path::Path::new(&path),
        "wander",
        &Config::default(),
        0,
        &mut agent,
        episodes,
    )
    .unwrap_or_else(|e| {
        eprintln!("outside_agent: {e}");
        std::process::exit(2);
    });
    println!(
        "recorded {n} trials of 'wander' to {path}; successes per sphere {:?}",
        agent.successes
    );
}
