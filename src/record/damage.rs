//! What a cut or damaged recording lost, in the words every reader of one
//! uses ([`super::reader`], `doctor`, `replay`, `diff`, `summarize`): the
//! damaged parts of the file ([`Damage`]) and trial ranges ([`TrialRange`]).

use std::ops::Range;
use std::path::Path;

use serde::Serialize;

/// A damaged part of a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Damage {
    /// What is damaged: `chunk (trials 100..200)`, `attachment
    /// 'checkpoint-00000100'`, `metadata 'cgrail'`, `header`, `data
    /// section`, `summary`, `footer`, `end of file` (a cut), ...
    pub part: String,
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

/// The `part` of the [`Damage`] that says a file is cut.
pub const END_OF_FILE: &str = "end of file";

pub(super) fn is_cut(damage: &[Damage]) -> bool {
    damage.iter().any(|d| d.part == END_OF_FILE)
}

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
                    d.part.clone()
                }
            })
            .collect();
        let next = if lost.is_empty() {
            format!("`cgrail repair {p} -o FIXED.mcap` rewrites it")
        } else {
            format!("`cgrail repair {p} -o FIXED.mcap` rebuilds the lost trials by re-execution")
        };
        return Some(format!(
            "{p}: {what} ({}); using its {n} intact trials ({}), lost: {}; \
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
