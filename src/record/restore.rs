//! Restoring a checkpoint of a recording, checked ([`restore_checkpoint`]):
//! what `doctor` calls a usable checkpoint and where `replay --from` and
//! `eval --at` start. Above the reader, which holds the checkpoints.

use super::checkpoint::Checkpoint;
use super::reader::Recording;
use crate::error::Error;
use crate::experiment::Experiment;

/// How the message of a checkpoint found damaged by re-execution (its CRC
/// matched) starts.
pub const CHECKPOINT_FOUND: &str = "its CRC matches but";

/// An error's message without the file name (the caller names the file).
pub(crate) fn plain(e: Error) -> String {
    e.detail()
}

/// Restore checkpoint `c` of `rec`: the experiment, or why it is not
/// usable although its CRC matched: it does not decompress or decode, it
/// restores another trial, or its state digest is not the one the intact
/// record of its last trial holds.
pub fn restore_checkpoint(rec: &Recording, c: &Checkpoint) -> Result<Experiment, String> {
    let exp = rec
        .checkpoint_state(c)
        .and_then(|st| Experiment::restore(&rec.header.spec, &st))
        .map_err(|e| format!("{CHECKPOINT_FOUND} it does not restore: {}", plain(e)))?;
    if exp.next_trial_index() != c.trials {
        return Err(format!(
            "{CHECKPOINT_FOUND} it restores trial {}",
            exp.next_trial_index()
        ));
    }
    if let Some(r) = c.trials.checked_sub(1).and_then(|t| rec.record(t))
        && r.state_digest != exp.state_digest()
    {
        return Err(format!(
            "{CHECKPOINT_FOUND} its state digest {:016x} is not the one trial {} recorded \
             ({:016x}): the checkpoint was altered",
            exp.state_digest(),
            r.trial,
            r.state_digest
        ));
    }
    Ok(exp)
}
