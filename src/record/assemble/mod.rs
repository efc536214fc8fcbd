//! The reading rules: what a [`Scan`] of a file holds, checked, for
//! [`super::read_scanned`] and [`super::read_index`] (one set of rules for
//! both; see [`super::reader`]'s module doc for what they are).
//!
//! [`assemble`] is a short driver over named stages, each a method of
//! [`Assembly`], whose fields carry what one stage leaves for the next:
//!
//! 1. [`identify`] the file: refused by the scan, an export copy, another
//!    MCAP file, or a cgrail recording with its `cgrail` metadata;
//! 2. [`Assembly::new`] reconciles that metadata's config with the
//!    `config.toml` attachment and reads the header;
//! 3. [`Assembly::find_trial_channel`]: the `/trial` schema and channel;
//! 4. [`Assembly::read_trials`], chunk by chunk ([`chunk_trials`], the one
//!    place a chunk's messages become trials, or a reason it is not used);
//! 5. [`Assembly::read_checkpoints`];
//! 6. [`Assembly::count_expected`]: how many trials the file should hold;
//! 7. [`Assembly::list_damage`]: every damaged part, in file order
//!    (`damage.rs`; the intact summary and the header checked against the
//!    data section in `summary.rs`);
//! 8. [`Assembly::assign_lost`]: which part lost which trials.
//!
//! [`Assembly`] itself lies in `state.rs`, below this driver and below
//! the stages of `damage.rs` and `summary.rs`; `trials.rs` reads a chunk's
//! trials. None of them uses this file.
//!
//! The shape is ripgrep's searcher core (`crates/searcher/src/searcher/core.rs`):
//! one struct holds the loop's state in fields (`pub struct Core<'s, M: 's,
//! S> { config, matcher, searcher, sink, binary, pos, absolute_byte_offset,
//! ... }`), and each step is a short method on it (`match_by_line`, `roll`,
//! `detect_binary`). Stages in files of their own under the type's folder,
//! adding their methods to it, follow rapier's physics pipeline, whose step
//! calls stages such as `pub(super) fn
//! build_islands_and_solve_velocity_constraints(&mut self, ...)`.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use mcap::records::{Channel, Metadata, Record, SchemaHeader};

mod damage;
mod state;
mod summary;
mod trials;

use state::Assembly;
pub use state::UsedChunk;
pub(super) use trials::{chunk_open_trials, chunk_trials};

use super::checkpoint::Checkpoint;
use super::damage::{Damage, PartName, TrialRange};
use super::scan::{self, DataCrc, Flip, FoundChunk, Scan, Status};
use super::schema::{self, HeaderProblem, RecordingHeader};
use crate::error::{Error, Result};
use crate::experiment::TrialRecord;

/// What [`assemble`] found: everything a [`super::Recording`] and an
/// [`super::Index`] say of the file but its trials.
pub(super) struct Assembled {
    pub(super) header: RecordingHeader,
    /// Number of intact trials.
    pub(super) trials: u64,
    pub(super) expected: u64,
    pub(super) lost: Vec<TrialRange>,
    pub(super) intact: Vec<TrialRange>,
    pub(super) damage: Vec<Damage>,
    pub(super) chunks: Vec<UsedChunk>,
    pub(super) channel: Option<u16>,
    pub(super) corrected: Option<Flip>,
    pub(super) checkpoints: Vec<Checkpoint>,
    /// Where each checkpoint lies in the file, by trial count.
    pub(super) checkpoint_spans: Vec<(u64, Range<u64>)>,
}

/// The reading rules (see the module doc): what scan `s` of the file at
/// `path` holds, checked. Each accepted chunk's trials, read by
/// [`chunk_trials`], go to `keep`, in trial order. A chunk's records are
/// the scan's ([`scan::FoundChunk::records`]) or, given the file's `bytes`,
/// opened again from them one chunk at a time ([`scan::open_chunk`]); the
/// checkpoints hold their data only when the scan keeps everything.
pub(super) fn assemble(
    path: &Path,
    s: &Scan,
    bytes: Option<&[u8]>,
    keep: &mut dyn FnMut(Vec<TrialRecord>),
) -> Result<Assembled> {
    let (meta_region, meta) = identify(path, s)?;
    let mut a = Assembly::new(path, s, bytes, meta_region, meta)?;
    a.find_trial_channel()?;
    a.read_trials(keep);
    a.require_trial_channel()?;
    a.read_checkpoints();
    a.count_expected()?;
    a.list_damage();
    a.assign_lost();
    Ok(a.finish())
}

