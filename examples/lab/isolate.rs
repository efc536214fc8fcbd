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
//! attempts, success over its last 500 attempts, goal-contexts, and how the
//! last 500 went (per arm; their failures on a plate, another sphere or the
//! time-out); then the share of seeds below 0.1 over the last 500 attempts
//! (retreat) and the mean, and for the learning seeds: the arms' shares,
//! where their time-outs end (joints at a limit, mean posture) and the
//! failure rate with each plate present and absent (a goal whose failures
//! do not depend on any plate misses on its own reach, not on a plate).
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
    /// The last 500 attempts: per arm (attempts, successes), and how the
    /// failures ended (a plate, another sphere, the time-out).
    tail_arms: [(u32, u32); 2],
    tail_ends: [u32; 3],
    /// Time-outs of the last 500 attempts: how many joints end within half
    /// a degree of a limit (summed), and the summed end posture (radians).
    tail_pinned: u32,
    tail_end_q: [f64; 4],
    /// The last 500 attempts by plate k present (index k) and absent
    /// (9 + k): (attempts, failures).
    tail_by_plate: [(u32, u32); 18],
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
    let mut tail: std::collections::VecDeque<(u8, bool, Outcome, [f64; 4], u16)> =
        Default::default();
    let limits = env.joint_limits();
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
            tail.push_back((
                r.arm,
                r.success,
                r.outcome,
                env.joints(r.arm),
                r.context & mask,
            ));
            if tail.len() > 500 {
                tail.pop_front();
            }
        }
    }
    for &(arm, success, outcome, q, context) in &tail {
        for k in 0..9 {
            let b = &mut res.tail_by_plate[if context >> k & 1 == 1 { k } else { 9 + k }];
            b.0 += 1;
            b.1 += u32::from(!success);
        }
        if !success && matches!(outcome, Outcome::Timeout) {
            for j in 0..4 {
                let near = |x: f64| (q[j] - x).abs() < 0.5f64.to_radians();
                res.tail_pinned += u32::from(near(limits[j].0) || near(limits[j].1));
                res.tail_end_q[j] += q[j];
            }
        }
        let a = &mut res.tail_arms[usize::from(arm)];
        a.0 += 1;
        a.1 += u32::from(success);
        if !success {
            res.tail_ends[match outcome {
                Outcome::Obstacle(_) => 0,
                Outcome::Sphere(_) => 1,
                Outcome::Timeout => 2,
            }] += 1;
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
                "seed {s}: discovered {:?} attempts {} first300 {} last500 {:.2} contexts {} \
                 (last 500: left arm {}/{}, right arm {}/{} successes/attempts; failures: plates {}, other sphere {}, time-outs {})",
                r.discovered,
                r.attempts,
                r.first300,
                r.last_rate,
                r.contexts,
                r.tail_arms[0].1,
                r.tail_arms[0].0,
                r.tail_arms[1].1,
                r.tail_arms[1].0,
                r.tail_ends[0],
                r.tail_ends[1],
                r.tail_ends[2]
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
    print_learning(&results);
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

/// The seeds that learn (last 500 attempts' success 0.1 or more): arms,
/// failures, where their time-outs end, and the failure rate by plate.
fn print_learning(results: &[SeedResult]) {
    let learning: Vec<&SeedResult> = results.iter().filter(|r| r.last_rate >= 0.1).collect();
    let nl = learning.len().max(1) as f64;
    let per = |f: &dyn Fn(&SeedResult) -> f64| learning.iter().map(|r| f(r)).sum::<f64>() / nl;
    let rate = |a: (u32, u32)| {
        if a.0 == 0 {
            f64::NAN
        } else {
            a.1 as f64 / a.0 as f64
        }
    };
    println!(
        "  learning seeds, last 500 attempts: the more used arm takes {:.3} of them and succeeds in {:.3}, the other {:.3} (over seeds where it moved at all); failures per 500: plates {:.1}, other sphere {:.1}, time-outs {:.1}",
        per(&|r| r.tail_arms[0].0.max(r.tail_arms[1].0) as f64
            / (r.tail_arms[0].0 + r.tail_arms[1].0).max(1) as f64),
        per(&|r| {
            let m = usize::from(r.tail_arms[1].0 > r.tail_arms[0].0);
            rate(r.tail_arms[m])
        }),
        {
            let v: Vec<f64> = learning
                .iter()
                .map(|r| rate(r.tail_arms[usize::from(r.tail_arms[1].0 <= r.tail_arms[0].0)]))
                .filter(|x| !x.is_nan())
                .collect();
            // NaN when the other arm never moved: no rate to give.
            v.iter().sum::<f64>() / v.len() as f64
        },
        per(&|r| r.tail_ends[0] as f64),
        per(&|r| r.tail_ends[1] as f64),
        per(&|r| r.tail_ends[2] as f64),
    );
    let timeouts: f64 = learning
        .iter()
        .map(|r| r.tail_ends[2] as f64)
        .sum::<f64>()
        .max(1.0);
    let q: Vec<f64> = (0..4)
        .map(|j| (learning.iter().map(|r| r.tail_end_q[j]).sum::<f64>() / timeouts).to_degrees())
        .map(|d| (d * 10.0).round() / 10.0)
        .collect();
    println!(
        "  their time-outs end with {:.2} of 4 joints at a limit on average, mean end posture {q:?} deg",
        learning.iter().map(|r| r.tail_pinned as f64).sum::<f64>() / timeouts
    );
    let fail = |i: usize| {
        let (a, f) = learning.iter().fold((0u32, 0u32), |(a, f), r| {
            (a + r.tail_by_plate[i].0, f + r.tail_by_plate[i].1)
        });
        (f as f64 / a.max(1) as f64 * 1000.0).round() / 1000.0
    };
    println!(
        "  their failure rate with plate k present / absent, k = 0..9 (left sphere's 0-2, centre's 3-5, right's 6-8): {:?}",
        (0..9).map(|k| (fail(k), fail(9 + k))).collect::<Vec<_>>()
    );
}
