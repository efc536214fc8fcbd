//! `cgrail doctor`: arguments -> [`cgrail::doctor::DoctorReport`].

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cgrail doctor` (the help text is on [`super::Command::Doctor`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Exit codes:
  0  intact: every CRC matches and no trial is lost (an interrupted but closed recording is intact)
  2  damaged, cut or unreadable (or an error, e.g. the file does not exist)

Examples:
  cgrail doctor run.mcap
  cgrail doctor run.mcap --json | jq '.lost_trials, .usable_checkpoints'")]
pub struct DoctorArgs {
    /// The recording.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Print the report as one JSON object (`cgrail-doctor/1`, see README, "Output formats").
    #[arg(long)]
    pub json: bool,
}

/// Run `cgrail doctor`.
pub fn run(args: DoctorArgs) -> anyhow::Result<ExitCode> {
    let report = cgrail::doctor::doctor(&args.file)?;
    if args.json {
        println!("{}", cgrail::doctor::to_json(&report));
    } else {
        print!("{}", cgrail::doctor::to_text(&report));
    }
    Ok(if report.intact {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}
