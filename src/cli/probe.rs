//! `cgrail probe`: arguments -> [`cgrail::probe::probe`], report.

use std::path::PathBuf;
use std::process::ExitCode;

use cgrail::probe::{self, ProbeOptions};

/// Output formats of `cgrail probe`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProbeFormat {
    /// The verdicts and figures for a person.
    Text,
    /// One JSON object, `{"format": "cgrail-probe/1", ...}` (README, "Designing a world").
    Json,
}

/// Arguments of `cgrail probe` (the help text is on [`super::Command::Probe`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail probe                                  # the default world
  cgrail probe --config docs/lab/screens/legacy.toml --check; echo $?
  cgrail probe --format json | jq .properties.P3
  cgrail probe --grid 9 --rollouts 16           # finer and slower

Exit codes:
  0  measured (with --check: and P1-P4 all hold)
  1  with --check: one of P1-P4 fails (the report is printed first)
  2  an error, e.g. a config value out of range")]
pub struct ProbeArgs {
    /// A TOML config: its [world] is probed with its [agent]'s noise model.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Output format.
    #[arg(long, value_enum, default_value_t = ProbeFormat::Text)]
    pub format: ProbeFormat,

    /// The same as --format json.
    #[arg(long, hide = true)]
    pub json: bool,

    /// Exit 1 when one of P1-P4 fails (after printing the report).
    #[arg(long)]
    pub check: bool,

    /// Random-exploration rollouts per arm.
    #[arg(long, value_name = "N", default_value_t = ProbeOptions::default().explore_rollouts)]
    pub explore: u32,

    /// Constant commands per joint and arm (GRID^4 reaches per arm).
    #[arg(long, value_name = "GRID", default_value_t = ProbeOptions::default().grid)]
    pub grid: u32,

    /// Noisy rollouts per reach.
    #[arg(long, value_name = "N", default_value_t = ProbeOptions::default().reach_rollouts)]
    pub rollouts: u32,

    /// Noise sd of the reaches (the agent's noise_sd times 1 - d_e).
    #[arg(long, value_name = "SD", default_value_t = ProbeOptions::default().reach_sd)]
    pub reach_sd: f64,

    /// Rollouts per level of the expert at the detector's threshold (at the agent's noise_sd).
    #[arg(long, value_name = "N", default_value_t = ProbeOptions::default().early_rollouts)]
    pub early: u32,

    /// Seed of the probe's own noise stream.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,

    /// Worker threads (0: one per core, at most the cores); the result does not depend on it.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = super::policy::parse_threads)]
    pub threads: usize,
}

/// Run `cgrail probe`.
pub fn run(args: ProbeArgs) -> anyhow::Result<ExitCode> {
    let cfg = match &args.config {
        Some(path) => cgrail::Config::from_toml_file(path)?,
        None => cgrail::Config::default(),
    };
    let opts = ProbeOptions {
        explore_rollouts: args.explore,
        grid: args.grid,
        reach_rollouts: args.rollouts,
        reach_sd: args.reach_sd,
        early_rollouts: args.early,
        seed: args.seed,
    };
    opts.validate()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {} worker threads: {e}", args.threads))?;
    let bar = super::progress::Progress::counting("probing", "jobs");
    let report = pool.install(|| {
        probe::probe_with_progress(&cfg.world, &cfg.agent, &opts, &|d, t| bar.update(d, t))
    });
    bar.finish();
    let report = report?;
    let format = if args.json {
        ProbeFormat::Json
    } else {
        args.format
    };
    match format {
        ProbeFormat::Text => print!("{}", report.to_text()),
        ProbeFormat::Json => println!(
            "{}",
            serde_json::to_string_pretty(&report).expect("a probe report serialises")
        ),
    }
    if args.check && !report.properties.all_hold() {
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
