//! Reading a recording back: header, decoded trial records, checkpoints,
//! and an honest account of a cut or damaged file.
//!
//! # Design
//!
//! The whole file is read into memory (a 50,000-trial recording is a few
//! MB) and walked once, front to back, with the MCAP crate's sans-io linear
//! reader: chunk CRCs are checked before any message of a chunk is used, the
//! data section CRC at its end, and no record may claim more than the file
//! holds, so damaged bytes end the readable prefix instead of being decoded.
//! Anything wrong before the recording's metadata is an error; anything
//! after it ends the intact prefix, which is returned with a [`Damage`] note.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::schema::{self, RecordingHeader};
use crate::error::{Error, Result};
use crate::experiment::TrialRecord;

/// Where a cut or damaged file stops being readable.
#[derive(Debug, Clone, PartialEq)]
pub struct Damage {
    /// Number of intact trials before the damage (trials `0..intact`).
    pub intact: u64,
    /// What the reader found.
    pub message: String,
}

/// A periodic (or end-of-interrupted-run) checkpoint stored in a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Trials completed when the state was taken (the next trial's index).
    pub trials: u64,
    /// The zstd-compressed postcard state, as stored.
    pub compressed: Vec<u8>,
    /// Periodic (`checkpoint-N`), or written where an interrupted run
    /// stopped (`stop-checkpoint-N`).
    pub periodic: bool,
}

impl Checkpoint {
    /// The attachment name: `checkpoint-00005000` or `stop-checkpoint-00001234`.
    pub fn name(&self) -> String {
        let prefix = if self.periodic {
            schema::CHECKPOINT_PREFIX
        } else {
            schema::STOP_CHECKPOINT_PREFIX
        };
        format!("{prefix}{:08}", self.trials)
    }

    /// The postcard state, ready for [`crate::experiment::Experiment::restore`].
    pub fn state(&self, path: &Path) -> Result<Vec<u8>> {
        // A checkpoint never decompresses to more than 1 GiB; a bigger claim is damage.
        zstd::bulk::decompress(&self.compressed, 1 << 30).map_err(|e| Error::Format {
            path: path.to_path_buf(),
            message: format!(
                "checkpoint after {} trials does not decompress: {e}",
                self.trials
            ),
        })
    }
}

/// A recording read from disk.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The file it was read from.
    pub path: PathBuf,
    /// What the recording says about itself.
    pub header: RecordingHeader,
    /// Trials `0..records.len()`, in order.
    pub records: Vec<TrialRecord>,
    /// Checkpoints, by increasing trial count.
    pub checkpoints: Vec<Checkpoint>,
    /// Set when the file is cut or damaged after some trials.
    pub damage: Option<Damage>,
    /// Set when every trial is intact but the summary section after them
    /// is cut or damaged (MCAP tools may then refuse the file).
    pub summary_damage: Option<String>,
}

impl Recording {
    /// Number of intact trial records.
    pub fn trials(&self) -> u64 {
        self.records.len() as u64
    }

    /// True when the file is undamaged and holds every requested trial.
    pub fn is_complete(&self) -> bool {
        self.damage.is_none()
            && self.summary_damage.is_none()
            && self.trials() == self.header.spec.trials
    }

