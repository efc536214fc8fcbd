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
//! [`read_index`] applies the same rules (one function, `assemble`, reads
//! both, and one, `chunk_trials`, turns a chunk's messages into trials) to a
//! scan that keeps no chunk's messages, and gives an [`Index`] of the file
//! instead of its trials, for readers that stream them ([`super::index`]).
//!
//! Readers that compute metrics over a recording with gaps (summarize,
//! diff, export) use the intact trials only: [`crate::metrics`] takes the
//! records in trial order and the trial indices as they are, so a curve has
//! no points inside a gap and each window holds the intact attempts.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use mcap::records::Record;

pub use super::checkpoint::Checkpoint;
pub use super::damage::{Damage, PartName, TrialRange, ranges_text};
use super::damage::{is_cut, warning};
use super::index::chunk_trials;
pub use super::index::{Index, UsedChunk, read_index};
use super::scan::{self, DataCrc, Keep, Scan, Status};
use super::schema::{self, RecordingHeader};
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

/// The refusal of [`read_with_trials`] (and [`Index::require_trials`]).
pub(super) fn no_trial(path: &Path, warning: Option<String>) -> Error {
    let why = warning.unwrap_or_else(|| format!("{}: holds no trial", path.display()));
    Error::Format {
        path: path.to_path_buf(),
        message: format!(
            "no intact trial to work on ({why}); `cgrail doctor {}` shows why",
            path.display()
        ),
    }
}

/// Read a recording from `bytes`; `path` names it in messages.
pub fn read_bytes(path: &Path, bytes: &[u8]) -> Result<Recording> {
    not_empty(path, bytes)?;
    let s = scan::scan(bytes);
    read_scanned(path, &s)
}

pub(super) fn not_empty(path: &Path, bytes: &[u8]) -> Result<()> {
    if bytes.is_empty() {
        return Err(Error::Format {
            path: path.to_path_buf(),
            message:
                "the file is empty, not a cgrail recording (was `cgrail record` killed at once?)"
                    .into(),
        });
    }
    Ok(())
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
    let (index, checkpoints, checkpoint_spans) =
        assemble(path, s, None, &mut |got| records.extend(got))?;
    Ok(Recording {
        path: index.path,
        header: index.header,
        records,
        checkpoints,
        expected: index.expected,
        lost: index.lost,
        damage: index.damage,
        checkpoint_spans,
    })
}

/// An [`Index`], the intact checkpoints and where they lie.
pub(super) type Assembled = (Index, Vec<Checkpoint>, Vec<(u64, Range<u64>)>);

