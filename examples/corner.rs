//! Where a constant command takes an arm: the scoop's path from the start
//! posture under one command held for a whole trial (no noise), what it
//! touches with every plate absent, and where it comes to rest when the
//! joints reach their limits.
//!
//! ```sh
//! cargo run --release --example corner -- [--config FILE] [--command 0,0,0,0] [--every 20]
//! ```
//!
//! The probe's best reach of the centre sphere is the command `[0, 0, 0, 0]`
//! (every joint at full speed towards its lower limit). Under noise its
//! saturated joints can only slow down, so a miss runs on to the joint-limit
//! corner, where the arm stays until the time-out (docs/screens/seeds).
use cgrail::agent::expert::to_delta;
use cgrail::sim::{Arm, World};
use clap::Parser;

#[derive(Parser)]
struct Args {
    /// A config file (TOML); the default world without one.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// The actor output held for the whole trial, four values in [0, 1]
    /// (0.5 keeps a joint still).
    #[arg(long, value_delimiter = ',', num_args = 4, default_values_t = [0.0, 0.0, 0.0, 0.0])]
    command: Vec<f64>,
    /// Print every N-th step.
    #[arg(long, default_value_t = 20)]
    every: u32,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p)?,
        None => cgrail::Config::default(),
    };
    let command: [f64; 4] = args.command.clone().try_into().expect("four values");
    let mut world = World::new(&config.world)?;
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
