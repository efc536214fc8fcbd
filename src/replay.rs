//! `cgrail replay`: re-execute a recording from its config and seed and
//! check every decision record (and with it the chained state digest)
//! against the file.
//!
//! # Design
//!
//! With `--from T` the run restores the latest checkpoint at or before `T`
//! and verifies every trial it re-executes from there (so a divergence just
//! before `T` is reported where it happened, not at `T`). Without
//! checkpoints before `T` it starts at trial 0. A truncated file is replayed
//! over its intact prefix.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::compare::{FieldDifference, first_field_difference};
use crate::error::{Error, Result};
use crate::experiment::{Experiment, TrialRecord};

pub use crate::compare::{CONTEXT_TRIALS, describe};

/// What `cgrail replay` should do.
#[derive(Debug, Clone)]
pub struct ReplayPlan {
    /// The recording.
    pub path: PathBuf,
    /// First trial to verify (default 0).
    pub from: Option<u64>,
    /// Verify trials before this one (default: all intact trials).
    pub to: Option<u64>,
}

/// The first trial where a replay differs from the recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// The trial index.
    pub trial: u64,
    /// The first differing field (`a` = recorded, `b` = replayed).
    pub field: FieldDifference,
    /// The recorded decisions just before it (up to [`CONTEXT_TRIALS`]).
    pub before: Vec<TrialRecord>,
}

/// The result of a replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// The recording.
    pub path: PathBuf,
    /// The warning of a cut or unfinished recording, if any.
    pub warning: Option<String>,
    /// The trial the re-execution started at (a checkpoint, or 0).
    pub started_at: u64,
    /// First trial asked for.
    pub from: u64,
    /// End of the checked range (exclusive).
    pub to: u64,
    /// Trials compared.
    pub checked: u64,
    /// The first divergence, if any.
    pub divergence: Option<Divergence>,
}

/// Replay `plan`; `progress(done, total)` is called after every trial.
pub fn replay(plan: &ReplayPlan, progress: &mut dyn FnMut(u64, u64)) -> Result<ReplayReport> {
    let rec = crate::record::read(&plan.path)?;
    let n = rec.trials();
    let to = plan.to.unwrap_or(n);
    let from = plan.from.unwrap_or(0);
    if to > n {
        return Err(Error::Invalid(format!(
            "--to {to}: {} holds only {n} trials (0..{n})",
            plan.path.display()
        )));
    }
    if from >= n && n > 0 {
        return Err(Error::Invalid(format!(
            "--from {from}: {} holds only {n} trials (0..{n})",
            plan.path.display()
        )));
    }
    if from >= to && !(from == 0 && to == 0) {
        return Err(Error::Invalid(format!(
            "--from {from} is not before --to {to}: nothing to replay"
        )));
    }
    let (mut exp, started_at) = start(&rec, &plan.path, from)?;
    let mut checked = 0;
    let mut divergence = None;
    while exp.next_trial_index() < to {
        let replayed = exp.step_trial();
        let t = replayed.trial;
        let recorded = &rec.records[t as usize];
        checked += 1;
        if let Some(field) = first_field_difference(recorded, &replayed) {
            let lo = (t as usize).saturating_sub(CONTEXT_TRIALS);
            divergence = Some(Divergence {
                trial: t,
                field,
                before: rec.records[lo..t as usize].to_vec(),
            });
            break;
        }
        progress(exp.next_trial_index() - started_at, to - started_at);
    }
    Ok(ReplayReport {
        path: plan.path.clone(),
        warning: rec.warning(),
        started_at,
        from,
        to,
        checked,
        divergence,
    })
}

/// An experiment positioned at the latest checkpoint at or before `from`.
fn start(rec: &crate::record::Recording, path: &Path, from: u64) -> Result<(Experiment, u64)> {
    let spec = &rec.header.spec;
    match rec.checkpoint_at_or_before(from) {
        Some(c) if c.trials > 0 => {
            let exp = Experiment::restore(spec, &c.state(path)?)?;
            if exp.next_trial_index() != c.trials {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    message: format!(
                        "its checkpoint after {} trials restores trial {}: damaged",
                        c.trials,
                        exp.next_trial_index()
                    ),
                });
            }
            Ok((exp, c.trials))
        }
        _ => Ok((Experiment::new(spec)?, 0)),
    }
}

/// The experiment of `rec` (read from `path`) after exactly `at` trials:
/// restored from the latest checkpoint at or before `at` and re-executed
/// from there, every trial checked against the recording as [`replay`]
/// does; a divergence is an error naming the trial and field.
pub fn experiment_at(rec: &crate::record::Recording, path: &Path, at: u64) -> Result<Experiment> {
    let n = rec.trials();
    if at > n {
        return Err(Error::Invalid(format!(
            "--at {at}: {} holds only {n} trials (0..={n})",
            path.display()
        )));
    }
    let (mut exp, _) = start(rec, path, at)?;
    while exp.next_trial_index() < at {
        let replayed = exp.step_trial();
        let t = replayed.trial as usize;
        if let Some(field) = first_field_difference(&rec.records[t], &replayed) {
            return Err(Error::Invalid(format!(
                "{} does not re-execute: trial {t} differs at {} (recorded {}, now {}); \
                 this cgrail's dynamics differ from the recording's (`cgrail replay` shows more)",
                path.display(),
                field.path,
                field.a,
                field.b
            )));
        }
    }
    Ok(exp)
}
