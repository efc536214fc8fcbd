//! One goal learned alone: the C-GRAIL agent in a world where only sphere
//! `--goal` lights up (touching another sphere still ends the trial, with
//! the Appendix's reward for another sphere, but it is never discovered as
//! a goal), so every trial after its discovery pursues that one goal with
//! the real agent code (context detector, expert selection, transfer).
//! Answers in seconds how often a goal's experts learn it and how often they
//! retreat (learn to avoid it), per seed, without the other goals' timing.
//!
//! ```sh
//! cargo run --release --example isolate -- 0..40 1500 [config.toml] [--goal 1] [--threads 2]
//! ```
//!
//! `--mask 0bBITS` keeps only those plates (the drawn context AND the mask);
//! `--pass-other-spheres` lets the sensor pass through the other spheres
//! (they neither end the trial nor reward it): mechanism tests.
//!
//! Per seed: the trial of discovery, successes in the goal's first 300
//! attempts, success over its last 500 attempts, goal-contexts; then the
//! share of seeds below 0.1 over the last 500 attempts (retreat) and the
//! mean.
use cgrail::agent::{Agent, System};
use cgrail::experiment::{Env, Outcome, SimEnv, Streams, run_trial};
use cgrail::rng::Stream;
use cgrail::sim::ChangeMap;

struct Isolated {
    inner: SimEnv,
    target: u8,
    mask: u16,
    other_ends: bool,
}

impl Env for Isolated {
    type Map = ChangeMap;
    fn draw_context(&self, stream: &mut Stream) -> u16 {
        self.inner.draw_context(stream)
    }
    fn reset(&mut self, context: u16) {
        self.inner.reset(context & self.mask)
    }
    fn joints(&self, arm: u8) -> [f64; 4] {
        self.inner.joints(arm)
    }
    fn step(&mut self, arm: u8, delta: [f64; 4]) -> (Option<Outcome>, Option<ChangeMap>) {
        let (touch, ch) = self.inner.step(arm, delta);
        match touch {
            Some(Outcome::Sphere(s)) if s != self.target && self.other_ends => (touch, None),
            Some(Outcome::Sphere(s)) if s != self.target => (None, None),
            _ => (touch, ch),
        }
    }
    fn joint_limits(&self) -> [(f64, f64); 4] {
        self.inner.joint_limits()
    }
    fn max_delta(&self) -> [f64; 4] {
        self.inner.max_delta()
    }
    fn max_steps(&self) -> u32 {
        self.inner.max_steps()
    }
}

#[derive(Clone, Copy, Default)]
struct SeedResult {
    discovered: Option<u64>,
    first300: u32,
    last_rate: f64,
    contexts: usize,
    attempts: u64,
    /// How the goal's first 300 attempts ended: plate 0..9, another sphere,
    /// time-out, success.
    early_ends: [u32; 12],
}

fn run_seed(
    config: &cgrail::Config,
    system: System,
    target: u8,
    mask: u16,
    other_ends: bool,
    seed: u64,
    trials: u64,
) -> SeedResult {
    let inner = SimEnv::new(&config.world).unwrap();
    let mut env = Isolated {
        inner,
        target,
        mask,
        other_ends,
    };
    let mut agent: Agent<ChangeMap> =
        Agent::new(system, &config.agent, env.joint_limits(), env.max_delta());
    let mut streams = Streams::new(seed);
    let mut digest = 0u64;
    let mut res = SeedResult::default();
    let mut outcomes: Vec<bool> = Vec::new();
    for t in 0..trials {
        let r = run_trial(t, &mut agent, &mut env, &mut streams, &mut digest);
        if !r.discovered_goals.is_empty() && res.discovered.is_none() {
            res.discovered = Some(t);
        }
        if r.goal.is_some() {
            if outcomes.len() < 300 {
                let k = if r.success {
                    11
                } else {
                    match r.outcome {
                        Outcome::Obstacle(p) => p as usize,
                        Outcome::Sphere(_) => 9,
                        Outcome::Timeout => 10,
                    }
                };
                res.early_ends[k] += 1;
            }
            outcomes.push(r.success);
        }
    }
    res.attempts = outcomes.len() as u64;
    res.first300 = outcomes.iter().take(300).filter(|&&s| s).count() as u32;
    let tail = &outcomes[outcomes.len().saturating_sub(500)..];
    res.last_rate = tail.iter().filter(|&&s| s).count() as f64 / tail.len().max(1) as f64;
    res.contexts = agent.context_count();
    res
}

