//! `cgrail claims`: arguments -> [`cgrail::claims::ClaimsPlan`] -> the table.

use std::path::PathBuf;
use std::process::ExitCode;

use cgrail::claims;

use super::policy::ReportFormat;

/// Arguments of `cgrail claims` (the help text is on [`super::Command::Claims`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail sweep --systems all --seeds 0..10 --trials 50000 -o runs/full && cgrail claims runs/full
  cgrail claims runs/full --trials 20000          # the claims after the first 20,000 trials
  cgrail claims runs/full --format json | jq '.claims[] | {claim, holds}'

Exit codes:
  0  the table is printed (whether or not the claims hold)
  2  an error: no such folder, no recordings in it, a damaged or unfinished
     recording, recordings of different configs, trial counts or seeds")]
pub struct ClaimsArgs {
    /// The folder of a `cgrail sweep` or `cgrail paper`: its recordings
    /// `{system}-seed{seed}.mcap` (other files are ignored).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,

    /// Output format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Text)]
    pub format: ReportFormat,

    /// The same as --format json.
    #[arg(long, hide = true)]
    pub json: bool,

    /// Judge the first N trials of every recording [default: all, which must be the same for all].
    #[arg(long, value_name = "N", value_parser = super::policy::parse_trials)]
    pub trials: Option<u64>,

    /// Trials between two points of the curves the claims are read from.
    #[arg(long, value_name = "N", default_value_t = claims::DEFAULT_EVERY, value_parser = super::policy::parse_positive)]
    pub every: u64,

    /// Worker threads reading the recordings (0: one per core, at most the cores).
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = super::policy::parse_threads)]
    pub threads: usize,
}

/// The claims table of a finished sweep folder, as text with its first
/// line naming what it was read from, or as `cgrail-claims/1` JSON.
pub fn report(table: &claims::Table, dir: &std::path::Path, format: ReportFormat) -> String {
    match format {
        ReportFormat::Text => format!("{}\n{}", header(table, dir), claims::to_text(table)),
        ReportFormat::Json => {
            let mut v = serde_json::to_value(table).expect("a claims table is JSON");
            v["recordings"] = dir.display().to_string().into();
            let v = super::policy::tagged(FORMAT, v);
            format!("{}\n", serde_json::to_string_pretty(&v).expect("JSON"))
        }
    }
}

/// The `format` tag of the JSON report.
pub const FORMAT: &str = "cgrail-claims/1";

/// "8 runs x 300 trials, 2 seeds (0..2); N learning steps; read from the recordings in DIR".
fn header(t: &claims::Table, dir: &std::path::Path) -> String {
    format!(
        "{} runs x {} trials, {} seeds ({}); {} learning steps; read from the recordings in {}\n",
        t.runs,
        t.trials,
        t.seeds.len(),
        claims::seeds_text(&t.seeds),
        t.steps,
        dir.display()
    )
}

/// Run `cgrail claims`.
pub fn run(args: ClaimsArgs) -> anyhow::Result<ExitCode> {
    let format = if args.json {
        ReportFormat::Json
    } else {
        args.format
    };
    let plan = claims::ClaimsPlan {
        dir: args.dir.clone(),
        trials: args.trials,
        every: args.every,
        threads: args.threads,
    };
    let table = claims::from_recordings(&plan)?;
    print!("{}", report(&table, &args.dir, format));
    Ok(ExitCode::SUCCESS)
}
