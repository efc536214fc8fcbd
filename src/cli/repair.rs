//! `cgrail repair`: arguments -> [`cgrail::record::RepairPlan`], report.

use std::path::PathBuf;
use std::process::ExitCode;

use cgrail::record::reader::ranges_text;

/// Arguments of `cgrail repair` (the help text is on [`super::Command::Repair`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail doctor run.mcap                      # what is damaged
  cgrail repair run.mcap -o run.fixed.mcap    # rebuild it
  cgrail replay run.fixed.mcap                # exit 0: every trial verified

An outside agent's recording (docs/agents.md) is rebuilt from its intact trials, each
re-simulated and checked: byte for byte when none is lost; a cut one closed after its last
intact trial; refused (exit 2) when trials are lost in its middle, their commands with them.

Exit codes:
  0  repaired (OUT is byte-identical to the undamaged recording), or nothing to repair
  2  refused: the header or config is unreadable, another cgrail version made the file,
     an intact trial does not re-execute identically, or the rebuilt file does not agree
     with every intact part of the damaged one (nothing is written); or an error")]
pub struct RepairArgs {
    /// The damaged or cut recording (only read).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Where the rebuilt recording goes.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,

    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,

    /// Output format: a report for a person, or one JSON object (see README, "Output formats").
    #[arg(long, value_enum, default_value_t = super::policy::ReportFormat::Text)]
    pub format: super::policy::ReportFormat,

    /// The same as --format json.
    #[arg(long, hide = true)]
    pub json: bool,
}

/// Run `cgrail repair`.
pub fn run(args: RepairArgs) -> anyhow::Result<ExitCode> {
    super::policy::file_only(
        &args.output,
        "-o",
        "a repaired recording is an MCAP file checked before it is renamed into place",
    )?;
    super::policy::output(&args.output, args.force, super::policy::Folder::Create)?;
    let plan = cgrail::record::RepairPlan {
        input: args.file,
        output: args.output,
        force: args.force,
    };
    let bar = super::record::Progress::new("repairing");
    let report = cgrail::record::repair(&plan, &mut |d, t| bar.update(d, t))?;
    bar.finish();
    if args.json || args.format == super::policy::ReportFormat::Json {
        let v = serde_json::to_value(&report).expect("a report serialises");
        println!("{}", super::policy::tagged("cgrail-repair/1", v));
    }
    let p = plan.input.display();
    match &report.output {
        None => eprintln!("cgrail: {p}: {}; nothing written", report.header_check),
        Some(out) => {
            let cps: Vec<String> = report
                .rebuilt_checkpoints
                .iter()
                .map(|c| c.to_string())
                .collect();
            eprintln!(
                "cgrail: repaired {p} into {} ({} trials, {} bytes): rebuilt trials {}, \
                 checkpoints {}; re-executed {} trials ({} of them intact in the file and \
                 identical); {}",
                out.display(),
                report.trials,
                report.bytes,
                ranges_text(&report.rebuilt),
                if cps.is_empty() {
                    "none".into()
                } else {
                    cps.join(", ")
                },
                report.reexecuted,
                report.checked,
                report.header_check
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
