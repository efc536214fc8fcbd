//! Where a constant command takes an arm: the scoop's path from the start
//! posture under one command held for a whole trial (no noise), what it
//! touches with every plate absent, and where it comes to rest when the
//! joints reach their limits.
//!
//! ```sh
//! cargo run --release --example corner -- [--config FILE] [--command 0,0,0,0] [--every 20]
//! cargo run --release --example corner -- --sd 1.2 [--rollouts 2000] [--context 0]
//! ```
//!
//! With `--sd`, the same command under the experts' exploration noise at
//! that sd (Eq. 14-15: a Gaussian smoothed by the Appendix's EMA, added,
//! clamped to [0, 1]) in one context, many rollouts: how the reaches end
//! (each sphere, a plate, the time-out) and where the time-outs end. This
//! is how reliable a competent expert's reach is at the noise it still has
//! late in a run.
//!
//! The probe's best reach of the centre sphere is the command `[0, 0, 0, 0]`
//! (every joint at full speed towards its lower limit). Under noise its
//! saturated joints can only slow down, so a miss runs on to the joint-limit
//! corner, where the arm stays until the time-out (docs/lab/screens/seeds).
use cgrail::agent::expert::{Noise, to_delta};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, Touch, World};
use clap::Parser;

#[derive(Parser)]
struct Args {
    /// A config file (TOML); the default world without one.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// The actor output held for the whole trial, four values in [0, 1]
    /// (0.5 keeps a joint still).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 0.0, 0.0, 0.0])]
    command: Vec<f64>,
    /// Print every N-th step.
    #[arg(long, default_value_t = 20)]
    every: u32,
    /// Run the command under exploration noise of this sd instead.
    #[arg(long)]
    sd: Option<f64>,
    /// Rollouts per arm with `--sd`.
    #[arg(long, default_value_t = 2000)]
    rollouts: u64,
    /// The context (nine obstacle bits, 0 = no plates) with `--sd`.
    #[arg(long, default_value_t = 0)]
    context: u16,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p)?,
        None => cgrail::Config::default(),
    };
    let Ok(command) = <[f64; 4]>::try_from(args.command.clone()) else {
        anyhow::bail!("--command takes four values in [0, 1], such as 0,0,0,0");
    };
    let mut world = World::new(&config.world)?;
    if let Some(sd) = args.sd {
        noisy(
            &mut world,
            &config,
            command,
            sd,
            args.rollouts,
            args.context,
        );
        return Ok(());
    }
    for arm in Arm::ALL {
        world.reset(0);
        let delta = to_delta(&command, &world.max_delta());
        let mut q = world.start_posture();
        let lim = world.joint_limits();
        let mut touched = None;
        for t in 1..=config.world.max_steps {
            for j in 0..4 {
                q[j] = (q[j] + delta[j]).clamp(lim[j].0, lim[j].1);
            }
            world.set_joints(arm, q);
            let p = world.scoop_centre(arm);
            let touch = world.touch_at(&p);
            if t % args.every == 0 || (touch.is_some() && touched.is_none()) {
                let deg = q.map(|v| (v.to_degrees() * 10.0).round() / 10.0);
                println!(
                    "{arm:?} step {t:4}: joints {deg:?} deg, scoop [{:.3}, {:.3}, {:.3}], touch {touch:?}",
                    p.x, p.y, p.z
                );
            }
            touched = touched.or(touch.map(|x| (t, x)));
        }
        let p = world.scoop_centre(arm);
        println!(
            "{arm:?}: first touch {touched:?}; at rest after {} steps at [{:.3}, {:.3}, {:.3}]",
            config.world.max_steps, p.x, p.y, p.z
        );
    }
    Ok(())
}

/// `command` under noise of `sd`, `rollouts` times per arm in `context`.
fn noisy(
    world: &mut World,
    config: &cgrail::Config,
    command: [f64; 4],
    sd: f64,
    rollouts: u64,
    context: u16,
) {
    let ema = config.agent.noise_ema;
    for arm in Arm::ALL {
        let mut rng = Stream::for_job(0, StreamId::Probe, arm.index() as u64);
        let (mut spheres, mut plates, mut timeouts) = ([0u64; 3], 0u64, 0u64);
        let (mut end, mut steps_ok) = ([0.0f64; 3], 0u64);
        for _ in 0..rollouts {
            world.reset(context);
            let mut noise = Noise::default();
            let mut outcome = None;
            for t in 1..=config.world.max_steps {
                noise.advance(sd, ema, std::array::from_fn(|_| rng.normal()));
                let delta = to_delta(&noise.apply(&command), &world.max_delta());
                if let Some(touch) = world.step(arm, delta).touch {
                    outcome = Some((t, touch));
                    break;
                }
            }
            match outcome {
                Some((t, Touch::Sphere(i))) => {
                    spheres[i as usize] += 1;
                    steps_ok += u64::from(t);
                }
                Some((_, Touch::Obstacle(_))) => plates += 1,
                None => {
                    timeouts += 1;
                    let p = world.scoop_centre(arm);
                    end = [end[0] + p.x, end[1] + p.y, end[2] + p.z];
                }
            }
        }
        let n = rollouts as f64;
        let k = timeouts.max(1) as f64;
        println!(
            "{arm:?} arm, command {command:?}, sd {sd}, context {context}, {rollouts} rollouts: \
             spheres L/C/R {:.3}/{:.3}/{:.3}, plates {:.3}, time-outs {:.3} (ending at \
             [{:.3}, {:.3}, {:.3}] on average)",
            spheres[0] as f64 / n,
            spheres[1] as f64 / n,
            spheres[2] as f64 / n,
            plates as f64 / n,
            timeouts as f64 / n,
            end[0] / k,
            end[1] / k,
            end[2] / k
        );
        let touched: u64 = spheres.iter().sum();
        if touched > 0 {
            println!(
                "  mean steps to a sphere: {:.0}",
                steps_ok as f64 / touched as f64
            );
        }
    }
}
