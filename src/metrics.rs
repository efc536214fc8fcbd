//! The performance metric of Section IV-B — the one definition that
//! `summarize`, `diff`, the golden tests and the claims table all use.
//!
//! **Performance of a goal** after a trial: for every context in which the
//! goal has been attempted, the success rate over the last [`WINDOW`] (30)
//! attempts at that goal in that context; then the mean over those contexts.
//! A goal not yet attempted has performance 0.
//!
//! - An *attempt at g* is a trial whose selected goal is `g`
//!   ([`TrialRecord::goal`]); it succeeds when goal matching said 1
//!   ([`TrialRecord::success`]).
//! - Goals are reported by their **target sphere** (0 left, 1 centre, 2
//!   right), taken from [`TrialRecord::discovered_goals`], so that curves of
//!   different systems and seeds are comparable whatever order the goals were
//!   discovered in. The agent never sees this mapping.
//!
//! # Design: which contexts
//!
//! The paper averages "over all the possible contexts" (Fig. 3) and shows,
//! per goal, the contexts made by the three obstacles next to that goal's
//! target (Fig. 5, 7, 9). With 512 full contexts a 50,000-trial run gives
//! each (goal, context) only about 30 attempts, so a 30-attempt window over
//! full contexts is nearly the cumulative success rate since trial 0 and can
//! never show the fast rise the paper reports. cgrail therefore groups
//! attempts by the target's **local context** ([`Grouping::Local`], the
//! default): the presence bits of the three obstacles of the goal's own
//! target, 8 groups — the contexts of Fig. 5. This is ground truth about the
//! world, identical for all four systems, so the comparison is fair.
//! [`Grouping::Full`] (all 9 bits, 512 groups) is available for the strict
//! reading.

use serde::{Deserialize, Serialize};

use crate::experiment::TrialRecord;

/// Attempts per (goal, context) that the success rate is taken over.
pub const WINDOW: u32 = 30;

/// Number of target spheres (goals are reported per sphere).
pub const SPHERES: usize = 3;
/// The target spheres' names, in index order: how every output names a goal.
pub const SPHERE_NAMES: [&str; SPHERES] = ["left", "centre", "right"];

/// The settings of a target sphere's own three obstacles (bit `k`: plate
/// `k` present): its local contexts, the contexts of Fig. 5 and the
/// probe's settings.
pub const LOCAL_SETTINGS: usize = 1 << 3;

/// How attempts are grouped into contexts for the metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Grouping {
    /// The 3 obstacle bits next to the goal's target sphere (8 contexts). (default)
    #[default]
    Local,
    /// The full 9-bit context (512 contexts).
    Full,
}

impl Grouping {
    /// Number of contexts in this grouping.
    pub fn groups(self) -> usize {
        match self {
            Grouping::Local => LOCAL_SETTINGS,
            Grouping::Full => 512,
        }
    }

    /// The group of full context `context` for target `sphere`.
    pub fn group(self, sphere: usize, context: u16) -> usize {
        match self {
            Grouping::Local => ((context >> (3 * sphere)) & 0b111) as usize,
            Grouping::Full => (context & 0x1ff) as usize,
        }
    }
}

/// The last [`WINDOW`] outcomes of one (goal, context), as bits.
#[derive(Debug, Clone, Copy, Default)]
struct Window {
    bits: u32,
    len: u32,
}

impl Window {
    fn push(&mut self, success: bool) {
        let mask = (1u32 << WINDOW) - 1;
        self.bits = ((self.bits << 1) | success as u32) & mask;
        self.len = (self.len + 1).min(WINDOW);
    }

    fn rate(&self) -> Option<f64> {
        (self.len > 0).then(|| self.bits.count_ones() as f64 / self.len as f64)
    }
}

/// Running performance per target sphere, fed one [`TrialRecord`] at a time.
#[derive(Debug, Clone)]
pub struct Performance {
    grouping: Grouping,
    /// Goal index -> target sphere, as discovered.
    goal_sphere: Vec<u8>,
    /// `windows[sphere][group]`.
    windows: [Vec<Window>; SPHERES],
}

impl Default for Performance {
    fn default() -> Self {
        Self::new()
    }
}

