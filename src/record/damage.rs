//! What a cut or damaged recording lost, in the words every reader of one
//! uses ([`super::reader`], `doctor`, `replay`, `diff`, `summarize`): the
//! damaged parts of the file ([`Damage`]) and trial ranges ([`TrialRange`]).

use std::ops::Range;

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
