//! `cgrail replay`: re-execute a recording from its config and seed and
//! check every decision record (and with it the chained state digest)
//! against the file.
//!
//! # Design
//!
//! With `--from T` the run restores the latest intact checkpoint at or
//! before `T` and verifies every trial it re-executes from there (so a
//! divergence just before `T` is reported where it happened, not at `T`).
//! Without checkpoints before `T` it starts at trial 0.
//!
//! A replay is honest about what it could check: [`ReplayReport::status`]
//! is `verified` only when every trial of the requested range (by default
//! every trial the recording asks for) was re-executed and matched and the
//! file is neither cut, nor damaged, nor unfinished. Trials lost to damage
//! are re-executed (the run must pass through them) but cannot be
//! compared; the chained state digest of the next intact trial still
//! checks them. A cut, damaged or unfinished file is `incomplete`; with
//! [`ReplayPlan::partial`] it is `partial` when every intact trial of the
//! range matched. A divergence in a file whose header or metadata is
//! damaged (they say what to re-execute) is `damaged`, not evidence that
//! the code changed.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::compare::{FieldDifference, first_field_difference};
use crate::error::{Error, Result};
use crate::experiment::{Experiment, TrialRecord};
use crate::record::reader::ranges_text;
use crate::record::{Damage, Recording, TrialRange};

pub use crate::compare::{CONTEXT_TRIALS, describe};

/// What `cgrail replay` should do.
#[derive(Debug, Clone, Default)]
pub struct ReplayPlan {
    /// The recording.
    pub path: PathBuf,
    /// First trial to verify (default 0).
    pub from: Option<u64>,
    /// Verify trials before this one (default: every trial the recording
    /// asks for).
    pub to: Option<u64>,
    /// Accept verifying the intact trials of a cut, damaged or unfinished
    /// file (status `partial` instead of `incomplete`).
    pub partial: bool,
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

/// The outcome of a replay; [`Status::exit_code`] maps it to the CLI's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Every trial of the range re-executed and matched; the file is whole.
    Verified,
    /// `--partial`: every intact trial of the range matched, but trials are
    /// missing or the file is damaged.
    Partial,
    /// A re-executed trial differs from the recording.
    Diverged,
    /// Trials of the range are missing, or the file is cut, damaged or
    /// unfinished (without `--partial`).
    Incomplete,
    /// A trial differs, but the header or metadata that say what to
    /// re-execute are damaged: the difference may be the damage.
    Damaged,
}

impl Status {
    /// 0 verified or partial, 1 diverged, 2 incomplete or damaged.
    pub fn exit_code(self) -> u8 {
        match self {
            Status::Verified | Status::Partial => 0,
            Status::Diverged => 1,
            Status::Incomplete | Status::Damaged => 2,
        }
    }
}

/// The result of a replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// What the replay found.
    pub status: Status,
    /// The recording.
    pub path: PathBuf,
    /// The warning of a cut, damaged or unfinished recording, if any.
    pub warning: Option<String>,
    /// The trial the re-execution started at (a checkpoint, or 0).
    pub started_at: u64,
    /// First trial asked for.
    pub from: u64,
    /// End of the checked range (exclusive).
    pub to: u64,
    /// Trials compared.
    pub checked: u64,
    /// Trial ranges that were re-executed and matched.
    pub verified: Vec<TrialRange>,
    /// Trial ranges of `from..to` that could not be compared: lost to
    /// damage or a cut, or never recorded (an interrupted run).
    pub missing: Vec<TrialRange>,
    /// The file's damaged parts (see [`crate::record::Damage`]).
    pub damage: Vec<Damage>,
    /// The first divergence, if any.
    pub divergence: Option<Divergence>,
}

impl ReplayReport {
    /// One line: what was verified, what is missing and why, what to do.
    pub fn summary_line(&self) -> String {
        let p = self.path.display();
        let why = if self.damage.is_empty() {
            "the recording was interrupted: `cgrail record --resume` completes it".to_string()
        } else {
            let parts: Vec<&str> = self.damage.iter().map(|d| d.part.as_str()).collect();
            format!(
                "damaged: {}; `cgrail doctor {p}` shows where, `cgrail repair {p} -o FIXED.mcap` \
                 rebuilds it",
                parts.join(", ")
            )
        };
        format!(
            "{p}: trials {} verified, {} missing ({why})",
            ranges_text(&self.verified),
            ranges_text(&self.missing)
        )
    }
}

