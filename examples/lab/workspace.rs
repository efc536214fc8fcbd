//! How deep each arm can reach into each sphere: the scoop's closest
//! approach to a point over the whole joint box (every posture within the
//! joint limits, not only those a trial's moves pass through).
//!
//! ```sh
//! cargo run --release --example workspace -- [--config FILE] [--grid 40] [--margin DEG] [--point X,Y,Z]...
//! ```
//!
//! Without `--point`, the config's three sphere centres. Per arm and point:
//! the closest distance of the scoop's centre (the touch sensor) to the
//! point, the posture that gets there, and the *contact depth*: how far the
//! sensor ball can enter the sphere's touch zone, `sphere_radius +
//! sensor_radius - closest`. A sphere well inside an arm's workspace has a
//! depth near the full touch radius (4 cm by default); a sphere at the
//! edge of the workspace can be touched only at its rim, by postures at the
//! joint limits, and a reach that misses by a few millimetres has nowhere
//! to go but the limits (docs/lab/screens/seeds, "Where the centre lies").
//!
//! With `--margin M` the search keeps every joint at least M degrees inside
//! its limits ("at a limit" then means at the shrunk limit): a point whose
//! depth falls with a small margin is reached only by pinning a joint.
//!
//! Method: a grid of `grid^4` postures over the joint limits, then a
//! pattern search (per-joint steps halved down to 0.01 degrees, clamped to
//! the limits) from the best grid posture.
use cgrail::sim::{Arm, ArmModel};
use clap::Parser;

#[derive(Parser)]
struct Args {
    /// A config file (TOML); the default world without one.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Postures per joint in the first, coarse search.
    #[arg(long, default_value_t = 40)]
    grid: usize,
    /// Search only postures at least this many degrees inside every joint
    /// limit: whether a point can be reached without pinning a joint.
    #[arg(long, default_value_t = 0.0)]
    margin: f64,
    /// A point X,Y,Z in metres (repeatable); the sphere centres without one.
    #[arg(long, value_parser = point)]
    point: Vec<[f64; 3]>,
}

fn point(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("'{x}': {e}")))
        .collect::<Result<_, _>>()?;
    <[f64; 3]>::try_from(v).map_err(|_| format!("'{s}': a point is X,Y,Z"))
}

fn distance(m: &ArmModel, q: &[f64; 4], t: &[f64; 3]) -> f64 {
    let p = m.pose(&q.map(f64::to_radians)).scoop;
    libm::sqrt((p.x - t[0]).powi(2) + (p.y - t[1]).powi(2) + (p.z - t[2]).powi(2))
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p)?,
        None => cgrail::Config::default(),
    };
    let w = &config.world;
    anyhow::ensure!(args.grid >= 2, "--grid takes at least 2 postures per joint");
    let names = ["left sphere", "centre sphere", "right sphere"];
    let points: Vec<(String, [f64; 3])> = if args.point.is_empty() {
        (0..3)
            .map(|i| (names[i].to_string(), w.sphere_centres[i]))
            .collect()
    } else {
        args.point.iter().map(|p| (format!("{p:?}"), *p)).collect()
    };
    let (lo, hi) = (
        w.joint_min_deg.map(|x| x + args.margin),
        w.joint_max_deg.map(|x| x - args.margin),
    );
    anyhow::ensure!(
        (0..4).all(|j| lo[j] < hi[j]),
        "--margin {} leaves no posture inside the joint limits",
        args.margin
    );
    let touch = w.sphere_radius + w.sensor_radius;
    let n = args.grid;
    for arm in [Arm::Left, Arm::Right] {
        let m = ArmModel::new(arm, w.scoop_length);
        let mut best = vec![(f64::MAX, [0.0; 4]); points.len()];
        for i in 0..n.pow(4) {
            let mut q = [0.0; 4];
            let mut k = i;
            for j in 0..4 {
                q[j] = lo[j] + (hi[j] - lo[j]) * (k % n) as f64 / (n - 1) as f64;
                k /= n;
            }
            for (b, (_, t)) in best.iter_mut().zip(&points) {
                let d = distance(&m, &q, t);
                if d < b.0 {
                    *b = (d, q);
                }
            }
        }
        for ((d, q), (name, t)) in best.iter_mut().zip(&points) {
            let mut step = (0..4)
                .map(|j| (hi[j] - lo[j]) / n as f64)
                .collect::<Vec<_>>();
            while step.iter().any(|s| *s > 0.01) {
                let mut moved = false;
                for j in 0..4 {
                    for sign in [-1.0, 1.0] {
                        let mut c = *q;
                        c[j] = (c[j] + sign * step[j]).clamp(lo[j], hi[j]);
                        let dc = distance(&m, &c, t);
                        if dc < *d {
                            (*d, *q) = (dc, c);
                            moved = true;
                        }
                    }
                }
                if !moved {
                    step.iter_mut().for_each(|s| *s /= 2.0);
                }
            }
            let p = m.pose(&q.map(f64::to_radians)).scoop;
            let at_limit: Vec<&str> = ["pitch", "roll", "yaw", "elbow"]
                .iter()
                .enumerate()
                .filter(|(j, _)| q[*j] <= lo[*j] + 1e-9 || q[*j] >= hi[*j] - 1e-9)
                .map(|(_, s)| *s)
                .collect();
            println!(
                "{arm:?} arm, {name}: closest {:.1} mm, contact depth {:.1} mm of {:.0}; \
                 posture [{:.1}, {:.1}, {:.1}, {:.1}] deg (at a limit: {}), scoop [{:.3}, {:.3}, {:.3}]",
                *d * 1e3,
                (touch - *d) * 1e3,
                touch * 1e3,
                q[0],
                q[1],
                q[2],
                q[3],
                if at_limit.is_empty() {
                    "none".to_string()
                } else {
                    at_limit.join(", ")
                },
                p.x,
                p.y,
                p.z
            );
        }
    }
    Ok(())
}
