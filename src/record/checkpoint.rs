//! Checkpoints stored in a recording: the experiment's whole state after
//! some trials (postcard, zstd), and how a reader decompresses one without
//! trusting its size ([`Checkpoint::state_within`]; a reader's cap is
//! [`super::Recording::checkpoint_state`], from
//! [`super::caps::max_state_bytes`]).

use std::path::Path;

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
    /// [`crate::record::Recording::checkpoint_state`], which caps its size.
    pub fn state(&self, path: &Path) -> Result<Vec<u8>> {
        self.state_within(path, 1 << 30)
    }

    /// The postcard state, when it decompresses to at most `limit` bytes
    /// (decompression stops there: no more memory is taken).
    pub fn state_within(&self, path: &Path, limit: u64) -> Result<Vec<u8>> {
        use std::io::Read;
        let fail = |why: String| Error::Damaged {
            path: path.to_path_buf(),
            message: format!(
                "checkpoint after {} trials does not decompress: {why}",
                self.trials
            ),
            partial: false,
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
