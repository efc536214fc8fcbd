//! What a cut or damaged recording lost, in the words every reader of one
//! uses ([`super::reader`], `doctor`, `replay`, `diff`, `summarize`): the
//! damaged parts of the file ([`Damage`]), what each is called
//! ([`PartName`], the one name of a region: [`PartName::of`]) and trial
//! ranges ([`TrialRange`]).

use std::ops::Range;
use std::path::Path;

use serde::{Serialize, Serializer};

use super::scan::{Guess, Part, Region, Scan};

/// A damaged part of a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Damage {
    /// What is damaged: `chunk (trials 100..200)`, `attachment
    /// 'checkpoint-00000100'`, `metadata 'cgrail'`, `header`, `data
    /// section`, `summary`, `footer`, `end of file` (a cut), ... (in JSON,
    /// that text).
    pub part: PartName,
    /// First byte of the damaged part.
    pub offset: u64,
    /// Its length in bytes.
    pub len: u64,
    /// Trial ranges lost with it (end exclusive); empty when none.
    pub lost: Vec<TrialRange>,
    /// What is wrong.
    pub message: String,
    /// True when the reader undid it (a single flipped bit located with
    /// the data-section CRC): nothing is lost.
    pub corrected: bool,
}

impl Damage {
    /// True when it is damage to the header (the magic, the MCAP header,
    /// the metadata records, the bytes where they lie, or the data section
    /// as a whole, which holds them) that the reader did not undo: the run
    /// it describes may not be the one recorded (`doctor`'s header check,
    /// `replay`'s `damaged` rather than `diverged`).
    pub fn is_header_damage(&self) -> bool {
        !self.corrected
            && match &self.part {
                PartName::Magic
                | PartName::Header
                | PartName::Metadata(_)
                | PartName::DataSection => true,
                PartName::Unreadable(g) => g.is_head(),
                _ => false,
            }
    }
}

/// What a part of a recording is called in every report (its `Display`,
/// also its JSON).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PartName {
    /// `magic`: the 8-byte MCAP magic at the start.
    Magic,
    /// `header`: the MCAP header record.
    Header,
    /// `metadata 'NAME'`.
    Metadata(String),
    /// `attachment 'NAME'`.
    Attachment(String),
    /// `chunk (trials A..B)`, or `chunk` when nothing a CRC vouches for
    /// says which trials it holds.
    Chunk(Option<TrialRange>),
    /// `message index (trials A..B)` (the trials of its chunk), else
    /// `message index (channel N)`.
    MessageIndex {
        /// The channel it indexes, when it was read.
        channel: Option<u16>,
        /// The trials of the chunk it indexes.
        trials: Option<TrialRange>,
    },
    /// `data end`: the data end record.
    DataEnd,
    /// `summary`.
    Summary,
    /// `footer`.
    Footer,
    /// `end magic`.
    EndMagic,
    /// `unreadable bytes (GUESS)`.
    Unreadable(Guess),
    /// `data section`: the bytes the data-section CRC covers, as a whole.
    DataSection,
    /// `end of file`: the file is cut.
    EndOfFile,
    /// `trials`: trials missing where no part of the file is damaged.
    Trials,
    /// `file`: a byte outside every region.
    File,
}

impl PartName {
    /// The name of region `r` of scan `s`, the one function that names a
    /// region (for `doctor`'s regions and damage, the readers and
    /// `replay`): its [`Part`], and for a chunk or message index the
    /// trials of the chunk, from what a CRC vouches for (its intact
    /// messages' log times, else the intact summary's chunk index; never
    /// the chunk header's times, which no CRC covers). Unreadable bytes
    /// that the summary's indexes say are one chunk, message index or
    /// attachment (of exactly their length) are named as that.
    pub fn of(s: &Scan, r: &Region) -> PartName {
        let trials = |t: Option<Range<u64>>| t.map(TrialRange::from);
        match &r.part {
            Part::Magic => PartName::Magic,
            Part::Header => PartName::Header,
            Part::Metadata(n) => PartName::Metadata(n.clone()),
            Part::Attachment(n) => PartName::Attachment(n.clone()),
            Part::Chunk => PartName::Chunk(trials(s.chunk_trials(r.offset))),
            Part::MessageIndex { channel, chunk } => PartName::MessageIndex {
                channel: Some(*channel),
                trials: trials(
                    chunk
                        .and_then(|at| s.chunk_trials(at))
                        .or_else(|| s.indexed_chunk_of_message_index(r.offset)),
                ),
            },
            Part::DataEnd => PartName::DataEnd,
            Part::Summary => PartName::Summary,
            Part::Footer => PartName::Footer,
            Part::EndMagic => PartName::EndMagic,
            Part::Unreadable { guess } => {
                if let Some(t) = s.indexed_chunk(r.offset) {
                    PartName::Chunk(Some(t.into()))
                } else if let Some(t) = s.indexed_chunk_of_message_index(r.offset) {
                    PartName::MessageIndex {
                        channel: None,
                        trials: Some(t.into()),
                    }
                } else if let Some(n) = s.indexed_attachment(r.offset, r.len) {
                    PartName::Attachment(n.to_string())
                } else {
                    PartName::Unreadable(guess.clone())
                }
            }
        }
    }

