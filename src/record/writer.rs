//! The MCAP writer of a recording: header, metadata, config attachment,
//! `/trial` messages flushed on a deterministic budget, checkpoints.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};

use super::checkpoint::Checkpoint;
use super::schema::{self, RecordingHeader};
pub use super::schema::{FLUSH_STEPS, FLUSH_TRIALS};
use crate::error::{Error, Result};
use crate::experiment::{Sink, TrialRecord};

/// zstd level of checkpoint attachments (MCAP does not compress attachments).
pub const CHECKPOINT_ZSTD_LEVEL: i32 = 3;

/// Compress an experiment state as checkpoints store it (zstd, level
/// [`CHECKPOINT_ZSTD_LEVEL`]): the same state always gives the same bytes.
pub fn compress_checkpoint(state: &[u8]) -> std::io::Result<Vec<u8>> {
    zstd::bulk::compress(state, CHECKPOINT_ZSTD_LEVEL)
}

/// Writes one recording to `W`.
pub struct RecordingWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    open: bool,
    path: PathBuf,
    channel: u16,
    next_trial: u64,
    steps: u64,
    pending_trials: u64,
    pending_steps: u64,
    pending_bytes: u64,
}

/// The options every cgrail recording of this version's format is written
/// with (see [`crate::record`]), and the viewing copies of `cgrail export`
/// too (with their own profile).
pub fn write_options() -> mcap::WriteOptions {
    write_options_of(schema::FORMAT_VERSION, &schema::library())
}

/// The options of a recording of `format_version` whose header's library
/// is `library`: `repair` and `record --resume` rebuild a file in the
/// format it was written in, byte for byte.
pub fn write_options_of(format_version: u32, library: &str) -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .profile(schema::PROFILE)
        .library(library)
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(0)
        .compression_threads(0)
        .chunk_size(None)
        .emit_message_indexes(schema::has_message_indexes(format_version))
}

fn mcap_err(path: &Path, e: mcap::McapError) -> Error {
    match e {
        mcap::McapError::Io(e) => Error::io(path, e),
        other => Error::Format {
            path: path.to_path_buf(),
            message: format!("cannot write the recording: {other}"),
        },
    }
}

