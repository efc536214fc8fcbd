//! `cgrail diff`: arguments -> two recordings -> [`cgrail::diff::DiffReport`].

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cgrail diff` (the help text is on [`super::Command::Diff`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail diff c-grail-seed0.mcap tweaked.mcap
  cgrail diff before.mcap after.mcap --json | jq .first_divergence")]
pub struct DiffArgs {
    /// Recording A.
    #[arg(value_name = "A")]
    pub a: PathBuf,

    /// Recording B.
    #[arg(value_name = "B")]
    pub b: PathBuf,

    /// Print the report as one JSON object (see README, "Output formats").
    #[arg(long)]
    pub json: bool,
}

/// Run `cgrail diff`.
pub fn run(args: DiffArgs) -> anyhow::Result<ExitCode> {
    let a = cgrail::record::read(&args.a)?;
    let b = cgrail::record::read(&args.b)?;
    let report = cgrail::diff::diff(&a, &b);
    for w in &report.warnings {
        eprintln!("cgrail: warning: {w}");
    }
    if args.json {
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
