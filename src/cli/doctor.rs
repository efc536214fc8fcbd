//! `cgrail doctor`: arguments -> [`cgrail::record::doctor::DoctorReport`].

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cgrail doctor` (the help text is on [`super::Command::Doctor`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail doctor run.mcap
  cgrail doctor run.mcap --format json | jq '.lost_trials, .usable_checkpoints'

Exit codes:
  0  intact: every CRC matches and no trial is lost (an interrupted but closed recording is intact)
  2  damaged, cut or unreadable (or an error, e.g. the file does not exist)")]
pub struct DoctorArgs {
    /// The recording.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Output format: a report for a person, or one JSON object (see README, "Output formats").
    #[arg(long, value_enum, default_value_t = super::policy::ReportFormat::Text)]
    pub format: super::policy::ReportFormat,

    /// The same as --format json.
    #[arg(long, hide = true)]
    pub json: bool,
}

/// Run `cgrail doctor`.
pub fn run(args: DoctorArgs) -> anyhow::Result<ExitCode> {
    let report = cgrail::record::doctor::doctor(&args.file)?;
    if args.json || args.format == super::policy::ReportFormat::Json {
        println!("{}", cgrail::record::doctor::to_json(&report));
    } else {
        print!("{}", cgrail::record::doctor::to_text(&report));
    }
    Ok(if report.intact {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}