/// Replay `plan`; `progress(done, total)` is called after every trial.
pub fn replay(plan: &ReplayPlan, progress: &mut dyn FnMut(u64, u64)) -> Result<ReplayReport> {
    let rec = crate::record::read(&plan.path)?;
    replay_recording(&rec, plan, progress)
}

/// [`replay`] of a recording already read.
pub fn replay_recording(
    rec: &Recording,
    plan: &ReplayPlan,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ReplayReport> {
    let total = rec.header.spec.trials;
    let to = plan.to.unwrap_or(total);
    let from = plan.from.unwrap_or(0);
    if to > total {
        return Err(Error::Invalid(format!(
            "--to {to}: {} records only {total} trials (0..{total})",
            plan.path.display()
        )));
    }
    if from >= total && total > 0 {
        return Err(Error::Invalid(format!(
            "--from {from}: {} records only {total} trials (0..{total})",
            plan.path.display()
        )));
    }
    if from >= to && !(from == 0 && to == 0) {
        return Err(Error::Invalid(format!(
            "--from {from} is not before --to {to}: nothing to replay"
        )));
    }
    // Re-execute up to the last intact trial of the range.
    let last = rec
        .records
        .iter()
        .rev()
        .find(|r| r.trial < to)
        .map_or(0, |r| r.trial + 1);
    let (mut exp, started_at) = start(rec, &plan.path, from)?;
    let mut checked = 0;
    let mut divergence = None;
    let mut verified: Vec<TrialRange> = Vec::new();
    while exp.next_trial_index() < last {
        let replayed = exp.step_trial();
        let t = replayed.trial;
        progress(exp.next_trial_index() - started_at, last - started_at);
        let Some(recorded) = rec.record(t) else {
            continue; // lost: re-executed, checked by the next intact trial's digest
        };
        checked += 1;
        if let Some(field) = first_field_difference(recorded, &replayed) {
            let before = rec
                .records
                .iter()
                .filter(|r| r.trial < t && r.trial + CONTEXT_TRIALS as u64 >= t)
                .cloned()
                .collect();
            divergence = Some(Divergence {
                trial: t,
                field,
                before,
            });
            break;
        }
        match verified.last_mut() {
            Some(v) if v.to == t => v.to += 1,
            _ => verified.push((t..t + 1).into()),
        }
    }
    let mut missing: Vec<TrialRange> = Vec::new();
    let mut at = from;
    for v in &verified {
        if v.from > at {
            missing.push((at..v.from).into());
        }
        at = at.max(v.to);
    }
    if divergence.is_none() && to > at {
        missing.push((at..to).into());
    }
    let whole = rec.damage.is_empty() && missing.is_empty();
    let header_suspect = rec.damage.iter().any(|d| {
        !d.corrected
            && (d.part == "data section" || d.part == "header" || d.part.starts_with("metadata"))
    });
    let status = match (&divergence, whole, plan.partial) {
        (Some(_), _, _) if header_suspect => Status::Damaged,
        (Some(_), _, _) => Status::Diverged,
        (None, true, _) => Status::Verified,
        (None, false, true) if checked > 0 || from == to => Status::Partial,
        (None, false, _) => Status::Incomplete,
    };
    Ok(ReplayReport {
        status,
        path: plan.path.clone(),
        warning: rec.warning(),
        started_at,
        from,
        to,
        checked,
        verified,
        missing,
        damage: rec.damage.clone(),
        divergence,
    })
}

/// An experiment positioned at the latest checkpoint at or before `from`.
fn start(rec: &Recording, path: &Path, from: u64) -> Result<(Experiment, u64)> {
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
/// from there, every intact trial checked against the recording as
/// [`replay`] does; a divergence is an error naming the trial and field.
/// Trials lost to damage are re-executed unchecked (the next intact
/// trial's chained digest checks them).
pub fn experiment_at(rec: &Recording, path: &Path, at: u64) -> Result<Experiment> {
    let n = rec.expected;
    if at > n {
        return Err(Error::Invalid(format!(
            "--at {at}: {} holds only {n} trials (0..={n})",
            path.display()
        )));
    }
    let (mut exp, _) = start(rec, path, at)?;
    while exp.next_trial_index() < at {
        let replayed = exp.step_trial();
        let t = replayed.trial;
        let Some(recorded) = rec.record(t) else {
            continue; // lost to damage: checked by the next intact trial's digest
        };
        if let Some(field) = first_field_difference(recorded, &replayed) {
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
