//! A batch of a sweep's recordings: which of them still need running, and
//! running them.
//!
//! [`skip_complete`] is `--skip-existing` (and how `cgrail paper` resumes):
//! a complete recording is kept, a cut or interrupted one of the same run
//! (renamed into place by Ctrl-C or SIGTERM, or its `.tmp` file after
//! SIGKILL) is resumed, a `.tmp` that cannot be resumed is removed, and a
//! recording of another run is refused. [`record_all`] records or resumes
//! every job of a batch in parallel ([`super::run_parallel`]) until a stop
//! flag is raised. The command line (`cgrail sweep`, `cgrail paper`) adds
//! the progress bar, Ctrl-C and the lines it prints.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::jobs::Job;
use super::pool::run_parallel;
use crate::error::{Error, Result};
use crate::record::{self, RecordPlan, RecordReport, ResumePlan};

/// What is left to do of a batch: [`skip_complete`]'s answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Todo {
    /// The jobs whose recording is not complete yet, in their order.
    pub jobs: Vec<Job>,
    /// The cut file to resume, by job index (the others are recorded afresh).
    pub resume_from: BTreeMap<usize, PathBuf>,
    /// Complete recordings kept.
    pub kept: usize,
}

/// Keep the jobs whose recording (`plan_of(job).output`) is not complete
/// yet, noting the cut files to resume and removing the `.tmp` files that
/// cannot be resumed.
///
/// `what_to_do` ends the message that refuses a recording of another run
/// (the caller says what its user can do).
pub fn skip_complete(
    jobs: Vec<Job>,
    plan_of: &dyn Fn(&Job) -> RecordPlan,
    what_to_do: &str,
) -> Result<Todo> {
    let mut todo = Todo {
        jobs: Vec::new(),
        resume_from: BTreeMap::new(),
        kept: 0,
    };
    for j in jobs {
        match existing(&plan_of(&j), what_to_do)? {
            Existing::Complete => todo.kept += 1,
            Existing::Missing => todo.jobs.push(j),
            Existing::Cut(p) => {
                todo.resume_from.insert(j.index, p);
                todo.jobs.push(j);
            }
        }
    }
    Ok(todo)
}

/// What [`skip_complete`] finds of one job's recording.
#[derive(Debug, PartialEq)]
enum Existing {
    /// A complete recording: nothing to do.
    Complete,
    /// Nothing usable: record it.
    Missing,
    /// A cut or interrupted recording of this very run: resume this file.
    Cut(PathBuf),
}

/// Look at `plan`'s output and its `.tmp` file. An interrupted recording
/// (renamed into place by Ctrl-C or SIGTERM) or a cut `.tmp` (SIGKILL) of the
/// same run is resumed; a `.tmp` with no readable header, or one complete but
/// never renamed, is removed and the run starts over; a recording of another
/// run (other trials, config or checkpoints) is an error.
fn existing(plan: &RecordPlan, what_to_do: &str) -> Result<Existing> {
    let same = |old: &record::Recording, path: &Path| {
        if old.header.spec == plan.spec && old.header.checkpoints == plan.checkpoints {
            Ok(())
        } else {
            Err(Error::Invalid(format!(
                "{} is a recording of another run (other trials, config or checkpoints) \
                 than this one: {what_to_do}",
                path.display()
            )))
        }
    };
    if plan.output.exists() {
        let old = record::read(&plan.output)?;
        same(&old, &plan.output)?;
        return Ok(if old.is_complete() {
            Existing::Complete
        } else {
            Existing::Cut(plan.output.clone())
        });
    }
    let tmp = record::recorder::temp_path(&plan.output);
    if !tmp.exists() {
        return Ok(Existing::Missing);
    }
    match record::read(&tmp) {
        Ok(old) if !old.is_complete() => {
            same(&old, &tmp)?;
            Ok(Existing::Cut(tmp))
        }
        _ => {
            std::fs::remove_file(&tmp).map_err(|e| Error::io(&tmp, e))?;
            Ok(Existing::Missing)
        }
    }
}

/// How a batch of recordings ended: [`record_all`]'s answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// What each job that ran did, in job order (interrupted ones included).
    pub reports: Vec<RecordReport>,
    /// Jobs not started because of a stop.
    pub not_started: usize,
}

impl Batch {
    /// Recordings cut by the stop flag (closed and resumable).
    pub fn interrupted(&self) -> usize {
        self.reports.iter().filter(|r| r.interrupted).count()
    }

    /// Was the batch stopped before every recording was complete?
    pub fn stopped(&self) -> bool {
        self.interrupted() + self.not_started > 0
    }
}

