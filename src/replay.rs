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
//!
//! Checkpoints are checked too. Every checkpoint the re-execution passes is
//! compared with the re-executed state, byte for byte; one whose CRC
//! matches but whose state differs (altered with its CRC recomputed) or
//! does not restore is a damaged checkpoint: it joins the report's damage,
//! so the replay is `incomplete` (or `partial`), never `verified`. A
//! checkpoint restored to start from (`--from`) must restore the trial it
//! names and the state digest of the record before it, or an earlier one
//! is used; and when a trial then differs, the replay runs again from the
//! checkpoint before it (back to trial 0 if need be), which compares the
//! state at the one it started from, so that a damaged checkpoint is named
//! instead of reported as a divergence of the code.
//!
//! What a replay is asked and finds ([`ReplayPlan`], [`ReplayReport`], the
//! verdict) lies in `replay/report.rs`, below this file and below the
//! outside agent's replay (`replay/outside.rs`), which both use it.

use std::path::Path;

use crate::compare::first_field_difference;
use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::record::{Checkpoint, Damage, PartName, Recording, TrialRange};

pub use crate::compare::{CONTEXT_TRIALS, describe};

mod outside;
mod report;

pub use crate::record::restore::CHECKPOINT_FOUND;
use crate::record::restore::{plain, restore_checkpoint};
pub use report::{Divergence, EarlierVersion, ReplayPlan, ReplayReport, Status};
use report::{missing_of, range_of, verdict};

/// Replay `plan`; `progress(done, total)` is called after every trial.
pub fn replay(plan: &ReplayPlan, progress: &mut dyn FnMut(u64, u64)) -> Result<ReplayReport> {
    let bytes = std::fs::read(&plan.path).map_err(|e| Error::io(&plan.path, e))?;
    let rec = crate::record::read_bytes(&plan.path, &bytes)?;
    if rec.header.is_open() {
        // An outside agent's: re-simulate the world from its commands.
        drop(rec);
        return outside::replay_open_file(plan, &plan.path, &bytes, progress);
    }
    replay_recording(&rec, plan, progress)
}

/// [`replay`] of a recording already read.
pub fn replay_recording(
    rec: &Recording,
    plan: &ReplayPlan,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ReplayReport> {
    let total = rec.header.spec.trials;
    let (from, to) = range_of(plan, &plan.path, total)?;
    // Re-execute up to the last intact trial of the range.
    let last = rec
        .records
        .iter()
        .rev()
        .find(|r| r.trial < to)
        .map_or(0, |r| r.trial + 1);
    let run = rerun_checked(rec, from, last, progress)?;
    let Rerun {
        started_at,
        checked,
        verified,
        divergence,
        bad_checkpoints,
        ..
    } = run;
    let missing = missing_of(from, to, &verified, divergence.is_some());
    let mut damage = rec.damage.clone();
    let mut warning = rec.warning();
    if !bad_checkpoints.is_empty() {
        let lines: Vec<String> = bad_checkpoints
            .iter()
            .map(|d| format!("damaged checkpoint: {}: {}", d.part, d.message))
            .collect();
        warning = Some(match warning {
            Some(w) => format!("{w}; {}", lines.join("; ")),
            None => format!("{}: {}", plan.path.display(), lines.join("; ")),
        });
    }
    damage.extend(bad_checkpoints);
    damage.sort_by_key(|d| (d.offset, d.len));
    let status = verdict(
        &damage,
        &missing,
        divergence.is_some(),
        plan.partial,
        checked > 0 || from == to,
    );
    Ok(ReplayReport {
        status,
        path: plan.path.clone(),
        warning,
        started_at,
        from,
        to,
        checked,
        verified,
        missing,
        damage,
        divergence,
        earlier_version: EarlierVersion::of(&rec.header),
    })
}

/// A re-execution of a recording, every intact trial compared with the
/// file and every checkpoint it reaches with the re-executed state.
struct Rerun {
    exp: Experiment,
    started_at: u64,
    checked: u64,
    verified: Vec<TrialRange>,
    divergence: Option<Divergence>,
    /// Checkpoints that do not restore or whose state is not the
    /// re-executed one.
    bad_checkpoints: Vec<Damage>,
}

/// [`rerun`], and when a trial differs after a restored checkpoint, the
/// checkpoint may be the difference: run again from the checkpoint before
/// it (or trial 0), which compares the state at this one, as far back as
/// need be. A divergence that the earlier start confirms, with the
/// checkpoint found sound, is reported from the later start.
fn rerun_checked(
    rec: &Recording,
    from: u64,
    last: u64,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Rerun> {
    let mut run = rerun(rec, from, last, progress)?;
    while run.divergence.is_some() && run.started_at > 0 {
        let c = run.started_at;
        let mut again = rerun(rec, c - 1, last, progress)?;
        let name = rec
            .checkpoints
            .iter()
            .find(|k| k.trials == c)
            .map(|k| PartName::Attachment(k.name()));
        let sound = !again
            .bad_checkpoints
            .iter()
            .any(|d| Some(&d.part) == name.as_ref());
        if sound && again.divergence == run.divergence {
            break;
        }
        for d in run.bad_checkpoints {
            if !again.bad_checkpoints.iter().any(|e| e.part == d.part) {
                again.bad_checkpoints.push(d);
            }
        }
        run = again;
    }
    Ok(run)
}

/// Re-execute `rec` from the latest usable checkpoint at or before `from`
/// up to trial `last`, stopping at the first divergence.
fn rerun(
    rec: &Recording,
    from: u64,
    last: u64,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Rerun> {
    let (mut exp, started_at, mut bad_checkpoints) = start(rec, from)?;
    let mut checked = 0;
    let mut divergence = None;
    let mut verified: Vec<TrialRange> = Vec::new();
    while exp.next_trial_index() < last {
        let replayed = exp.step_trial();
        let t = replayed.trial;
        let n = exp.next_trial_index();
        progress(n - started_at, last - started_at);
        if let Some(recorded) = rec.record(t) {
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
                    goal_spheres: crate::compare::goal_spheres_before(&rec.records, t),
                });
                break;
            }
            match verified.last_mut() {
                Some(v) if v.to == t => v.to += 1,
                _ => verified.push((t..t + 1).into()),
            }
        } // else lost: re-executed, checked by the next intact trial's digest
        if let Some(c) = rec.checkpoints.iter().find(|c| c.trials == n)
            && let Some(why) = checkpoint_differs(rec, c, &exp)
            && !bad_checkpoints
                .iter()
                .any(|d| d.part == PartName::Attachment(c.name()))
        {
            bad_checkpoints.push(rec.checkpoint_damage(c, why));
        }
    }
    Ok(Rerun {
        exp,
        started_at,
        checked,
        verified,
        divergence,
        bad_checkpoints,
    })
}

