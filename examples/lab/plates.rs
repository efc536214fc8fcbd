//! Where to put a sphere's plates: for one sphere, every
//! candidate plate on a grid around it, how often each kind of motion would
//! touch it before the rollout ends, if it were there.
//!
//! The motions are the probe's (`cgrail probe`): the expert at the smart
//! context detector's threshold for this sphere (its arm, `lambda` and
//! noise, from the probe's own report), the sphere's best single reach `B`
//! with the reach noise, and each arm's untrained exploration. A plate worth
//! having is touched often by the first (the detector learns it as the
//! sphere's own feature, P4), rarely by exploration (P1), and the best
//! reaches of some arm go around it (P2, checked afterwards with the probe).
//!
//! ```sh
//! cargo run --release --example plates -- CONFIG SPHERE [ROLLOUTS] [TOP] [BOUND]
//! ```
//!
//! Prints the `TOP` candidates (default 25) by the threshold expert's touch
//! rate, among those each arm's exploration touches at most `BOUND` times
//! (default 0.5) as often as the more often exploring arm touches the
//! sphere itself. A touch is the sensor ball meeting the box, as the scene
//! tests it; plates are absent during the rollouts, so every candidate is
//! scored on the same rollouts.
use cgrail::agent::expert::{JOINTS, Noise, to_delta};
use cgrail::probe::{ProbeOptions, probe};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, World};
use nalgebra::{Point3, Vector3};

const SHAPES: [(&str, [f64; 3]); 6] = [
    ("flat", [0.015, 0.015, 0.004]),
    ("y-facing", [0.015, 0.004, 0.015]),
    ("x-facing", [0.004, 0.015, 0.015]),
    ("flat-2cm", [0.01, 0.01, 0.004]),
    ("y-2cm", [0.01, 0.004, 0.01]),
    ("x-2cm", [0.004, 0.01, 0.01]),
];

struct Candidate {
    shape: usize,
    offset: [f64; 3],
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 2 {
        eprintln!("usage: plates CONFIG SPHERE [ROLLOUTS] [TOP] [BOUND]");
        std::process::exit(2);
    }
    let cfg = cgrail::Config::from_toml_file(std::path::Path::new(&a[0])).expect("config");
    let s: usize = a[1].parse().expect("sphere 0..3");
    let n: u32 = a.get(2).map_or(400, |x| x.parse().expect("rollouts"));
    let top: usize = a.get(3).map_or(25, |x| x.parse().expect("top"));
    let bound: f64 = a.get(4).map_or(0.5, |x| x.parse().expect("bound"));
    let report = probe(&cfg.world, &cfg.agent, &ProbeOptions::default()).expect("probe");
    let sr = &report.spheres[s];
    let world = World::new(&cfg.world).expect("world");
    let centre = Vector3::from(cfg.world.sphere_centres[s]);
    let sensor = cfg.world.sensor_radius;
    let sphere_r = cfg.world.sphere_radius;

    let cands = candidates(sphere_r);
    let arm_of = |name: &str| {
        if name == "left" {
            Arm::Left
        } else {
            Arm::Right
        }
    };
    let early = &sr.early;
    let o_b = sr.one_reach_best.command;
    let o_early = o_b.map(|x| 0.5 + early.lambda * (x - 0.5));
    let reach_sd = ProbeOptions::default().reach_sd;
    let motions: Vec<(String, Arm, [f64; JOINTS], f64)> = vec![
        (
            format!(
                "threshold ({} arm, lambda {:.1}, sd {:.2})",
                early.arm, early.lambda, early.noise_sd
            ),
            arm_of(early.arm),
            o_early,
            early.noise_sd,
        ),
        (
            format!("B ({} arm, sd {reach_sd})", sr.one_reach_best.arm),
            arm_of(sr.one_reach_best.arm),
            o_b,
            reach_sd,
        ),
        (
            "explore left".into(),
            Arm::Left,
            [0.5; JOINTS],
            cfg.agent.noise_sd,
        ),
        (
            "explore right".into(),
            Arm::Right,
            [0.5; JOINTS],
            cfg.agent.noise_sd,
        ),
    ];
    // rates[m][c]: share of motion m's rollouts touching candidate c before they end;
    // sphere[m]: share ending on the sphere.
    let mut rates = vec![vec![0u32; cands.len()]; motions.len()];
    let mut sphere_hits = vec![0u32; motions.len()];
    for (m, (_, arm, o, sd)) in motions.iter().enumerate() {
        let mut rng = Stream::for_job(0, StreamId::Probe, 7 << 50 | m as u64);
        let model = world.arm_model(*arm);
        let scene = world.scene();
        let md = world.max_delta();
        let limits = world.joint_limits();
        for _ in 0..n {
            let mut q = world.start_posture();
            let mut noise = Noise::default();
            let mut touched = vec![false; cands.len()];
            for _ in 0..cfg.world.max_steps {
                let z = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
                noise.advance(*sd, cfg.agent.noise_ema, z);
                q = World::advance(&q, &to_delta(&noise.apply(o), &md), &md, &limits);
                let p: Point3<f64> = model.pose(&q).scoop;
                let rel = p.coords - centre;
                touch(&rel, &cands, &mut touched, sensor);
                if (0..3).any(|k| scene.touches_sphere(&p, k)) {
                    if scene.touches_sphere(&p, s) {
                        sphere_hits[m] += 1;
                    }
                    break;
                }
            }
            for (c, t) in touched.iter().enumerate() {
                rates[m][c] += *t as u32;
            }
        }
    }
    let f = n as f64;
    for (m, (name, ..)) in motions.iter().enumerate() {
        println!(
            "{name}: ends on the sphere {:.3}",
            sphere_hits[m] as f64 / f
        );
    }
    print_candidates(&cands, &rates, &sphere_hits, f, top, bound);
}

