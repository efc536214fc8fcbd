//! Sweeps: one recording per (system, seed), run in parallel, shardable.
//!
//! A sweep is a list of jobs in a fixed order (systems in the order given,
//! then seeds ascending); they start longest first ([`start_order`]), with
//! at most half the workers on memory-heavy runs ([`memory_heavy`]), and
//! are reported in that fixed order. `--shard I/N` keeps the jobs whose index is `I`
//! modulo `N`, so an array job of `N` tasks on a cluster covers the sweep
//! exactly once. Each job's recording is a pure function of (cgrail version,
//! config, system, seed, trials): the thread count only changes how many run
//! at the same time, never their bytes.
//!
//! [`sbatch_script`] writes the Slurm array job of a sweep: one task per
//! recording (or fewer, each taking every N-th job), each running
//! `cgrail sweep --shard I/N --skip-existing`, so submitting the same script
//! again finishes a cut or cancelled sweep.
//!
//! [`batch`] decides which recordings of a sweep still need running
//! (`--skip-existing`) and records or resumes them.
//!
//! The files use each other one way (`tests/modules.rs` checks it):
//! `jobs.rs` (the jobs and shards), `pool.rs` (running them in parallel),
//! [`batch`], and this file (parsing a sweep's systems and seeds, and its
//! Slurm script) on top.

pub mod batch;
mod jobs;
mod pool;

pub use jobs::{Job, Shard, job_path, jobs};
pub use pool::{memory_heavy, run_parallel, start_order, work_estimate};

use std::path::{Path, PathBuf};

use crate::agent::System;
use crate::error::{Error, Result};

/// Parse a seed range: `A..B` (B excluded), `A..=B`, or a single seed `A`.
pub fn parse_seeds(s: &str) -> Result<std::ops::Range<u64>> {
    let bad = || {
        Error::Invalid(format!(
            "seeds '{s}' is not a range like 0..10 (0 to 9), 0..=9, or a single seed like 4 \
             (seeds are non-negative whole numbers)"
        ))
    };
    let range = if let Some((a, b)) = s.split_once("..=") {
        let a: u64 = a.trim().parse().map_err(|_| bad())?;
        let b: u64 = b.trim().parse().map_err(|_| bad())?;
        a..b.checked_add(1).ok_or_else(bad)?
    } else if let Some((a, b)) = s.split_once("..") {
        a.trim().parse().map_err(|_| bad())?..b.trim().parse().map_err(|_| bad())?
    } else {
        let a: u64 = s.trim().parse().map_err(|_| bad())?;
        a..a + 1
    };
    if range.is_empty() {
        return Err(Error::Invalid(format!("seeds '{s}' is an empty range")));
    }
    Ok(range)
}

/// The most recordings one sweep may have: far more than any study needs
/// (the paper's protocol has 40), few enough to list in memory at once.
pub const MAX_JOBS: u64 = 100_000;

/// Refuse a sweep of more than [`MAX_JOBS`] recordings, before any job is listed.
pub fn check_size(systems: usize, seeds: &std::ops::Range<u64>) -> Result<()> {
    let count = seeds.end.saturating_sub(seeds.start);
    let n = systems as u128 * count as u128;
    if n > MAX_JOBS as u128 {
        return Err(Error::Invalid(format!(
            "the sweep has {n} recordings ({systems} system(s) x {count} seeds): give at most \
             {MAX_JOBS} (fewer seeds or systems)"
        )));
    }
    Ok(())
}

/// Slurm's default `MaxArraySize`: an array's task indices must stay below it.
pub const SLURM_DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// Parse a list of systems: `all`, or names separated by commas.
pub fn parse_systems(s: &str) -> Result<Vec<System>> {
    if s.trim() == "all" {
        return Ok(System::ALL.to_vec());
    }
    let mut out = Vec::new();
    for name in s.split(',') {
        let sys: System = name.trim().parse()?;
        if !out.contains(&sys) {
            out.push(sys);
        }
    }
    Ok(out)
}

/// A Slurm array job for one sweep: what [`sbatch_script`] needs.
///
/// Paths must be absolute (the job runs in whatever directory Slurm starts
/// it in).
#[derive(Debug, Clone, PartialEq)]
pub struct SbatchPlan {
    /// The `cgrail` binary the tasks run.
    pub binary: PathBuf,
    /// Systems, in sweep order.
    pub systems: Vec<System>,
    /// Seeds.
    pub seeds: std::ops::Range<u64>,
    /// Trials per recording.
    pub trials: u64,
    /// The TOML config every run uses, if any.
    pub config: Option<PathBuf>,
    /// The sweep's directory: recordings and the tasks' logs.
    pub output: PathBuf,
    /// `--checkpoint-every`.
    pub checkpoint_every: u64,
    /// `--checkpoint-budget`, in megabytes.
    pub checkpoint_budget_mb: u64,
    /// Array tasks (`None`: one per recording; more than the recordings are
    /// cut down to one per recording).
    pub tasks: Option<usize>,
}

