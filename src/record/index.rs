//! A recording read for streaming its trials: an [`Index`] of the file
//! (what [`super::Recording`] says of it, without its trials) and the
//! file's bytes, read back one chunk of trials at a time.
//!
//! # Design
//!
//! [`read_index`] applies the reader's rules ([`super::reader`]) with a scan
//! that keeps no chunk's messages ([`scan::Keep::Definitions`]): each chunk
//! is decompressed again when its trials are read and checked, and dropped
//! before the next. So reading the index holds the file and at most one
//! chunk; [`Index::chunk_trials`] later reads one chunk's trials from the
//! same bytes. Both go through `chunk_trials` (`record/assemble.rs`), the
//! one place a chunk's messages become trials (or a reason the chunk is
//! not used).

use std::path::{Path, PathBuf};

pub use super::assemble::UsedChunk;
use super::assemble::{assemble, chunk_open_trials, chunk_trials, no_trial, not_empty};
use super::damage::{Damage, TrialRange, is_cut, warning};
use super::open_trial::OpenTrial;
use super::scan::{self, Flip, Keep};
use super::schema::RecordingHeader;
use crate::error::{Error, Result};
use crate::experiment::TrialRecord;

/// A recording read without keeping its trials: what [`super::Recording`] says of
/// the file (the same checks, damage and trial ranges: [`read_index`] and
/// [`super::read`] apply one set of rules), and which chunks hold its intact
/// trials, so that [`Index::chunk_trials`] reads them one chunk at a time
/// from the file's bytes.
#[derive(Debug, Clone)]
pub struct Index {
    /// The file it was read from.
    pub path: PathBuf,
    /// What the recording says about itself.
    pub header: RecordingHeader,
    /// Number of intact trial records ([`super::Recording::trials`]).
    pub trials: u64,
    /// How many trials the file should hold ([`super::Recording::expected`]).
    pub expected: u64,
    /// Trial ranges of `0..expected` that are lost ([`super::Recording::lost`]).
    pub lost: Vec<TrialRange>,
    /// The intact trial ranges, in order ([`super::Recording::intact`]).
    pub intact: Vec<TrialRange>,
    /// Every damaged part, in file order ([`super::Recording::damage`]).
    pub damage: Vec<Damage>,
    /// The chunks whose trials are used, in file and trial order: their
    /// trials, in this order, are [`super::Recording::records`].
    pub chunks: Vec<UsedChunk>,
    /// The `/trial` channel's id, when known.
    pub channel: Option<u16>,
    /// The flipped bit the scan located and undid, if any.
    pub corrected: Option<Flip>,
}

impl Index {
    /// True when some part of the file is damaged or it is cut.
    pub fn is_damaged(&self) -> bool {
        !self.damage.is_empty()
    }

    /// True when the file is cut (it ends before its data end record).
    pub fn is_cut(&self) -> bool {
        is_cut(&self.damage)
    }

    /// [`super::Recording::warning`].
    pub fn warning(&self) -> Option<String> {
        warning(
            &self.path,
            &self.damage,
            &self.lost,
            &self.intact,
            self.trials,
            self.header.spec.trials,
        )
    }

    /// The index, unless it holds no intact trial: then the refusal of
    /// [`super::read_with_trials`], with its message.
    pub fn require_trials(self) -> Result<Index> {
        if self.trials == 0 {
            return Err(no_trial(&self.path, self.warning()));
        }
        Ok(self)
    }

    /// The trials of [`Index::chunks`]`[i]`, in trial order, decompressed
    /// and decoded again from `bytes`, the file the index was read from.
    /// Other bytes than those give an error.
    pub fn chunk_trials(&self, bytes: &[u8], i: usize) -> Result<Vec<TrialRecord>> {
        let (requested, open) = (self.requested(), self.header.is_open());
        self.read_chunk(
            bytes,
            i,
            |records, next| chunk_trials(records, self.channel, next, requested, open),
            |r| r.trial,
        )
    }