impl<W: Write + Seek> RecordingWriter<W> {
    /// Start a recording described by `header` on `w`; `path` names it in errors.
    pub fn new(w: W, path: &Path, header: &RecordingHeader) -> Result<Self> {
        let err = |e| mcap_err(path, e);
        let library = schema::library_of(&header.cgrail_version);
        let mut mcap = write_options_of(header.format_version, &library)
            .create(w)
            .map_err(err)?;
        mcap.write_metadata(&Metadata {
            name: schema::METADATA_NAME.into(),
            metadata: header.metadata(),
        })
        .map_err(err)?;
        mcap.write_metadata(&Metadata {
            name: schema::PROVENANCE_NAME.into(),
            metadata: header.provenance.clone(),
        })
        .map_err(err)?;
        mcap.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: schema::CONFIG_ATTACHMENT.into(),
            media_type: "application/toml".into(),
            data: header.config_text().into_bytes().into(),
        })
        .map_err(err)?;
        let (schema_name, schema_data) = schema::schema_of(header);
        let schema_id = mcap
            .add_schema(schema_name, schema::TRIAL_SCHEMA_ENCODING, &schema_data)
            .map_err(err)?;
        let mut meta = std::collections::BTreeMap::new();
        meta.insert(
            "format_version".to_string(),
            header.format_version.to_string(),
        );
        let channel = mcap
            .add_channel(
                schema_id,
                schema::TRIAL_TOPIC,
                schema::TRIAL_MESSAGE_ENCODING,
                &meta,
            )
            .map_err(err)?;
        Ok(RecordingWriter {
            mcap,
            open: header.is_open(),
            path: path.to_path_buf(),
            channel,
            next_trial: 0,
            steps: 0,
            pending_trials: 0,
            pending_steps: 0,
            pending_bytes: 0,
        })
    }

    /// Trials written so far.
    pub fn trials_written(&self) -> u64 {
        self.next_trial
    }

    /// Learning steps of the trials written so far.
    pub fn steps_written(&self) -> u64 {
        self.steps
    }

    /// Append one trial's record (trial indices must run 0, 1, 2, ...).
    pub fn write_trial(&mut self, record: &TrialRecord) -> Result<()> {
        if self.open {
            return Err(Error::Invalid(format!(
                "{}: an outside agent's recording holds OpenTrial records, not TrialRecords",
                self.path.display()
            )));
        }
        self.write_message(record.trial, record.steps, &schema::encode_trial(record))
    }

    /// Append one trial of an outside agent's recording (trial indices must
    /// run 0, 1, 2, ...).
    pub fn write_open_trial(&mut self, record: &super::open_trial::OpenTrial) -> Result<()> {
        if !self.open {
            return Err(Error::Invalid(format!(
                "{}: a recording of cgrail's own system holds TrialRecords, not OpenTrials",
                self.path.display()
            )));
        }
        self.write_message(
            record.trial,
            record.steps,
            &schema::encode_open_trial(record),
        )
    }

    fn write_message(&mut self, trial: u64, steps: u32, data: &[u8]) -> Result<()> {
        if trial != self.next_trial {
            return Err(Error::Invalid(format!(
                "{}: trial {trial} written where trial {} was due",
                self.path.display(),
                self.next_trial
            )));
        }
        let header = MessageHeader {
            channel_id: self.channel,
            sequence: trial as u32,
            log_time: trial,
            publish_time: trial,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|e| mcap_err(&self.path, e))?;
        self.next_trial += 1;
        self.steps += u64::from(steps);
        self.pending_trials += 1;
        self.pending_steps += u64::from(steps);
        self.pending_bytes += data.len() as u64;
        let full = self.open && self.pending_bytes >= super::caps::OPEN_FLUSH_BYTES;
        if self.pending_trials >= FLUSH_TRIALS || self.pending_steps >= FLUSH_STEPS || full {
            self.flush()?;
        }
        Ok(())
    }

    /// Close the current chunk and flush it to the operating system.
    pub fn flush(&mut self) -> Result<()> {
        self.pending_trials = 0;
        self.pending_steps = 0;
        self.pending_bytes = 0;
        self.mcap.flush().map_err(|e| mcap_err(&self.path, e))
    }

    /// Compress an experiment state (postcard bytes of
    /// [`crate::experiment::Experiment::checkpoint`]) as checkpoints store it.
    pub fn compress_checkpoint(&self, state: &[u8]) -> Result<Vec<u8>> {
        compress_checkpoint(state).map_err(|e| Error::io(&self.path, e))
    }

    /// Attach a compressed checkpoint taken after `trials` trials: periodic,
    /// or the one an interrupted run writes where it stopped.
    pub fn write_checkpoint(&mut self, cp: &Checkpoint) -> Result<()> {
        let trials = cp.trials;
        if trials != self.next_trial {
            return Err(Error::Invalid(format!(
                "{}: checkpoint after {trials} trials written after {} trials",
                self.path.display(),
                self.next_trial
            )));
        }
        self.pending_trials = 0;
        self.pending_steps = 0;
        self.pending_bytes = 0;
        self.mcap
            .attach(&mcap::Attachment {
                log_time: trials,
                create_time: 0,
                name: cp.name(),
                media_type: schema::CHECKPOINT_MEDIA_TYPE.into(),
                data: cp.compressed.as_slice().into(),
            })
            .map_err(|e| mcap_err(&self.path, e))?;
        self.mcap.flush().map_err(|e| mcap_err(&self.path, e))
    }

    /// Write the summary and footer; returns the underlying writer.
    pub fn finish(mut self) -> Result<W> {
        self.mcap.finish().map_err(|e| mcap_err(&self.path, e))?;
        Ok(self.mcap.into_inner())
    }
}

impl<W: Write + Seek> Sink for RecordingWriter<W> {
    fn trial(&mut self, record: &TrialRecord) -> Result<()> {
        self.write_trial(record)
    }
}

/// Write a complete recording of `records` and `checkpoints` to `path` in
/// one go. Used to build recordings from decoded parts, e.g. an edited copy.
pub fn write_recording(
    path: &Path,
    header: &RecordingHeader,
    records: &[TrialRecord],
    checkpoints: &[Checkpoint],
) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    let mut w = RecordingWriter::new(std::io::BufWriter::new(file), path, header)?;
    let mut cps = checkpoints.iter().peekable();
    for r in records {
        while let Some(c) = cps.next_if(|c| c.trials == w.trials_written()) {
            w.write_checkpoint(c)?;
        }
        w.write_trial(r)?;
    }
    while let Some(c) = cps.next_if(|c| c.trials == w.trials_written()) {
        w.write_checkpoint(c)?;
    }
    let buf = w.finish()?;
    buf.into_inner()
        .map_err(|e| Error::io(path, e.into_error()))?
        .sync_all()
        .map_err(|e| Error::io(path, e))
}
