//! `cgrail replay`: arguments -> [`cgrail::replay::ReplayPlan`], report.

use std::path::PathBuf;
use std::process::ExitCode;

use cgrail::replay::{self, ReplayPlan, ReplayReport};

/// Arguments of `cgrail replay` (the help text is on [`super::Command::Replay`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail replay c-grail-seed0.mcap
  cgrail replay c-grail-seed0.mcap --from 30000 --to 31000   # starts at the checkpoint at or before 30000
  cgrail replay run.mcap --json | jq .divergence")]
pub struct ReplayArgs {
    /// The recording.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Verify from this trial on (re-executes from the latest checkpoint at or before it).
    #[arg(long, value_name = "TRIAL")]
    pub from: Option<u64>,

    /// Stop before this trial [default: the end of the recording].
    #[arg(long, value_name = "TRIAL")]
    pub to: Option<u64>,

    /// Print the report as one JSON object (see README, "Output formats").
    #[arg(long)]
    pub json: bool,
}

/// Run `cgrail replay`.
pub fn run(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let plan = ReplayPlan {
        path: args.file,
        from: args.from,
        to: args.to,
    };
    let mut bar = super::record::Progress::new("replaying");
    let report = replay::replay(&plan, &mut |d, t| bar.update(d, t))?;
    bar.finish();
    if let Some(w) = &report.warning {
        eprintln!("cgrail: warning: {w}");
    }
    if args.json {
        println!("{}", json(&report));
    } else {
        print!("{}", text(&report));
    }
    Ok(if report.divergence.is_some() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn json(r: &ReplayReport) -> String {
    let mut v = serde_json::to_value(r).expect("a report serialises");
    let status = if r.divergence.is_some() {
        "diverged"
    } else {
        "verified"
    };
    v["status"] = serde_json::Value::from(status);
    v.to_string()
}

fn text(r: &ReplayReport) -> String {
    let p = r.path.display();
    match &r.divergence {
        None if r.checked == 0 => format!("verified: {p}: it holds no trials to check\n"),
        None => format!(
            "verified: {p}: trials {}..{} match (re-executed from trial {})\n",
            r.started_at, r.to, r.started_at
        ),
        Some(d) => {
            let mut s = format!(
                "diverged: {p}: trial {}, field `{}`: recorded {}, replayed {}\n",
                d.trial, d.field.path, d.field.a, d.field.b
            );
            if !d.before.is_empty() {
                s.push_str("decisions before it (recorded):\n");
                for b in &d.before {
                    s.push_str(&format!("  {}\n", replay::describe(b)));
                }
            }
            s
        }
    }
}
