//! The command line: clap structs per subcommand, turned into library plans.
//! No logic lives here beyond argument checking.

pub mod scene;

use clap::{Parser, Subcommand};

pub mod diff;
pub mod export;
pub mod record;
pub mod replay;
pub mod summarize;
pub mod sweep;

/// Reproducible C-GRAIL experiments: record, replay, diff and summarize runs.
#[derive(Debug, Parser)]
#[command(name = "cgrail", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the default config as TOML (a starting point for --config files).
    Config,
    /// Draw the world (camera image, top and side views) in one context as SVG.
    Scene(scene::SceneArgs),
    /// Run an experiment and record every trial's decisions to an MCAP file.
    Record(record::RecordArgs),
    /// Re-execute a recording and verify every trial (exit 0 match, 1 diverged, 2 error).
    Replay(replay::ReplayArgs),
    /// Compare two recordings: settings, first divergent trial, learning curves (exit 0 same, 1 different).
    Diff(diff::DiffArgs),
    /// Summarise runs: per-goal learning curves, trials to 0.5/0.9, goals, experts, transfers.
    Summarize(summarize::SummarizeArgs),
    /// Write a JSON copy of a recording for Foxglove and other MCAP viewers.
    Export(export::ExportArgs),
    /// Record many (system, seed) runs in parallel, optionally one shard of them.
    Sweep(sweep::SweepArgs),
}