    /// Chunk `i`'s records opened again from `bytes`, decoded by `decode`
    /// (given where its trials must start) and checked against the index.
    fn read_chunk<T>(
        &self,
        bytes: &[u8],
        i: usize,
        decode: impl Fn(&[mcap::records::Record<'_>], u64) -> std::result::Result<Vec<T>, String>,
        trial: impl Fn(&T) -> u64,
    ) -> Result<Vec<T>> {
        let u = self.used(i)?;
        let next = i.checked_sub(1).map_or(0, |j| self.chunks[j].trials.end);
        let records = scan::open_chunk(bytes, u.bytes.clone(), self.corrected, self.kind())
            .map_err(|w| self.changed(i, w))?;
        let got = decode(&records, next).map_err(|w| self.changed(i, w))?;
        self.check_chunk(
            i,
            got.first().map(&trial),
            got.last().map(|r| trial(r) + 1),
            got.len(),
        )?;
        Ok(got)
    }

    /// Which records its chunks hold.
    fn kind(&self) -> super::caps::Kind {
        if self.header.is_open() {
            super::caps::Kind::Outside
        } else {
            super::caps::Kind::Own
        }
    }

    /// The trial count below which trials are accepted.
    fn requested(&self) -> u64 {
        if self.header.is_open() {
            u64::MAX
        } else {
            self.header.spec.trials
        }
    }

    /// The trials of [`Index::chunks`]`[i]` of an outside agent's recording,
    /// with every command (for re-simulating them), read again from `bytes`.
    pub fn chunk_open_trials(&self, bytes: &[u8], i: usize) -> Result<Vec<OpenTrial>> {
        if !self.header.is_open() {
            return Err(Error::Invalid(format!(
                "{}: a recording of cgrail's own {}, not of an outside agent",
                self.path.display(),
                self.header.spec.system
            )));
        }
        self.read_chunk(
            bytes,
            i,
            |records, next| chunk_open_trials(records, self.channel, next),
            |t| t.trial,
        )
    }

    fn changed(&self, i: usize, why: String) -> Error {
        Error::Format {
            path: self.path.clone(),
            message: format!(
                "its chunk {i} no longer reads as it did when the file was indexed ({why}): \
                 the bytes are not the file's"
            ),
        }
    }

    fn used(&self, i: usize) -> Result<&UsedChunk> {
        self.chunks
            .get(i)
            .ok_or_else(|| self.changed(i, format!("the index has {} chunks", self.chunks.len())))
    }

    fn check_chunk(&self, i: usize, first: Option<u64>, end: Option<u64>, n: usize) -> Result<()> {
        let u = self.used(i)?;
        if n as u64 != u.count || first != Some(u.trials.start) || end != Some(u.trials.end) {
            return Err(self.changed(
                i,
                format!(
                    "{n} trials from {first:?}, not {} from {}",
                    u.count, u.trials.start
                ),
            ));
        }
        Ok(())
    }

    /// Every intact trial, one chunk's trials at a time ([`Index::chunk_trials`]).
    pub fn trials_in<'a>(
        &'a self,
        bytes: &'a [u8],
    ) -> impl Iterator<Item = Result<Vec<TrialRecord>>> + 'a {
        (0..self.chunks.len()).map(move |i| self.chunk_trials(bytes, i))
    }
}

/// Read the [`Index`] of a recording from its `bytes` (`path` names it in
/// messages): the same checks, damage and trial ranges as [`super::read_bytes`],
/// holding no trial and at most one chunk's records at a time.
pub fn read_index(path: &Path, bytes: &[u8]) -> Result<Index> {
    not_empty(path, bytes)?;
    let s = scan::scan_keeping(bytes, Keep::Definitions);
    let a = assemble(path, &s, Some(bytes), &mut |_| {})?;
    Ok(Index {
        path: path.to_path_buf(),
        header: a.header,
        trials: a.trials,
        expected: a.expected,
        lost: a.lost,
        intact: a.intact,
        damage: a.damage,
        chunks: a.chunks,
        channel: a.channel,
        corrected: a.corrected,
    })
}
