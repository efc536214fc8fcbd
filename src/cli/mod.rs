//! The command line: clap structs per subcommand, turned into library plans.
//! No logic lives here beyond argument checking.
//!
//! [`main`] is the whole command line: the `cgrail` binary (`src/main.rs`)
//! calls it with the process's arguments, and the Python package's `cgrail`
//! command (`python/src/cli.rs`, which compiles these same files into its
//! native module) with `sys.argv`.

pub mod scene;

use std::ffi::OsString;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

pub mod claims;
pub mod diff;
pub mod doctor;
pub mod eval;
pub mod export;
pub mod meta;
pub mod paper;
pub mod policy;
pub mod probe;
pub mod progress;
pub mod record;
pub mod repair;
pub mod replay;
pub mod summarize;
pub mod sweep;

/// Reproducible C-GRAIL experiments: record, replay, diff and summarize runs; doctor and repair damaged recordings.
#[derive(Debug, Parser)]
#[command(name = "cgrail", version = meta::VERSION, about, long_about = None, after_help = "\
Exit codes (each subcommand's --help lists its own):
  0    success: done, the same, verified
  1    different or diverged (diff, replay; probe --check)
  2    an error or a refusal: the message names the problem and what to do
  130  interrupted by Ctrl-C (record, sweep): the files are closed and resumable")]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the default config as TOML (a starting point for --config files).
    #[command(after_help = "\
Examples:
  cgrail config > my.toml && cgrail record --config my.toml -o tweaked.mcap

Exit codes:
  0  printed
  2  an error (a wrong argument)")]
    Config,
    /// Draw the world (camera image, top and side views) in one context as SVG.
    Scene(scene::SceneArgs),
    /// Run an experiment and record every trial's decisions to an MCAP file.
    ///
    /// The file is a pure function of the cgrail version, config, system,
    /// seed and trial count: recording twice gives the same bytes. It is
    /// written to FILE.tmp and renamed when complete; a killed run leaves a
    /// FILE.tmp that --resume completes. Ctrl-C finishes the current trial
    /// and closes a valid, resumable file (exit code 130); a second Ctrl-C
    /// quits at once. Progress (trials/s, ETA) shows only on a terminal.
    Record(record::RecordArgs),
    /// Re-execute a recording and verify every trial (exit 0 verified, 1 diverged, 2 incomplete or error).
    ///
    /// Every decision record and the chained digest of the agent's learnable
    /// state are compared with the file. On the first divergence it prints
    /// the trial, the field path, the recorded and replayed values, and the
    /// decisions before it, and exits 1. Exit 0 means every trial the
    /// recording asks for (or --from/--to) was re-executed and matched and
    /// the file is whole. A cut, damaged or unfinished file exits 2 with one
    /// line saying which trials were verified and which are missing; trials
    /// after a damaged part are still verified. --partial accepts verifying
    /// the trials that survived (exit 0 when they match). An outside agent's
    /// recording (`cgrail.RecordTrials`, docs/agents.md) is re-simulated
    /// from its recorded commands: every trial's context, end, steps,
    /// reward and world digest are verified.
    Replay(replay::ReplayArgs),
    /// Check every CRC of a recording: intact and lost trials, usable checkpoints (exit 0 intact, 2 damaged).
    ///
    /// Lists every region of the file (header, metadata, each chunk and
    /// attachment, data end, summary, footer) with its check: the CRC of
    /// every chunk and attachment, the data-section CRC (which alone covers
    /// the header and metadata) and the summary CRC. Says whether the header
    /// and config are intact, which trial ranges are intact and which are
    /// lost, which checkpoints restore, and what to do. Only reads the file.
    Doctor(doctor::DoctorArgs),
    /// Rebuild a damaged or cut recording byte for byte by re-execution (exit 0 repaired, 2 refused).
    ///
    /// A recording is a pure function of the cgrail version, config, system
    /// and seed, so what damage destroyed can be computed again: intact
    /// trials and checkpoints are copied, lost ones re-executed from the
    /// latest checkpoint before them (or trial 0), every intact trial passed
    /// on the way and the first one after each gap are compared with their
    /// re-execution, and the result must agree with every intact part of
    /// the damaged file and its data-section CRC before it is written to
    /// OUT. Refuses (exit 2, nothing written) when the header or config is
    /// unreadable or the file was made by another cgrail version.
    Repair(repair::RepairArgs),
    /// Compare two recordings: settings, first divergent trial, learning curves (exit 0 same, 1 different).
    ///
    /// Records are decoded and aligned on trial index (bytes are not
    /// compared, so files from other machines or with other checkpoint
    /// spacing compare fine). Reports the settings that differ (config
    /// fields by dotted path), the first divergent trial and field, and per
    /// goal what the divergence did to the learning curve: final
    /// performance, the largest gap, and trials to 0.5 and 0.9 in each.
    Diff(diff::DiffArgs),
    /// Summarise runs: per-goal learning curves, trials to 0.5/0.9, goals, experts, transfers.
    ///
    /// Per run: each goal's performance curve (success rate over the last 30
    /// attempts per context, mean over contexts: Section IV-B), trials until
    /// it first reached 0.5 and 0.9, when each goal was discovered, its
    /// relevant features and contexts, experts created, transfers and total
    /// learning steps. Several seeds of one experiment (the same system and
    /// settings: world, agent, trials) add the mean and spread per trial;
    /// runs that differ in a setting are shown side by side, labelled by
    /// what differs; the same run given twice is an error. Formats are
    /// documented in README, "Output formats".
    Summarize(summarize::SummarizeArgs),
    /// Export a recording: a copy that Foxglove shows, or CSV / JSON lines for notebooks.
    ///
    /// The Foxglove copy has `/trial` (every decision record as JSON, with a
    /// JSON Schema) and `/performance` (each goal's Section IV-B performance
    /// after every trial, ready for a Plot panel). With --trajectories or
    /// --trajectories-every it also has, for those trials, a 3D scene per
    /// step (`/scene`, foxglove.SceneUpdate: arms, spheres lighting up,
    /// obstacles) and the scoops' frames (`/scoop`, foxglove.FrameTransform),
    /// re-simulated from the nearest checkpoint and checked against the
    /// recording. Open it in Foxglove (File > Open local file). The copy is
    /// for viewing: replay, diff and summarize read the original.
    ///
    /// Log time: a trial takes 1 ms, and a simulated step is taken to be 10
    /// ms (at most 0.75 degrees per joint per step by default, 1.125 for the
    /// shoulder pitch: 75 degrees a second, an unhurried reach), so a traced
    /// reach plays as fast as an
    /// arm would make it. A traced trial gets a slot of world.max_steps steps
    /// (8 s) after its 1 ms, so its steps never overlap the next trial.
    /// Trial t therefore starts at t ms plus 8 s for every traced trial
    /// before it; to scrub to trial N, go to that time on Foxglove's
    /// timeline (it counts from trial 0 at 0 s). Without trajectories, trial
    /// N is at N ms (trial 20,000 at 20 s; 50,000 trials play in 50 s); with
    /// --trajectories-every K, at N ms + 8 s x ceil(N / K). The command
    /// prints where each traced trial starts.
    Export(export::ExportArgs),
    /// Evaluate a recorded agent: every discovered goal in all 512 contexts, no learning.
    ///
    /// Restores the agent after --at trials (re-executing from the nearest
    /// checkpoint and checking every trial against the recording, as replay
    /// does), or at every checkpoint, then runs --episodes episodes of each
    /// goal in each context exactly as a trial would choose its
    /// goal-context and expert (greedy over the expert-selector values),
    /// with the experts' own noise or none, from a random stream of its own.
    /// Reports per goal the success over all contexts (the honest metric),
    /// per setting of the target's own obstacles, per context, how failures
    /// end and the mean steps to success. The recording is only read.
    Eval(eval::EvalArgs),
    /// Measure a world's properties P1-P4 in seconds, without training (exit 1 with --check if one fails).
    ///
    /// Random exploration of each arm (an untrained expert's noise) and
    /// constant-command reaches on a grid, each rollout evaluated exactly in
    /// all 512 contexts at once: how often exploration touches each sphere
    /// and plate, b(c) (the best reach of each sphere when its own plates
    /// are in setting c), B (the best single reach over the 8 settings),
    /// which plate ends the failures and where misses end. P1 no retreat,
    /// P2 every context easy for some arm, P3 no one reach serves all, P4
    /// parsimony: see README, "Designing a world".
    Probe(probe::ProbeArgs),
    /// Record many (system, seed) runs in parallel, optionally one shard of them.
    Sweep(sweep::SweepArgs),
    /// Judge the paper's five claims on a sweep's recordings: a table beside the paper's numbers.
    ///
    /// Reads every `{system}-seed{seed}.mcap` in DIR (as `cgrail sweep`
    /// names them), feeds each trial to the Section IV-B performance metric
    /// (success over the last 30 attempts per context, mean over contexts),
    /// and prints per system, as the mean over its seeds: the performance of
    /// each goal at trial 10,000 and at the end, trials to 0.9 (the first
    /// point of the mean curve from which it stays at or above 0.9 for 1,000
    /// trials), goal-contexts (mean and most of any run), the mean drop of a
    /// goal's performance in the 1,000 trials after a new relevant feature,
    /// transfers, and what the paper reports; then whether each claim holds
    /// (HOLDS / DOES NOT HOLD):
    ///
    /// (1) C-GRAIL >= 0.9 on every goal by trial 10,000, and holding;
    /// (2) C-GRAIL reaches 0.9 at least 2x sooner than C-Transfer and Smart
    /// C-Bandit; (3) Bandit's final mean < 0.7; (4) C-GRAIL <= 32
    /// goal-contexts in every run, C-Transfer > 100 on average; (5) C-GRAIL's
    /// drop after a new relevant feature < half of Smart C-Bandit's. A claim
    /// is judged only when its systems are in DIR. The recordings are only
    /// read.
    Claims(claims::ClaimsArgs),
    /// The paper in one command: run its protocol, then write the claims table, Fig. 3 and Fig. 9.
    ///
    /// Records all four systems on every seed of --seeds, --trials trials
    /// each, into DIR exactly as `cgrail sweep --systems all
    /// --skip-existing` does (the same bytes; in parallel; progress on a
    /// terminal): a complete recording already in DIR is kept, not run
    /// again, and a cut one is resumed, so an interrupted or finished call
    /// can simply be run again. Then it reads the recordings and writes
    /// into DIR the claims table as text and JSON (what `cgrail claims DIR`
    /// prints), Fig. 3 (each system's learning curves: success over the
    /// last 30 attempts per context, mean over contexts; mean over seeds
    /// with the min..max band; a point every trials/100) and Fig. 9
    /// (C-GRAIL on the first seed, the left sphere's goal: performance per
    /// local context, new relevant features, transfers, Delta C; a point
    /// every trials/200), each as SVG and as PNG (drawn in-process at twice
    /// the SVG's size with the system's fonts). Every table and figure is
    /// checked before any work: an existing one is replaced only with
    /// --force. The paper's protocol (the defaults) is 40 recordings of
    /// 50,000 trials, about 14 minutes on two cores.
    Paper(paper::PaperArgs),
    /// Print a shell completion script for cgrail to stdout.
    #[command(after_help = "\
Examples:
  cgrail completions bash > ~/.local/share/bash-completion/completions/cgrail
  cgrail completions zsh > ~/.zfunc/_cgrail        # with fpath+=~/.zfunc before compinit
  cgrail completions fish > ~/.config/fish/completions/cgrail.fish
  cgrail completions powershell >> $PROFILE

Exit codes:
  0  printed
  2  an error (an unknown shell)")]
    Completions(meta::CompletionsArgs),
    /// Print cgrail's manual page (roff), or one subcommand's, to stdout.
    #[command(after_help = "\
Examples:
  cgrail man > cgrail.1 && man ./cgrail.1
  cgrail man paper > cgrail-paper.1
  for c in '' record replay diff summarize sweep paper claims; do
    cgrail man $c | gzip > /usr/local/share/man/man1/cgrail${c:+-$c}.1.gz; done

Exit codes:
  0  printed
  2  an error (an unknown subcommand)")]
    Man(meta::ManArgs),
}

