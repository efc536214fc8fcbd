//! What an untrained expert's exploration is worth to each goal: for each
//! arm and each sphere taken as the pursued goal, the mean discounted return
//! of random exploration (the Appendix's rewards: +1 the pursued sphere, 0
//! another sphere, -1 a plate, -0.5 at the time-out, discount 0.99), exact
//! over the 512 contexts of every rollout (the probe's traces), and which
//! plates take the plate touches.
//!
//! ```sh
//! cargo run --release --example returns -- [config.toml] [--rollouts N] [--sd SD]
//! ```
//!
//! A negative return for a goal means that, before any success, the critic
//! learns that moving is worse than staying put (a time-out 800 steps away
//! is worth -0.5 * 0.99^800 = -0.0002): the retreat.
use cgrail::agent::expert::JOINTS;
use cgrail::probe::{End, rollout};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, N_CONTEXTS, N_OBSTACLES, N_SPHERES, World};

/// What random exploration is worth to each goal (see the module doc).
#[derive(clap::Parser)]
struct Args {
    /// A config file (TOML); the default world without one.
    config: Option<std::path::PathBuf>,
    /// Rollouts per arm.
    #[arg(long, default_value_t = 2000)]
    rollouts: u64,
    /// The exploration noise's sd (the Appendix's initial 2.0).
    #[arg(long, default_value_t = 2.0)]
    sd: f64,
}

fn main() {
    let args = <Args as clap::Parser>::parse();
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p).unwrap(),
        None => cgrail::Config::default(),
    };
    let (rollouts, sd) = (args.rollouts, args.sd);
    let world = World::new(&config.world).unwrap();
    let a = &config.agent;
    let gamma: f64 = a.discount;
    for arm in Arm::ALL {
        let mut rng = Stream::for_job(0, StreamId::Probe, arm.index() as u64);
        // returns[goal], sphere touches, plate touches by plate, timeouts,
        // discounted weights of sphere and plate touches.
        let mut ret = [0.0f64; N_SPHERES];
        let mut sph = [0u64; N_SPHERES];
        let mut sph_disc = [0.0f64; N_SPHERES];
        let mut pl = [0u64; N_OBSTACLES];
        let mut pl_disc = [0.0f64; N_OBSTACLES];
        let mut to = 0u64;
        let mut n = 0u64;
        for _ in 0..rollouts {
            let tr = rollout(
                &world,
                config.world.max_steps,
                arm,
                [0.5; JOINTS],
                sd,
                a.noise_ema,
                &mut rng,
            );
            for ctx in 0..N_CONTEXTS as u16 {
                // Each context counted by its probability under the
                // world's draw (an integer weight, exact).
                let w = config.world.context_draw.weight(ctx);
                n += w;
                let (end, step) = tr.in_context(ctx);
                let disc = w as f64 * libm::pow(gamma, (step - 1) as f64);
                match end {
                    End::Sphere(s) => {
                        sph[s as usize] += w;
                        sph_disc[s as usize] += disc;
                        ret[s as usize] += disc * a.reward_goal;
                        for (g, r) in ret.iter_mut().enumerate() {
                            if g != s as usize {
                                *r += disc * a.reward_other_sphere;
                            }
                        }
                    }
                    End::Plate(p) => {
                        pl[p as usize] += w;
                        pl_disc[p as usize] += disc;
                        for r in ret.iter_mut() {
                            *r += disc * a.reward_obstacle;
                        }
                    }
                    End::Timeout => {
                        to += w;
                        for r in ret.iter_mut() {
                            *r += disc * a.reward_timeout;
                        }
                    }
                }
            }
        }
        let nf = n as f64;
        println!(
            "{arm:?} arm, {rollouts} rollouts x 512 contexts (as the world draws them), sd {sd}: timeouts {:.3}",
            to as f64 / nf
        );
        for s in 0..N_SPHERES {
            println!(
                "  sphere {s}: touched {:.3} (discounted {:.4}); return if pursued {:+.4}",
                sph[s] as f64 / nf,
                sph_disc[s] / nf,
                ret[s] / nf
            );
        }
        for s in 0..N_SPHERES {
            let k = 3 * s;
            println!(
                "  plates of sphere {s} (left, middle, right): touched {:.3} {:.3} {:.3} (discounted {:.4} {:.4} {:.4})",
                pl[k] as f64 / nf,
                pl[k + 1] as f64 / nf,
                pl[k + 2] as f64 / nf,
                pl_disc[k] / nf,
                pl_disc[k + 1] / nf,
                pl_disc[k + 2] / nf
            );
        }
        println!(
            "  all plates: touched {:.3} (discounted {:.4})",
            pl.iter().sum::<u64>() as f64 / nf,
            pl_disc.iter().sum::<f64>() / nf
        );
    }
}