mod common;

/// One goal alone, many seeds (see the module doc).
#[derive(clap::Parser)]
struct Args {
    #[command(flatten)]
    runs: common::Runs,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Keep only these plates, as nine bits (e.g. 0b110111011).
    #[arg(long, value_parser = mask, default_value = "0b111111111")]
    mask: u16,
    /// Let the touch sensor pass through the other spheres.
    #[arg(long)]
    pass_other_spheres: bool,
}

fn mask(s: &str) -> Result<u16, String> {
    u16::from_str_radix(s.trim_start_matches("0b"), 2)
        .ok()
        .filter(|m| *m <= 0x1ff)
        .ok_or_else(|| format!("'{s}' is not nine bits such as 0b110111011"))
}

fn main() {
    let args = <Args as clap::Parser>::parse();
    let r = &args.runs;
    let config = r.config();
    let (s0, s1, trials) = (r.seeds.start, r.seeds.end, r.trials);
    let (target, threads, system, quiet) = (r.goal, args.threads, r.system, r.quiet);
    let (mask, other_ends) = (args.mask, !args.pass_other_spheres);
    let seeds: Vec<u64> = (s0..s1).collect();
    let mut results = vec![SeedResult::default(); seeds.len()];
    let chunk = seeds.len().div_ceil(threads.max(1));
    std::thread::scope(|sc| {
        for (ss, rs) in seeds.chunks(chunk).zip(results.chunks_mut(chunk)) {
            let config = &config;
            sc.spawn(move || {
                for (s, r) in ss.iter().zip(rs.iter_mut()) {
                    *r = run_seed(config, system, target, mask, other_ends, *s, trials);
                }
            });
        }
    });
    let mut retreat = 0;
    let mut sum = 0.0;
    for (s, r) in seeds.iter().zip(&results) {
        if !quiet {
            println!(
                "seed {s}: discovered {:?} attempts {} first300 {} last500 {:.2} contexts {}",
                r.discovered, r.attempts, r.first300, r.last_rate, r.contexts
            );
        }
        if r.last_rate < 0.1 {
            retreat += 1;
        }
        sum += r.last_rate;
    }
    let below = |x: f64| results.iter().filter(|r| r.last_rate < x).count();
    let mut sorted: Vec<f64> = results.iter().map(|r| r.last_rate).collect();
    sorted.sort_by(f64::total_cmp);
    let first300: f64 =
        results.iter().map(|r| r.first300 as f64).sum::<f64>() / results.len() as f64;
    for (name, keep) in [("learning", false), ("retreating", true)] {
        let group: Vec<&SeedResult> = results
            .iter()
            .filter(|r| (r.last_rate < 0.1) == keep)
            .collect();
        let mut ends = [0u32; 12];
        for r in &group {
            for (e, c) in ends.iter_mut().zip(r.early_ends) {
                *e += c;
            }
        }
        let n = group.len().max(1) as f64;
        println!(
            "  {name} seeds ({}): first 300 attempts end, per seed: plates {:?} other sphere {:.1} time-out {:.1} success {:.1}",
            group.len(),
            ends[..9]
                .iter()
                .map(|&c| (c as f64 / n * 10.0).round() / 10.0)
                .collect::<Vec<_>>(),
            ends[9] as f64 / n,
            ends[10] as f64 / n,
            ends[11] as f64 / n
        );
    }
    println!(
        "goal sphere {target}, {} seeds x {trials} trials: retreat (last 500 < 0.1) {retreat}, < 0.3 {}, < 0.5 {}, mean last500 {:.3}, 10th pct {:.2}, successes in first 300 attempts {first300:.1}, goal-contexts {:.1} (max {})",
        seeds.len(),
        below(0.3),
        below(0.5),
        sum / seeds.len() as f64,
        sorted[sorted.len() / 10],
        results.iter().map(|r| r.contexts).sum::<usize>() as f64 / seeds.len() as f64,
        results.iter().map(|r| r.contexts).max().unwrap_or(0),
    );
}