/// The time bound of one recording in `--time`, per trial: about 15 times
/// what a trial takes on one core of a 2020s machine (well under 1.5 ms over
/// 50,000 trials), so a slow or busy node does not get its task killed.
pub const SBATCH_MS_PER_TRIAL: u64 = 20;

/// The least `--time` of a task, in minutes (start-up, small sweeps).
pub const SBATCH_MIN_MINUTES: u64 = 10;

/// `--time` of a task that records `recordings` recordings of `trials`
/// trials one after the other: [`SBATCH_MS_PER_TRIAL`] per trial, rounded
/// up to whole minutes, at least [`SBATCH_MIN_MINUTES`]. Formatted as Slurm
/// reads it (`H:MM:SS`, or `D-HH:MM:SS` from one day on).
pub fn sbatch_time(recordings: u64, trials: u64) -> String {
    let ms = recordings
        .saturating_mul(trials)
        .saturating_mul(SBATCH_MS_PER_TRIAL);
    let minutes = ms.div_ceil(60_000).max(SBATCH_MIN_MINUTES);
    let (days, hours, mins) = (minutes / 1440, minutes / 60 % 24, minutes % 60);
    if days > 0 {
        format!("{days}-{hours:02}:{mins:02}:00")
    } else {
        format!("{hours}:{mins:02}:00")
    }
}