/// An [`Error::NotRecording`]: the file at `path` is `what`.
fn not_recording(path: &Path, what: String) -> Error {
    Error::NotRecording {
        path: path.to_path_buf(),
        what,
    }
}

/// An [`Error::Damaged`] of the file at `path` that no request can go on
/// with (its header or trial count).
fn damaged(path: &Path, message: String) -> Error {
    Error::Damaged {
        path: path.to_path_buf(),
        message,
        partial: false,
    }
}

/// Stage 1: the `cgrail` metadata record (and its region), or what the
/// file is instead of a cgrail recording.
fn identify<'s>(path: &Path, s: &'s Scan) -> Result<(usize, &'s Metadata)> {
    if let Some(why) = &s.refused {
        return Err(not_recording(
            path,
            format!(
                "{why}; nothing in it is read (if it should be a recording, record the run again)"
            ),
        ));
    }
    if let Some(h) = &s.header
        && h.profile == schema::EXPORT_PROFILE
    {
        return Err(not_recording(
            path,
            "a viewing copy written by `cgrail export`, not a recording: \
             use the recording it was exported from"
                .into(),
        ));
    }
    let meta = s
        .metadata
        .iter()
        .find(|(_, m)| m.name == schema::METADATA_NAME);
    match meta {
        Some((region, m)) => Ok((*region, m)),
        None => Err(not_a_recording(path, s)),
    }
}

/// Why a file without `cgrail` metadata is not a (usable) recording.
fn not_a_recording(path: &Path, s: &Scan) -> Error {
    let why = s
        .regions
        .iter()
        .find_map(|r| match &r.status {
            Status::Damaged(m) => Some(format!("{m} at byte {}", r.offset)),
            _ => None,
        })
        .unwrap_or_else(|| "it has no cgrail metadata record".into());
    let magic = s.regions.first().is_some_and(|r| r.status.usable());
    match &s.header {
        Some(h) if h.profile == schema::PROFILE => damaged(
            path,
            format!(
                "a cgrail recording cut or damaged before its metadata was read ({why}): \
                 without its config and seed nothing in it can be used; record it again \
                 (`cgrail doctor` shows what is left)"
            ),
        ),
        Some(h) => not_recording(
            path,
            format!(
                "an MCAP file with profile '{}' (library '{}'), not a cgrail recording",
                h.profile, h.library
            ),
        ),
        None if !magic => not_recording(
            path,
            "not an MCAP file (it does not start with the MCAP magic), so not a cgrail recording"
                .into(),
        ),
        None => not_recording(path, format!("not a cgrail recording ({why})")),
    }
}

/// A schema or a channel record, from a chunk or the summary.
type Definition<'a> = (Option<(&'a SchemaHeader, &'a [u8])>, Option<&'a Channel>);

impl<'a> Assembly<'a> {
    /// Stage 2: the header, from metadata `meta` (region `meta_region`),
    /// whose config gives way to the `config.toml` attachment's (CRC)
    /// when they differ: then the metadata is damaged.
    fn new(
        path: &'a Path,
        s: &'a Scan,
        bytes: Option<&'a [u8]>,
        meta_region: usize,
        meta: &Metadata,
    ) -> Result<Self> {
        let (meta, damage) = reconcile_config(s, bytes, meta_region, meta);
        let provenance = s
            .metadata
            .iter()
            .find(|(_, m)| m.name == schema::PROVENANCE_NAME)
            .map(|(_, m)| &m.metadata);
        let header = RecordingHeader::from_metadata(&meta, provenance).map_err(|p| match p {
            // A damaged file's version is not trusted to be another's.
            HeaderProblem::OtherVersion { format, written_by } if damaged_hint(s).is_empty() => {
                Error::OtherVersion {
                    path: path.to_path_buf(),
                    format,
                    written_by,
                    oldest: schema::OLDEST_READABLE,
                    newest: schema::NEWEST_READABLE,
                }
            }
            HeaderProblem::OtherVersion { format, written_by } => damaged(
                path,
                format!(
                    "it says format version {format} (cgrail {written_by}), which this cgrail \
                     does not read{}",
                    damaged_hint(s)
                ),
            ),
            HeaderProblem::Malformed(m) => damaged(path, format!("{m}{}", damaged_hint(s))),
        })?;
        let open = header.is_open();
        let data_damaged = s
            .regions
            .iter()
            .any(|r| !r.status.usable() && s.data_end.is_none_or(|de| r.offset < de));
        Ok(Assembly {
            path,
            s,
            bytes,
            requested: if open { u64::MAX } else { header.spec.trials },
            header,
            open,
            damage,
            channel: None,
            data_damaged,
            chunks: Vec::new(),
            rejected: BTreeMap::new(),
            count: 0,
            intact: Vec::new(),
            lost: Vec::new(),
            checkpoints: Vec::new(),
            checkpoint_spans: Vec::new(),
            expected: 0,
        })
    }

