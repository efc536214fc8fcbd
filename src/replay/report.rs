//! What a replay is asked ([`ReplayPlan`], the range it checks) and what
//! it finds ([`ReplayReport`], its [`Status`] and the verdict that sets
//! it), for both replays: the one of [`super::replay_recording`] and the
//! outside agent's (`replay/outside.rs`). The leaf of `replay/`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::compare::FieldDifference;
use crate::error::{Error, Result};
use crate::experiment::TrialRecord;
use crate::record::reader::ranges_text;
use crate::record::restore::CHECKPOINT_FOUND;
use crate::record::{Damage, TrialRange};

/// What `cgrail replay` should do.
#[derive(Debug, Clone, Default)]
pub struct ReplayPlan {
    /// The recording.
    pub path: PathBuf,
    /// First trial to verify (default 0).
    pub from: Option<u64>,
    /// Verify trials before this one (default: every trial the recording
    /// asks for).
    pub to: Option<u64>,
    /// Accept verifying the intact trials of a cut, damaged or unfinished
    /// file (status `partial` instead of `incomplete`).
    pub partial: bool,
}

/// The first trial where a replay differs from the recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// The trial index.
    pub trial: u64,
    /// The first differing field (`a` = recorded, `b` = replayed).
    pub field: FieldDifference,
    /// The recorded decisions just before it (up to [`CONTEXT_TRIALS`](crate::compare::CONTEXT_TRIALS)).
    pub before: Vec<TrialRecord>,
    /// The target sphere of each goal index discovered before it
    /// (`u8::MAX`: not seen), to name the goals of `before`.
    pub goal_spheres: Vec<u8>,
}

/// The outcome of a replay; [`Status::exit_code`] maps it to the CLI's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Every trial of the range re-executed and matched; the file is whole.
    Verified,
    /// `--partial`: every intact trial of the range matched, but trials are
    /// missing or the file is damaged.
    Partial,
    /// A re-executed trial differs from the recording.
    Diverged,
    /// Trials of the range are missing, or the file is cut, damaged or
    /// unfinished (without `--partial`).
    Incomplete,
    /// A trial differs, but the header or metadata that say what to
    /// re-execute are damaged: the difference may be the damage.
    Damaged,
}

impl Status {
    /// 0 verified or partial, 1 diverged, 2 incomplete or damaged.
    pub fn exit_code(self) -> u8 {
        match self {
            Status::Verified | Status::Partial => 0,
            Status::Diverged => 1,
            Status::Incomplete | Status::Damaged => 2,
        }
    }
}

/// The result of a replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// What the replay found.
    pub status: Status,
    /// The recording.
    pub path: PathBuf,
    /// The warning of a cut, damaged or unfinished recording, if any.
    pub warning: Option<String>,
    /// The trial the re-execution started at (a checkpoint, or 0).
    pub started_at: u64,
    /// First trial asked for.
    pub from: u64,
    /// End of the checked range (exclusive).
    pub to: u64,
    /// Trials compared.
    pub checked: u64,
    /// Trial ranges that were re-executed and matched.
    pub verified: Vec<TrialRange>,
    /// Trial ranges of `from..to` that could not be compared: lost to
    /// damage or a cut, or never recorded (an interrupted run).
    pub missing: Vec<TrialRange>,
    /// The file's damaged parts (see [`crate::record::Damage`]).
    pub damage: Vec<Damage>,
    /// The first divergence, if any.
    pub divergence: Option<Divergence>,
    /// When an earlier cgrail wrote the recording: which, and in which
    /// format version (a divergence may then be an intended change of the
    /// learning dynamics since, listed in CHANGELOG.md).
    pub earlier_version: Option<EarlierVersion>,
}

/// The cgrail version and format version of a recording written by
/// another (earlier) cgrail than this one.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct EarlierVersion {
    /// The cgrail version that wrote it.
    pub cgrail_version: String,
    /// Its format version.
    pub format_version: u32,
}

