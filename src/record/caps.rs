//! Caps on what a reader accepts, derived from what cgrail's writer can
//! write, so that a reader's time and memory stay proportional to the size
//! of the file it reads, whatever the file holds. Past a cap a part is
//! damaged, or the whole file is refused.
//!
//! # Derivation
//!
//! - **A trial record** ([`max_trial_record_bytes`]) is postcard-encoded,
//!   and its size grows with the number of goals, whose index is a `u8`:
//!   at most 256 goals. The largest record has every variable-length field
//!   at its longest for 256 goals (256 goal-contexts, 256 new goal-contexts
//!   each with one expert per arm and the context it was initialised from,
//!   256 goal-selection probabilities, 256 rcf additions, 256 discovered
//!   goals) and every integer at its widest varint. It is encoded here, so
//!   the cap follows the record type: 9,343 bytes today (a real record,
//!   with 3 goals, is about 150).
//! - **A chunk** ([`max_chunk_bytes`]): the writer closes a chunk after
//!   [`FLUSH_TRIALS`] (1,024) trials at most (or after 262,144 simulated
//!   steps, or at a checkpoint: both only make it shorter). Uncompressed it
//!   holds at most the schema and channel records of `/trial`
//!   ([`chunk_head_bytes`]) and 1,024 message records of
//!   [`MESSAGE_FRAMING`] bytes of MCAP framing and one trial record each:
//!   about 9.6 MB, so a chunk never takes more memory than that. A chunk
//!   that states more is damaged, before anything is decompressed. The
//!   writer compresses every chunk with zstd; a chunk compressed otherwise
//!   (or not at all) is damaged too.
//! - **Compression ratio** ([`max_uncompressed`]): every trial record holds
//!   its 8-byte chained state digest, a blake3 hash that changes from trial
//!   to trial and that no compressor can shrink, so a chunk of `m` messages
//!   compresses to at least `8 m` bytes, and its uncompressed size is at
//!   most `chunk_head_bytes + (compressed size / 8) * max message`. A chunk
//!   that states more is damaged, before anything is decompressed. So
//!   decompressing all the chunks of a file costs at most about 1,170
//!   times its size (a real recording decompresses to a few times its size).
//! - **An outside agent's recording** (format 5, [`Kind::Outside`]): its
//!   trial records hold every step's commands (32 or 64 bytes a step) and
//!   up to [`super::outside::MAX_FIELDS_BYTES`] of the agent's own fields;
//!   an episode takes at most [`super::outside::MAX_RECORDED_STEPS`] steps.
//!   The writer also closes such a chunk once its records take
//!   [`OPEN_FLUSH_BYTES`] (1 MiB), so a chunk holds at most that, one
//!   largest record more, and the framing of 1,024 messages:
//!   [`max_chunk_bytes_of`] (about 1.7 MB, in memory per recorded world,
//!   with at most [`super::outside::WRITE_QUEUE_TRIALS`] finished trials
//!   queued for its writer thread: 2.6 MB more at the longest episodes).
//!   An agent's commands can be as compressible as it likes (a policy that
//!   outputs zeros), so no ratio holds for them: such a chunk is capped by
//!   that size alone, and decompressing a file of outside trials costs at
//!   most 1.7 MB per chunk.
//! - **A checkpoint's state** ([`max_state_bytes`]) is the postcard
//!   encoding of the experiment: the run and its streams, the agent's
//!   config and switches (under 1 kB together), one change image per goal
//!   (75 words), per goal-context its predictor with its last 2 PT
//!   predictions, its value, selector and expert ids, and per expert its
//!   place, level and (once trained) 625 critic and 2,500 actor weights
//!   (~25 kB). The record of the trial before the checkpoint says how many
//!   goals, goal-contexts and experts the agent has; when that record is
//!   lost, the latest intact record before it does, grown by what each lost
//!   trial can add (256 goals, 256 goal-contexts and their 512 experts). A
//!   checkpoint that decompresses to more is damaged: decompression stops
//!   there, so it never takes more memory than the state it stands for.
//! - **Strings** in attachment and chunk headers ([`MAX_NAME_BYTES`]): the
//!   longest name and media type the writer gives an attachment are 24
//!   and 46 bytes, a chunk's compression is `zstd`. Longer ones are
//!   damage, refused before they are copied.
//! - **Failed checks** ([`failed_work_budget`]): the records cgrail writes
//!   never overlap, and in a file it wrote, cut or damaged, a record whose
//!   check fails is checked once by the walk over the file and the search
//!   for the next intact record starts after it, so failed CRC checks cover
//!   about the damaged records' bytes, at most the file's size; a failed
//!   chunk decompresses at most what its compressed size allows (above);
//!   and failed checks of
//!   records that start inside another failed record (a few chance opcodes
//!   in damaged bytes) decompress next to nothing. Records nested inside
//!   each other, each claiming the rest of the file, would instead cost
//!   time quadratic in the file's size. A walk therefore counts the bytes
//!   that failed checks CRC-check, parse, and decompress inside an earlier
//!   failed record, and refuses the file once that exceeds 4 times the
//!   file's size plus one [`max_chunk_bytes`].

