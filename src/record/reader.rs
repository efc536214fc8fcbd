//! Reading a recording back: header, every intact trial record, the intact
//! checkpoints, and an exact account of what is cut, damaged or missing.
//!
//! # Design
//!
//! The whole file is read into memory (a 50,000-trial recording is a few
//! MB) and walked by [`super::scan`], which checks every chunk's and
//! attachment's CRC and the data-section CRC, finds its way past damage,
//! and never uses a byte that no CRC vouches for (beyond the header and
//! metadata, which MCAP gives no CRC of their own). This module turns that
//! walk into a [`Recording`]:
//!
//! - [`Recording::records`] holds **every intact trial**, in trial order.
//!   A damaged chunk loses only its own trials; a damaged checkpoint loses
//!   nothing but itself. [`Recording::lost`] lists the trial ranges that
//!   are missing, [`Recording::intact`] the ranges that are there, and
//!   [`Recording::damage`] every damaged part of the file (with the trials
//!   lost with it).
//! - [`Recording::expected`] is how many trials the file should hold: the
//!   summary's message count when the summary is intact, the point where
//!   an interrupted run stopped (its stop checkpoint), or else the trial
//!   count its header asks for.
//! - Anything wrong with the header or the `cgrail` metadata that leaves
//!   the run unknown (system, seed, config) is an error; so is a file
//!   written by a build with another record layout.
//! - When the config in the metadata differs from the `config.toml`
//!   attachment, whose CRC checks, the attachment's config is used and the
//!   metadata is reported damaged.
//!
//! [`read_index`] applies the same rules (one function, `assemble` in
//! `record/assemble.rs`, reads both, in named stages, and one there,
//! `chunk_trials`, turns a chunk's messages into trials) to a
//! scan that keeps no chunk's messages, and gives an [`Index`] of the file
//! instead of its trials, for readers that stream them ([`super::index`]).
//!
//! Readers that compute metrics over a recording with gaps (summarize,
//! diff, export) use the intact trials only: [`crate::metrics`] takes the
//! records in trial order and the trial indices as they are, so a curve has
//! no points inside a gap and each window holds the intact attempts.

use std::ops::Range;
use std::path::{Path, PathBuf};

use super::assemble::{assemble, no_trial, not_empty};
pub use super::checkpoint::Checkpoint;
pub use super::damage::{Damage, PartName, TrialRange, ranges_text};
use super::damage::{is_cut, warning};
pub use super::index::{Index, UsedChunk, read_index};
use super::scan::{self, Keep, Scan};
use super::schema::RecordingHeader;
use crate::error::{Error, Result};
use crate::experiment::TrialRecord;

/// A recording read from disk.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The file it was read from.
    pub path: PathBuf,
    /// What the recording says about itself.
    pub header: RecordingHeader,
    /// Every intact trial record, in trial order. Trials lost to damage or
    /// a cut are missing (see [`Recording::lost`]), so `records[i].trial`
    /// equals `i` only up to the first gap: use [`Recording::record`].
    pub records: Vec<TrialRecord>,
    /// Intact checkpoints, by increasing trial count.
    pub checkpoints: Vec<Checkpoint>,
    /// How many trials the file should hold (see the module doc).
    pub expected: u64,
    /// Trial ranges of `0..expected` that are not in `records`.
    pub lost: Vec<TrialRange>,
    /// Every damaged part, in file order; empty for an undamaged file (an
    /// interrupted but closed recording is not damaged).
    pub damage: Vec<Damage>,
    /// Where each of [`Recording::checkpoints`] lies in the file (byte
    /// range of its attachment), by trial count.
    pub checkpoint_spans: Vec<(u64, Range<u64>)>,
}

impl Recording {
    /// Number of intact trial records.
    pub fn trials(&self) -> u64 {
        self.records.len() as u64
    }

    /// One past the last intact trial (0 without any).
    pub fn end(&self) -> u64 {
        self.records.last().map_or(0, |r| r.trial + 1)
    }

    /// The intact records from trial 0 up to the first gap.
    pub fn prefix(&self) -> &[TrialRecord] {
        let n = self
            .records
            .iter()
            .enumerate()
            .take_while(|(i, r)| r.trial == *i as u64)
            .count();
        &self.records[..n]
    }

    /// The intact record of trial `t`, if any.
    pub fn record(&self, t: u64) -> Option<&TrialRecord> {
        self.records
            .binary_search_by_key(&t, |r| r.trial)
            .ok()
            .map(|i| &self.records[i])
    }

    /// The intact trial ranges, in order.
    pub fn intact(&self) -> Vec<TrialRange> {
        let mut out: Vec<TrialRange> = Vec::new();
        for r in &self.records {
            match out.last_mut() {
                Some(last) if last.to == r.trial => last.to += 1,
                _ => out.push((r.trial..r.trial + 1).into()),
            }
        }
        out
    }