    /// The name of the region of `s` that holds byte `offset` (`file` when
    /// none does).
    pub fn at(s: &Scan, offset: u64) -> PartName {
        s.region_at(offset)
            .map_or(PartName::File, |r| PartName::of(s, r))
    }
}

impl std::fmt::Display for PartName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PartName::Magic => write!(f, "magic"),
            PartName::Header => write!(f, "header"),
            PartName::Metadata(n) => write!(f, "metadata '{n}'"),
            PartName::Attachment(n) => write!(f, "attachment '{n}'"),
            PartName::Chunk(Some(t)) => write!(f, "chunk (trials {t})"),
            PartName::Chunk(None) => write!(f, "chunk"),
            PartName::MessageIndex {
                trials: Some(t), ..
            } => write!(f, "message index (trials {t})"),
            PartName::MessageIndex {
                channel: Some(c), ..
            } => write!(f, "message index (channel {c})"),
            PartName::MessageIndex { .. } => write!(f, "message index"),
            PartName::DataEnd => write!(f, "data end"),
            PartName::Summary => write!(f, "summary"),
            PartName::Footer => write!(f, "footer"),
            PartName::EndMagic => write!(f, "end magic"),
            PartName::Unreadable(g) => write!(f, "unreadable bytes ({g})"),
            PartName::DataSection => write!(f, "data section"),
            PartName::EndOfFile => write!(f, "end of file"),
            PartName::Trials => write!(f, "trials"),
            PartName::File => write!(f, "file"),
        }
    }
}

impl Serialize for PartName {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// A half-open range of trials, `from..to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct TrialRange {
    /// First trial.
    pub from: u64,
    /// One past the last trial.
    pub to: u64,
}

impl TrialRange {
    /// As a Rust range.
    pub fn range(&self) -> Range<u64> {
        self.from..self.to
    }
}

impl From<Range<u64>> for TrialRange {
    fn from(r: Range<u64>) -> Self {
        TrialRange {
            from: r.start,
            to: r.end,
        }
    }
}

impl std::fmt::Display for TrialRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.from, self.to)
    }
}

/// Ranges as `0..100, 200..400` (or `none`).
pub fn ranges_text(r: &[TrialRange]) -> String {
    if r.is_empty() {
        return "none".into();
    }
    r.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn is_cut(damage: &[Damage]) -> bool {
    damage.iter().any(|d| d.part == PartName::EndOfFile)
}

/// How a reading's warning ([`super::Recording::warning`], which says
/// what it goes on with: "using its N intact trials") reads in a refusal
/// that uses none of them ("it holds N intact trials").
pub fn as_refusal(warning: &str) -> String {
    warning.replacen(USING, "; it holds ", 1)
}

/// How a damaged reading's warning says what it goes on with.
const USING: &str = "; using its ";

/// [`super::Recording::warning`] of a reading: its damage, lost and intact trial
/// ranges, `n` intact trials of `requested`.
pub(super) fn warning(
    path: &Path,
    damage: &[Damage],
    lost: &[TrialRange],
    intact: &[TrialRange],
    n: u64,
    requested: u64,
) -> Option<String> {
    let p = path.display();
    if !damage.is_empty() {
        let what = if is_cut(damage) {
            "truncated"
        } else {
            "damaged"
        };
        let parts: Vec<String> = damage
            .iter()
            .map(|d| {
                if d.corrected {
                    format!("{} (corrected)", d.part)
                } else {
                    d.part.to_string()
                }
            })
            .collect();
        let next = if lost.is_empty() {
            format!("`cgrail repair {p} -o FIXED.mcap` rewrites it")
        } else {
            format!("`cgrail repair {p} -o FIXED.mcap` rebuilds the lost trials by re-execution")
        };
        return Some(format!(
            "{p}: {what} ({}){USING}{n} intact trials ({}), lost: {}; \
             `cgrail doctor {p}` shows every part, {next}",
            parts.join(", "),
            ranges_text(intact),
            ranges_text(lost),
        ));
    }
    if n < requested {
        return Some(format!(
            "{p}: holds {n} of {requested} trials (the recording was interrupted); \
             `cgrail record --resume {p}` completes it"
        ));
    }
    None
}