    /// A one-line warning when the recording is cut, damaged or unfinished.
    pub fn warning(&self) -> Option<String> {
        let p = self.path.display();
        let n = self.trials();
        if let Some(d) = &self.damage {
            let last = match n {
                0 => "before trial 0".to_string(),
                n => format!("after trial {}", n - 1),
            };
            return Some(format!(
                "{p}: truncated or damaged {last} ({}); using its {n} intact trials \
                 (`cgrail record --resume {p}` completes a cut recording)",
                d.message
            ));
        }
        if let Some(m) = &self.summary_damage {
            return Some(format!(
                "{p}: truncated or damaged after its {n} trials, in the summary section ({m}); \
                 every trial is intact (`cgrail record --resume {p}` rewrites it)"
            ));
        }
        if n < self.header.spec.trials {
            return Some(format!(
                "{p}: holds {n} of {} trials (the recording was interrupted); \
                 `cgrail record --resume {p}` completes it",
                self.header.spec.trials
            ));
        }
        None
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

/// Read a recording from `bytes`; `path` names it in messages.
pub fn read_bytes(path: &Path, bytes: &[u8]) -> Result<Recording> {
    let fail = |message: String| Error::Format {
        path: path.to_path_buf(),
        message,
    };
    if bytes.is_empty() {
        return Err(fail(
            "the file is empty, not a cgrail recording (was `cgrail record` killed at once?)"
                .into(),
        ));
    }
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(fail(
            "not an MCAP file (it does not start with the MCAP magic), so not a cgrail recording"
                .into(),
        ));
    }
    let mut state = ReadState::default();
    let limit = bytes.len().max(64 << 20);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(limit),
    );
    let mut rest = bytes;
    let mut stop: Option<String> = None;
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let outcome = match mcap::parse_record(opcode, data) {
                    Ok(record) => state.take(record),
                    Err(e) => Err(Problem::Damage(e.to_string())),
                };
                match outcome {
                    Ok(()) => {}
                    Err(Problem::Fatal(m)) => return Err(fail(m)),
                    Err(Problem::Damage(m)) => {
                        stop = Some(m);
                        break;
                    }
                }
            }
            Err(e) => {
                stop = Some(e.to_string());
                break;
            }
        }
    }
    if stop.is_none() && !state.data_end {
        stop = Some("the file ends before its data end record".into());
    }
    let Some(meta) = state.metadata else {
        let why = stop.unwrap_or_else(|| "it has no cgrail metadata record".into());
        let msg = if state.profile.is_some() {
            format!(
                "a cgrail recording cut or damaged before its metadata ({why}); record it again"
            )
        } else {
            format!("not a cgrail recording ({why})")
        };
        return Err(fail(msg));
    };
    let header = RecordingHeader::from_metadata(&meta, state.provenance.as_ref()).map_err(fail)?;
    // Damage after the data end record (in the summary) leaves every record intact.
    let (damage, summary_damage) = match stop {
        Some(m) if !state.data_end => (
            Some(Damage {
                intact: state.records.len() as u64,
                message: m,
            }),
            None,
        ),
        other => (None, other),
    };
    if damage.is_none() && state.channel.is_none() && header.spec.trials > 0 {
        return Err(fail(
            "it has no /trial channel, so not a cgrail recording".into(),
        ));
    }
    let n = state.records.len() as u64;
    if n > header.spec.trials {
        return Err(fail(format!(
            "it holds {n} trials but says it records {}: damaged",
            header.spec.trials
        )));
    }
    state.checkpoints.retain(|c| c.trials <= n);
    Ok(Recording {
        path: path.to_path_buf(),
        header,
        records: state.records,
        checkpoints: state.checkpoints,
        damage,
        summary_damage,
    })
}

enum Problem {
    /// The file is not a readable cgrail recording at all.
    Fatal(String),
    /// The intact prefix ends here.
    Damage(String),
}

#[derive(Default)]
struct ReadState {
    profile: Option<String>,
    metadata: Option<BTreeMap<String, String>>,
    provenance: Option<BTreeMap<String, String>>,
    schema: Option<u16>,
    channel: Option<u16>,
    records: Vec<TrialRecord>,
    checkpoints: Vec<Checkpoint>,
    data_end: bool,
}

