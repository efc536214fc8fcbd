//! What the claims need of one run ([`RunSummary`]), folded trial by
//! trial ([`Summariser`]), and the claims' parameters: the bottom of
//! `claims/`.

use serde::{Deserialize, Serialize};

use crate::agent::System;
use crate::experiment::TrialRecord;
use crate::metrics::{Performance, SPHERES};

/// Trials between two points of the claims' curves (default: `50`).
pub const DEFAULT_EVERY: u64 = 50;

/// The trial at which claim 1 reads the performance (`10,000`).
pub const PERF_AT: u64 = 10_000;

/// How long a curve must stay at or above 0.9 to count as reached, and the
/// window after a new relevant feature in which its drop is measured
/// (`1,000` trials).
pub const SPAN: u64 = 1_000;

/// What the claims need of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The system.
    pub system: System,
    /// The seed.
    pub seed: u64,
    /// Trials summarised.
    pub trials: u64,
    /// Trials between two curve points.
    pub every: u64,
    /// Performance per sphere after every `every` trials.
    pub curve: Vec<[f64; SPHERES]>,
    /// Goal-contexts of all goals at the end.
    pub contexts_total: u32,
    /// Goal-contexts per target sphere at the end.
    pub contexts_per_sphere: [u32; SPHERES],
    /// Goals discovered.
    pub goals: u32,
    /// Every new relevant feature: (trial, sphere of the goal, bits added).
    pub rcf_events: Vec<(u64, u8, u16)>,
    /// Trials with a transfer.
    pub transfers: u64,
    /// Transfers that copied the teacher's parameters.
    pub copies: u64,
    /// Learning steps (simulation steps of all trials).
    pub steps: u64,
    /// Wall-clock seconds the run took (0 when read from a recording).
    pub seconds: f64,
}

/// Folds one run's records, in trial order, into its [`RunSummary`].
pub struct Summariser {
    s: RunSummary,
    perf: Performance,
    goal_sphere: Vec<u8>,
    contexts_per_goal: Vec<u32>,
}

impl Summariser {
    /// An empty summary of `trials` trials of (`system`, `seed`), a curve point every `every`.
    pub fn new(system: System, seed: u64, trials: u64, every: u64) -> Self {
        Summariser {
            s: RunSummary {
                system,
                seed,
                trials,
                every: every.max(1),
                curve: Vec::new(),
                contexts_total: 0,
                contexts_per_sphere: [0; SPHERES],
                goals: 0,
                rcf_events: Vec::new(),
                transfers: 0,
                copies: 0,
                steps: 0,
                seconds: 0.0,
            },
            perf: Performance::new(),
            goal_sphere: Vec::new(),
            contexts_per_goal: Vec::new(),
        }
    }

    /// Take in the next trial's record.
    pub fn observe(&mut self, r: &TrialRecord) {
        let s = &mut self.s;
        self.perf.observe(r);
        for &(g, sph) in &r.discovered_goals {
            if self.goal_sphere.len() <= g as usize {
                self.goal_sphere.resize(g as usize + 1, u8::MAX);
            }
            self.goal_sphere[g as usize] = sph;
        }
        for nc in &r.new_contexts {
            if self.contexts_per_goal.len() <= nc.goal as usize {
                self.contexts_per_goal.resize(nc.goal as usize + 1, 0);
            }
            self.contexts_per_goal[nc.goal as usize] += 1;
        }
        for &(g, bits) in &r.rcf_added {
            let sph = self.goal_sphere.get(g as usize).copied().unwrap_or(u8::MAX);
            s.rcf_events.push((r.trial, sph, bits));
        }
        if let Some(tr) = &r.transfer {
            s.transfers += 1;
            s.copies += tr.copied as u64;
        }
        s.steps += r.steps as u64;
        if (r.trial + 1).is_multiple_of(s.every) {
            s.curve.push(self.perf.values());
        }
        s.contexts_total = r.contexts_total;
        s.goals = self.goal_sphere.len() as u32;
    }

    /// Goal-contexts created so far, per goal index.
    pub fn contexts_per_goal(&self) -> &[u32] {
        &self.contexts_per_goal
    }

    /// The summary; goal-contexts per sphere from the records' new contexts.
    pub fn finish(mut self, seconds: f64) -> RunSummary {
        for (g, &n) in self.contexts_per_goal.iter().enumerate() {
            if let Some(&sph) = self.goal_sphere.get(g)
                && (sph as usize) < SPHERES
            {
                self.s.contexts_per_sphere[sph as usize] += n;
            }
        }
        self.s.seconds = seconds;
        self.s
    }
}

/// The summary of `records` (trials in order from 0) of (`system`, `seed`).
pub fn summarise(system: System, seed: u64, records: &[TrialRecord], every: u64) -> RunSummary {
    let mut s = Summariser::new(system, seed, records.len() as u64, every);
    for r in records {
        s.observe(r);
    }
    s.finish(0.0)
}
