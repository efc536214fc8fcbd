//! What the seed-study examples (`centre`, `isolate`) share: the seeds,
//! trials, config, goal and system of a batch of runs.
use cgrail::agent::System;

/// A batch of runs: seeds A..B of one system, each `trials` long.
#[derive(clap::Args)]
pub struct Runs {
    /// Seeds, A..B (B excluded).
    #[arg(value_parser = seeds)]
    pub seeds: std::ops::Range<u64>,
    /// Trials per seed.
    pub trials: u64,
    /// A config file (TOML); the default world without one.
    pub config: Option<std::path::PathBuf>,
    /// The goal, by sphere index (0 left, 1 centre, 2 right).
    #[arg(long, default_value_t = 1)]
    pub goal: u8,
    /// The system to run.
    #[arg(long, default_value = "c-grail")]
    pub system: System,
    /// The summary only.
    #[arg(long)]
    pub quiet: bool,
}

impl Runs {
    /// The config file's config, or the default.
    pub fn config(&self) -> cgrail::Config {
        match &self.config {
            Some(p) => cgrail::Config::from_toml_file(p).unwrap_or_else(|e| {
                eprintln!("{e}");
                std::process::exit(2)
            }),
            None => cgrail::Config::default(),
        }
    }
}

fn seeds(s: &str) -> Result<std::ops::Range<u64>, String> {
    cgrail::sweep::parse_seeds(s).map_err(|e| e.to_string())
}
