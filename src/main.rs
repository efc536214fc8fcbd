//! The `cgrail` binary: parse arguments, call the library, map errors to exit
//! codes (0 same/verified, 1 different/diverged, 2 error).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        cli::Command::Config => {
            print!("{}", cgrail::Config::default().to_toml());
            Ok(ExitCode::SUCCESS)
        }
        cli::Command::Scene(args) => cli::scene::run(args),
        cli::Command::Record(args) => cli::record::run(args),
        cli::Command::Replay(args) => cli::replay::run(args),
        cli::Command::Doctor(args) => cli::doctor::run(args),
        cli::Command::Repair(args) => cli::repair::run(args),
        cli::Command::Diff(args) => cli::diff::run(args),
        cli::Command::Summarize(args) => cli::summarize::run(args),
        cli::Command::Export(args) => cli::export::run(args),
        cli::Command::Sweep(args) => cli::sweep::run(args),
        cli::Command::Probe(args) => cli::probe::run(args),
        cli::Command::Eval(args) => cli::eval::run(args),
        cli::Command::Claims(args) => cli::claims::run(args),
        cli::Command::Paper(args) => cli::paper::run(args),
        cli::Command::Completions(args) => cli::meta::completions(args),
        cli::Command::Man(args) => cli::meta::man(args),
    }
}

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cgrail: {}", message(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes, each cause once: a cause whose text the
/// message already holds (an I/O error that our error also displays) is
/// not repeated.
fn message(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
    }
    out
}