impl Performance {
    /// The metric with the default [`Grouping::Local`].
    pub fn new() -> Self {
        Self::with_grouping(Grouping::Local)
    }

    /// The metric with a chosen grouping.
    pub fn with_grouping(grouping: Grouping) -> Self {
        let w = vec![Window::default(); grouping.groups()];
        Performance {
            grouping,
            goal_sphere: Vec::new(),
            windows: [w.clone(), w.clone(), w],
        }
    }

    /// Account for one trial (records must come in trial order).
    pub fn observe(&mut self, rec: &TrialRecord) {
        for &(goal, sphere) in &rec.discovered_goals {
            let g = goal as usize;
            if self.goal_sphere.len() <= g {
                self.goal_sphere.resize(g + 1, u8::MAX);
            }
            self.goal_sphere[g] = sphere;
        }
        let Some(goal) = rec.goal else { return };
        let Some(&sphere) = self.goal_sphere.get(goal as usize) else {
            return;
        };
        let sphere = sphere as usize;
        if sphere >= SPHERES {
            return;
        }
        let group = self.grouping.group(sphere, rec.context);
        self.windows[sphere][group].push(rec.success);
    }

    /// Performance of the goal whose target is `sphere`: the mean, over the
    /// contexts where it was attempted, of the success rate over the last
    /// [`WINDOW`] attempts there; 0 before any attempt.
    pub fn value(&self, sphere: usize) -> f64 {
        let (mut sum, mut n) = (0.0, 0u32);
        for rate in self.windows[sphere].iter().filter_map(Window::rate) {
            sum += rate;
            n += 1;
        }
        if n == 0 { 0.0 } else { sum / n as f64 }
    }

    /// [`Performance::value`] of each sphere (left, centre, right).
    pub fn values(&self) -> [f64; SPHERES] {
        [self.value(0), self.value(1), self.value(2)]
    }

    /// Success rate over the last [`WINDOW`] attempts in each context of the
    /// grouping (`None` where the goal was never attempted) — Fig. 5's lines.
    pub fn per_context(&self, sphere: usize) -> Vec<Option<f64>> {
        self.windows[sphere].iter().map(Window::rate).collect()
    }
}

/// One point of a learning curve: performance per sphere after `trials` trials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Number of trials done.
    pub trials: u64,
    /// Performance per target sphere (left, centre, right).
    pub perf: [f64; SPHERES],
}

/// The learning curve of a run: a point after every `every` trials, and
/// after the last trial if that is not a multiple of `every`.
///
/// `records` are in trial order; a point's `trials` is the record's trial
/// index + 1. When trials are missing (a damaged recording's gaps), the
/// metric is computed on the records given, the intact trials only: the
/// curve has no points inside a gap, and each window holds the intact
/// attempts (its last 30 may then span the gap).
pub fn curve(records: &[TrialRecord], every: u64) -> Vec<CurvePoint> {
    let every = every.max(1);
    let mut perf = Performance::new();
    let mut out = Vec::with_capacity(records.len() / every as usize + 1);
    for (i, rec) in records.iter().enumerate() {
        perf.observe(rec);
        let done = rec.trial + 1;
        if done.is_multiple_of(every) || i + 1 == records.len() {
            out.push(CurvePoint {
                trials: done,
                perf: perf.values(),
            });
        }
    }
    out
}

/// How many trials a curve must hold a threshold for [`trials_to_reach`] to
/// count it as reached.
pub const HOLD_TRIALS: u64 = 1000;

