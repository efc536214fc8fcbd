//! Which constant commands reach which sphere, how fast, and how reliably
//! under noise: every command on a grid of `--levels` values per joint
//! (`levels^4` commands, 0 and 1 included), each held from the start
//! posture for a whole trial in one context (no noise), per arm.
//!
//! ```sh
//! cargo run --release --example reaches -- [--config FILE] [--levels 9] [--context 0] [--sd 1.2] [--rollouts 100]
//! ```
//!
//! Per arm and sphere: the share of the grid's commands whose first touch
//! is that sphere (how much of the command space leads there), the fewest
//! steps any of them takes and the median over them; and the share that
//! ends on a plate or times out. Then every command that reaches a sphere
//! is run `--rollouts` times under the experts' exploration noise at `--sd`
//! (as `corner --sd`): how many reach it in at least 90% of them, and the
//! most reliable, with how its rollouts end. A sphere that only a
//! saturated command reaches, with a long reach, is missed under noise
//! more often than one reached by interior commands in a few dozen steps
//! (docs/lab/screens/seeds, "Where the centre lies").
use cgrail::agent::expert::{Noise, to_delta};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, Touch, World};
use clap::Parser;

#[derive(Parser)]
struct Args {
    /// A config file (TOML); the default world without one.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Values per joint on the command grid (at least 2: 0 and 1).
    #[arg(long, default_value_t = 9)]
    levels: usize,
    /// The context (nine obstacle bits, 0 = no plates).
    #[arg(long, default_value_t = 0)]
    context: u16,
    /// Exploration noise sd of the reliability test.
    #[arg(long, default_value_t = 1.2)]
    sd: f64,
    /// Noisy rollouts per command that reaches a sphere.
    #[arg(long, default_value_t = 100)]
    rollouts: u64,
}

/// How a trial under one constant command ends: the step and what it touched.
fn run(
    world: &mut World,
    arm: Arm,
    command: &[f64; 4],
    context: u16,
    max_steps: u32,
) -> Option<(u32, Touch)> {
    world.reset(context);
    let delta = to_delta(command, &world.max_delta());
    (1..=max_steps).find_map(|t| world.step(arm, delta).touch.map(|x| (t, x)))
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        args.levels >= 2,
        "--levels takes at least 2 values per joint"
    );
    anyhow::ensure!(
        args.context < 512,
        "--context is nine obstacle bits, 0..=511"
    );
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p)?,
        None => cgrail::Config::default(),
    };
    let max_steps = config.world.max_steps;
    let mut world = World::new(&config.world)?;
    let l = args.levels;
    let value = |i: usize| i as f64 / (l - 1) as f64;
    let commands: Vec<[f64; 4]> = (0..l.pow(4))
        .map(|n| {
            [
                value(n % l),
                value(n / l % l),
                value(n / (l * l) % l),
                value(n / (l * l * l)),
            ]
        })
        .collect();
    let names = ["left", "centre", "right"];
    println!(
        "{} commands ({l} levels per joint), context {:#011b}, {max_steps} steps",
        commands.len(),
        args.context
    );
    for arm in Arm::ALL {
        // Per sphere: (steps, command) of every command that reaches it.
        let mut reach: [Vec<(u32, [f64; 4])>; 3] = Default::default();
        let (mut plates, mut timeouts) = (0usize, 0usize);
        for c in &commands {
            match run(&mut world, arm, c, args.context, max_steps) {
                Some((t, Touch::Sphere(i))) => reach[i as usize].push((t, *c)),
                Some((_, Touch::Obstacle(_))) => plates += 1,
                None => timeouts += 1,
            }
        }
        let n = commands.len() as f64;
        println!(
            "{arm:?} arm: plates {:.3}, time-outs {:.3} of the commands",
            plates as f64 / n,
            timeouts as f64 / n
        );
        for (s, hits) in reach.iter_mut().enumerate() {
            hits.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.partial_cmp(&b.1).expect("finite")));
            if hits.is_empty() {
                println!("  {:6}: no command reaches it", names[s]);
                continue;
            }
            let median = hits[hits.len() / 2].0;
            // Every command that reaches it, under noise: the most reliable
            // one and how many reach it in at least 90% of the rollouts.
            let mut best = (-1.0, [0.0; 4], [0.0; 5], 0u32);
            let mut reliable = 0usize;
            for (t, c) in hits.iter() {
                let ends = noisy(
                    &mut world,
                    &config,
                    arm,
                    c,
                    args.sd,
                    args.rollouts,
                    args.context,
                );
                reliable += usize::from(ends[s] >= 0.9);
                if ends[s] > best.0 {
                    best = (ends[s], *c, ends, *t);
                }
            }
            let e = best.2;
            println!(
                "  {:6}: {:.3} of the commands, fewest steps {} ({:?}), median {median}; at sd {}: \
                 {reliable} reach it in >= 0.9 of {} rollouts; the most reliable {:?} ({} steps): \
                 L/C/R {:.3}/{:.3}/{:.3}, plates {:.3}, time-outs {:.3}",
                names[s],
                hits.len() as f64 / n,
                hits[0].0,
                hits[0].1,
                args.sd,
                args.rollouts,
                best.1,
                best.3,
                e[0],
                e[1],
                e[2],
                e[3],
                e[4]
            );
        }
    }
    Ok(())
}

/// Shares of `rollouts` noisy rollouts of `command` that end on each
/// sphere, on a plate, and at the time-out.
fn noisy(
    world: &mut World,
    config: &cgrail::Config,
    arm: Arm,
    command: &[f64; 4],
    sd: f64,
    rollouts: u64,
    context: u16,
) -> [f64; 5] {
    let ema = config.agent.noise_ema;
    let mut rng = Stream::for_job(0, StreamId::Probe, arm.index() as u64);
    let mut ends = [0u64; 5];
    for _ in 0..rollouts {
        world.reset(context);
        let mut noise = Noise::default();
        let mut end = 4;
        for _ in 0..config.world.max_steps {
            noise.advance(sd, ema, std::array::from_fn(|_| rng.normal()));
            let delta = to_delta(&noise.apply(command), &world.max_delta());
            match world.step(arm, delta).touch {
                Some(Touch::Sphere(i)) => {
                    end = i as usize;
                    break;
                }
                Some(Touch::Obstacle(_)) => {
                    end = 3;
                    break;
                }
                None => {}
            }
        }
        ends[end] += 1;
    }
    ends.map(|k| k as f64 / rollouts as f64)
}
