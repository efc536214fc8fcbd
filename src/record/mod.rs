//! Recordings: the versioned record schema, the MCAP writer and reader,
//! checkpoints, the `record` / `record --resume` runs, and what can be done
//! with a damaged recording ([`doctor`], [`repair()`]).
//!
//! # The file
//!
//! A recording is an [MCAP](https://mcap.dev) file, a pure function of
//! (cgrail version, config, system, seed, trials, checkpoint spacing): the
//! same inputs give the same bytes, on any machine, except for the one
//! provenance metadata record.
//!
//! | part | content |
//! |---|---|
//! | header | profile `cgrail`, library `cgrail <version>` |
//! | message indexes (format 4 on) | after each chunk, one per channel: each message's log time and offset in the chunk |
//! | metadata `cgrail` | `format_version`, `cgrail_version`, `system`, `seed`, `trials`, `checkpoint_every`, `checkpoint_budget` (bytes), `config` (TOML) — compared by replay and diff |
//! | metadata `cgrail.provenance` | `target` (architecture-OS) — shown, never compared |
//! | attachment `config.toml` | the config again, for MCAP tools (`application/toml`) |
//! | channel `/trial` | one message per trial: a postcard [`TrialRecord`](crate::experiment::TrialRecord), log time = publish time = trial index |
//! | schema `cgrail.TrialRecord` | encoding `cgrail-postcard-layout+json`: format version and the record's serde layout ([`schema::trial_schema`]) |
//! | attachments `checkpoint-NNNNNNNN` | periodic: the whole experiment state after NNNNNNNN trials, postcard, zstd-compressed (level 3), log time = trials done, media type `application/x-cgrail-checkpoint+postcard+zstd` |
//! | attachment `stop-checkpoint-NNNNNNNN` | the same, where an interrupted (Ctrl-C) run stopped |
//!
//! Chunks are zstd-compressed (single-threaded, default level); from format
//! version 4 on each is followed by its message index records (where each
//! trial lies in the chunk, for MCAP's indexed readers, Foxglove's among
//! them; 16 bytes a trial), and the chunk indexes in the summary give each
//! chunk's trial range and where its message indexes are. A file is
//! written in its own format version ([`writer::write_options_of`]): this
//! build reads format 3, which has none, and `repair` rebuilds it so. A chunk is closed and flushed every [`writer::FLUSH_TRIALS`]
//! trials or [`writer::FLUSH_STEPS`] simulated steps, whichever comes first,
//! so a killed `record` loses about the last second of trials and every
//! reader still reads the rest.
//!
//! Periodic checkpoints are taken every `checkpoint_every` trials (default
//! 5,000) while they fit in `checkpoint_budget` (default 32 MB in total;
//! see [`CheckpointPolicy`]), never at the end of a complete run; an
//! interrupted (Ctrl-C) run adds one where it stopped. They make
//! `replay --from T` start near `T` and let `record --resume` continue a cut
//! recording. A file written by `record --resume` equals the uncut one.
//!
//! A cut or damaged file loses only what is damaged: [`scan`] walks it
//! record by record, checking every CRC and finding its way past damage,
//! [`reader`] keeps every intact trial and checkpoint and lists what is
//! lost ([`damage`], which also names every region of the file), by rules
//! it shares with [`index`] (`record/assemble/`, a short driver over
//! named stages), [`index`] reads the same trials back one chunk at a
//! time (for streaming them), [`doctor`] reports what is intact and what
//! is damaged (with every checkpoint restored, checked, by [`restore`]),
//! and [`repair()`] rebuilds the original bytes by re-execution.
//!
//! Postcard is not an MCAP encoding that viewers know, so `cgrail export`
//! ([`crate::export::foxglove`]) writes a JSON copy for Foxglove and other
//! MCAP tools.
//!
//! # Layers
//!
//! The files of this folder use each other one way, in this order (each
//! only those before it; `tests/modules.rs` checks it): `open_trial` (an
//! outside agent's trial record), [`schema`], [`caps`], [`scan`],
//! [`damage`], [`checkpoint`], `assemble` (the reading rules), [`index`],
//! [`reader`], [`restore`] (a checkpoint restored, checked), [`doctor`],
//! [`writer`], [`outside`], [`recorder`], [`repair()`]. This file only
//! declares and re-exports them.
//!
//! # Design
//!
//! Checkpoints are attachments rather than messages: they can be large
//! (C-Transfer holds thousands of experts), MCAP tools list attachments by
//! name, and the reader can skip them without decoding. They are compressed
//! by cgrail because MCAP does not compress attachments.

mod assemble;
pub mod caps;
pub mod checkpoint;
pub mod damage;
pub mod doctor;
pub mod index;
mod open_trial;
pub mod outside;
pub mod reader;
pub mod recorder;
pub mod repair;
pub mod restore;
pub mod scan;
pub mod schema;
pub mod writer;

pub use reader::{
    Checkpoint, Damage, Index, PartName, Recording, TrialRange, UsedChunk, read, read_bytes,
    read_index, read_scanned, read_with_trials,
};
pub use recorder::{RecordPlan, RecordReport, ResumePlan, record, resume};
pub use repair::{RepairPlan, RepairReport, repair, repair_bytes};
pub use schema::{CheckpointPolicy, FORMAT_VERSION, OLDEST_READABLE, RecordingHeader};
pub use writer::{RecordingWriter, write_recording};
