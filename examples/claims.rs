//! The paper's experiment (Section IV-V) and the five claims of
//! `docs/reproduction.md`, as a table beside the paper's numbers.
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
//! The paper's protocol through one sweep, then its claims table:
//!
//! ```sh
//! cgrail sweep --systems all --seeds 0..10 --trials 50000 -o runs/full
//! cargo run --release --example claims -- --recordings runs/full
//! ```
//!
//! Each run is summarised while it runs (no records are kept): the learning
//! curve per target sphere from [`cgrail::metrics::Performance`], the total
//! number of goal-contexts, every new relevant feature (rcf) with the trial
//! it happened in, the number of transfers and copies, and the learning
//! steps taken. The table then checks, on the mean over seeds:
//!
//! 1. C-GRAIL >= 0.9 on every goal by trial 10,000, and the mean curve stays
//!    >= 0.9 from there to the end;
//! 2. trials to reach 0.9 on each goal (the first point of the mean curve
//!    from which it stays >= 0.9 for 1,000 trials): C-GRAIL at least 2x fewer than
//!    C-Transfer and Smart C-Bandit (a system that never reaches 0.9 counts
//!    as needing more than the whole run);
//! 3. Bandit's final mean performance (over goals) < 0.7;
//! 4. goal-contexts at the end: C-GRAIL <= 32 in every run, C-Transfer > 100;
//! 5. the drop of a goal's performance after a new relevant feature of that
//!    goal is found: the performance at the event minus the lowest
//!    performance in the next 1,000 trials, averaged over all events of all
//!    seeds; holds if C-GRAIL's mean drop is less than half of Smart
//!    C-Bandit's.

use std::path::PathBuf;

use cgrail::agent::System;
use cgrail::experiment::{Experiment, RunSpec};
use cgrail::metrics::{Performance, SPHERES};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunSummary {
    system: System,
    seed: u64,
    trials: u64,
    every: u64,
    /// Performance per sphere after every `every` trials.
    curve: Vec<[f64; SPHERES]>,
    contexts_total: u32,
    contexts_per_sphere: [u32; SPHERES],
    goals: u32,
    /// (trial, sphere of the goal, bits added).
    rcf_events: Vec<(u64, u8, u16)>,
    transfers: u64,
    copies: u64,
    steps: u64,
    seconds: f64,
}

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
        every: 50,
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

/// Folds one run's records, in trial order, into its summary.
struct Summariser {
    s: RunSummary,
    perf: Performance,
    goal_sphere: Vec<u8>,
    contexts_per_goal: Vec<u32>,
}

impl Summariser {
    fn new(system: System, seed: u64, trials: u64, every: u64) -> Self {
        Summariser {
            s: RunSummary {
                system,
                seed,
                trials,
                every,
                curve: Vec::new(),
                contexts_total: 0,
                contexts_per_sphere: [0; SPHERES],
                goals: 0,
                rcf_events: Vec::new(),
                transfers: 0,
                copies: 0,
                steps: 0,
                seconds: 0.0,
            },
            perf: Performance::new(),
            goal_sphere: Vec::new(),
            contexts_per_goal: Vec::new(),
        }
    }

    fn observe(&mut self, r: &cgrail::experiment::TrialRecord) {
        let s = &mut self.s;
        self.perf.observe(r);
        for &(g, sph) in &r.discovered_goals {
            if self.goal_sphere.len() <= g as usize {
                self.goal_sphere.resize(g as usize + 1, u8::MAX);
            }
            self.goal_sphere[g as usize] = sph;
        }
        for nc in &r.new_contexts {
            if self.contexts_per_goal.len() <= nc.goal as usize {
                self.contexts_per_goal.resize(nc.goal as usize + 1, 0);
            }
            self.contexts_per_goal[nc.goal as usize] += 1;
        }
        for &(g, bits) in &r.rcf_added {
            let sph = self.goal_sphere.get(g as usize).copied().unwrap_or(u8::MAX);
            s.rcf_events.push((r.trial, sph, bits));
        }
        if let Some(tr) = &r.transfer {
            s.transfers += 1;
            s.copies += tr.copied as u64;
        }
        s.steps += r.steps as u64;
        if (r.trial + 1).is_multiple_of(s.every) {
            s.curve.push(self.perf.values());
        }
        s.contexts_total = r.contexts_total;
        s.goals = self.goal_sphere.len() as u32;
    }