/// Parse `args` (the program name first) and run the command: the exit code
/// (0 success or the same, 1 different or diverged, 2 an error, with its
/// message on stderr; 130 after Ctrl-C).
pub fn main(args: impl IntoIterator<Item = OsString>) -> ExitCode {
    let cli = match Cli::try_parse_from(args) {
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

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Config => {
            print!("{}", cgrail::Config::default().to_toml());
            Ok(ExitCode::SUCCESS)
        }
        Command::Scene(args) => scene::run(args),
        Command::Record(args) => record::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Doctor(args) => doctor::run(args),
        Command::Repair(args) => repair::run(args),
        Command::Diff(args) => diff::run(args),
        Command::Summarize(args) => summarize::run(args),
        Command::Export(args) => export::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Probe(args) => probe::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Claims(args) => claims::run(args),
        Command::Paper(args) => paper::run(args),
        Command::Completions(args) => meta::completions(args, Cli::command()),
        Command::Man(args) => meta::man(args, Cli::command()),
    }
}

/// The error and its causes, each cause once: a cause whose text the
/// message already holds is not repeated (cgrail's own errors name their
/// cause in their message and return none as `source()`; this guards the
/// errors of the crates under them).
fn message(e: &anyhow::Error) -> String {
    let text = |c: &(dyn std::error::Error + 'static)| {
        c.downcast_ref::<cgrail::Error>()
            .map_or_else(|| c.to_string(), in_our_words)
    };
    let mut out = text(e.as_ref());
    for cause in e.chain().skip(1) {
        let text = text(cause);
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
    }
    out
}

/// A library error in the command line's words: the library names a
/// parameter as its field (`episodes`) and a replacement or a partial
/// answer as something to ask for; here they are this binary's flags.
fn in_our_words(e: &cgrail::Error) -> String {
    use cgrail::Error as E;
    match e {
        E::Exists { path, cut: false } => format!(
            "{} exists: pass --force to replace it, or choose another name with -o",
            path.display()
        ),
        E::Exists { path, cut: true } => format!(
            "{p} exists (a cut recording?): continue it with `cgrail record --resume {p}`, \
             or pass --force to start over",
            p = path.display()
        ),
        E::Parameter {
            name,
            value,
            problem,
        } => format!("{} {value}: {problem}", flag(name)),
        E::Damaged {
            path,
            message,
            partial: true,
        } => format!(
            "{}: {message}: pass --partial to go on with the intact trials alone",
            path.display()
        ),
        other => other.to_string(),
    }
}

/// The flag of the library's parameter `name` (a field of its request).
fn flag(name: &str) -> String {
    match name {
        "explore_rollouts" => "--explore".into(),
        "reach_rollouts" => "--rollouts".into(),
        "early_rollouts" => "--early".into(),
        n => format!("--{}", n.replace('_', "-")),
    }
}
