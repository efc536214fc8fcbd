//! The paper's experiment (Section IV-V) and its five claims, as a table
//! beside the paper's numbers, run here without keeping recordings (for
//! screening worlds and settings); the claims and how each is checked are
//! in [`cgrail::claims`].
//!
//! ```sh
//! cargo run --release --example claims -- --seeds 0..10 --trials 50000 --threads 2 --out runs/claims
//! ```
//!
//! Options: `--systems all|LIST` (comma-separated names), `--seeds A..B`,
//! `--trials N`, `--threads N` (0 = all cores), `--config FILE` (TOML),
//! `--out DIR` (one JSON summary per run; a run whose summary exists is not
//! run again, so an interrupted sweep resumes), `--every N` (curve spacing,
//! default 50), `--recordings DIR` (read the recordings
//! `DIR/{system}-seed{seed}.mcap` of a `cgrail sweep` instead of running:
//! the same table from the same trials, the first `--trials` of each).
//!
//! From recordings, `cgrail claims DIR` prints the same table (the same
//! library code), and `cgrail paper -o DIR` runs the whole protocol and
//! writes the table with Fig. 3 and Fig. 9:
//!
//! ```sh
//! cgrail sweep --systems all --seeds 0..10 --trials 50000 -o runs/full
//! cgrail claims runs/full
//! ```

use std::path::PathBuf;

use cgrail::agent::System;
use cgrail::claims::{self, RunSummary, Summariser};
use cgrail::experiment::{Experiment, RunSpec};

struct Args {
    systems: Vec<System>,
    seeds: std::ops::Range<u64>,
    trials: u64,
    threads: usize,
    config: cgrail::Config,
    out: PathBuf,
    every: u64,
    recordings: Option<PathBuf>,
}

fn parse() -> cgrail::Result<Args> {
    let mut a = Args {
        systems: System::ALL.to_vec(),
        seeds: 0..10,
        trials: 50_000,
        threads: 2,
        config: Default::default(),
        out: PathBuf::from("runs/claims"),
        every: claims::DEFAULT_EVERY,
        recordings: None,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    let bad = |m: String| cgrail::Error::Invalid(m);
    while i < argv.len() {
        let v = argv
            .get(i + 1)
            .ok_or_else(|| bad(format!("{} needs a value", argv[i])))?;
        match argv[i].as_str() {
            "--systems" => a.systems = cgrail::sweep::parse_systems(v)?,
            "--seeds" => a.seeds = cgrail::sweep::parse_seeds(v)?,
            "--trials" => a.trials = v.parse().map_err(|e| bad(format!("--trials {v}: {e}")))?,
            "--threads" => a.threads = v.parse().map_err(|e| bad(format!("--threads {v}: {e}")))?,
            "--every" => a.every = v.parse().map_err(|e| bad(format!("--every {v}: {e}")))?,
            "--config" => a.config = cgrail::Config::from_toml_file(std::path::Path::new(v))?,
            "--out" => a.out = PathBuf::from(v),
            "--recordings" => a.recordings = Some(PathBuf::from(v)),
            other => {
                return Err(bad(format!(
                    "unknown option {other}: see the doc comment of examples/claims.rs"
                )));
            }
        }
        i += 2;
    }
    Ok(a)
}

fn run_one(a: &Args, system: System, seed: u64) -> cgrail::Result<RunSummary> {
    if let Some(dir) = &a.recordings {
        let path = dir.join(format!("{}-seed{}.mcap", system.name(), seed));
        let rec = cgrail::record::read(&path)?;
        if let Some(w) = rec.warning().filter(|_| rec.is_damaged()) {
            return Err(cgrail::Error::Invalid(w));
        }
        let trials = rec.records.len() as u64;
        if trials < a.trials {
            return Err(cgrail::Error::Invalid(format!(
                "{} holds {trials} trials, fewer than --trials {}",
                path.display(),
                a.trials
            )));
        }
        let records = &rec.records[..a.trials as usize];
        return Ok(claims::summarise(system, seed, records, a.every));
    }
    let path = a.out.join(format!("{}-seed{}.json", system.name(), seed));
    if let Ok(text) = std::fs::read_to_string(&path)
        && let Ok(s) = serde_json::from_str::<RunSummary>(&text)
        && s.trials == a.trials
        && s.every == a.every
    {
        return Ok(s);
    }
    let spec = RunSpec {
        system,
        seed,
        trials: a.trials,
        config: a.config.clone(),
    };
    let t0 = std::time::Instant::now();
    let mut exp = Experiment::new(&spec)?;
    let mut sum = Summariser::new(system, seed, a.trials, a.every);
    for _ in 0..a.trials {
        sum.observe(&exp.step_trial());
    }
    // The goal-contexts counted from the records are the agent's.
    for (g, goal) in exp.agent().goals().iter().enumerate() {
        let counted = sum.contexts_per_goal().get(g).copied().unwrap_or(0);
        assert_eq!(
            counted as usize,
            goal.contexts.len(),
            "goal {g}: contexts in records vs agent"
        );
    }
    let s = sum.finish(t0.elapsed().as_secs_f64());
    std::fs::create_dir_all(&a.out).map_err(|e| cgrail::Error::io(&a.out, e))?;
    let text = serde_json::to_string(&s).expect("summary serialises");
    std::fs::write(&path, text).map_err(|e| cgrail::Error::io(&path, e))?;
    eprintln!(
        "{} seed {}: {:.0} s, {} steps ({:.0} steps/s), final perf {:?}, contexts {}",
        system,
        seed,
        s.seconds,
        s.steps,
        s.steps as f64 / s.seconds,
        s.curve
            .last()
            .map(|p| p.map(|x| (x * 100.0).round() / 100.0)),
        s.contexts_total
    );
    Ok(s)
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("claims: {e:#}");
        std::process::exit(2);
    }
}

fn real_main() -> cgrail::Result<()> {
    let a = parse()?;
    let jobs = cgrail::sweep::jobs(&a.systems, a.seeds.clone(), None);
    let t0 = std::time::Instant::now();
    let runs = cgrail::sweep::run_parallel(&jobs, a.threads, |j| run_one(&a, j.system, j.seed))?;
    let wall = t0.elapsed().as_secs_f64();
    let steps: u64 = runs.iter().map(|r| r.steps).sum();
    let cpu: f64 = runs.iter().map(|r| r.seconds).sum();
    if let Some(dir) = &a.recordings {
        println!(
            "{} runs x {} trials, {} seeds ({:?}); {} learning steps; read from the recordings in {}\n",
            runs.len(),
            a.trials,
            a.seeds.end - a.seeds.start,
            a.seeds,
            steps,
            dir.display()
        );
    } else {
        println!(
            "{} runs x {} trials, {} seeds ({:?}); {} learning steps; wall {:.0} s ({} threads); {:.0} steps/s per run-thread\n",
            runs.len(),
            a.trials,
            a.seeds.end - a.seeds.start,
            a.seeds,
            steps,
            wall,
            a.threads,
            steps as f64 / cpu
        );
    }
    print!(
        "{}",
        claims::to_text(&claims::table(&runs, a.trials, a.every)?)
    );
    Ok(())
}