use std::sync::OnceLock;

use super::schema::{self, FLUSH_TRIALS};
use crate::experiment::{NewContext, Outcome, Transfer, TrialRecord};

/// Goals a run can have: goal indices are `u8`.
pub const MAX_GOALS: usize = 256;

/// Arms (one expert per arm in every new goal-context).
const ARMS: usize = 2;

/// MCAP framing of one message record in a chunk: opcode (1), length (8),
/// channel id (2), sequence (4), log time (8), publish time (8).
pub const MESSAGE_FRAMING: u64 = 31;

/// Bytes of the largest message index record body cgrail writes: one
/// channel id (2), the entries' byte length (4), and one 16-byte entry (log
/// time, offset) for each of the at most [`FLUSH_TRIALS`] messages of a
/// chunk's channel. A message index that claims more is damaged before it
/// is parsed.
pub const fn max_message_index_bytes() -> u64 {
    2 + 4 + 16 * FLUSH_TRIALS
}

/// Longest string accepted in an attachment's or a chunk's header (name,
/// media type, compression): cgrail writes at most 46 bytes there.
pub const MAX_NAME_BYTES: usize = 256;

/// Bytes of the largest trial record cgrail can write (see the module doc).
pub fn max_trial_record_bytes() -> u64 {
    static N: OnceLock<u64> = OnceLock::new();
    *N.get_or_init(|| {
        let g = MAX_GOALS;
        let record = TrialRecord {
            trial: u64::MAX,
            context: u16::MAX,
            goal_contexts: vec![u16::MAX; g],
            new_contexts: vec![
                NewContext {
                    goal: u8::MAX,
                    context: u16::MAX,
                    experts: vec![u32::MAX; ARMS],
                    initialised_from: Some(u16::MAX),
                };
                g
            ],
            goal_probabilities: vec![f64::MAX; g],
            goal: Some(u8::MAX),
            arm: u8::MAX,
            expert: Some(u32::MAX),
            expert_probabilities: vec![f64::MAX; ARMS],
            prior: f64::MAX,
            posterior: f64::MAX,
            delta_c: f64::MAX,
            transfer: Some(Transfer {
                teacher: u32::MAX,
                teacher_context: u16::MAX,
                copied: true,
            }),
            outcome: Outcome::Obstacle(u8::MAX),
            success: true,
            steps: u32::MAX,
            rcf_added: vec![(u8::MAX, u16::MAX); g],
            discovered_goals: vec![(u8::MAX, u8::MAX); g],
            noise_sd: f64::MAX,
            state_digest: u64::MAX,
            goal_value: f64::MAX,
            contexts_total: u32::MAX,
            experts_total: u32::MAX,
        };
        schema::encode_trial(&record).len() as u64
    })
}

/// Which records a file's chunks hold: cgrail's own trial records or an
/// outside agent's (the caps differ, see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kind {
    /// [`TrialRecord`]s (formats 3 and 4).
    #[default]
    Own,
    /// [`super::outside::OpenTrial`]s (format 5).
    Outside,
}

impl Kind {
    /// The kind a file's metadata record `m` says, if it is cgrail's.
    pub fn of_metadata(m: &mcap::records::Metadata) -> Option<Kind> {
        (m.name == schema::METADATA_NAME).then(|| match m.metadata.get(schema::AGENT_KEY.0) {
            Some(v) if v == schema::AGENT_KEY.1 => Kind::Outside,
            _ => Kind::Own,
        })
    }
}

/// Bytes of an outside agent's largest trial record without its commands
/// (with the most fields it may carry).
pub fn max_open_trial_fixed_bytes() -> u64 {
    use super::open_trial::{MAX_FIELDS_BYTES, OpenEnd, OpenTrial};
    let t = OpenTrial {
        trial: u64::MAX,
        context: u16::MAX,
        draw: Some(u64::MAX),
        start_digest: u64::MAX,
        goal: Some(u8::MAX),
        first_declared: true,
        end: Some(OpenEnd {
            outcome: Outcome::Obstacle(u8::MAX),
            arm: u8::MAX,
        }),
        steps: u32::MAX,
        reward: f64::MAX,
        commands: super::open_trial::CommandLog::F64(Vec::new()),
        digest: u64::MAX,
        fields: vec![u8::MAX; MAX_FIELDS_BYTES],
    };
    // The commands' length prefix: a varint of at most 10,000 (2 bytes).
    schema::encode_open_trial(&t).len() as u64 + 2
}

/// An outside agent's recording closes a chunk once the trial records in
/// it take this many bytes (besides [`FLUSH_TRIALS`] and the step budget):
/// its records hold every step's commands, so the step budget alone would
/// let a chunk grow to 16 MB in memory, per recorded world.
pub const OPEN_FLUSH_BYTES: u64 = 1 << 20;

/// Bytes of one step's commands in an outside agent's trial record (at most).
pub const COMMAND_BYTES: u64 = 64;