    fn not_recording(&self, what: String) -> Error {
        not_recording(self.path, what)
    }

    fn damaged(&self, message: String) -> Error {
        damaged(self.path, message)
    }

    /// Stage 3: the `/trial` schema and channel, from the intact chunks,
    /// else the summary.
    fn find_trial_channel(&mut self) -> Result<()> {
        let (schema_name, _) = schema::schema_of(&self.header);
        let mut schema_id = None;
        let mut channel = None;
        for (sch, ch) in self.definitions() {
            if let Some((h, data)) = sch
                && h.name == schema_name
                && schema_id.is_none()
            {
                check_schema(self.path, &self.header, &h.encoding, data)?;
                schema_id = Some(h.id);
            }
            if let Some(c) = ch
                && c.topic == schema::TRIAL_TOPIC
                && channel.is_none()
            {
                if c.message_encoding != schema::TRIAL_MESSAGE_ENCODING {
                    return Err(self.not_recording(format!(
                        "its /trial channel is encoded as '{}', expected '{}'",
                        c.message_encoding,
                        schema::TRIAL_MESSAGE_ENCODING
                    )));
                }
                channel = Some((c.id, c.schema_id));
            }
        }
        self.channel = match (channel, schema_id) {
            (Some((_, sid)), Some(known)) if sid != known => {
                return Err(self.damaged(format!(
                    "its /trial channel refers to schema {sid}, not the trial schema {known}"
                )));
            }
            (Some((id, _)), _) => Some(id),
            // The chunk holding the channel record is lost and the summary too:
            // cgrail's writer always gives /trial channel id 1; every message
            // must still decode as a trial record with its own index.
            (None, _)
                if self.data_damaged && self.header.cgrail_version == env!("CARGO_PKG_VERSION") =>
            {
                Some(1)
            }
            (None, _) => None,
        };
        Ok(())
    }

    /// The schema and channel records of the intact chunks, then of the
    /// summary.
    fn definitions(&self) -> impl Iterator<Item = Definition<'a>> + 'a {
        let s = self.s;
        let summary_records = s.summary.iter().flat_map(|x| {
            x.schemas
                .iter()
                .map(|(h, d)| (Some((h, d.as_slice())), None))
                .chain(x.channels.iter().map(|c| (None, Some(c))))
        });
        let chunk_records = s.chunks.iter().flat_map(|c| {
            c.records.iter().filter_map(|r| match r {
                Record::Schema { header, data } => Some((Some((header, &data[..])), None)),
                Record::Channel(c) => Some((None, Some(c))),
                _ => None,
            })
        });
        chunk_records.chain(summary_records)
    }

    /// Stage 4: every intact chunk's trials, to `keep`, or why the chunk is
    /// not used.
    fn read_trials(&mut self, keep: &mut dyn FnMut(Vec<TrialRecord>)) {
        for c in &self.s.chunks {
            match self.chunk_of(c) {
                Ok(got) => self.take(c, got, keep),
                Err(m) => {
                    self.rejected.insert(c.region, m);
                }
            }
        }
    }

    /// The trials of chunk `c`, after those read so far.
    fn chunk_of(&self, c: &FoundChunk) -> std::result::Result<Vec<TrialRecord>, String> {
        let s = self.s;
        let next = self.chunks.last().map_or(0, |u| u.trials.end);
        let (channel, requested, open) = (self.channel, self.requested, self.open);
        match self.bytes {
            None => chunk_trials(&c.records, channel, next, requested, open),
            Some(b) => {
                let range = s.regions[c.region].range();
                let records = scan::open_chunk(b, range, s.corrected, s.kind)?;
                chunk_trials(&records, channel, next, requested, open)
            }
        }
    }