/// Quote `s` for bash when it holds anything but plain path characters.
fn shell_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./,:=+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The text of the Slurm array-job script that runs the sweep of `plan`.
///
/// Task `I` of `N` runs `cgrail sweep ... --shard I/N --skip-existing
/// --threads 1`: the recordings are those of the local sweep, byte for byte,
/// and a resubmission runs only the missing ones (resuming a task's cut
/// `.tmp` file). `N` is written into the command rather than read from
/// `SLURM_ARRAY_TASK_COUNT`, so `sbatch --array=3,7 FILE` reruns just those
/// tasks. Logs go to `OUTPUT/slurm-<job>_<task>.log`.
pub fn sbatch_script(plan: &SbatchPlan) -> Result<String> {
    for (what, p) in [
        ("binary", Some(&plan.binary)),
        ("output directory", Some(&plan.output)),
        ("config", plan.config.as_ref()),
    ] {
        if let Some(p) = p.filter(|p| !p.is_absolute()) {
            return Err(Error::Invalid(format!(
                "the sweep's {what} {} is not an absolute path; a Slurm task starts in another directory",
                p.display()
            )));
        }
    }
    let out = plan.output.to_str().ok_or_else(|| {
        Error::Invalid(format!(
            "output directory {} is not UTF-8",
            plan.output.display()
        ))
    })?;
    if out.chars().any(char::is_whitespace) {
        return Err(Error::Invalid(format!(
            "output directory '{out}' contains white space, which an #SBATCH --output line cannot hold: choose a directory without spaces"
        )));
    }
    check_size(plan.systems.len(), &plan.seeds)?;
    let all = jobs(&plan.systems, plan.seeds.clone(), None);
    if all.is_empty() {
        return Err(Error::Invalid("the sweep has no jobs".into()));
    }
    let tasks = plan.tasks.unwrap_or(all.len()).min(all.len());
    if tasks == 0 {
        return Err(Error::parameter(
            "tasks",
            0,
            "an array job needs at least one task",
        ));
    }
    let per_task = all.len().div_ceil(tasks) as u64;
    let systems: Vec<&str> = plan.systems.iter().map(|s| s.name()).collect();
    let mut cmd = vec![
        shell_quote(&plan.binary.to_string_lossy()),
        "sweep".into(),
        "--systems".into(),
        systems.join(","),
        "--seeds".into(),
        format!("{}..{}", plan.seeds.start, plan.seeds.end),
        "--trials".into(),
        plan.trials.to_string(),
    ];
    if let Some(c) = &plan.config {
        cmd.push("--config".into());
        cmd.push(shell_quote(&c.to_string_lossy()));
    }
    cmd.extend([
        "--checkpoint-every".into(),
        plan.checkpoint_every.to_string(),
        "--checkpoint-budget".into(),
        plan.checkpoint_budget_mb.to_string(),
        "-o".into(),
        shell_quote(out),
        "--threads".into(),
        "1".into(),
        "--skip-existing".into(),
        "--shard".into(),
        format!("\"$SLURM_ARRAY_TASK_ID/{tasks}\""),
    ]);
    let log = Path::new(&out.replace('%', "%%")).join("slurm-%A_%a.log");
    Ok(format!(
        "#!/bin/bash
# Slurm array job written by `cgrail sweep --sbatch` (cgrail {version}).
# {n} recordings: systems {systems}, seeds {seeds}, {trials} trials each.
# Task I of {tasks} records jobs I, I+{tasks}, ... of the sweep, skipping those done.
# Run:      sbatch --wait THIS_FILE && cgrail summarize {out}
# Cut or cancelled? Submit it again: only missing recordings run.
#SBATCH --job-name=cgrail-sweep
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task=1
#SBATCH --time={time}
#SBATCH --output={log}
set -euo pipefail
exec {cmd}
",
        version = env!("CARGO_PKG_VERSION"),
        n = all.len(),
        systems = systems.join(","),
        seeds = format_args!("{}..{}", plan.seeds.start, plan.seeds.end),
        trials = plan.trials,
        last = tasks - 1,
        time = sbatch_time(per_task, plan.trials),
        log = log.display(),
        cmd = cmd.join(" "),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> SbatchPlan {
        SbatchPlan {
            binary: "/opt/cgrail/bin/cgrail".into(),
            systems: vec![System::Bandit, System::CGrail],
            seeds: 0..3,
            trials: 300,
            config: Some("/home/me/my world.toml".into()),
            output: "/scratch/runs".into(),
            checkpoint_every: 100,
            checkpoint_budget_mb: 64,
            tasks: None,
        }
    }

    #[test]
    fn sbatch_time_is_generous_per_trial_with_a_minimum() {
        assert_eq!(sbatch_time(1, 300), "0:10:00");
        // 50,000 trials x 20 ms = 1000 s: 17 minutes, rounded up.
        assert_eq!(sbatch_time(1, 50_000), "0:17:00");
        assert_eq!(sbatch_time(4, 50_000), "1:07:00");
        assert_eq!(sbatch_time(100, 50_000), "1-03:47:00");
    }

    #[test]
    fn sbatch_script_runs_one_shard_per_task_of_exactly_this_sweep() {
        let s = sbatch_script(&plan()).unwrap();
        assert!(s.starts_with("#!/bin/bash\n"), "{s}");
        for line in [
            "#SBATCH --array=0-5",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --time=0:10:00",
            "#SBATCH --output=/scratch/runs/slurm-%A_%a.log",
            "exec /opt/cgrail/bin/cgrail sweep --systems bandit,c-grail --seeds 0..3 --trials 300 \
             --config '/home/me/my world.toml' --checkpoint-every 100 --checkpoint-budget 64 \
             -o /scratch/runs --threads 1 --skip-existing --shard \"$SLURM_ARRAY_TASK_ID/6\"",
        ] {
            let line = line.split_whitespace().collect::<Vec<_>>().join(" ");
            assert!(s.lines().any(|l| l == line), "no line {line:?} in\n{s}");
        }
        // Two tasks: each records 3 of the 6 recordings, and gets the time for 3.
        let s = sbatch_script(&SbatchPlan {
            tasks: Some(2),
            trials: 50_000,
            ..plan()
        })
        .unwrap();
        assert!(s.contains("#SBATCH --array=0-1\n"), "{s}");
        assert!(s.contains("#SBATCH --time=0:50:00\n"), "{s}");
        assert!(s.contains("--shard \"$SLURM_ARRAY_TASK_ID/2\"\n"), "{s}");
        // More tasks than recordings: one per recording.
        let s = sbatch_script(&SbatchPlan {
            tasks: Some(100),
            ..plan()
        })
        .unwrap();
        assert!(s.contains("#SBATCH --array=0-5\n"), "{s}");
    }

    #[test]
    fn sbatch_script_refuses_relative_paths_spaces_and_no_tasks() {
        let e = sbatch_script(&SbatchPlan {
            output: "runs".into(),
            ..plan()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("runs is not an absolute path"), "{e}");
        let e = sbatch_script(&SbatchPlan {
            output: "/scratch/my runs".into(),
            ..plan()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("white space"), "{e}");
        let e = sbatch_script(&SbatchPlan {
            tasks: Some(0),
            ..plan()
        })
        .unwrap_err();
        assert!(
            matches!(&e, Error::Parameter { name: "tasks", value, .. } if value == "0"),
            "{e}"
        );
    }

    #[test]
    fn shards_partition_the_sweep() {
        let all = jobs(&System::ALL, 0..10, None);
        assert_eq!(all.len(), 40);
        assert_eq!(
            all[0],
            Job {
                index: 0,
                system: System::Bandit,
                seed: 0
            }
        );
        assert_eq!(all[39].file_name(), "c-grail-seed9.mcap");
        let mut seen: Vec<usize> = (0..7)
            .flat_map(|i| jobs(&System::ALL, 0..10, Some(Shard { index: i, count: 7 })))
            .map(|j| j.index)
            .collect();
        seen.sort();
        assert_eq!(seen, (0..40).collect::<Vec<_>>());
    }

    #[test]
    fn parses_shards_seeds_and_systems() {
        assert_eq!(
            "3/10".parse::<Shard>().unwrap(),
            Shard {
                index: 3,
                count: 10
            }
        );
        for bad in ["10/10", "1/0", "a/2", "3", "-1/4"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(parse_seeds("0..10").unwrap(), 0..10);
        assert_eq!(parse_seeds("2..=4").unwrap(), 2..5);
        assert_eq!(parse_seeds("7").unwrap(), 7..8);
        assert!(parse_seeds("5..5").is_err());
        assert!(parse_seeds("x..3").is_err());
        assert_eq!(parse_systems("all").unwrap().len(), 4);
        assert_eq!(
            parse_systems("c-grail,bandit").unwrap(),
            vec![System::CGrail, System::Bandit]
        );
        let e = parse_systems("c-grail,grail").unwrap_err().to_string();
        assert!(e.contains("unknown system 'grail'"), "{e}");
    }

    #[test]
    fn results_come_back_in_job_order_whatever_the_thread_count() {
        let js = jobs(&System::ALL, 0..5, None);
        let one = run_parallel(&js, 1, |j| Ok(j.index * 2)).unwrap();
        let two = run_parallel(&js, 2, |j| Ok(j.index * 2)).unwrap();
        assert_eq!(one, two);
        assert_eq!(one, (0..20).map(|i| i * 2).collect::<Vec<_>>());
        let err = run_parallel(&js, 2, |j| {
            if j.index == 7 {
                Err(Error::Invalid("boom".into()))
            } else {
                Ok(())
            }
        });
        assert!(err.is_err());
    }

    #[test]
    fn jobs_start_longest_first_and_results_keep_job_order() {
        let js = jobs(&System::ALL, 0..3, None);
        let order = start_order(&js);
        let systems: Vec<System> = order.iter().map(|&i| js[i].system).collect();
        let by = |s| vec![s; 3];
        let expect = [
            by(System::CTransfer),
            by(System::SmartCBandit),
            by(System::Bandit),
            by(System::CGrail),
        ]
        .concat();
        assert_eq!(systems, expect);
        // Within a system, seeds keep their order.
        assert_eq!(&order[..3], &[3, 4, 5]);
        // With one thread the jobs run exactly in that order.
        let started = std::sync::Mutex::new(Vec::new());
        let out = run_parallel(&js, 1, |j| {
            started.lock().unwrap().push(j.index);
            Ok(j.seed)
        })
        .unwrap();
        assert_eq!(started.into_inner().unwrap(), order);
        assert_eq!(out, js.iter().map(|j| j.seed).collect::<Vec<_>>());
        // The first error in job order wins, whatever ran first.
        let err = run_parallel(&js, 2, |j| match j.index {
            1 => Err(Error::Invalid("first".into())),
            4 => Err(Error::Invalid("second".into())),
            _ => Ok(()),
        })
        .unwrap_err()
        .to_string();
        assert!(err.contains("first"), "{err}");
    }

    #[test]
    fn at_most_half_the_workers_run_memory_heavy_jobs() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let js = jobs(&System::ALL, 0..6, None);
        for threads in [1, 2, 4] {
            let (now, most) = (AtomicUsize::new(0), AtomicUsize::new(0));
            let out = run_parallel(&js, threads, |j| {
                if memory_heavy(j.system) {
                    let n = now.fetch_add(1, Ordering::SeqCst) + 1;
                    most.fetch_max(n, Ordering::SeqCst);
                    std::thread::sleep(std::time::Duration::from_millis(20));
                    now.fetch_sub(1, Ordering::SeqCst);
                } else {
                    std::thread::sleep(std::time::Duration::from_millis(5));
                }
                Ok(j.index)
            })
            .unwrap();
            assert_eq!(out, (0..24).collect::<Vec<_>>());
            let limit = (threads / 2).max(1);
            assert!(most.into_inner() <= limit, "{threads} threads");
        }
    }
}
