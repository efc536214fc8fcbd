//! The paper's five claims (Section V), checked on runs of the four systems,
//! as a table beside the paper's numbers.
//!
//! Each run is folded, trial by trial, into a small [`RunSummary`] (the
//! learning curve per target sphere from [`crate::metrics::Performance`],
//! the goal-contexts, every new relevant feature with its trial, transfers
//! and copies, learning steps); [`table`] then checks, on the mean curve
//! over seeds of each system:
//!
//! 1. C-GRAIL >= 0.9 on every goal by trial 10,000, and the mean curve stays
//!    >= 0.9 from there to the end;
//! 2. trials to reach 0.9 on each goal (the first point of the mean curve
//!    from which it stays >= 0.9 for 1,000 trials): C-GRAIL at least 2x
//!    fewer than C-Transfer and Smart C-Bandit (a system that never reaches
//!    0.9 counts as needing more than the whole run);
//! 3. Bandit's final mean performance (over goals) < 0.7;
//! 4. goal-contexts at the end: C-GRAIL <= 32 in every run, C-Transfer > 100
//!    on average;
//! 5. the drop of a goal's performance after a new relevant feature of that
//!    goal is found: the performance at the event minus the lowest
//!    performance in the next 1,000 trials, averaged over all events of all
//!    seeds; holds if C-GRAIL's mean drop is less than half of Smart
//!    C-Bandit's.
//!
//! Besides the claims, every system's line gives the tail over its seeds
//! ([`Holds`]): per seed, the trial from which its slowest goal holds 0.9
//! (the first point of the run's own curve from which every goal is at
//! least 0.9 at that point and at every later point to the end of the
//! judged trials), and over the seeds the median, the 90th percentile and
//! the maximum (nearest rank), naming the seeds that hold only after trial
//! 10,000 or not within the run.
//!
//! A claim is checked only when the systems it compares are among the
//! runs. [`from_recordings`] reads the recordings of a `cgrail sweep`
//! (`DIR/{system}-seed{seed}.mcap`) and refuses, with a message naming the
//! file and what to do, a folder without recordings, a damaged or
//! unfinished recording, one whose name does not match its content, and
//! recordings of different configs, trial counts or seeds.
//!
//! # Design
//!
//! The curve is sampled every [`DEFAULT_EVERY`] trials, finer than a plot
//! needs, so that "trials to 0.9" and the drops are resolved to 50 trials.
//! Everything here is computed from the trial records alone, so the table
//! of a recording is the table of the run that made it.
//!
//! # Layers
//!
//! The files of `claims/` use each other one way (`tests/modules.rs`
//! checks it): `run.rs` (a run's summary and the claims' parameters),
//! `holds.rs`, `table.rs` (the table and the claims), `text.rs` (the table
//! as text) and `read.rs` (the table of a sweep's recordings); this file
//! only declares and re-exports them.

mod holds;
mod read;
mod run;
mod table;
#[cfg(test)]
mod tests;
mod text;

pub use holds::{HOLD, Holds, SeedHold, holds, seed_hold};
pub use read::{ClaimsPlan, from_recordings, sweep_files};
pub use run::{DEFAULT_EVERY, PERF_AT, RunSummary, SPAN, Summariser, summarise};
pub use table::{Claim, PAPER, SystemRow, Table, drops, reach, seeds_text, table};
pub use text::to_text;
