//! The claims table of a sweep's recordings: which files, what each
//! gives, and what must agree between them (see [`super`]).

use std::path::{Path, PathBuf};

use super::run::{RunSummary, summarise};
use super::table::{Table, seeds_text, table};
use crate::agent::System;
use crate::error::{Error, Result};

/// What [`from_recordings`] reads.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimsPlan {
    /// The folder of a sweep: `{system}-seed{seed}.mcap` files.
    pub dir: PathBuf,
    /// Judge the first this many trials of each (`None`: all the recordings
    /// hold, which must then be the same for all).
    pub trials: Option<u64>,
    /// Trials between two curve points ([`DEFAULT_EVERY`](super::DEFAULT_EVERY)).
    pub every: u64,
    /// Worker threads (0: one per core).
    pub threads: usize,
}

/// The recordings of a sweep folder, by system (paper order) then seed:
/// every file named `{system}-seed{seed}.mcap`.
pub fn sweep_files(dir: &Path) -> Result<Vec<(System, u64, PathBuf)>> {
    let d = dir.display();
    if !dir.exists() {
        return Err(Error::Invalid(format!(
            "{d} does not exist: give the folder of a `cgrail sweep` or `cgrail paper` run"
        )));
    }
    if !dir.is_dir() {
        return Err(Error::Invalid(format!(
            "{d} is not a folder: give the folder that holds a sweep's {{system}}-seed{{seed}}.mcap recordings"
        )));
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let path = e.map_err(|e| Error::io(dir, e))?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let Some(stem) = name.strip_suffix(".mcap") else {
            continue;
        };
        let Some((system, seed)) = stem.rsplit_once("-seed") else {
            continue;
        };
        let (Ok(system), Ok(seed)) = (system.parse::<System>(), seed.parse::<u64>()) else {
            continue;
        };
        out.push((system, seed, path));
    }
    out.sort();
    if out.is_empty() {
        return Err(Error::Invalid(format!(
            "{d} holds no recordings named {{system}}-seed{{seed}}.mcap: record them with \
             `cgrail sweep --systems all --seeds 0..10 -o {d}` (or `cgrail paper -o {d}`)"
        )));
    }
    Ok(out)
}

/// What one recording gives the claims, with what must agree between them.
struct Read {
    summary: RunSummary,
    path: PathBuf,
    held: u64,
    fingerprint: String,
}

/// The claims table of the recordings in `plan.dir`.
pub fn from_recordings(plan: &ClaimsPlan) -> Result<Table> {
    let files = sweep_files(&plan.dir)?;
    let jobs: Vec<crate::sweep::Job> = files
        .iter()
        .enumerate()
        .map(|(index, (system, seed, _))| crate::sweep::Job {
            index,
            system: *system,
            seed: *seed,
        })
        .collect();
    let read = crate::sweep::run_parallel(&jobs, plan.threads, |j| {
        read_one(&files[j.index].2, j.system, j.seed, plan)
    })?;
    let first = &read[0];
    let name = |r: &Read| r.path.display().to_string();
    if let Some(r) = read.iter().find(|r| r.fingerprint != first.fingerprint) {
        return Err(Error::Invalid(format!(
            "{} and {} were recorded with different configs (fingerprints {} and {}): \
             the claims compare the systems in one world; keep each sweep in its own folder \
             (`cgrail diff` shows what differs)",
            name(first),
            name(r),
            first.fingerprint,
            r.fingerprint
        )));
    }
    let trials = match plan.trials {
        Some(t) => t,
        None => {
            if let Some(r) = read.iter().find(|r| r.held != first.held) {
                return Err(Error::parameter(
                    "trials",
                    "not given",
                    format!(
                        "{} holds {} trials and {} holds {}: give how many trials of every \
                         run to judge (at most the fewest), or finish the short ones",
                        name(first),
                        first.held,
                        name(r),
                        r.held
                    ),
                ));
            }
            first.held
        }
    };
    let seeds_of = |s: System| -> Vec<u64> {
        read.iter()
            .filter(|r| r.summary.system == s)
            .map(|r| r.summary.seed)
            .collect()
    };
    let base = seeds_of(first.summary.system);
    for s in System::ALL {
        let other = seeds_of(s);
        if !other.is_empty() && other != base {
            return Err(Error::Invalid(format!(
                "{} has seeds {} but {} has seeds {}: the claims compare the systems on the \
                 same seeds; finish the sweep (`cgrail sweep --seeds ... -o {} --skip-existing`) \
                 or move the extra recordings away",
                first.summary.system,
                seeds_text(&base),
                s,
                seeds_text(&other),
                plan.dir.display()
            )));
        }
    }
    let summaries: Vec<RunSummary> = read.into_iter().map(|r| r.summary).collect();
    table(&summaries, trials, plan.every)
}

fn read_one(path: &Path, system: System, seed: u64, plan: &ClaimsPlan) -> Result<Read> {
    let p = path.display();
    let rec = crate::record::read(path)?;
    if rec.is_damaged() {
        return Err(Error::Invalid(rec.warning().unwrap_or_else(|| {
            format!("{p}: damaged; `cgrail doctor {p}` shows where")
        })));
    }
    let spec = &rec.header.spec;
    if spec.system != system || spec.seed != seed {
        return Err(Error::Invalid(format!(
            "{p} is named for {system} seed {seed} but holds {} seed {}: rename it \
             {}-seed{}.mcap or move it out of the folder",
            spec.system,
            spec.seed,
            spec.system.name(),
            spec.seed
        )));
    }
    let held = rec.trials();
    if held < spec.trials {
        return Err(Error::Invalid(format!(
            "{p} holds {held} of its {} trials (the recording was interrupted): \
             `cgrail record --resume {p}` (or `cgrail sweep ... --skip-existing` again) completes it",
            spec.trials
        )));
    }
    let trials = plan.trials.unwrap_or(held);
    if trials > held {
        return Err(Error::parameter(
            "trials",
            trials,
            format!("{p} holds {held} trials, fewer: give at most {held}"),
        ));
    }
    Ok(Read {
        summary: summarise(system, seed, &rec.records[..trials as usize], plan.every),
        path: path.to_path_buf(),
        held,
        fingerprint: spec.config.fingerprint(),
    })
}