impl EarlierVersion {
    /// The recording's versions, when they are not this build's.
    pub fn of(h: &crate::record::RecordingHeader) -> Option<Self> {
        let current = if h.is_open() {
            crate::record::schema::OPEN_FORMAT_VERSION
        } else {
            crate::record::FORMAT_VERSION
        };
        (h.cgrail_version != env!("CARGO_PKG_VERSION") || h.format_version != current).then(|| {
            EarlierVersion {
                cgrail_version: h.cgrail_version.clone(),
                format_version: h.format_version,
            }
        })
    }
}

impl ReplayReport {
    /// One line: what was verified, what is missing and why, what to do.
    pub fn summary_line(&self) -> String {
        let p = self.path.display();
        // Checkpoints whose CRC matches, found damaged by re-executing.
        let (found, file): (Vec<&Damage>, Vec<&Damage>) = self
            .damage
            .iter()
            .partition(|d| d.message.starts_with(CHECKPOINT_FOUND));
        let mut why = Vec::new();
        if !file.is_empty() {
            let parts: Vec<String> = file.iter().map(|d| d.part.to_string()).collect();
            why.push(format!(
                "damaged: {}; `cgrail doctor {p}` shows where, `cgrail repair {p} -o FIXED.mcap` \
                 rebuilds it",
                parts.join(", ")
            ));
        }
        for d in found {
            why.push(format!("damaged checkpoint: {}: {}", d.part, d.message));
        }
        if why.is_empty() {
            why.push("the recording was interrupted: `cgrail record --resume` completes it".into());
        }
        let why = why.join("; ");
        format!(
            "{p}: trials {} verified, {} missing ({why})",
            ranges_text(&self.verified),
            ranges_text(&self.missing)
        )
    }
}

/// The trial range `from..to` that `plan` asks of a recording of `total`
/// trials at `path`, checked.
pub(super) fn range_of(plan: &ReplayPlan, path: &Path, total: u64) -> Result<(u64, u64)> {
    let to = plan.to.unwrap_or(total);
    let from = plan.from.unwrap_or(0);
    let only = || {
        format!(
            "{} records only {total} trials (0..{total})",
            path.display()
        )
    };
    if to > total {
        return Err(Error::parameter("to", to, only()));
    }
    if from >= total && total > 0 {
        return Err(Error::parameter("from", from, only()));
    }
    if from >= to && !(from == 0 && to == 0) {
        return Err(Error::parameter(
            "from",
            from,
            format!("not before the range's end {to}: nothing to replay"),
        ));
    }
    Ok((from, to))
}

/// The ranges of `from..to` that `verified` leaves out (up to a divergence,
/// which stops the run).
pub(super) fn missing_of(
    from: u64,
    to: u64,
    verified: &[TrialRange],
    diverged: bool,
) -> Vec<TrialRange> {
    let mut missing: Vec<TrialRange> = Vec::new();
    let mut at = from;
    for v in verified {
        if v.from > at {
            missing.push((at..v.from).into());
        }
        at = at.max(v.to);
    }
    if !diverged && to > at {
        missing.push((at..to).into());
    }
    missing
}

/// What a replay found, from the file's `damage`, the trials `missing`,
/// whether a trial `diverged`, whether the plan accepts a `partial` check
/// and whether it `checked_some` (or had nothing to check).
pub(super) fn verdict(
    damage: &[Damage],
    missing: &[TrialRange],
    diverged: bool,
    partial: bool,
    checked_some: bool,
) -> Status {
    let whole = damage.is_empty() && missing.is_empty();
    match (diverged, whole, partial) {
        (true, _, _) if damage.iter().any(Damage::is_header_damage) => Status::Damaged,
        (true, _, _) => Status::Diverged,
        (false, true, _) => Status::Verified,
        (false, false, true) if checked_some => Status::Partial,
        (false, false, _) => Status::Incomplete,
    }
}
