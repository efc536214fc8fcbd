//! `cgrail export`: arguments -> [`cgrail::record::export::ExportPlan`].

use std::path::PathBuf;
use std::process::ExitCode;

use cgrail::record::export::{self, ExportPlan};

/// Write a copy of a recording that Foxglove and other MCAP viewers show.
///
/// The copy has `/trial` (every decision record as JSON, with a JSON
/// Schema) and `/performance` (each goal's Section IV-B performance after
/// every trial, ready for a Plot panel); trial t is at t ms of log time.
/// Open it in Foxglove (File > Open local file). The copy is for viewing:
/// replay, diff and summarize read the original.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail export c-grail-seed0.mcap                 # -> c-grail-seed0.foxglove.mcap
  cgrail export run.mcap -o /tmp/view.mcap --force")]
pub struct ExportArgs {
    /// The recording.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Where to write the copy [default: FILE with `.foxglove.mcap`].
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,

    /// Replace an existing OUT.
    #[arg(long)]
    pub force: bool,
}

/// Run `cgrail export`.
pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    let output = args
        .output
        .unwrap_or_else(|| export::default_output(&args.file));
    let plan = ExportPlan {
        input: args.file,
        output,
        force: args.force,
    };
    let n = export::export(&plan)?;
    eprintln!("cgrail: wrote {n} trials to {}", plan.output.display());
    Ok(ExitCode::SUCCESS)
}
