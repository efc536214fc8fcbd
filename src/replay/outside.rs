//! `cgrail replay` of an outside agent's recording: re-simulate the world
//! from every trial's recorded commands
//! ([`crate::record::outside::resimulate`]) and verify everything the world
//! decided, bit for bit. Every intact trial is re-simulated on its own, also
//! after a lost one; trials lost to damage cannot be re-simulated (their
//! commands are lost) and are reported missing.
//!
//! Compared with the file, field by field: the context (a drawn one must
//! be the stream's draw), the start digest (the previous trial's digest,
//! when that trial is intact; 0 for trial 0), whether it is the first to
//! declare its goal (when no trial before it is lost), how it ended, its
//! steps, its reward and its digest. Commands recorded after the world
//! ended the episode, or an end recorded where the world did not end, are
//! divergences too.

use std::collections::VecDeque;
use std::path::Path;

use super::report::{
    Divergence, EarlierVersion, ReplayPlan, ReplayReport, missing_of, range_of, verdict,
};
use crate::compare::{CONTEXT_TRIALS, first_difference};
use crate::error::{Error, Result};
use crate::experiment::TrialRecord;
use crate::open::OpenEnded;
use crate::record::outside::{OpenTrial, resimulate};
use crate::record::{Index, TrialRange};
use crate::sim::N_SPHERES;

/// Where the replay stands.
struct Verify<'a> {
    env: OpenEnded,
    from: u64,
    to: u64,
    declared: [bool; N_SPHERES],
    /// The goals declared before the next trial are known (no trial lost so far).
    declared_known: bool,
    /// The last trial seen and its digest.
    previous: Option<(u64, u64)>,
    recent: VecDeque<TrialRecord>,
    checked: u64,
    verified: Vec<TrialRange>,
    divergence: Option<Divergence>,
    progress: &'a mut dyn FnMut(u64, u64),
}

impl Verify<'_> {
    fn trial(&mut self, t: &OpenTrial) -> Result<()> {
        let contiguous = self
            .previous
            .map_or(t.trial == 0, |(p, _)| p + 1 == t.trial);
        if !contiguous {
            // A trial before it is lost: which goals it declared is not known.
            self.declared_known = false;
        }
        let declared = self.declared_known.then_some(&self.declared);
        let mut replayed = resimulate(&mut self.env, t, declared)?;
        // The chain: its start is the digest of the trial before, when intact.
        match self.previous {
            Some((p, d)) if p + 1 == t.trial => replayed.start_digest = d,
            None if t.trial == 0 => replayed.start_digest = 0,
            _ => {}
        }
        if let Some(g) = t.goal {
            self.declared[usize::from(g)] = true;
        }
        self.previous = Some((t.trial, t.digest));
        if t.trial < self.from {
            self.push_recent(t);
            return Ok(());
        }
        self.checked += 1;
        (self.progress)(self.checked, self.to - self.from);
        if let Some(field) = first_difference(t, &replayed) {
            self.divergence = Some(Divergence {
                trial: t.trial,
                field,
                before: self.recent.iter().cloned().collect(),
                goal_spheres: (0..N_SPHERES as u8).collect(),
            });
            return Ok(());
        }
        match self.verified.last_mut() {
            Some(v) if v.to == t.trial => v.to += 1,
            _ => self.verified.push((t.trial..t.trial + 1).into()),
        }
        self.push_recent(t);
        Ok(())
    }

    fn push_recent(&mut self, t: &OpenTrial) {
        if self.recent.len() == CONTEXT_TRIALS {
            self.recent.pop_front();
        }
        self.recent.push_back(t.view());
    }
}

/// Replay an outside agent's recording, read as `index` from its `bytes`.
pub fn replay_open(
    plan: &ReplayPlan,
    bytes: &[u8],
    index: &Index,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ReplayReport> {
    let total = index.header.spec.trials;
    let (from, to) = range_of(plan, &plan.path, total)?;
    let mut v = Verify {
        env: OpenEnded::new(&index.header.spec.config, index.header.spec.seed)?,
        from,
        to,
        declared: [false; N_SPHERES],
        declared_known: true,
        previous: None,
        recent: VecDeque::new(),
        checked: 0,
        verified: Vec::new(),
        divergence: None,
        progress,
    };
    'chunks: for (i, u) in index.chunks.iter().enumerate() {
        if u.trials.start >= to {
            break;
        }
        for t in index.chunk_open_trials(bytes, i)? {
            if t.trial >= to {
                break 'chunks;
            }
            v.trial(&t)?;
            if v.divergence.is_some() {
                break 'chunks;
            }
        }
    }
    let missing = missing_of(from, to, &v.verified, v.divergence.is_some());
    let damage = index.damage.clone();
    let checked_some = v.checked > 0 || from == to;
    let status = verdict(
        &damage,
        &missing,
        v.divergence.is_some(),
        plan.partial,
        checked_some,
    );
    Ok(ReplayReport {
        status,
        path: plan.path.clone(),
        warning: index.warning(),
        started_at: from,
        from,
        to,
        checked: v.checked,
        verified: v.verified,
        missing,
        damage,
        divergence: v.divergence,
        earlier_version: EarlierVersion::of(&index.header),
    })
}

/// Replay the outside agent's recording at `path` (its `bytes` read).
pub fn replay_open_file(
    plan: &ReplayPlan,
    path: &Path,
    bytes: &[u8],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ReplayReport> {
    let index = crate::record::read_index(path, bytes)?;
    if !index.header.is_open() {
        return Err(Error::Invalid(format!(
            "{}: not an outside agent's recording",
            path.display()
        )));
    }
    replay_open(plan, bytes, &index, progress)
}
