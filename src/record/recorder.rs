//! `record` and `record --resume`: run an experiment into a recording file,
//! atomically, stoppable between trials.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::reader::{self, Checkpoint, Recording};
use super::schema::{CheckpointPolicy, RecordingHeader};
use super::writer::RecordingWriter;
use crate::error::{Error, Result};
use crate::experiment::{Experiment, RunSpec, TrialRecord};

/// What `cgrail record` should do.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// The run.
    pub spec: RunSpec,
    /// Where the recording goes.
    pub output: PathBuf,
    /// Replace an existing file (and a left-over temporary file).
    pub force: bool,
    /// When periodic checkpoints are taken.
    pub checkpoints: CheckpointPolicy,
}

/// What `cgrail record --resume` should do.
#[derive(Debug, Clone)]
pub struct ResumePlan {
    /// The cut or interrupted recording (or its `.tmp` file).
    pub input: PathBuf,
    /// Where the completed recording goes (default: `input` without `.tmp`).
    pub output: Option<PathBuf>,
    /// Change the number of trials (default: what the recording asked for).
    pub trials: Option<u64>,
    /// Replace an existing output file other than `input`.
    pub force: bool,
}

/// What a record run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// The file written.
    pub output: PathBuf,
    /// Trials in it.
    pub trials: u64,
    /// Trials requested.
    pub requested: u64,
    /// Stopped early by the stop flag (the file is valid and resumable).
    pub interrupted: bool,
    /// The trial count resumed from (checkpoint), for `--resume`.
    pub resumed_from: Option<u64>,
    /// Size of the file in bytes.
    pub bytes: u64,
    /// Learning steps of all its trials.
    pub steps: u64,
}

/// The default output name of a run: `{system}-seed{seed}.mcap`.
pub fn default_output(spec: &RunSpec) -> PathBuf {
    PathBuf::from(format!("{}-seed{}.mcap", spec.system, spec.seed))
}

