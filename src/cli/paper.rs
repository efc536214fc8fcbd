//! `cgrail paper`: the protocol through the sweep's runner, then
//! [`cgrail::paper::results`] written as text, JSON, SVG and PNG.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use cgrail::agent::System;
use cgrail::experiment::RunSpec;
use cgrail::record::{CheckpointPolicy, RecordPlan};
use cgrail::sweep;

use super::policy::ReportFormat;

/// Arguments of `cgrail paper` (the help text is on [`super::Command::Paper`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail paper -o runs/paper                          # the paper's protocol (10 seeds x 50,000 trials)
  cgrail paper -o runs/small --seeds 0..2 --trials 5000
  cgrail paper -o runs/paper --force                  # draw again; complete recordings are kept

Files written into DIR:
  {system}-seed{seed}.mcap   the recordings (as `cgrail sweep` names them)
  claims.txt, claims.json    the claims table (`cgrail claims DIR`; JSON cgrail-claims/1)
  fig3.svg, fig3.png         Fig. 3: each system's learning curves, mean and min..max over seeds
  fig9.svg, fig9.png         Fig. 9: C-GRAIL's first seed, the left sphere's goal in detail

Exit codes:
  0    everything is written
  2    refused or an error, e.g. a table or figure exists (pass --force), or DIR holds a
       recording of another run (other trials or config)
  130  interrupted (Ctrl-C, SIGTERM): the same command resumes the cut recordings")]
pub struct PaperArgs {
    /// The folder for the recordings, the claims table and the figures (created if missing).
    #[arg(short, long, value_name = "DIR", required = true)]
    pub output: PathBuf,

    /// Seeds: `A..B` (B excluded), `A..=B`, or one seed.
    #[arg(
        long,
        value_name = "RANGE",
        default_value = "0..10",
        allow_hyphen_values = true
    )]
    pub seeds: String,

    /// Trials per recording (at least 50: the claims read a curve point every 50 trials).
    #[arg(long, value_name = "N", default_value_t = 50_000, value_parser = parse_paper_trials)]
    pub trials: u64,

    /// Worker threads (0: one per core, at most the cores).
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = super::policy::parse_threads)]
    pub threads: usize,

    /// A TOML config file for every run; fields left out keep their defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Replace the tables and figures. Recordings are never replaced: a
    /// complete one is kept, a cut one resumed.
    #[arg(long)]
    pub force: bool,
}

/// `--trials`: at least one curve point of the claims.
fn parse_paper_trials(s: &str) -> Result<u64, String> {
    let n = super::policy::parse_trials(s)?;
    if n < cgrail::claims::DEFAULT_EVERY {
        return Err(format!(
            "give at least {} trials: the claims read a curve point every {} trials",
            cgrail::claims::DEFAULT_EVERY,
            cgrail::claims::DEFAULT_EVERY
        ));
    }
    Ok(n)
}

/// The files `cgrail paper` writes besides the recordings, in order.
pub const PRODUCTS: [&str; 6] = [
    "claims.txt",
    "claims.json",
    "fig3.svg",
    "fig3.png",
    "fig9.svg",
    "fig9.png",
];

/// The PNGs are drawn at this many times the SVG's size (sharp on
/// high-density screens and in print).
pub const PNG_SCALE: f32 = 2.0;

/// Run `cgrail paper`.
pub fn run(args: PaperArgs) -> anyhow::Result<ExitCode> {
    let seeds = sweep::parse_seeds(&args.seeds)?;
    let systems = System::ALL.to_vec();
    sweep::check_size(systems.len(), &seeds)?;
    let dir = &args.output;
    super::policy::file_only(
        dir,
        "-o",
        "paper writes its recordings, tables and figures into a folder",
    )?;
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!(
            "{} is a file, not a folder: give the folder for the recordings and figures",
            dir.display()
        );
    }
    for name in PRODUCTS {
        let path = dir.join(name);
        if path.exists() && !args.force {
            anyhow::bail!(
                "{} exists (from an earlier `cgrail paper`): pass --force to write the tables and \
                 figures again (complete recordings are kept, not run again), or give another -o DIR",
                path.display()
            );
        }
        super::policy::output(&path, args.force, super::policy::Folder::Create)?;
    }
    let config = match &args.config {
        Some(p) => cgrail::Config::from_toml_file(p)?,
        None => cgrail::Config::default(),
    };
    config.validate()?;
    std::fs::create_dir_all(dir).map_err(|e| cgrail::Error::io(dir, e))?;
    let plan_of = |job: &sweep::Job| RecordPlan {
        spec: RunSpec {
            system: job.system,
            seed: job.seed,
            trials: args.trials,
            config: config.clone(),
        },
        output: sweep::job_path(dir, job),
        force: false,
        checkpoints: CheckpointPolicy::default(),
    };
    let all = sweep::jobs(&systems, seeds.clone(), None);
    let todo = sweep::batch::skip_complete(
        all,
        &plan_of,
        "give another -o DIR, or move it away (recordings are never replaced)",
    )?;
    eprintln!(
        "cgrail: paper in {}: {} recording(s) complete and kept, {} to record ({} of them resumed)",
        dir.display(),
        todo.kept,
        todo.jobs.len(),
        todo.resume_from.len()
    );
    if !todo.jobs.is_empty() {
        let done = super::sweep::run_jobs(
            &todo.jobs,
            &todo.resume_from,
            &plan_of,
            args.threads,
            args.trials,
            dir,
        )?;
        if done.stopped() {
            eprintln!(
                "cgrail: {} recording(s) interrupted, {} not started: run the same `cgrail paper` command again to resume",
                done.interrupted(),
                done.not_started
            );
            return Ok(ExitCode::from(130));
        }
    }
    eprintln!("cgrail: reading the recordings, judging the claims, drawing Fig. 3 and Fig. 9");
    let results = cgrail::paper::results(dir, &systems, seeds, args.trials, args.threads)?;
    let text = super::claims::report(&results.claims, dir, ReportFormat::Text);
    write(&dir.join("claims.txt"), text.as_bytes())?;
    let json = super::claims::report(&results.claims, dir, ReportFormat::Json);
    write(&dir.join("claims.json"), json.as_bytes())?;
    let mut fonts = usize::MAX;
    let mut figure = |name: &str, svg: &str| -> anyhow::Result<()> {
        write(&dir.join(format!("{name}.svg")), svg.as_bytes())?;
        let png = cgrail::png::from_svg(svg, PNG_SCALE)?;
        fonts = fonts.min(png.fonts);
        write(&dir.join(format!("{name}.png")), &png.bytes)
    };
    figure("fig3", &results.fig3)?;
    let (seed, fig9) = results
        .fig9
        .as_ref()
        .expect("the protocol runs C-GRAIL, so Fig. 9 is drawn");
    figure("fig9", fig9)?;
    if fonts == 0 {
        eprintln!(
            "cgrail: warning: no fonts found on this machine, so the PNGs have no text \
             (the SVGs do): install a font package (e.g. fonts-dejavu-core) and run \
             `cgrail paper -o {} --force`",
            dir.display()
        );
    }
    print!("{text}");
    eprintln!(
        "cgrail: wrote {} (Fig. 9: c-grail seed {seed}, the left sphere's goal)",
        PRODUCTS
            .iter()
            .map(|n| dir.join(n).display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(ExitCode::SUCCESS)
}

/// Write `bytes` to `path` through a temporary file renamed into place, so
/// that a figure is never left half written.
fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, bytes).map_err(|e| cgrail::Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| cgrail::Error::io(path, e))?;
    Ok(())
}