    /// Use trials `got` of chunk `c`: note their ranges and the gap before.
    fn take(
        &mut self,
        c: &FoundChunk,
        got: Vec<TrialRecord>,
        keep: &mut dyn FnMut(Vec<TrialRecord>),
    ) {
        let (Some(a), Some(b)) = (got.first(), got.last()) else {
            return;
        };
        self.chunks.push(UsedChunk {
            bytes: self.s.regions[c.region].range(),
            trials: a.trial..b.trial + 1,
            count: got.len() as u64,
        });
        for r in &got {
            let at = self.intact.last().map_or(0, |l| l.to);
            match self.intact.last_mut() {
                Some(last) if last.to == r.trial => last.to += 1,
                _ => {
                    if r.trial > at {
                        self.lost.push((at..r.trial).into());
                    }
                    self.intact.push((r.trial..r.trial + 1).into());
                }
            }
        }
        self.count += got.len() as u64;
        keep(got);
    }

    /// An intact file that asks for trials must have a `/trial` channel.
    fn require_trial_channel(&self) -> Result<()> {
        if self.channel.is_none()
            && self.header.spec.trials > 0
            && !self.data_damaged
            && self.s.data_end.is_some()
        {
            return Err(
                self.not_recording("it has no /trial channel, so not a cgrail recording".into())
            );
        }
        Ok(())
    }

    /// Stage 5: the checkpoints, in trial order (one out of place is not used).
    fn read_checkpoints(&mut self) {
        for a in &self.s.attachments {
            let name = &a.header.name;
            let periodic = name.starts_with(schema::CHECKPOINT_PREFIX);
            if !periodic && !name.starts_with(schema::STOP_CHECKPOINT_PREFIX) {
                continue;
            }
            let cp = Checkpoint {
                trials: a.header.log_time,
                compressed: a.data.clone(),
                periodic,
            };
            let after = self.checkpoints.last().map_or(0, |c| c.trials);
            if *name != cp.name() || (cp.trials < after && !self.checkpoints.is_empty()) {
                let why = format!(
                    "checkpoint '{name}' is out of place (log time {})",
                    cp.trials
                );
                self.rejected.insert(a.region, why);
                continue;
            }
            self.checkpoint_spans
                .push((cp.trials, self.s.regions[a.region].range()));
            self.checkpoints.push(cp);
        }
    }

    /// One past the last trial read.
    fn end(&self) -> u64 {
        self.chunks.last().map_or(0, |u| u.trials.end)
    }

    /// Stage 6: how many trials the file should hold (see the reader's
    /// module doc); no checkpoint beyond them is used.
    fn count_expected(&mut self) -> Result<()> {
        let end = self.end();
        let s = self.s;
        let stop = self
            .checkpoints
            .iter()
            .rev()
            .find(|c| !c.periodic)
            .map(|c| c.trials);
        let counted = s
            .summary
            .as_ref()
            .and_then(|x| x.statistics.as_ref())
            .map(|st| {
                self.channel
                    .and_then(|id| st.channel_message_counts.get(&id).copied())
                    .unwrap_or(st.message_count)
            });
        let whole = s.data_end.is_some() && !self.data_damaged && self.rejected.is_empty();
        let expected = match counted {
            Some(n) => n,
            None if whole => end,
            // An outside agent's cut recording: nothing says how many trials
            // came after the last intact one.
            None if self.open => end,
            None => stop
                .filter(|&k| k >= end)
                .unwrap_or(self.header.spec.trials),
        }
        .max(end);
        if self.open {
            // Its trial count is what it holds (see `schema::OPEN_FORMAT_VERSION`).
            self.header.spec.trials = expected;
        }
        if expected > self.header.spec.trials {
            return Err(self.damaged(format!(
                "it holds {expected} trials but says it records {}: damaged{}",
                self.header.spec.trials,
                damaged_hint(s)
            )));
        }
        self.checkpoints.retain(|c| c.trials <= expected);
        self.checkpoint_spans.retain(|(t, _)| *t <= expected);
        self.expected = expected;
        Ok(())
    }

    /// Stage 8: each lost trial range goes to the damaged part between the
    /// chunks around it (else to a `trials` part of its own).
    fn assign_lost(&mut self) {
        let end = self.end();
        if self.expected > end {
            self.lost.push((end..self.expected).into());
        }
        for l in self.lost.clone() {
            let (lo, hi) = self.gap(l);
            match self.holder(lo..=hi) {
                Some(i) => self.damage[i].lost.push(l),
                None => self.damage.push(Damage {
                    part: PartName::Trials,
                    offset: lo,
                    len: hi.min(self.s.len).saturating_sub(lo),
                    lost: vec![l],
                    message: format!(
                        "trials {l} are missing, although no part of the file is damaged there"
                    ),
                    corrected: false,
                }),
            }
        }
    }