    /// True when some part of the file is damaged or it is cut.
    pub fn is_damaged(&self) -> bool {
        !self.damage.is_empty()
    }

    /// True when the file is cut (it ends before its data end record).
    pub fn is_cut(&self) -> bool {
        is_cut(&self.damage)
    }

    /// True when the file is undamaged and holds every requested trial.
    pub fn is_complete(&self) -> bool {
        self.damage.is_empty() && self.lost.is_empty() && self.expected == self.header.spec.trials
    }

    /// A one-line warning when the recording is cut, damaged or unfinished.
    pub fn warning(&self) -> Option<String> {
        warning(
            &self.path,
            &self.damage,
            &self.lost,
            &self.intact(),
            self.trials(),
            self.header.spec.trials,
        )
    }

    /// The latest checkpoint taken at or before `trial` trials, if any.
    pub fn checkpoint_at_or_before(&self, trials: u64) -> Option<&Checkpoint> {
        self.checkpoints.iter().rev().find(|c| c.trials <= trials)
    }
}

/// Read the recording at `path`.
pub fn read(path: &Path) -> Result<Recording> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &bytes)
}

/// Read the recording at `path` for a tool that works on its trials
/// (`summarize`, `diff`, `export`): as [`read`], but a recording that holds
/// no intact trial is refused (there is nothing to compute, and an empty
/// answer would read as a result).
pub fn read_with_trials(path: &Path) -> Result<Recording> {
    let rec = read(path)?;
    if rec.trials() == 0 {
        return Err(no_trial(path, rec.warning()));
    }
    Ok(rec)
}

/// Read a recording from `bytes`; `path` names it in messages.
pub fn read_bytes(path: &Path, bytes: &[u8]) -> Result<Recording> {
    not_empty(path, bytes)?;
    let s = scan::scan(bytes);
    read_scanned(path, &s)
}

/// Turn a [`scan::scan`] of a file into a [`Recording`] (see the module
/// doc). The scan must keep every record ([`Keep::Everything`]; a scan
/// that does not is refused as [`Error::Invalid`]: read its file with
/// [`read_index`]).
pub fn read_scanned(path: &Path, s: &Scan) -> Result<Recording> {
    if s.kept != Keep::Everything {
        return Err(Error::Invalid(
            "read_scanned needs a scan that keeps every chunk's records".into(),
        ));
    }
    let mut records: Vec<TrialRecord> = Vec::new();
    let a = assemble(path, s, None, &mut |got| records.extend(got))?;
    Ok(Recording {
        path: path.to_path_buf(),
        header: a.header,
        records,
        checkpoints: a.checkpoints,
        expected: a.expected,
        lost: a.lost,
        damage: a.damage,
        checkpoint_spans: a.checkpoint_spans,
    })
}

/// Checkpoints of a recording read: a checkpoint's state within the cap
/// of what the agent can hold at its trial, and damage naming one.
impl Recording {
    /// The state of checkpoint `c`, decompressed to at most the largest
    /// state the agent can have at that trial ([`super::caps::max_state_bytes`]
    /// of the goals, goal-contexts and experts that the latest intact
    /// record before it reports, grown by what each trial since can add).
    pub fn checkpoint_state(&self, c: &Checkpoint) -> Result<Vec<u8>> {
        use super::caps::MAX_GOALS;
        let g = MAX_GOALS as u64;
        let i = self.records.partition_point(|r| r.trial < c.trials);
        let (goals, contexts, experts, lost) = match i.checked_sub(1).map(|i| &self.records[i]) {
            Some(r) => (
                (r.goal_contexts.len() + r.discovered_goals.len()) as u64,
                u64::from(r.contexts_total),
                u64::from(r.experts_total),
                c.trials - 1 - r.trial,
            ),
            None => (0, 0, 0, c.trials),
        };
        let limit = super::caps::max_state_bytes(
            if lost > 0 { g } else { goals.min(g) },
            contexts.saturating_add(lost.saturating_mul(g)),
            experts.saturating_add(lost.saturating_mul(2 * g)),
            u64::from(self.header.spec.config.agent.im_window),
        );
        c.state_within(&self.path, limit)
    }

    /// A [`Damage`] naming checkpoint `c` (whose CRC matched) as damaged:
    /// a reader found that `message` (it does not restore, or its state is
    /// not the re-executed one).
    pub fn checkpoint_damage(&self, c: &Checkpoint, message: String) -> Damage {
        let span = self
            .checkpoint_spans
            .iter()
            .find(|(t, _)| *t == c.trials)
            .map_or(0..0, |(_, r)| r.clone());
        Damage {
            part: PartName::Attachment(c.name()),
            offset: span.start,
            len: span.end - span.start,
            lost: vec![],
            message,
            corrected: false,
        }
    }
}
