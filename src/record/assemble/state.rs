//! The state that [`super::assemble`]'s stages hand on (its fields are
//! what one stage leaves for the next), and the [`UsedChunk`]s it lists:
//! below the driver (`mod.rs`) and the stages in `damage.rs` and
//! `summary.rs`, which add their methods to [`Assembly`].

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use crate::record::checkpoint::Checkpoint;
use crate::record::damage::{Damage, TrialRange};
use crate::record::scan::Scan;
use crate::record::schema::RecordingHeader;

/// A chunk whose trials a reading uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UsedChunk {
    /// Its byte range in the file.
    pub bytes: Range<u64>,
    /// Its first trial and one past its last.
    pub trials: Range<u64>,
    /// How many trials it holds.
    pub count: u64,
}

/// The state of [`assemble`](super::assemble) between its stages.
pub(super) struct Assembly<'a> {
    pub(super) path: &'a Path,
    pub(super) s: &'a Scan,
    pub(super) bytes: Option<&'a [u8]>,
    /// From the metadata, reconciled with `config.toml`.
    pub(super) header: RecordingHeader,
    /// An outside agent's recording (says nothing of its length in advance).
    pub(super) open: bool,
    /// The trial count below which trials are accepted.
    pub(super) requested: u64,
    /// Every damaged part found so far.
    pub(super) damage: Vec<Damage>,
    /// The `/trial` channel's id, when known.
    pub(super) channel: Option<u16>,
    /// Some region of the data section is damaged.
    pub(super) data_damaged: bool,
    /// The chunks whose trials are used.
    pub(super) chunks: Vec<UsedChunk>,
    /// Intact regions (by index) that are not used, with why.
    pub(super) rejected: BTreeMap<usize, String>,
    /// The trials read so far: how many, their ranges, the gaps between them.
    pub(super) count: u64,
    pub(super) intact: Vec<TrialRange>,
    pub(super) lost: Vec<TrialRange>,
    pub(super) checkpoints: Vec<Checkpoint>,
    pub(super) checkpoint_spans: Vec<(u64, Range<u64>)>,
    /// How many trials the file should hold.
    pub(super) expected: u64,
}