/// Record every job (or resume it from its file in `resume_from`) with
/// `threads` workers (0: all cores). `stop` is polled between trials and
/// before a job starts; `trials_done(n)` is called as `n` more trials of
/// some job are done, `job_done()` as a job ends, from worker threads.
pub fn record_all(
    jobs: &[Job],
    resume_from: &BTreeMap<usize, PathBuf>,
    plan_of: &(dyn Fn(&Job) -> RecordPlan + Sync),
    threads: usize,
    stop: &AtomicBool,
    trials_done: &(dyn Fn(u64) + Sync),
    job_done: &(dyn Fn() + Sync),
) -> Result<Batch> {
    let reports = run_parallel(jobs, threads, |job| {
        if stop.load(Ordering::SeqCst) {
            return Ok(None); // stopped before this job started
        }
        let plan = plan_of(job);
        let mut last = 0;
        let mut progress = |d, _| {
            trials_done(d - last);
            last = d;
        };
        let report = if let Some(input) = resume_from.get(&job.index) {
            let resume = ResumePlan {
                input: input.clone(),
                output: Some(plan.output.clone()),
                trials: None,
                force: false,
            };
            record::resume(&resume, stop, &mut progress)?
        } else {
            record::record(&plan, stop, &mut progress)?
        };
        job_done();
        Ok(Some(report))
    })?;
    let not_started = reports.iter().filter(|r| r.is_none()).count();
    Ok(Batch {
        reports: reports.into_iter().flatten().collect(),
        not_started,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::System;
    use crate::experiment::RunSpec;
    use crate::record::CheckpointPolicy;

    const TRIALS: u64 = 40;

    /// A fresh folder for one test, removed on drop.
    struct Dir(PathBuf);

    impl Dir {
        fn new(name: &str) -> Dir {
            let p =
                std::env::temp_dir().join(format!("cgrail-batch-{}-{name}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(&p).unwrap();
            Dir(p)
        }
    }

    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn jobs(n: u64) -> Vec<Job> {
        crate::sweep::jobs::jobs(&[System::Bandit], 0..n, None)
    }

    fn plan_in(dir: &Path, trials: u64) -> impl Fn(&Job) -> RecordPlan + Sync {
        let dir = dir.to_path_buf();
        move |job: &Job| RecordPlan {
            spec: RunSpec {
                system: job.system,
                seed: job.seed,
                trials,
                config: Default::default(),
            },
            output: crate::sweep::jobs::job_path(&dir, job),
            force: false,
            checkpoints: CheckpointPolicy::default(),
        }
    }

    /// Record `plan` and stop after `at` trials (closed and resumable).
    fn record_cut(plan: &RecordPlan, at: u64) {
        let stop = AtomicBool::new(false);
        let report = record::record(plan, &stop, &mut |d, _| {
            if d >= at {
                stop.store(true, Ordering::SeqCst)
            }
        })
        .unwrap();
        assert!(report.interrupted);
    }

    fn record_all_of(todo: &Todo, plan_of: &(dyn Fn(&Job) -> RecordPlan + Sync)) -> Batch {
        let stop = AtomicBool::new(false);
        record_all(
            &todo.jobs,
            &todo.resume_from,
            plan_of,
            2,
            &stop,
            &|_| {},
            &|| {},
        )
        .unwrap()
    }

    #[test]
    fn skip_existing_keeps_complete_recordings_resumes_cut_ones_and_runs_missing_ones() {
        let dir = Dir::new("skip");
        let plan_of = plan_in(&dir.0, TRIALS);
        let all = jobs(3);
        record::record(&plan_of(&all[0]), &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        record_cut(&plan_of(&all[1]), 10);
        let todo = skip_complete(all.clone(), &plan_of, "advice").unwrap();
        assert_eq!(todo.kept, 1);
        assert_eq!(todo.jobs, all[1..]);
        let cut = BTreeMap::from([(1, plan_of(&all[1]).output)]);
        assert_eq!(todo.resume_from, cut);

        let batch = record_all_of(&todo, &plan_of);
        assert!(!batch.stopped());
        assert_eq!(batch.reports.len(), 2);
        assert!(batch.reports[0].resumed_from.is_some());
        let again = skip_complete(all, &plan_of, "advice").unwrap();
        assert_eq!((again.kept, again.jobs.len()), (3, 0));
    }

    #[test]
    fn a_cut_tmp_file_is_resumed_and_one_that_cannot_be_is_removed() {
        let dir = Dir::new("tmp");
        let plan_of = plan_in(&dir.0, TRIALS);
        let all = jobs(2);
        // A SIGKILL leaves the cut recording under its `.tmp` name.
        let cut = plan_of(&all[0]);
        record_cut(&cut, 10);
        let tmp = record::recorder::temp_path(&cut.output);
        std::fs::rename(&cut.output, &tmp).unwrap();
        assert_eq!(
            existing(&cut, "advice").unwrap(),
            Existing::Cut(tmp.clone())
        );
        // No readable header: removed, and the run starts over.
        let bad = record::recorder::temp_path(&plan_of(&all[1]).output);
        std::fs::write(&bad, b"not a recording").unwrap();
        assert_eq!(
            existing(&plan_of(&all[1]), "advice").unwrap(),
            Existing::Missing
        );
        assert!(!bad.exists());
        assert!(tmp.exists());
    }

    #[test]
    fn a_recording_of_another_run_is_refused_with_the_callers_advice() {
        let dir = Dir::new("other");
        let all = jobs(1);
        let short = plan_in(&dir.0, TRIALS / 2);
        record::record(&short(&all[0]), &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        let err = skip_complete(all, &plan_in(&dir.0, TRIALS), "move it away")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("is a recording of another run") && err.ends_with("move it away"),
            "{err}"
        );
    }

    #[test]
    fn a_raised_stop_starts_no_job() {
        let dir = Dir::new("stop");
        let plan_of = plan_in(&dir.0, TRIALS);
        let all = jobs(2);
        let stop = AtomicBool::new(true);
        let none = BTreeMap::new();
        let batch = record_all(&all, &none, &plan_of, 1, &stop, &|_| {}, &|| {}).unwrap();
        assert_eq!((batch.reports.len(), batch.not_started), (0, 2));
        assert!(batch.stopped());
        assert!(!plan_of(&all[0]).output.exists());
    }
}
