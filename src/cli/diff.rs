//! `cgrail diff`: arguments -> two recordings -> [`cgrail::diff::DiffReport`].

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cgrail diff` (the help text is on [`super::Command::Diff`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail diff c-grail-seed0.mcap tweaked.mcap
  cgrail diff before.mcap after.mcap --format json | jq .first_divergence

Exit codes:
  0  the same: every setting and every decoded trial agree, and neither file lost trials
  1  different: a setting, a trial or the trials held differ
  2  an error, e.g. a file is not a recording")]
pub struct DiffArgs {
    /// Recording A.
    #[arg(value_name = "A")]
    pub a: PathBuf,

    /// Recording B.
    #[arg(value_name = "B")]
    pub b: PathBuf,

    /// Output format: a report for a person, or one JSON object (see README, "Output formats").
    #[arg(long, value_enum, default_value_t = super::policy::ReportFormat::Text)]
    pub format: super::policy::ReportFormat,

    /// The same as --format json.
    #[arg(long, hide = true)]
    pub json: bool,
}

/// Run `cgrail diff`.
pub fn run(args: DiffArgs) -> anyhow::Result<ExitCode> {
    let a = cgrail::record::read_with_trials(&args.a)?;
    let b = cgrail::record::read_with_trials(&args.b)?;
    let report = cgrail::diff::diff(&a, &b);
    for w in &report.warnings {
        eprintln!("cgrail: warning: {w}");
    }
    if args.json || args.format == super::policy::ReportFormat::Json {
        println!("{}", cgrail::diff::to_json(&report));
    } else {
        print!("{}", cgrail::diff::to_text(&report));
    }
    Ok(if report.identical() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
