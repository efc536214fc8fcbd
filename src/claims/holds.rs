//! When each run holds 0.9: per seed, the trial from which its slowest goal
//! holds [`HOLD`] to the end of the run, and the tail over the seeds (see
//! [`super`]).

use serde::Serialize;

use super::run::RunSummary;
use crate::metrics::SPHERES;

/// The performance every goal of a run must hold for [`Holds`] (`0.9`).
pub const HOLD: f64 = 0.9;

/// When one run's goals hold [`HOLD`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedHold {
    /// The seed.
    pub seed: u64,
    /// The trial (trials done) of the first point of the run's curve from
    /// which every goal is >= 0.9 at that point and at every later point
    /// to the end of the judged trials; `None` when its last point has a
    /// goal below 0.9.
    pub holds_from: Option<u64>,
    /// The goal that holds last (left, centre or right): the one whose own
    /// hold point is latest; of goals that never hold, the lowest at the
    /// end (the first such in left, centre, right order on a tie).
    pub slowest_goal: &'static str,
    /// Performance per goal at the last point.
    pub final_perf: [f64; SPHERES],
}

/// The tail of one system's runs: when each seed's slowest goal holds 0.9.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Holds {
    /// A seed is late when it holds only after this trial or not within
    /// the run: trial 10,000, or the judged trials if fewer.
    pub late_after: u64,
    /// Median of `holds_from` over the seeds (nearest rank: the
    /// `ceil(n / 2)`-th smallest; a seed that does not hold counts as later
    /// than any that do; `None`: that seed does not hold within the run).
    pub median: Option<u64>,
    /// 90th percentile, nearest rank (the `ceil(0.9 n)`-th smallest).
    pub p90: Option<u64>,
    /// The latest (`None`: some seed does not hold within the run).
    pub max: Option<u64>,
    /// The late seeds, ascending.
    pub late: Vec<u64>,
    /// Every seed, ascending.
    pub per_seed: Vec<SeedHold>,
}

/// The first point of `curve` from which goal `k` is >= `th` at every later
/// point, as its trial (`None` when the last point is below `th`).
fn holds_from(curve: &[[f64; SPHERES]], every: u64, k: usize, th: f64) -> Option<u64> {
    let below = curve.iter().rposition(|p| p[k] < th);
    match below {
        Some(i) if i + 1 == curve.len() => None,
        Some(i) => Some((i as u64 + 2) * every),
        None if curve.is_empty() => None,
        None => Some(every),
    }
}

/// When run `r`'s goals hold [`HOLD`] (see [`SeedHold`]).
pub fn seed_hold(r: &RunSummary) -> SeedHold {
    let per: [Option<u64>; SPHERES] =
        std::array::from_fn(|k| holds_from(&r.curve, r.every, k, HOLD));
    let final_perf = r.curve.last().copied().unwrap_or([0.0; SPHERES]);
    let never = (0..SPHERES).filter(|&k| per[k].is_none());
    let slowest = never
        .min_by(|&a, &b| final_perf[a].total_cmp(&final_perf[b]).then(a.cmp(&b)))
        .unwrap_or_else(|| {
            (0..SPHERES)
                .max_by(|&a, &b| per[a].cmp(&per[b]).then(b.cmp(&a)))
                .expect("three goals")
        });
    SeedHold {
        seed: r.seed,
        holds_from: per.iter().try_fold(0, |m, p| p.map(|t| m.max(t))),
        slowest_goal: crate::metrics::SPHERE_NAMES[slowest],
        final_perf,
    }
}

/// The nearest-rank `pct`-th percentile of `sorted` (ascending, `None`
/// last): the `ceil(pct / 100 * n)`-th smallest.
fn nearest_rank(sorted: &[Option<u64>], pct: usize) -> Option<u64> {
    let n = sorted.len();
    let rank = (pct * n).div_ceil(100).clamp(1, n.max(1));
    sorted.get(rank - 1).copied().flatten()
}

/// The tail of `runs` (one system's), late after trial `late_after`.
pub fn holds(runs: &[&RunSummary], late_after: u64) -> Holds {
    let mut per_seed: Vec<SeedHold> = runs.iter().map(|r| seed_hold(r)).collect();
    per_seed.sort_by_key(|h| h.seed);
    let mut sorted: Vec<Option<u64>> = per_seed.iter().map(|h| h.holds_from).collect();
    sorted.sort_by_key(|t| t.unwrap_or(u64::MAX));
    Holds {
        late_after,
        median: nearest_rank(&sorted, 50),
        p90: nearest_rank(&sorted, 90),
        max: nearest_rank(&sorted, 100),
        late: per_seed
            .iter()
            .filter(|h| h.holds_from.is_none_or(|t| t > late_after))
            .map(|h| h.seed)
            .collect(),
        per_seed,
    }
}
