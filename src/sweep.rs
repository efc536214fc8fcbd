//! Sweeps: one recording per (system, seed), run in parallel, shardable.
//!
//! A sweep is a list of jobs in a fixed order (systems in the order given,
//! then seeds ascending). `--shard I/N` keeps the jobs whose index is `I`
//! modulo `N`, so an array job of `N` tasks on a cluster covers the sweep
//! exactly once. Each job's recording is a pure function of (cgrail version,
//! config, system, seed, trials): the thread count only changes how many run
//! at the same time, never their bytes.

use std::path::{Path, PathBuf};

use crate::agent::System;
use crate::error::{Error, Result};

/// One recording of a sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// Position in the whole (unsharded) sweep.
    pub index: usize,
    /// Which system.
    pub system: System,
    /// Which seed.
    pub seed: u64,
}

impl Job {
    /// The recording's file name inside the sweep's directory.
    pub fn file_name(&self) -> String {
        format!("{}-seed{}.mcap", self.system.name(), self.seed)
    }
}

/// `I/N`: this task's share of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which share, `0..count`.
    pub index: usize,
    /// How many shares.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::Invalid(format!(
                "shard '{s}' is not of the form I/N with 0 <= I < N (for example 3/10; with Slurm: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// Parse a seed range: `A..B` (B excluded), `A..=B`, or a single seed `A`.
pub fn parse_seeds(s: &str) -> Result<std::ops::Range<u64>> {
    let bad = || {
        Error::Invalid(format!(
            "seeds '{s}' is not a range like 0..10 (0 to 9), 0..=9, or a single seed like 4"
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

/// The jobs of a sweep, in order, keeping only `shard`'s share if given.
pub fn jobs(systems: &[System], seeds: std::ops::Range<u64>, shard: Option<Shard>) -> Vec<Job> {
    let mut out = Vec::new();
    let mut index = 0;
    for &system in systems {
        for seed in seeds.clone() {
            if shard.is_none_or(|s| index % s.count == s.index) {
                out.push(Job {
                    index,
                    system,
                    seed,
                });
            }
            index += 1;
        }
    }
    out
}

/// Where each job writes: `dir/<system>-seed<seed>.mcap`.
pub fn job_path(dir: &Path, job: &Job) -> PathBuf {
    dir.join(job.file_name())
}

/// Run `work` on every job with `threads` worker threads (0 = all cores).
/// Jobs start in order; results come back in job order. The first error is
/// returned after the running jobs finish.
pub fn run_parallel<T, F>(jobs: &[Job], threads: usize, work: F) -> Result<Vec<T>>
where
    T: Send,
    F: Fn(&Job) -> Result<T> + Sync,
{
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start {threads} worker threads: {e}")))?;
    pool.install(|| jobs.par_iter().map(&work).collect::<Vec<Result<T>>>())
        .into_iter()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