/// Why checkpoint `c` is not the state `exp` re-executed to (`None` when it is).
fn checkpoint_differs(rec: &Recording, c: &Checkpoint, exp: &Experiment) -> Option<String> {
    let state = match rec.checkpoint_state(c) {
        Ok(s) => s,
        Err(e) => return Some(format!("{CHECKPOINT_FOUND} {}", plain(e))),
    };
    // (The digest check of `restore_checkpoint` is implied: the state
    // re-executed to here has the recorded digest, or a trial diverged.)
    if state == exp.checkpoint() {
        return None;
    }
    Some(match Experiment::restore(&rec.header.spec, &state) {
        Err(e) => format!("{CHECKPOINT_FOUND} it does not restore: {}", plain(e)),
        Ok(_) => format!(
            "{CHECKPOINT_FOUND} its state differs from the state re-executed to trial {}, \
             whose trials all match the recording: the checkpoint was altered (its CRC \
             recomputed) or written by a faulty build; do not restore it (`replay --from`, \
             `eval --at`), record the run again to replace it",
            c.trials
        ),
    })
}

/// An experiment positioned at the latest usable checkpoint at or before
/// `from` (or at trial 0), and the checkpoints passed over on the way
/// ([`restore_checkpoint`] says why).
fn start(rec: &Recording, from: u64) -> Result<(Experiment, u64, Vec<Damage>)> {
    let mut bad = Vec::new();
    for c in rec
        .checkpoints
        .iter()
        .rev()
        .filter(|c| c.trials <= from && c.trials > 0)
    {
        match restore_checkpoint(rec, c) {
            Ok(exp) => return Ok((exp, c.trials, bad)),
            Err(why) => bad.push(rec.checkpoint_damage(c, why)),
        }
    }
    Ok((Experiment::new(&rec.header.spec)?, 0, bad))
}

/// The experiment of `rec` (read from `path`) after exactly `at` trials:
/// restored from the latest usable checkpoint at or before `at` and
/// re-executed from there, every intact trial checked against the
/// recording as [`replay`] does; a divergence is an error naming the trial
/// and field. Trials lost to damage are re-executed unchecked (the next
/// intact trial's chained digest checks them).
///
/// A divergence after a checkpoint may be the checkpoint's fault: then the
/// run is re-executed from the checkpoint before it (as far back as need
/// be), which compares the state at this one, and the checkpoints found
/// damaged are returned with the experiment. A
/// checkpoint restored exactly at `at` is checked by its digest only.
pub fn experiment_at(rec: &Recording, path: &Path, at: u64) -> Result<(Experiment, Vec<Damage>)> {
    let n = rec.expected;
    if at > n {
        return Err(Error::parameter(
            "at",
            at,
            format!("{} holds only {n} trials (0..={n})", path.display()),
        ));
    }
    let run = rerun_checked(rec, at, at, &mut |_, _| {})?;
    if let Some(d) = &run.divergence {
        return Err(Error::Invalid(format!(
            "{} does not re-execute: trial {} differs at {} (recorded {}, now {}); \
             this cgrail's dynamics differ from the recording's (`cgrail replay` shows more)",
            path.display(),
            d.trial,
            d.field.path,
            d.field.a,
            d.field.b
        )));
    }
    Ok((run.exp, run.bad_checkpoints))
}