    /// The summary; goal-contexts per sphere from the records' new contexts.
    fn finish(mut self, seconds: f64) -> RunSummary {
        for (g, &n) in self.contexts_per_goal.iter().enumerate() {
            if let Some(&sph) = self.goal_sphere.get(g)
                && (sph as usize) < SPHERES
            {
                self.s.contexts_per_sphere[sph as usize] += n;
            }
        }
        self.s.seconds = seconds;
        self.s
    }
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
        let mut sum = Summariser::new(system, seed, a.trials, a.every);
        for r in &rec.records[..a.trials as usize] {
            sum.observe(r);
        }
        return Ok(sum.finish(0.0));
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
        let counted = sum.contexts_per_goal.get(g).copied().unwrap_or(0);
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

fn mean_curve(runs: &[&RunSummary]) -> Vec<[f64; SPHERES]> {
    let n = runs[0].curve.len();
    (0..n)
        .map(|i| {
            let mut m = [0.0; SPHERES];
            for r in runs {
                for (m, x) in m.iter_mut().zip(&r.curve[i]) {
                    *m += x;
                }
            }
            m.map(|x| x / runs.len() as f64)
        })
        .collect()
}

/// Trials to reach `th` on sphere `k`: the first curve point from which the
/// curve stays >= `th` for the next 1,000 trials (or to the end), so that a
/// lucky first attempt (a window of one success) does not count.
fn reach(curve: &[[f64; SPHERES]], every: u64, k: usize, th: f64) -> Option<u64> {
    let span = (1000 / every) as usize;
    (0..curve.len())
        .find(|&i| {
            curve[i..(i + span + 1).min(curve.len())]
                .iter()
                .all(|p| p[k] >= th)
        })
        .map(|i| (i as u64 + 1) * every)
}

fn drops(r: &RunSummary, horizon: u64) -> Vec<f64> {
    let mut out = Vec::new();
    for &(t, sph, _) in &r.rcf_events {
        if sph as usize >= SPHERES {
            continue;
        }
        let i0 = (t / r.every) as usize;
        let i1 = (((t + horizon) / r.every) as usize).min(r.curve.len() - 1);
        if i0 >= r.curve.len() {
            continue;
        }
        let before = r.curve[i0.saturating_sub(1)][sph as usize];
        let low = (i0..=i1)
            .map(|i| r.curve[i][sph as usize])
            .fold(f64::INFINITY, f64::min);
        out.push((before - low).max(0.0));
    }
    out
}

fn fmt_reach(x: Option<u64>) -> String {
    x.map(|t| t.to_string()).unwrap_or_else(|| "never".into())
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
    let by = |s: System| runs.iter().filter(|r| r.system == s).collect::<Vec<_>>();
    let every = a.every;
    let at = |c: &[[f64; SPHERES]], trial: u64| c[((trial / every) as usize).clamp(1, c.len()) - 1];
    let sphere_name = ["left", "centre", "right"];

    println!(
        "| system | perf @10k (L/C/R) | final perf (L/C/R) | trials to 0.9 (L/C/R) | goal-contexts (mean, max) | mean drop after new rcf | transfers (copies) |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut stats = std::collections::BTreeMap::new();
    for &s in &a.systems {
        let rs = by(s);
        if rs.is_empty() {
            continue;
        }
        let c = mean_curve(&rs);
        let p10 = at(&c, 10_000.min(a.trials));
        let fin = *c.last().unwrap();
        let r9: Vec<Option<u64>> = (0..SPHERES).map(|k| reach(&c, every, k, 0.9)).collect();
        let ctx_mean = rs.iter().map(|r| r.contexts_total as f64).sum::<f64>() / rs.len() as f64;
        let ctx_max = rs.iter().map(|r| r.contexts_total).max().unwrap();
        let d: Vec<f64> = rs.iter().flat_map(|r| drops(r, 1000)).collect();
        let dmean = if d.is_empty() {
            0.0
        } else {
            d.iter().sum::<f64>() / d.len() as f64
        };
        let tr = rs.iter().map(|r| r.transfers).sum::<u64>() / rs.len() as u64;
        let cp = rs.iter().map(|r| r.copies).sum::<u64>() / rs.len() as u64;
        println!(
            "| {} | {:.2}/{:.2}/{:.2} | {:.2}/{:.2}/{:.2} | {}/{}/{} | {:.1}, {} | {:.3} ({} events) | {} ({}) |",
            s,
            p10[0],
            p10[1],
            p10[2],
            fin[0],
            fin[1],
            fin[2],
            fmt_reach(r9[0]),
            fmt_reach(r9[1]),
            fmt_reach(r9[2]),
            ctx_mean,
            ctx_max,
            dmean,
            d.len(),
            tr,
            cp
        );
        // Holds from 10k on?
        let i10 = ((10_000 / every) as usize)
            .saturating_sub(1)
            .min(c.len() - 1);
        let min_after: [f64; SPHERES] =
            std::array::from_fn(|k| c[i10..].iter().map(|p| p[k]).fold(f64::INFINITY, f64::min));
        stats.insert(s, (p10, fin, r9, ctx_max, dmean, min_after, ctx_mean));
    }
    println!();
    let g = |s: System| stats.get(&s);
    if let Some((p10, _, _, _, _, min_after, _)) = g(System::CGrail) {
        let ok = (0..SPHERES).all(|k| p10[k] >= 0.9 && min_after[k] >= 0.9);
        println!(
            "1. C-GRAIL >= 0.9 on every goal by trial 10,000 and holding: {} (at 10k {:.2}/{:.2}/{:.2}; lowest after 10k {:.2}/{:.2}/{:.2})",
            if ok { "HOLDS" } else { "DOES NOT HOLD" },
            p10[0],
            p10[1],
            p10[2],
            min_after[0],
            min_after[1],
            min_after[2]
        );
    }
    if let (Some(cg), Some(ct), Some(sb)) = (
        g(System::CGrail),
        g(System::CTransfer),
        g(System::SmartCBandit),
    ) {
        let horizon = a.trials + every;
        let mut ok = true;
        let mut parts = Vec::new();
        for (k, name) in sphere_name.iter().enumerate() {
            let c = cg.2[k].unwrap_or(u64::MAX);
            let t = ct.2[k].unwrap_or(horizon);
            let b = sb.2[k].unwrap_or(horizon);
            ok &= c != u64::MAX && 2 * c <= t && 2 * c <= b;
            parts.push(format!(
                "{}: {} vs {} / {}",
                name,
                fmt_reach(cg.2[k]),
                fmt_reach(ct.2[k]),
                fmt_reach(sb.2[k])
            ));
        }
        println!(
            "2. C-GRAIL reaches 0.9 at least 2x sooner than C-Transfer and Smart C-Bandit: {} ({})",
            if ok { "HOLDS" } else { "DOES NOT HOLD" },
            parts.join("; ")
        );
    }
    if let Some((_, fin, ..)) = g(System::Bandit) {
        let m = fin.iter().sum::<f64>() / SPHERES as f64;
        println!(
            "3. Bandit final mean performance < 0.7: {} ({:.2})",
            if m < 0.7 { "HOLDS" } else { "DOES NOT HOLD" },
            m
        );
    }
    if let (Some(cg), Some(ct)) = (g(System::CGrail), g(System::CTransfer)) {
        let ok = cg.3 <= 32 && ct.6 > 100.0;
        println!(
            "4. C-GRAIL <= 32 goal-contexts (max over seeds {}), C-Transfer > 100 (mean {:.0}): {}",
            cg.3,
            ct.6,
            if ok { "HOLDS" } else { "DOES NOT HOLD" }
        );
    }
    if let (Some(cg), Some(sb)) = (g(System::CGrail), g(System::SmartCBandit)) {
        let ok = cg.4 < 0.5 * sb.4;
        println!(
            "5. C-GRAIL's drop after a new relevant context < half of Smart C-Bandit's: {} ({:.3} vs {:.3})",
            if ok { "HOLDS" } else { "DOES NOT HOLD" },
            cg.4,
            sb.4
        );
    }
    Ok(())
}