/// The reading rules, for [`read_scanned`] and [`read_index`]: what a
/// scan of a file holds, checked. Each accepted chunk's trials, read by
/// [`chunk_trials`], go to `keep`, in trial order. A chunk's records are
/// the scan's ([`scan::FoundChunk::records`]) or, given the file's `bytes`,
/// opened again from them one chunk at a time ([`scan::open_chunk`]);
/// the checkpoints hold their data only when the scan keeps everything.
pub(super) fn assemble(
    path: &Path,
    s: &Scan,
    bytes: Option<&[u8]>,
    keep: &mut dyn FnMut(Vec<TrialRecord>),
) -> Result<Assembled> {
    let fail = |message: String| Error::Format {
        path: path.to_path_buf(),
        message,
    };
    if let Some(why) = &s.refused {
        return Err(fail(format!(
            "{why}; nothing in it is read (if it should be a recording, record the run again)"
        )));
    }
    let damaged_hint = if matches!(s.data_crc, DataCrc::Mismatch { .. }) || s.corrected.is_some() {
        " (the file is damaged: `cgrail doctor` shows where)"
    } else {
        ""
    };
    if let Some(h) = &s.header
        && h.profile == schema::EXPORT_PROFILE
    {
        return Err(fail(
            "a viewing copy written by `cgrail export`, not a recording: \
             use the recording it was exported from"
                .into(),
        ));
    }
    let meta = s
        .metadata
        .iter()
        .find(|(_, m)| m.name == schema::METADATA_NAME);
    let Some((meta_region, meta)) = meta else {
        let why = s
            .regions
            .iter()
            .find_map(|r| match &r.status {
                Status::Damaged(m) => Some(format!("{m} at byte {}", r.offset)),
                _ => None,
            })
            .unwrap_or_else(|| "it has no cgrail metadata record".into());
        let magic = s.regions.first().is_some_and(|r| r.status.usable());
        return Err(fail(match &s.header {
            Some(h) if h.profile == schema::PROFILE => format!(
                "a cgrail recording cut or damaged before its metadata was read ({why}): \
                 without its config and seed nothing in it can be used; record it again \
                 (`cgrail doctor` shows what is left)"
            ),
            Some(h) => format!(
                "an MCAP file with profile '{}' (library '{}'), not a cgrail recording",
                h.profile, h.library
            ),
            None if !magic => {
                "not an MCAP file (it does not start with the MCAP magic), so not a cgrail recording"
                    .into()
            }
            None => format!("not a cgrail recording ({why})"),
        }));
    };
    let mut damage: Vec<Damage> = Vec::new();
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
        let r = &s.regions[*meta_region];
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
    let provenance = s
        .metadata
        .iter()
        .find(|(_, m)| m.name == schema::PROVENANCE_NAME)
        .map(|(_, m)| &m.metadata);
    let mut header = RecordingHeader::from_metadata(&meta, provenance)
        .map_err(|m| fail(format!("{m}{damaged_hint}")))?;
    let open = header.is_open();
    let (schema_name, _) = schema::schema_of(&header);
    // An outside agent's recording says nothing of its length in advance.
    let requested = if open { u64::MAX } else { header.spec.trials };

    // The /trial schema and channel: from the intact chunks, else the summary.
    let mut schema_id = None;
    let mut channel = None;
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
    for (sch, ch) in chunk_records.chain(summary_records) {
        if let Some((h, data)) = sch
            && h.name == schema_name
            && schema_id.is_none()
        {
            check_schema(&header, &h.encoding, data).map_err(fail)?;
            schema_id = Some(h.id);
        }
        if let Some(c) = ch
            && c.topic == schema::TRIAL_TOPIC
            && channel.is_none()
        {
            if c.message_encoding != schema::TRIAL_MESSAGE_ENCODING {
                return Err(fail(format!(
                    "its /trial channel is encoded as '{}', expected '{}'",
                    c.message_encoding,
                    schema::TRIAL_MESSAGE_ENCODING
                )));
            }
            channel = Some((c.id, c.schema_id));
        }
    }
    let data_damaged = s
        .regions
        .iter()
        .any(|r| !r.status.usable() && s.data_end.is_none_or(|de| r.offset < de));
    let channel = match (channel, schema_id) {
        (Some((_, sid)), Some(known)) if sid != known => {
            return Err(fail(format!(
                "its /trial channel refers to schema {sid}, not the trial schema {known}"
            )));
        }
        (Some((id, _)), _) => Some(id),
        // The chunk holding the channel record is lost and the summary too:
        // cgrail's writer always gives /trial channel id 1; every message
        // must still decode as a trial record with its own index.
        (None, _) if data_damaged && header.cgrail_version == env!("CARGO_PKG_VERSION") => Some(1),
        (None, _) => None,
    };

    // Trials, chunk by chunk.
    let mut chunks: Vec<UsedChunk> = Vec::new();
    let mut rejected: BTreeMap<usize, String> = BTreeMap::new();
    // The trials read so far: how many, their ranges, the gaps between them.
    let mut count = 0u64;
    let mut intact: Vec<TrialRange> = Vec::new();
    let mut lost: Vec<TrialRange> = Vec::new();
    for c in &s.chunks {
        let range = s.regions[c.region].range();
        let opened = bytes.map(|b| scan::open_chunk(b, range.clone(), s.corrected, s.kind));
        let next = chunks.last().map_or(0, |u| u.trials.end);
        let got = match &opened {
            None => chunk_trials(&c.records, channel, next, requested, open),
            Some(Ok(records)) => chunk_trials(records, channel, next, requested, open),
            Some(Err(why)) => Err(why.clone()),
        };
        drop(opened);
        let got = match got {
            Ok(got) => got,
            Err(m) => {
                rejected.insert(c.region, m);
                continue;
            }
        };
        let (Some(a), Some(b)) = (got.first(), got.last()) else {
            continue;
        };
        chunks.push(UsedChunk {
            bytes: range,
            trials: a.trial..b.trial + 1,
            count: got.len() as u64,
        });
        for r in &got {
            let at = intact.last().map_or(0, |l| l.to);
            match intact.last_mut() {
                Some(last) if last.to == r.trial => last.to += 1,
                _ => {
                    if r.trial > at {
                        lost.push((at..r.trial).into());
                    }
                    intact.push((r.trial..r.trial + 1).into());
                }
            }
        }
        count += got.len() as u64;
        keep(got);
    }
    if channel.is_none() && header.spec.trials > 0 && !data_damaged && s.data_end.is_some() {
        return Err(fail(
            "it has no /trial channel, so not a cgrail recording".into(),
        ));
    }

    // Checkpoints.
    let mut checkpoints: Vec<Checkpoint> = Vec::new();
    let mut checkpoint_spans: Vec<(u64, Range<u64>)> = Vec::new();
    for a in &s.attachments {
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
        let after = checkpoints.last().map_or(0, |c| c.trials);
        if *name != cp.name() || (cp.trials < after && !checkpoints.is_empty()) {
            rejected.insert(
                a.region,
                format!(
                    "checkpoint '{name}' is out of place (log time {})",
                    cp.trials
                ),
            );
            continue;
        }
        checkpoint_spans.push((cp.trials, s.regions[a.region].range()));
        checkpoints.push(cp);
    }

    // How many trials the file should hold.
    let end = chunks.last().map_or(0, |u| u.trials.end);
    let stop = checkpoints
        .iter()
        .rev()
        .find(|c| !c.periodic)
        .map(|c| c.trials);
    let counted = s
        .summary
        .as_ref()
        .and_then(|x| x.statistics.as_ref())
        .map(|st| {
            channel
                .and_then(|id| st.channel_message_counts.get(&id).copied())
                .unwrap_or(st.message_count)
        });
    let expected = match counted {
        Some(n) => n,
        None if s.data_end.is_some() && !data_damaged && rejected.is_empty() => end,
        // An outside agent's cut recording: nothing says how many trials
        // came after the last intact one.
        None if open => end,
        None => stop.filter(|&k| k >= end).unwrap_or(header.spec.trials),
    }
    .max(end);
    if open {
        // Its trial count is what it holds (see `schema::OPEN_FORMAT_VERSION`).
        header.spec.trials = expected;
    }
    if expected > header.spec.trials {
        return Err(fail(format!(
            "it holds {expected} trials but says it records {}: damaged{damaged_hint}",
            header.spec.trials
        )));
    }
    checkpoints.retain(|c| c.trials <= expected);
    checkpoint_spans.retain(|(t, _)| *t <= expected);

    // Every damaged part, in file order.
    for (i, r) in s.regions.iter().enumerate() {
        let message = match (&r.status, rejected.get(&i)) {
            (_, Some(m)) => m.clone(),
            (Status::Damaged(m) | Status::Inconsistent(m), None) => m.clone(),
            _ => continue,
        };
        damage.push(Damage {
            part: PartName::of(s, r),
            offset: r.offset,
            len: r.len,
            lost: vec![],
            message,
            corrected: false,
        });
    }
    if let Some(f) = s.corrected {
        let part = PartName::at(s, f.offset);
        damage.push(Damage {
            part,
            offset: f.offset,
            len: 1,
            lost: vec![],
            message: format!(
                "bit {} of byte {} was flipped; located with the data-section CRC and undone \
                 while reading",
                f.bit, f.offset
            ),
            corrected: true,
        });
    }
    if let (DataCrc::Mismatch { stored, computed }, Some(de)) = (&s.data_crc, s.data_end)
        && !s
            .regions
            .iter()
            .any(|r| r.offset < de && !matches!(r.status, Status::Intact | Status::Unchecked))
    {
        let single = (0..4).any(|i| (stored ^ computed) & !(0xffu32 << (8 * i)) == 0);
        if single {
            damage.push(Damage {
                part: PartName::DataEnd,
                offset: de,
                len: 13,
                lost: vec![],
                message: format!(
                    "the data-section CRC it stores ({stored:08x}) is one byte off the CRC of \
                     the data section ({computed:08x}): the stored CRC itself is damaged; every \
                     chunk and attachment is intact"
                ),
                corrected: false,
            });
        } else {
            let message = format!(
                "the data-section CRC does not match (stored {stored:08x}, computed \
                 {computed:08x}): bytes that no other CRC covers (the header, the metadata, \
                 a chunk's header or the stored CRC) are damaged; every chunk and attachment \
                 is intact"
            );
            damage.push(Damage {
                part: PartName::DataSection,
                offset: 0,
                len: de,
                lost: vec![],
                message,
                corrected: false,
            });
        }
    }
    if s.data_end.is_some()
        && s.summary.is_none()
        && !damage.iter().any(|d| d.part == PartName::Summary)
    {
        damage.push(Damage {
            part: PartName::Summary,
            offset: s.data_end.unwrap_or(0) + 13,
            len: s.len - (s.data_end.unwrap_or(0) + 13).min(s.len),
            lost: vec![],
            message: s
                .summary_problem
                .clone()
                .unwrap_or_else(|| "the summary and footer are missing".into()),
            corrected: false,
        });
    }
    if s.data_end.is_none() {
        damage.push(Damage {
            part: PartName::EndOfFile,
            offset: s.len,
            len: 0,
            lost: vec![],
            message: format!(
                "the file ends at byte {}, before its data end record: it was cut",
                s.len
            ),
            corrected: false,
        });
    }
    damage.sort_by_key(|d| (d.offset, d.len));

    // Which trials are lost, and with which part.
    if expected > end {
        lost.push((end..expected).into());
    }
    for l in &lost {
        let lo = chunks
            .iter()
            .find(|u| u.trials.end == l.from)
            .map_or(0, |u| u.bytes.end);
        let hi = chunks
            .iter()
            .find(|u| u.trials.start == l.to)
            .map_or(u64::MAX, |u| u.bytes.start);
        let holder = damage
            .iter()
            .position(|d| {
                !d.corrected
                    && (lo..=hi).contains(&d.offset)
                    && !matches!(
                        d.part,
                        PartName::Attachment(_)
                            | PartName::Metadata(_)
                            | PartName::MessageIndex { .. }
                    )
            })
            .or_else(|| {
                damage
                    .iter()
                    .position(|d| !d.corrected && (lo..=hi).contains(&d.offset))
            });
        match holder {
            Some(i) => damage[i].lost.push(*l),
            None => damage.push(Damage {
                part: PartName::Trials,
                offset: lo,
                len: hi.min(s.len).saturating_sub(lo),
                lost: vec![*l],
                message: format!(
                    "trials {l} are missing, although no part of the file is damaged there"
                ),
                corrected: false,
            }),
        }
    }
    let index = Index {
        path: path.to_path_buf(),
        header,
        trials: count,
        expected,
        lost,
        intact,
        damage,
        chunks,
        channel,
        corrected: s.corrected,
    };
    Ok((index, checkpoints, checkpoint_spans))
}

fn check_schema(header: &RecordingHeader, encoding: &str, data: &[u8]) -> Result<(), String> {
    if encoding == schema::TRIAL_SCHEMA_ENCODING && data == schema::schema_of(header).1.as_slice() {
        return Ok(());
    }
    Err(format!(
        "its trial records have a different layout than this cgrail ({}) reads: it was \
         written by cgrail {} with another record type; read it with that build, \
         or record it again",
        env!("CARGO_PKG_VERSION"),
        header.cgrail_version
    ))
}