impl ReadState {
    fn take(&mut self, record: Record<'_>) -> Result<(), Problem> {
        if self.data_end {
            // The summary repeats what the data section said; it was checked by CRC.
            return Ok(());
        }
        if self.profile.is_none() && !matches!(record, Record::Header(_)) {
            return Err(Problem::Fatal(
                "not a cgrail recording (its first record is not an MCAP header)".into(),
            ));
        }
        match record {
            Record::Header(h) => {
                if h.profile == schema::EXPORT_PROFILE {
                    return Err(Problem::Fatal(
                        "a viewing copy written by `cgrail export`, not a recording: \
                         use the recording it was exported from"
                            .into(),
                    ));
                }
                if h.profile != schema::PROFILE {
                    return Err(Problem::Fatal(format!(
                        "an MCAP file with profile '{}' (library '{}'), not a cgrail recording",
                        h.profile, h.library
                    )));
                }
                self.profile = Some(h.profile);
            }
            Record::Metadata(m) if m.name == schema::METADATA_NAME => {
                if self.metadata.is_some() {
                    return Err(Problem::Damage("a second cgrail metadata record".into()));
                }
                // Refuse other format versions before anything else is decoded.
                RecordingHeader::from_metadata(&m.metadata, None).map_err(Problem::Fatal)?;
                self.metadata = Some(m.metadata);
            }
            Record::Metadata(m) if m.name == schema::PROVENANCE_NAME => {
                self.provenance = Some(m.metadata);
            }
            Record::Schema { header, data } if header.name == schema::TRIAL_SCHEMA_NAME => {
                self.check_schema(&header.encoding, &data)?;
                self.schema = Some(header.id);
            }
            Record::Channel(c) if c.topic == schema::TRIAL_TOPIC => {
                if self.schema != Some(c.schema_id) || self.schema.is_none() {
                    return Err(Problem::Damage(
                        "the /trial channel refers to an unknown schema".into(),
                    ));
                }
                if c.message_encoding != schema::TRIAL_MESSAGE_ENCODING {
                    return Err(Problem::Fatal(format!(
                        "its /trial channel is encoded as '{}', expected '{}'",
                        c.message_encoding,
                        schema::TRIAL_MESSAGE_ENCODING
                    )));
                }
                self.channel = Some(c.id);
            }
            Record::Message { header, data } if Some(header.channel_id) == self.channel => {
                let expected = self.records.len() as u64;
                let rec = schema::decode_trial(&data).map_err(|e| {
                    Problem::Damage(format!("trial {expected} does not decode: {e}"))
                })?;
                if rec.trial != expected || header.log_time != expected {
                    return Err(Problem::Damage(format!(
                        "found trial {} where trial {expected} was due",
                        rec.trial
                    )));
                }
                self.records.push(rec);
            }
            Record::Attachment { header, data, .. }
                if header.name.starts_with(schema::CHECKPOINT_PREFIX)
                    || header.name.starts_with(schema::STOP_CHECKPOINT_PREFIX) =>
            {
                let cp = Checkpoint {
                    trials: header.log_time,
                    compressed: data.into_owned(),
                    periodic: header.name.starts_with(schema::CHECKPOINT_PREFIX),
                };
                if cp.trials != self.records.len() as u64 || header.name != cp.name() {
                    return Err(Problem::Damage(format!(
                        "checkpoint '{}' found after {} trials",
                        header.name,
                        self.records.len()
                    )));
                }
                self.checkpoints.push(cp);
            }
            Record::DataEnd(_) if self.metadata.is_some() => self.data_end = true,
            _ => {}
        }
        Ok(())
    }

    fn check_schema(&self, encoding: &str, data: &[u8]) -> Result<(), Problem> {
        if encoding == schema::TRIAL_SCHEMA_ENCODING && data == schema::trial_schema().as_slice() {
            return Ok(());
        }
        let version = self
            .metadata
            .as_ref()
            .and_then(|m| m.get("cgrail_version"))
            .map_or("an unknown version", |s| s.as_str());
        Err(Problem::Fatal(format!(
            "its trial records have a different layout than this cgrail ({}) reads: it was \
             written by cgrail {version} with another record type; read it with that build, \
             or record it again",
            env!("CARGO_PKG_VERSION")
        )))
    }
}
