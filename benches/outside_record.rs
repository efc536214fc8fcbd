//! Recording an outside agent: the cost of `cgrail::record::outside::Recorder`
//! over the bare world (`cgrail::open::OpenEnded`) it drives, and the bytes
//! per trial (a hand-written harness: its figures are ratios of two runs
//! timed alternately, and file sizes).
//!
//! ```sh
//! cargo bench --bench outside_record                       # 2,000 episodes, 5 repetitions
//! cargo bench --bench outside_record -- --episodes 5000 --reps 7
//! ```
//!
//! The agent is a cheap scripted one (a wandering sweep of both arms, the
//! commands changing every step, a declared goal in every other episode), so
//! that the world's step and the recording are what is timed. Each
//! repetition runs the episodes on the bare world, then the same episodes
//! recorded to a file (commands kept, postcard encoding, zstd chunks,
//! flushes, the summary); the two alternate so that load from elsewhere on
//! the machine hits both, and the fastest repetition of each is compared.
//! Target: recording costs at most 20% of the world's step time.

use std::time::Instant;

use cgrail::config::Config;
use cgrail::open::{Commands, OpenEnded, Reset};
use cgrail::record::outside::Recorder;

fn arg(name: &str, default: u64) -> u64 {
    let v: Vec<String> = std::env::args().collect();
    v.iter()
        .position(|a| a == name)
        .and_then(|i| v.get(i + 1))
        .map_or(default, |s| s.parse().expect("a number"))
}

fn commands(episode: u64, step: u32) -> Commands {
    let t = f64::from(step) * 0.05 + episode as f64 * 0.7;
    let a = |k: f64| libm::sin(t * (1.0 + 0.3 * k) + k);
    [
        [a(0.0), a(1.0), -a(2.0), a(3.0)],
        [-a(4.0), a(5.0), a(6.0), -a(7.0)],
    ]
}

fn opts(k: u64) -> Reset {
    Reset {
        context: None,
        goal: (k % 2 == 1).then_some((k / 2 % 3) as u8),
    }
}

/// The bare world: (seconds, steps).
fn bare(episodes: u64) -> (f64, u64) {
    let mut env = OpenEnded::new(&Config::default(), 0).unwrap();
    let start = Instant::now();
    let mut steps = 0u64;
    for k in 0..episodes {
        env.reset(opts(k)).unwrap();
        loop {
            let s = env.step(&commands(k, env.steps())).unwrap();
            if s.end.is_some() {
                steps += u64::from(s.steps);
                break;
            }
        }
    }
    (start.elapsed().as_secs_f64(), steps)
}

/// The same episodes recorded to `path`: (seconds, steps).
fn recorded(episodes: u64, path: &std::path::Path) -> (f64, u64) {
    let start = Instant::now();
    let mut r = Recorder::create(path, "bench", &Config::default(), 0, true).unwrap();
    let mut steps = 0u64;
    for k in 0..episodes {
        r.reset(opts(k)).unwrap();
        loop {
            let s = r.step(&commands(k, r.env().steps())).unwrap();
            if s.end.is_some() {
                steps += u64::from(s.steps);
                break;
            }
        }
    }
    r.finish().unwrap();
    (start.elapsed().as_secs_f64(), steps)
}

fn main() {
    let episodes = arg("--episodes", 2_000);
    let reps = arg("--reps", 5) as usize;
    let dir = std::env::temp_dir().join(format!("cgrail-bench-outside-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bench.mcap");
    let (mut best_bare, mut best_rec) = (f64::INFINITY, f64::INFINITY);
    let mut steps = 0;
    for rep in 0..reps {
        let (b, s) = bare(episodes);
        let (r, s2) = recorded(episodes, &path);
        assert_eq!(s, s2, "the same episodes");
        steps = s;
        best_bare = best_bare.min(b);
        best_rec = best_rec.min(r);
        println!(
            "rep {rep}: bare {b:.3} s, recorded {r:.3} s ({:+.1}%)",
            100.0 * (r / b - 1.0)
        );
    }
    let bytes = std::fs::metadata(&path).unwrap().len();
    println!(
        "{episodes} episodes, {steps} steps: bare {:.1} ns/step, recorded {:.1} ns/step; \
         overhead {:+.1}% (fastest of {reps}); {bytes} bytes, {:.0} bytes/trial, {:.2} bytes/step",
        1e9 * best_bare / steps as f64,
        1e9 * best_rec / steps as f64,
        100.0 * (best_rec / best_bare - 1.0),
        bytes as f64 / episodes as f64,
        bytes as f64 / steps as f64
    );
    std::fs::remove_dir_all(&dir).ok();
}