/// The largest uncompressed chunk of `kind` cgrail can write.
pub fn max_chunk_bytes_of(kind: Kind) -> u64 {
    match kind {
        Kind::Own => max_chunk_bytes(),
        Kind::Outside => {
            let largest = max_open_trial_fixed_bytes()
                + u64::from(super::open_trial::MAX_RECORDED_STEPS) * COMMAND_BYTES;
            open_chunk_head_bytes() + OPEN_FLUSH_BYTES + largest + FLUSH_TRIALS * MESSAGE_FRAMING
        }
    }
}

/// The largest uncompressed size a chunk of `kind` and `compressed` zstd
/// bytes can have (see the module doc).
pub fn max_uncompressed_of(kind: Kind, compressed: u64) -> u64 {
    match kind {
        Kind::Own => max_uncompressed(compressed),
        Kind::Outside => max_chunk_bytes_of(kind),
    }
}

/// [`chunk_head_bytes`] of an outside agent's recording.
pub fn open_chunk_head_bytes() -> u64 {
    let s = |x: &str| 4 + x.len() as u64;
    chunk_head_bytes() - s(schema::TRIAL_SCHEMA_NAME) - schema::trial_schema().len() as u64
        + s(schema::OPEN_TRIAL_SCHEMA_NAME)
        + schema::open_trial_schema_of(schema::OPEN_FORMAT_VERSION).len() as u64
}

/// Bytes of the `/trial` schema and channel records, which open a
/// recording's first chunk.
pub fn chunk_head_bytes() -> u64 {
    let s = |x: &str| 4 + x.len() as u64;
    // Schema: opcode, length, id, name, encoding, data (u32 length).
    let schema = 9
        + 2
        + s(schema::TRIAL_SCHEMA_NAME)
        + s(schema::TRIAL_SCHEMA_ENCODING)
        + 4
        + schema::trial_schema().len() as u64;
    // Channel: opcode, length, id, schema id, topic, encoding, metadata
    // map (u32 length; `format_version` and its value).
    let version = schema::FORMAT_VERSION.to_string();
    let channel = 9
        + 2
        + 2
        + s(schema::TRIAL_TOPIC)
        + s(schema::TRIAL_MESSAGE_ENCODING)
        + 4
        + s("format_version")
        + s(&version);
    schema + channel
}

/// The largest uncompressed chunk cgrail can write (see the module doc).
pub fn max_chunk_bytes() -> u64 {
    chunk_head_bytes() + FLUSH_TRIALS * (MESSAGE_FRAMING + max_trial_record_bytes())
}

/// The largest uncompressed size a chunk of `compressed` zstd bytes can
/// have (see the module doc: 8 incompressible bytes per message).
pub fn max_uncompressed(compressed: u64) -> u64 {
    let message = MESSAGE_FRAMING + max_trial_record_bytes();
    chunk_head_bytes().saturating_add((compressed / 8).saturating_mul(message))
}

/// Bytes that failed checks may cost a walk over a file of `len` bytes
/// before it refuses the file (see the module doc).
pub fn failed_work_budget(len: u64) -> u64 {
    len.saturating_mul(4).saturating_add(max_chunk_bytes())
}

/// The largest decompressed checkpoint state (postcard, every varint at its
/// widest) of an agent with `goals` goals, `contexts` goal-contexts and
/// `experts` experts, and competence window `window` (see the module doc).
pub fn max_state_bytes(goals: u64, contexts: u64, experts: u64, window: u64) -> u64 {
    use crate::agent::expert::{JOINTS, UNITS};
    let (joints, units, arms) = (JOINTS as u64, UNITS as u64, ARMS as u64);
    // The run, its five streams, the agent's config and switches, joint
    // limits and per-step deltas, the lengths of its vectors: under 1 kB.
    const FIXED: u64 = 4096;
    // Its change image (75 words) in the goal memory; rcf and its contexts' map.
    let goal = 5 + crate::percept::WORDS as u64 * 10 + 5 + 3 + 5;
    // phi, the predictor and its last 2 PT predictions, Q, the selector, expert ids.
    let context = 3 + 8 + 5 + 2 * window * 8 + 8 + arms * 8 + arms * 5;
    // goal, context, arm, d, and once trained its critic and actor.
    let expert = 1 + 3 + 1 + 8 + 1 + (5 + units * 8) + 8 + (5 + units * joints * 8) + joints * 8;
    FIXED
        .saturating_add(goals.saturating_mul(goal))
        .saturating_add(contexts.saturating_mul(context))
        .saturating_add(experts.saturating_mul(expert))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_caps_are_what_the_module_doc_says() {
        assert_eq!(max_trial_record_bytes(), 9343);
        eprintln!(
            "head {} chunk {} ratio {}",
            chunk_head_bytes(),
            max_chunk_bytes(),
            max_uncompressed(8000) / 1000
        );
        let m = max_chunk_bytes();
        assert!((9_500_000..10_000_000).contains(&m), "{m}");
        assert!(max_uncompressed(1000) > 1000 * 1000);
        let open = max_chunk_bytes_of(Kind::Outside);
        assert!((1_600_000..1_800_000).contains(&open), "{open}");
        assert_eq!(max_uncompressed_of(Kind::Outside, 10), open);
    }
}
