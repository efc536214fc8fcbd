//! The jobs of a sweep ([`Job`]: one recording per system and seed), in
//! their fixed order, and a task's share of them ([`Shard`]). The leaf of
//! `sweep/`.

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
                "shard '{s}' is not of the form I/N with 0 <= I < N (for example 3/10; under Slurm: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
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
