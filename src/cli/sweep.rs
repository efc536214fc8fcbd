//! `cgrail sweep`: arguments -> one [`cgrail::record::RecordPlan`] per
//! (system, seed), run in parallel by [`cgrail::sweep::run_parallel`].

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use cgrail::experiment::RunSpec;
use cgrail::record::{CheckpointPolicy, RecordPlan};
use cgrail::sweep::batch::Batch;
use cgrail::sweep::{self, Shard};

/// Record many runs at once: every system of --systems with every seed of
/// --seeds, one recording each, in parallel on all cores.
///
/// Each recording is byte-identical to `cgrail record` of the same system,
/// seed, trials and config, whatever the thread count or shard. Jobs are
/// numbered systems-major (bandit seeds 0..N, then c-transfer, ...);
/// `--shard I/N` runs the jobs whose number is I modulo N, so N array tasks
/// on a cluster cover the sweep exactly once (see README, "Sweeps on a
/// cluster"). Ctrl-C (or SIGTERM, as from `scancel`) finishes the running
/// trials and leaves resumable files, which `--skip-existing` resumes.
///
/// `--sbatch FILE` writes, and does not submit, the Slurm array job of this
/// sweep: one task per recording (or `--tasks N`), each running
/// `cgrail sweep --shard I/N --skip-existing --threads 1` with this binary,
/// these options and the absolute output directory (created if missing).
/// `--time` is 20 ms per trial of the recordings of one task, at least 10
/// minutes.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail sweep --systems all --seeds 0..10 --trials 50000 -o runs/   # the paper's protocol
  cgrail sweep --systems c-grail,bandit --seeds 0..=4 -o runs/ --threads 1
  cgrail sweep --seeds 0..10 -o runs/ --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT
  cgrail sweep --systems all --seeds 0..10 -o runs/ --sbatch sweep.sh && sbatch --wait sweep.sh
  cgrail summarize runs/*.mcap

Exit codes:
  0    every recording of the sweep (or shard) is complete, or the --sbatch script is written
  2    refused or an error, e.g. recordings exist (pass --skip-existing or --force)
  130  interrupted (Ctrl-C, SIGTERM): `--skip-existing` resumes the cut recordings")]
pub struct SweepArgs {
    /// Systems to run: `all`, or names separated by commas.
    #[arg(long, value_name = "LIST", default_value = "all")]
    pub systems: String,

    /// Seeds: `A..B` (B excluded), `A..=B`, or one seed.
    #[arg(
        long,
        value_name = "RANGE",
        default_value = "0..10",
        allow_hyphen_values = true
    )]
    pub seeds: String,

    /// Trials per recording.
    #[arg(long, value_name = "N", default_value_t = 50_000, value_parser = super::policy::parse_trials)]
    pub trials: u64,

    /// A TOML config file for every run; fields left out keep their defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Directory for the recordings (`{system}-seed{seed}.mcap`); created if missing.
    #[arg(short, long, value_name = "DIR", default_value = "runs")]
    pub output: PathBuf,

    /// Run only share I of N of the jobs (0 <= I < N).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,

    /// Worker threads (0: one per core, at most the cores).
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = super::policy::parse_threads)]
    pub threads: usize,

    /// Replace recordings that already exist (with --sbatch: the script).
    #[arg(long, conflicts_with = "skip_existing")]
    pub force: bool,

    /// Keep complete recordings, resume cut or interrupted ones (and their
    /// `.tmp` files), run the missing ones.
    #[arg(long)]
    pub skip_existing: bool,

    /// Write a Slurm array-job script for this sweep to FILE (`-`: print it)
    /// instead of running anything; submit it with `sbatch --wait FILE`.
    #[arg(long, value_name = "FILE", conflicts_with = "shard")]
    pub sbatch: Option<PathBuf>,

    /// Array tasks of the --sbatch script (default: one per recording).
    #[arg(long, value_name = "N", requires = "sbatch")]
    pub tasks: Option<usize>,

    /// Trials between two whole-state checkpoints in each recording (0: none).
    #[arg(long, value_name = "N", default_value_t = CheckpointPolicy::default().every)]
    pub checkpoint_every: u64,

    /// Most megabytes all periodic checkpoints of one recording may take (see `cgrail record --help`).
    #[arg(long, value_name = "MB", default_value_t = CheckpointPolicy::default().budget_bytes / 1_000_000)]
    pub checkpoint_budget: u64,
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Run `cgrail sweep`.
pub fn run(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let systems = sweep::parse_systems(&args.systems)?;
    let seeds = sweep::parse_seeds(&args.seeds)?;
    sweep::check_size(systems.len(), &seeds)?;
    super::policy::file_only(
        &args.output,
        "-o",
        "a sweep writes one recording per run into a folder",
    )?;
    if let Some(file) = args
        .sbatch
        .as_deref()
        .filter(|f| !super::policy::is_stdout(f))
    {
        super::policy::output(file, args.force, super::policy::Folder::MustExist)?;
    }
    let shard: Option<Shard> = args.shard.as_deref().map(str::parse).transpose()?;
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p)?,
        None => cgrail::Config::default(),
    };
    config.validate()?;
    std::fs::create_dir_all(&args.output).map_err(|e| cgrail::Error::io(&args.output, e))?;
    if let Some(file) = &args.sbatch {
        return write_sbatch(&args, file, systems, seeds);
    }
    let mut jobs = sweep::jobs(&systems, seeds, shard);
    let plan_of = |job: &sweep::Job| RecordPlan {
        spec: RunSpec {
            system: job.system,
            seed: job.seed,
            trials: args.trials,
            config: config.clone(),
        },
        output: sweep::job_path(&args.output, job),
        force: args.force,
        checkpoints: CheckpointPolicy {
            every: args.checkpoint_every,
            budget_bytes: args.checkpoint_budget.saturating_mul(1_000_000),
        },
    };
    let mut resume_from = std::collections::BTreeMap::new();
    if args.skip_existing {
        let todo = sweep::batch::skip_complete(
            jobs,
            &plan_of,
            "remove it, or pass --force to replace it",
        )?;
        (jobs, resume_from) = (todo.jobs, todo.resume_from);
    } else if !args.force {
        let existing: Vec<String> = jobs
            .iter()
            .map(|j| sweep::job_path(&args.output, j))
            .filter(|p| p.exists())
            .map(|p| p.display().to_string())
            .collect();
        if !existing.is_empty() {
            anyhow::bail!(
                "{} recording(s) already exist ({}{}): pass --skip-existing to keep them and run the rest, or --force to replace them",
                existing.len(),
                existing[..existing.len().min(3)].join(", "),
                if existing.len() > 3 { ", ..." } else { "" }
            );
        }
    }
    let done = run_jobs(
        &jobs,
        &resume_from,
        &plan_of,
        args.threads,
        args.trials,
        &args.output,
    )?;
    if done.stopped() {
        eprintln!(
            "cgrail: {} recording(s) interrupted, {} not started: `cgrail sweep ... --skip-existing` resumes the cut ones and runs the missing ones",
            done.interrupted(),
            done.not_started
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

/// Record (or resume, per `resume_from`) every job in parallel
/// ([`sweep::batch::record_all`]), with a progress bar on a terminal,
/// Ctrl-C / SIGTERM finishing the running trials, and one line per
/// recording and a closing line on stderr.
pub fn run_jobs(
    jobs: &[sweep::Job],
    resume_from: &std::collections::BTreeMap<usize, PathBuf>,
    plan_of: &(dyn Fn(&sweep::Job) -> RecordPlan + Sync),
    threads: usize,
    trials: u64,
    output: &std::path::Path,
) -> cgrail::Result<Batch> {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });

    let total = jobs.len() as u64 * trials;
    let done_trials = AtomicU64::new(0);
    let done_jobs = AtomicU64::new(0);
    let bar = (std::io::stderr().is_terminal() && total > 0).then(|| {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(super::progress::style("trials"));
        b.set_message(format!("sweep 0/{}", jobs.len()));
        b
    });
    let started = Instant::now();
    let trials_done = |d| {
        done_trials.fetch_add(d, Ordering::Relaxed);
        if let Some(b) = &bar {
            b.inc(d);
        }
    };
    let job_done = || {
        let n = done_jobs.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(b) = &bar {
            b.set_message(format!("sweep {n}/{}", jobs.len()));
        }
    };
    let batch = sweep::batch::record_all(
        jobs,
        resume_from,
        plan_of,
        threads,
        &STOP,
        &trials_done,
        &job_done,
    )?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let secs = started.elapsed().as_secs_f64();
    let steps: u64 = batch.reports.iter().map(|r| r.steps).sum();
    for r in &batch.reports {
        let state = if r.interrupted {
            "interrupted at"
        } else {
            "recorded"
        };
        eprintln!(
            "  {} {state} {} trials, {} steps",
            r.output.display(),
            r.trials,
            r.steps
        );
    }
    eprintln!(
        "cgrail: sweep of {} recording(s) in {}: {} trials, {steps} learning steps in {secs:.1} s ({:.0} steps/s)",
        batch.reports.len(),
        output.display(),
        done_trials.load(Ordering::Relaxed),
        steps as f64 / secs.max(1e-9)
    );
    Ok(batch)
}

/// `--sbatch FILE`: write the array job of this sweep and run nothing.
fn write_sbatch(
    args: &SweepArgs,
    file: &std::path::Path,
    systems: Vec<cgrail::agent::System>,
    seeds: std::ops::Range<u64>,
) -> anyhow::Result<ExitCode> {
    let absolute =
        |p: &std::path::Path| std::fs::canonicalize(p).map_err(|e| cgrail::Error::io(p, e));
    let binary = std::env::current_exe().map_err(|e| {
        anyhow::anyhow!("cannot find the path of this cgrail binary for the script: {e}")
    })?;
    let plan = sweep::SbatchPlan {
        binary,
        systems,
        seeds,
        trials: args.trials,
        config: args.config.as_deref().map(absolute).transpose()?,
        output: absolute(&args.output)?,
        checkpoint_every: args.checkpoint_every,
        checkpoint_budget_mb: args.checkpoint_budget,
        tasks: args.tasks,
    };
    let script = sweep::sbatch_script(&plan)?;
    let recordings = plan.systems.len() * plan.seeds.clone().count();
    let tasks = plan.tasks.unwrap_or(recordings).min(recordings);
    if tasks > sweep::SLURM_DEFAULT_MAX_ARRAY_SIZE {
        eprintln!(
            "cgrail: warning: the script's array has {tasks} tasks (--array=0-{}), more than \
             Slurm's default MaxArraySize ({}) allows: sbatch refuses it unless the cluster \
             raised it (`scontrol show config | grep MaxArraySize`); pass --tasks {} to run \
             several recordings per task",
            tasks - 1,
            sweep::SLURM_DEFAULT_MAX_ARRAY_SIZE,
            sweep::SLURM_DEFAULT_MAX_ARRAY_SIZE - 1
        );
    }
    if file.as_os_str() == "-" {
        print!("{script}");
    } else {
        std::fs::write(file, &script).map_err(|e| cgrail::Error::io(file, e))?;
        eprintln!(
            "cgrail: wrote {} (nothing submitted): `sbatch --wait {}` runs it, then `cgrail summarize {}`",
            file.display(),
            file.display(),
            plan.output.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
