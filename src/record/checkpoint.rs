//! Checkpoints stored in a recording: the experiment's whole state after
//! some trials (postcard, zstd), and how a reader decompresses one without
//! trusting its size ([`Recording::checkpoint_state`], capped by
//! [`super::caps::max_state_bytes`]).

use std::path::Path;

use super::damage::Damage;
use super::reader::Recording;
use super::schema;
use crate::error::{Error, Result};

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

    /// The postcard state, ready for [`crate::experiment::Experiment::restore`],
    /// of a checkpoint cgrail just wrote. One read from a file goes through
    /// [`Recording::checkpoint_state`], which caps its size.
    pub fn state(&self, path: &Path) -> Result<Vec<u8>> {
        self.state_within(path, 1 << 30)
    }

    /// The postcard state, when it decompresses to at most `limit` bytes
    /// (decompression stops there: no more memory is taken).
    pub fn state_within(&self, path: &Path, limit: u64) -> Result<Vec<u8>> {
        use std::io::Read;
        let fail = |why: String| Error::Format {
            path: path.to_path_buf(),
            message: format!(
                "checkpoint after {} trials does not decompress: {why}",
                self.trials
            ),
        };
        let mut out = Vec::new();
        zstd::stream::read::Decoder::new(self.compressed.as_slice())
            .map_err(|e| fail(e.to_string()))?
            .take(limit.saturating_add(1))
            .read_to_end(&mut out)
            .map_err(|e| fail(e.to_string()))?;
        if out.len() as u64 > limit {
            return Err(fail(format!(
                "it holds more than {limit} bytes, more than the state of the agent the \
                 recording describes at that trial can take (see `record::caps`): damaged"
            )));
        }
        Ok(out)
    }
}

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
            part: super::damage::PartName::Attachment(c.name()),
            offset: span.start,
            len: span.end - span.start,
            lost: vec![],
            message,
            corrected: false,
        }
    }
}
