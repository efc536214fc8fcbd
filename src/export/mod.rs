//! Exports of a recording for other tools: CSV and JSON lines for notebooks
//! (pandas, polars), and an MCAP file with JSON channels that Foxglove shows
//! without custom code.
//!
//! # CSV and JSON lines
//!
//! One row (line) per trial, in trial order. The CSV columns are
//! [`CSV_COLUMNS`]; JSON lines carry every field of the trial record (as
//! `cgrail replay --format json` names them) plus `perf_left`, `perf_centre`,
//! `perf_right`: the Section IV-B performance ([`crate::metrics`]) after
//! that trial. Both are stable; a new column or key is only ever appended.
//!
//! # 3D trajectories for Foxglove
//!
//! `cgrail export --format foxglove` ([`foxglove`]) writes the
//! decisions and performance as JSON channels; with `--trajectories` it also
//! calls [`write_traces`], which adds, for each asked trial, one message per
//! step on:
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | both arms (line strips), the spheres (a lit one green), the present obstacles, the touch sensors |
//! | `/scoop` | `foxglove.FrameTransform` | `world` -> `scoop_left` / `scoop_right` |
//!
//! Log time is laid out by [`timeline`]: a trial takes 1 ms, a simulated
//! step 10 ms, and each traced trial a slot of `world.max_steps` steps (8 s)
//! after its own 1 ms, so its steps play at the speed of a reach and never
//! overlap the next trial. Step `s` of trial `t` is at
//! [`timeline::Timeline::step_time`]`(t, s)`.
//!
//! # Design: trajectories by re-simulation
//!
//! Recordings hold decisions, not per-step trajectories (that keeps a
//! 50,000-trial recording at a few MB). A recording is a pure function of
//! its config and seed, so the export re-runs the trials asked for from the
//! nearest checkpoint ([`retrace`]) and checks that each re-run trial's
//! record equals the recorded one before drawing it; a recording made by
//! another cgrail version whose dynamics differ is refused with a clear
//! message.
//!
//! # Layers
//!
//! The files of `export/` use each other one way (`tests/modules.rs`
//! checks it): [`timeline`] and `rows.rs` (the CSV columns and JSON lines)
//! at the bottom, `traces.rs` (the re-simulated trajectories) on
//! [`timeline`], [`foxglove`] on all three; this file declares and
//! re-exports them.

pub mod foxglove;
mod rows;
pub mod timeline;
mod traces;

use std::path::Path;

pub use rows::{
    CSV_COLUMNS, OWN_ONLY_COLUMNS, Tracker, digest_text, outcome_parts, outcome_text, rcf_text,
    to_csv, to_jsonl,
};
pub use traces::{TRACE_TOPICS, foxglove_schemas, retrace, retrace_with_progress, write_traces};

use crate::error::{Error, Result};

/// Write `text` to `path` (helper for the CSV / JSON lines exports).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}