/// The temporary file a recording is written to before it is renamed.
pub fn temp_path(output: &Path) -> PathBuf {
    let mut s = output.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Can a recording be written to `output`? Unless `force`, neither it nor
/// its temporary file ([`temp_path`]) may exist: [`Error::Exists`], with
/// `cut` for the temporary file (a recording cut off, which resuming it
/// continues).
pub fn check_output(output: &Path, force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    let tmp = temp_path(output);
    for (path, cut) in [(output, false), (tmp.as_path(), true)] {
        if path.exists() {
            return Err(Error::Exists {
                path: path.to_path_buf(),
                cut,
            });
        }
    }
    Ok(())
}

/// Record `plan.spec` into `plan.output`. `stop` is polled between trials;
/// `progress(done, total)` is called after every trial.
pub fn record(
    plan: &RecordPlan,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RecordReport> {
    let exp = Experiment::new(&plan.spec)?;
    let tmp = temp_path(&plan.output);
    check_output(&plan.output, plan.force)?;
    let header = RecordingHeader::new(&plan.spec, plan.checkpoints);
    let mut w = create(&tmp, &header)?;
    let mut budget = Budget::new(header.checkpoints);
    let result = drive(exp, &mut w, &header, &mut budget, &[], stop, progress);
    let done = finish(result, w, &tmp, &plan.output)?;
    Ok(RecordReport {
        output: plan.output.clone(),
        trials: done.trials,
        requested: plan.spec.trials,
        interrupted: done.interrupted,
        resumed_from: None,
        bytes: done.bytes,
        steps: done.steps,
    })
}

/// Can this build continue `old` (read from `input`) at all? Not an
/// outside agent's recording (cgrail does not have the agent), nor another
/// cgrail version's (whose dynamics and writer may differ).
fn check_resumable(old: &reader::Recording, input: &std::path::Path) -> Result<()> {
    if old.header.is_open() {
        return Err(Error::Invalid(format!(
            "{} is the recording of an outside agent ('{}'): cgrail does not have the agent, \
             so it cannot continue it; `cgrail repair` closes a cut one after its last intact \
             trial",
            input.display(),
            old.header.system_name()
        )));
    }
    let ours = env!("CARGO_PKG_VERSION");
    if old.header.cgrail_version != ours {
        return Err(Error::Invalid(format!(
            "{} was made by cgrail {} (format version {}), this is cgrail {ours}: another \
             version's dynamics and writer may differ, so this one cannot continue it as that \
             version would; resume it with cgrail {}, or record the run again with this one",
            input.display(),
            old.header.cgrail_version,
            old.header.format_version,
            old.header.cgrail_version
        )));
    }
    Ok(())
}

/// Continue a cut or interrupted recording from its last checkpoint.
///
/// The result is the recording an uncut run would have written (same bytes,
/// apart from provenance when resumed on another machine): the intact trials
/// up to the checkpoint and the periodic checkpoints are copied, the rest is
/// run again and checked against the trials the cut file still holds.
pub fn resume(
    plan: &ResumePlan,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RecordReport> {
    let old = reader::read(&plan.input)?;
    check_resumable(&old, &plan.input)?;
    let mut header = old.header.clone();
    header.provenance = RecordingHeader::new(&header.spec, header.checkpoints).provenance;
    if let Some(t) = plan.trials {
        header.spec.trials = t;
    }
    let n = old.end();
    if header.spec.trials < n {
        return Err(Error::Invalid(format!(
            "{} already holds {n} trials, more than the {} asked for",
            plan.input.display(),
            header.spec.trials
        )));
    }
    if old.is_complete() && n == header.spec.trials {
        return Err(Error::Invalid(format!(
            "{} is complete ({n} trials): nothing to resume (resume it with more trials to \
             extend it)",
            plan.input.display()
        )));
    }
    let output = plan.output.clone().unwrap_or_else(|| {
        let s = plan.input.to_string_lossy();
        match s.strip_suffix(".tmp") {
            Some(stem) => PathBuf::from(stem),
            None => plan.input.clone(),
        }
    });
    if !plan.force && output != plan.input && output.exists() {
        return Err(Error::Exists {
            path: output,
            cut: false,
        });
    }
    // Restore from the latest checkpoint of the clean prefix; without one,
    // start from trial 0.
    let (exp, start) = match clean_restore_point(&old, header.spec.trials) {
        Some(c) => (
            Experiment::restore(&header.spec, &old.checkpoint_state(c)?)?,
            c.trials,
        ),
        None => (Experiment::new(&header.spec)?, 0),
    };
    if exp.next_trial_index() != start {
        return Err(Error::Damaged {
            path: plan.input.clone(),
            message: format!(
                "its checkpoint after {start} trials restores trial {}: damaged",
                { exp.next_trial_index() }
            ),
            partial: false,
        });
    }
    let mut tmp = temp_path(&output);
    if tmp == plan.input {
        tmp = PathBuf::from(format!("{}.resume.tmp", output.display()));
    }
    let mut w = create(&tmp, &header)?;
    let mut budget = Budget::new(header.checkpoints);
    let result = (|| {
        // Copy the trials before the checkpoint, with the periodic checkpoints
        // the uncut run writes (a missing one means the budget ran out there:
        // `clean_restore_point` never starts after a lost one).
        for rec in &old.records[..start as usize] {
            w.write_trial(rec)?;
            let t = w.trials_written();
            if header.checkpoints.due(t, header.spec.trials) && !budget.exhausted {
                match old.checkpoints.iter().find(|c| c.trials == t && c.periodic) {
                    Some(c) if budget.admit(c) => w.write_checkpoint(c)?,
                    _ => budget.exhausted = true,
                }
            }
        }
        drive(
            exp,
            &mut w,
            &header,
            &mut budget,
            &old.records,
            stop,
            progress,
        )
    })();
    let done = finish(result, w, &tmp, &output)?;
    if plan.input != output && plan.input.extension().is_some_and(|e| e == "tmp") {
        let _ = std::fs::remove_file(&plan.input);
    }
    Ok(RecordReport {
        output,
        trials: done.trials,
        requested: header.spec.trials,
        interrupted: done.interrupted,
        resumed_from: Some(start),
        bytes: done.bytes,
        steps: done.steps,
    })
}

/// What a finished (or stopped) run left in its file.
struct Finished {
    interrupted: bool,
    trials: u64,
    steps: u64,
    bytes: u64,
}

/// Close the recording of a run that ended with `result` and rename `tmp`
/// to `output`; on an error remove `tmp` (nothing half-written is left).
fn finish(result: Result<bool>, w: FileWriter, tmp: &Path, output: &Path) -> Result<Finished> {
    let interrupted = match result {
        Ok(i) => i,
        Err(e) => {
            drop(w);
            let _ = std::fs::remove_file(tmp);
            return Err(e);
        }
    };
    let (trials, steps) = (w.trials_written(), w.steps_written());
    let bytes = close(w, tmp, output)?;
    Ok(Finished {
        interrupted,
        trials,
        steps,
        bytes,
    })
}

/// The checkpoint `record --resume` restores: the latest intact one such
/// that every trial before it is intact and no periodic checkpoint due
/// before it (in a `total`-trial run) is missing, so that copying what
/// comes before it and re-executing the rest gives the uncut file. (A
/// missing one may be lost to damage or left out by the budget; only
/// re-executing through it tells which.)
pub(crate) fn clean_restore_point(old: &Recording, total: u64) -> Option<&Checkpoint> {
    let prefix = old.prefix().len() as u64;
    let policy = old.header.checkpoints;
    let first_missing = (1..prefix.min(total))
        .filter(|&t| policy.due(t, total))
        .find(|&t| !old.checkpoints.iter().any(|c| c.trials == t && c.periodic))
        .unwrap_or(u64::MAX);
    old.checkpoints
        .iter()
        .rev()
        .find(|c| c.trials <= prefix && c.trials <= first_missing)
}

/// The periodic checkpoints' byte budget (see [`CheckpointPolicy`]).
pub(crate) struct Budget {
    policy: CheckpointPolicy,
    used: u64,
    pub(crate) exhausted: bool,
}

impl Budget {
    pub(crate) fn new(policy: CheckpointPolicy) -> Self {
        Budget {
            policy,
            used: 0,
            exhausted: false,
        }
    }

    /// Count `c` if it fits; otherwise no later checkpoint is written either.
    pub(crate) fn admit(&mut self, c: &Checkpoint) -> bool {
        let len = c.compressed.len() as u64;
        if !self.exhausted && self.used + len <= self.policy.budget_bytes {
            self.used += len;
            true
        } else {
            self.exhausted = true;
            false
        }
    }
}

pub(crate) type FileWriter = RecordingWriter<BufWriter<File>>;

/// Create `tmp` (and its missing parent directories) and start a recording in it.
pub(crate) fn create(tmp: &Path, header: &RecordingHeader) -> Result<FileWriter> {
    if let Some(dir) = tmp.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let file = File::create(tmp).map_err(|e| Error::io(tmp, e))?;
    RecordingWriter::new(BufWriter::new(file), tmp, header)
}

/// Finish the file, make it durable, rename it into place; returns its size.
fn close(w: FileWriter, tmp: &Path, output: &Path) -> Result<u64> {
    let buf = w.finish()?;
    let file = buf
        .into_inner()
        .map_err(|e| Error::io(tmp, e.into_error()))?;
    file.sync_all().map_err(|e| Error::io(tmp, e))?;
    let bytes = file.metadata().map_err(|e| Error::io(tmp, e))?.len();
    drop(file);
    std::fs::rename(tmp, output).map_err(|e| Error::io(output, e))?;
    Ok(bytes)
}

/// Run `exp` to the end of the spec, writing every trial and checkpoint.
/// Trials that `expected` (a cut file's intact records, in trial order)
/// holds must come out equal.
/// Returns whether `stop` ended the run early.
fn drive(
    mut exp: Experiment,
    w: &mut FileWriter,
    header: &RecordingHeader,
    budget: &mut Budget,
    expected: &[TrialRecord],
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<bool> {
    let total = header.spec.trials;
    let mut last_checkpoint = None;
    while exp.next_trial_index() < total {
        if stop.load(Ordering::Relaxed) {
            let t = exp.next_trial_index();
            // Let `--resume` continue from exactly here.
            if last_checkpoint != Some(t) {
                let cp = Checkpoint {
                    trials: t,
                    compressed: w.compress_checkpoint(&exp.checkpoint())?,
                    periodic: false,
                };
                w.write_checkpoint(&cp)?;
            }
            return Ok(true);
        }
        let rec = exp.step_trial();
        if let Ok(i) = expected.binary_search_by_key(&rec.trial, |r| r.trial)
            && let Some(d) = crate::compare::first_field_difference(&expected[i], &rec)
        {
            return Err(Error::Invalid(format!(
                "the resumed run differs from the cut recording at trial {}, field `{}` \
                 (recorded {}, now {}): this build does not reproduce it; record it again",
                rec.trial, d.path, d.a, d.b
            )));
        }
        w.write_trial(&rec)?;
        let t = exp.next_trial_index();
        if header.checkpoints.due(t, total) && !budget.exhausted {
            let cp = Checkpoint {
                trials: t,
                compressed: w.compress_checkpoint(&exp.checkpoint())?,
                periodic: true,
            };
            if budget.admit(&cp) {
                w.write_checkpoint(&cp)?;
                last_checkpoint = Some(t);
            }
        }
        progress(t, total);
    }
    Ok(false)
}
