//! Instrument for the centre goal's early learning: for each seed, how the
//! pursued goal's attempts end per arm in windows of attempts, what the
//! moving expert's actor outputs and critic value are at the start posture,
//! and where its time-outs end (the scoop's final position).
//!
//! ```sh
//! cargo run --release --example centre -- 500..540 10000 [config.toml] [--goal SPHERE] [--window N] [--quiet]
//! ```
//!
//! Prints one line per window per seed (unless `--quiet`) and one summary
//! line per seed: the goal's performance at the end, its successes in its
//! first 100 / 300 / 1000 attempts, the trial it was discovered, and the
//! mean final scoop position of its time-outs.
use cgrail::agent::{Agent, ContextEntry};
use cgrail::experiment::{Experiment, Outcome, RunSpec, TraceStep};
use cgrail::metrics::Performance;
use cgrail::sim::{Arm, ChangeMap, World};

mod common;

/// The centre goal's attempts per seed and window (see the module doc).
#[derive(clap::Parser)]
struct Args {
    #[command(flatten)]
    runs: common::Runs,
    /// Attempts of that goal per printed window.
    #[arg(long, default_value_t = 250)]
    window: u64,
}

fn main() {
    let args = <Args as clap::Parser>::parse();
    let r = &args.runs;
    let config = r.config();
    let (s0, s1, trials) = (r.seeds.start, r.seeds.end, r.trials);
    let (target, window, quiet, system) = (r.goal, args.window, r.quiet, r.system);
    let world = World::new(&config.world).unwrap();
    let mut worst_count = 0;
    for seed in s0..s1 {
        let spec = RunSpec {
            system,
            seed,
            trials,
            config: config.clone(),
        };
        let mut exp = Experiment::new(&spec).unwrap();
        let mut perf = Performance::new();
        let mut spheres: Vec<u8> = vec![];
        let mut trace: Vec<TraceStep> = Vec::new();
        let mut attempts = 0u64;
        let mut successes_at = [0u64; 3]; // first 100, 300, 1000 attempts
        let mut discovered_at = None;
        // per arm: [attempts, success, other sphere, plate, timeout]
        let mut w = [[0u64; 5]; 2];
        let mut to_end = [0.0f64; 3];
        let mut to_n = 0u64;
        for t in 0..trials {
            trace.clear();
            let r = exp.step_trial_traced(&mut trace);
            perf.observe(&r);
            for &(_, s) in &r.discovered_goals {
                spheres.push(s);
                if s == target {
                    discovered_at = Some(t);
                }
            }
            let Some(g) = r.goal else { continue };
            if spheres[g as usize] != target {
                continue;
            }
            attempts += 1;
            let a = r.arm as usize;
            w[a][0] += 1;
            let k = if r.success {
                1
            } else {
                match r.outcome {
                    Outcome::Sphere(_) => 2,
                    Outcome::Obstacle(_) => 3,
                    Outcome::Timeout => 4,
                }
            };
            w[a][k] += 1;
            if r.success {
                for (j, lim) in [100u64, 300, 1000].iter().enumerate() {
                    if attempts <= *lim {
                        successes_at[j] += 1;
                    }
                }
            }
            if k == 4
                && let Some(last) = trace.last()
            {
                let arm = if last.arm == 0 { Arm::Left } else { Arm::Right };
                let p = world.arm_model(arm).pose(&last.joints).scoop;
                to_end[0] += p.x;
                to_end[1] += p.y * if last.arm == 0 { 1.0 } else { -1.0 };
                to_end[2] += p.z;
                to_n += 1;
            }
            if attempts.is_multiple_of(window) && !quiet {
                let agent = exp.agent();
                let goal = &agent.goals()[g as usize];
                let mut line = format!(
                    "seed {seed} t{:>6} att {:>5} rcf {:09b} ctx {:>3} perf {:.2} |",
                    t + 1,
                    attempts,
                    goal.rcf,
                    goal.contexts.len(),
                    perf.values()[target as usize],
                );
                // the goal-context of this trial
                let entry = &goal.contexts[&r.goal_contexts[g as usize]];
                line += &arm_columns(agent, &world, entry, &w);
                if to_n > 0 {
                    line += &format!(
                        " to-end x{:.3} |y|{:.3} z{:+.3}",
                        to_end[0] / to_n as f64,
                        to_end[1] / to_n as f64,
                        to_end[2] / to_n as f64
                    );
                }
                println!("{line}");
                w = [[0; 5]; 2];
                to_end = [0.0; 3];
                to_n = 0;
            }
        }
        let p = perf.values();
        let worst = p.iter().take(3).cloned().fold(1.0f64, f64::min);
        if worst < 0.9 {
            worst_count += 1;
        }
        println!(
            "SEED {seed} perf {:.2}/{:.2}/{:.2} worst {:.2} goal{target}: discovered t{:?} attempts {attempts} succ first100 {} first300 {} first1000 {} contexts {}",
            p[0],
            p[1],
            p[2],
            worst,
            discovered_at,
            successes_at[0],
            successes_at[1],
            successes_at[2],
            exp.agent().context_count(),
        );
    }
    println!("seeds with a goal below 0.9: {worst_count} of {}", s1 - s0);
}

/// The columns of each arm's expert in goal-context `entry` after a window
/// of `w` (attempts, successes, other sphere, plate, time-out per arm):
/// its counts, gain, selector, outputs and value at the start posture.
fn arm_columns(
    agent: &Agent<ChangeMap>,
    world: &World,
    entry: &ContextEntry,
    w: &[[u64; 5]; 2],
) -> String {
    let start = world.start_posture();
    let mut line = String::new();
    let mut y = Box::new([0.0; cgrail::agent::expert::UNITS]);
    agent.rbf().encode(&start, &mut y);
    for (arm, &c) in w.iter().enumerate() {
        let e = &agent.experts()[entry.experts[arm] as usize];
        let (o, v) = e
            .params
            .as_ref()
            .map(|p| {
                let f = p.forward(&y);
                (f.action, f.value)
            })
            .unwrap_or(([0.5; 4], 0.0));
        line += &format!(
            " {} n{:>4} ok{:>4} oth{:>4} pl{:>4} to{:>4} d{:.3} sel{:.2} o[{:.2} {:.2} {:.2} {:.2}] V{:+.3} |",
            if arm == 0 { "L" } else { "R" },
            c[0],
            c[1],
            c[2],
            c[3],
            c[4],
            e.d,
            entry.selector[arm],
            o[0],
            o[1],
            o[2],
            o[3],
            v
        );
    }
    line
}