/// The first point of `curve` from which `sphere`'s performance stays at or
/// above `threshold` for the next [`HOLD_TRIALS`] trials (or to the end of
/// the curve), as a trial count; `None` if it never does. Early in a run a
/// context's window holds one or two attempts, so a lucky first success
/// puts the metric at 1.0 for a moment: that does not count.
pub fn trials_to_reach(curve: &[CurvePoint], sphere: usize, threshold: f64) -> Option<u64> {
    (0..curve.len())
        .find(|&i| {
            let until = curve[i].trials + HOLD_TRIALS;
            curve[i..]
                .iter()
                .take_while(|p| p.trials <= until)
                .all(|p| p.perf[sphere] >= threshold)
        })
        .map(|i| curve[i].trials)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(trial: u64, context: u16, goal: Option<u8>, success: bool) -> TrialRecord {
        TrialRecord {
            trial,
            context,
            goal,
            success,
            ..Default::default()
        }
    }

    #[test]
    fn goals_are_reported_by_sphere_and_averaged_over_local_contexts() {
        let mut p = Performance::new();
        // Goal 0 is the right sphere (2), discovered in trial 0.
        let mut r = rec(0, 0, None, false);
        r.discovered_goals = vec![(0, 2)];
        p.observe(&r);
        assert_eq!(p.values(), [0.0, 0.0, 0.0]);
        // Right sphere's local bits are 6..9. Context 0: 2 successes of 2.
        p.observe(&rec(1, 0, Some(0), true));
        p.observe(&rec(2, 0b000_000_111, Some(0), true)); // left obstacles don't matter: same group
        // Local context 0b001 (obstacle 6 present): 1 success of 4.
        for (i, s) in [true, false, false, false].into_iter().enumerate() {
            p.observe(&rec(3 + i as u64, 1 << 6, Some(0), s));
        }
        assert_eq!(p.value(2), (1.0 + 0.25) / 2.0);
        assert_eq!(p.value(0), 0.0);
        let pc = p.per_context(2);
        assert_eq!(pc[0], Some(1.0));
        assert_eq!(pc[1], Some(0.25));
        assert_eq!(pc[2], None);
    }

    #[test]
    fn only_the_last_thirty_attempts_count() {
        let mut p = Performance::new();
        let mut r = rec(0, 0, None, false);
        r.discovered_goals = vec![(0, 0)];
        p.observe(&r);
        for t in 0..100 {
            p.observe(&rec(t + 1, 0, Some(0), false));
        }
        for t in 0..29 {
            p.observe(&rec(t + 101, 0, Some(0), true));
        }
        assert_eq!(p.value(0), 29.0 / 30.0);
        p.observe(&rec(200, 0, Some(0), true));
        assert_eq!(p.value(0), 1.0);
    }

    #[test]
    fn full_grouping_separates_all_nine_bits() {
        let mut p = Performance::with_grouping(Grouping::Full);
        let mut r = rec(0, 0, None, false);
        r.discovered_goals = vec![(0, 1)];
        p.observe(&r);
        p.observe(&rec(1, 0, Some(0), true));
        p.observe(&rec(2, 1, Some(0), false));
        assert_eq!(p.value(1), 0.5);
    }

    #[test]
    fn curve_points_and_trials_to_reach() {
        let mut recs = vec![rec(0, 0, None, false)];
        recs[0].discovered_goals = vec![(0, 1)];
        for t in 1..10 {
            recs.push(rec(t, 0, Some(0), t >= 5));
        }
        let c = curve(&recs, 4);
        assert_eq!(
            c.iter().map(|p| p.trials).collect::<Vec<_>>(),
            vec![4, 8, 10]
        );
        assert_eq!(c[0].perf[1], 0.0);
        assert_eq!(c[1].perf[1], 3.0 / 7.0);
        assert_eq!(trials_to_reach(&c, 1, 0.4), Some(8));
        assert_eq!(trials_to_reach(&c, 1, 0.9), None);
    }

    #[test]
    fn a_threshold_counts_as_reached_only_when_it_is_held() {
        let point = |trials, p| CurvePoint {
            trials,
            perf: [0.0, p, 0.0],
        };
        // A lucky spike at trial 5, then the real rise from trial 3,000.
        let mut c = vec![point(5, 1.0), point(500, 0.2), point(1000, 0.3)];
        c.extend((3..=6).map(|k| point(k * 1000, 0.95)));
        assert_eq!(trials_to_reach(&c, 1, 0.9), Some(3000));
        // A dip within the hold moves it to after the dip.
        c[4].perf[1] = 0.5;
        assert_eq!(trials_to_reach(&c, 1, 0.9), Some(5000));
        // Held to the end of a curve shorter than the hold counts.
        let short = vec![point(10, 0.0), point(20, 0.95)];
        assert_eq!(trials_to_reach(&short, 1, 0.9), Some(20));
        assert_eq!(trials_to_reach(&short, 0, 0.9), None);
    }
}