/// The `top` plate candidates that exploration touches at most `bound`
/// times as often as it touches the sphere, ranked by the threshold
/// motion's touches (shares of `f` rollouts).
fn print_candidates(
    cands: &[Candidate],
    rates: &[Vec<u32>],
    sphere_hits: &[u32],
    f: f64,
    top: usize,
    bound: f64,
) {
    // Exploration may touch the plate at most BOUND times as often as the
    // more often exploring arm touches the sphere.
    let explore_bound = sphere_hits[2].max(sphere_hits[3]) as f64 * bound;
    let mut order: Vec<usize> = (0..cands.len())
        .filter(|&c| rates[2][c].max(rates[3][c]) as f64 <= explore_bound)
        .collect();
    order.sort_by(|&x, &y| rates[0][y].cmp(&rates[0][x]).then(x.cmp(&y)));
    println!("shape     offset (m)               threshold  B      explore L  explore R");
    for &c in order.iter().take(top) {
        let cand = &cands[c];
        println!(
            "{:9} [{:5.2}, {:5.2}, {:5.2}]   {:.3}      {:.3}  {:.3}      {:.3}",
            SHAPES[cand.shape].0,
            cand.offset[0],
            cand.offset[1],
            cand.offset[2],
            rates[0][c] as f64 / f,
            rates[1][c] as f64 / f,
            rates[2][c] as f64 / f,
            rates[3][c] as f64 / f
        );
    }
}

/// Distance from point `p` to the box at `centre` with half extents `h` (0 inside).
fn point_box_distance(p: &Vector3<f64>, centre: &Vector3<f64>, h: &[f64; 3]) -> f64 {
    let d = p - centre;
    let out = Vector3::new(
        (d.x.abs() - h[0]).max(0.0),
        (d.y.abs() - h[1]).max(0.0),
        (d.z.abs() - h[2]).max(0.0),
    );
    out.norm()
}

/// Every plate a candidate: each shape at offsets of -7..=7 cm on each axis
/// from the sphere's centre that keep 1 cm from a sphere of radius `sphere_r`.
fn candidates(sphere_r: f64) -> Vec<Candidate> {
    let mut cands = Vec::new();
    for (shape, (_, h)) in SHAPES.iter().enumerate() {
        for ix in -7..=7 {
            for iy in -7..=7 {
                for iz in -7..=7 {
                    let o = [ix as f64 * 0.01, iy as f64 * 0.01, iz as f64 * 0.01];
                    // The plate may not overlap the sphere (1 cm clearance).
                    let d = point_box_distance(&Vector3::zeros(), &Vector3::from(o), h);
                    if d >= sphere_r + 0.01 {
                        cands.push(Candidate { shape, offset: o });
                    }
                }
            }
        }
    }
    cands
}

/// Mark the candidates (not yet `touched`) that a scoop at `rel` from the
/// sphere's centre touches within `sensor`.
fn touch(rel: &Vector3<f64>, cands: &[Candidate], touched: &mut [bool], sensor: f64) {
    if rel.norm() < 0.12 {
        for (c, cand) in cands.iter().enumerate() {
            if !touched[c]
                && point_box_distance(rel, &Vector3::from(cand.offset), &SHAPES[cand.shape].1)
                    <= sensor
            {
                touched[c] = true;
            }
        }
    }
}