    /// The bytes between the used chunks around lost trials `l`.
    fn gap(&self, l: TrialRange) -> (u64, u64) {
        let lo = self
            .chunks
            .iter()
            .find(|u| u.trials.end == l.from)
            .map_or(0, |u| u.bytes.end);
        let hi = self
            .chunks
            .iter()
            .find(|u| u.trials.start == l.to)
            .map_or(u64::MAX, |u| u.bytes.start);
        (lo, hi)
    }

    /// The damage that starts within `bytes` and can hold trials: the
    /// first that is no attachment, metadata or message index, else the
    /// first; never a corrected one.
    fn holder(&self, bytes: std::ops::RangeInclusive<u64>) -> Option<usize> {
        let within = |d: &Damage| !d.corrected && bytes.contains(&d.offset);
        self.damage
            .iter()
            .position(|d| {
                within(d)
                    && !matches!(
                        d.part,
                        PartName::Attachment(_)
                            | PartName::Metadata(_)
                            | PartName::MessageIndex { .. }
                    )
            })
            .or_else(|| self.damage.iter().position(within))
    }

    fn finish(self) -> Assembled {
        Assembled {
            header: self.header,
            trials: self.count,
            expected: self.expected,
            lost: self.lost,
            intact: self.intact,
            damage: self.damage,
            chunks: self.chunks,
            channel: self.channel,
            corrected: self.s.corrected,
            checkpoints: self.checkpoints,
            checkpoint_spans: self.checkpoint_spans,
        }
    }
}

/// The metadata `meta` (region `meta_region`) with the config of the
/// `config.toml` attachment (CRC) when the two differ, and then the
/// metadata's damage.
fn reconcile_config(
    s: &Scan,
    bytes: Option<&[u8]>,
    meta_region: usize,
    meta: &Metadata,
) -> (BTreeMap<String, String>, Vec<Damage>) {
    let mut damage = Vec::new();
    let mut meta = meta.metadata.clone();
    let config_attachment = s
        .attachments
        .iter()
        .find(|a| a.header.name == schema::CONFIG_ATTACHMENT)
        .and_then(|a| {
            String::from_utf8(s.attachment_data(a, bytes.unwrap_or_default()).into()).ok()
        });
    if let Some(text) = config_attachment
        && meta.get("config") != Some(&text)
    {
        let r = &s.regions[meta_region];
        damage.push(Damage {
            part: PartName::Metadata(schema::METADATA_NAME.into()),
            offset: r.offset,
            len: r.len,
            lost: vec![],
            message: "its config differs from the config.toml attachment, whose CRC checks: \
                      the attachment's config is used"
                .into(),
            corrected: false,
        });
        meta.insert("config".into(), text);
    }
    (meta, damage)
}

/// What an error about the header adds when the file is damaged.
fn damaged_hint(s: &Scan) -> &'static str {
    if matches!(s.data_crc, DataCrc::Mismatch { .. }) || s.corrected.is_some() {
        " (the file is damaged: `cgrail doctor` shows where)"
    } else {
        ""
    }
}

/// The `/trial` schema must be the one this build writes for the file's
/// format version: else another build (of the same format version) wrote
/// it with another record type.
fn check_schema(path: &Path, header: &RecordingHeader, encoding: &str, data: &[u8]) -> Result<()> {
    if encoding == schema::TRIAL_SCHEMA_ENCODING && data == schema::schema_of(header).1.as_slice() {
        return Ok(());
    }
    Err(Error::OtherVersion {
        path: path.to_path_buf(),
        format: header.format_version,
        written_by: header.cgrail_version.clone(),
        oldest: schema::OLDEST_READABLE,
        newest: schema::NEWEST_READABLE,
    })
}

/// The refusal of [`read_with_trials`] (and [`Index::require_trials`]).
pub(super) fn no_trial(path: &Path, warning: Option<String>) -> Error {
    Error::NoTrials {
        path: path.to_path_buf(),
        why: warning.unwrap_or_else(|| format!("{}: holds no trial", path.display())),
    }
}

pub(super) fn not_empty(path: &Path, bytes: &[u8]) -> Result<()> {
    if bytes.is_empty() {
        return Err(not_recording(
            path,
            "the file is empty, not a cgrail recording (was `cgrail record` killed at once?)"
                .into(),
        ));
    }
    Ok(())
}
