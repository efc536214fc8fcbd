//! The claims table of a set of runs ([`table`]): each system's line
//! ([`SystemRow`], with its [`Holds`]) and the five claims judged on them
//! ([`Claim`]).

use serde::Serialize;

use super::holds::{Holds, holds};
use super::run::{PERF_AT, RunSummary, SPAN};
use crate::agent::System;
use crate::error::{Error, Result};
use crate::metrics::SPHERES;

/// What the paper reports for each system (Section V, Fig. 3-9), in the
/// order of [`System::ALL`].
pub const PAPER: [&str; 4] = [
    "cannot achieve a sufficient performance",
    "~0.8 on all goals only at 50k; 512 contexts per goal",
    "0.45-0.8 at 50k; 16 contexts for goal 1; drops at new contexts",
    "1.0 on all goals by ~8k trials; 4 contexts for goal 1, 8 in total; no drops",
];

/// One system's line of the table (means over its runs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SystemRow {
    /// The system.
    pub system: System,
    /// Its seeds, ascending.
    pub seeds: Vec<u64>,
    /// Mean performance per goal (left, centre, right) at trial 10,000 (or the end, if sooner).
    pub perf_at_10k: [f64; SPHERES],
    /// Mean performance per goal at the end.
    pub final_perf: [f64; SPHERES],
    /// The lowest mean performance per goal from trial 10,000 to the end.
    pub lowest_after_10k: [f64; SPHERES],
    /// Trials to 0.9 per goal on the mean curve (`None`: never).
    pub trials_to_0_9: [Option<u64>; SPHERES],
    /// Goal-contexts at the end: mean over runs.
    pub goal_contexts_mean: f64,
    /// Goal-contexts at the end: the most of any run.
    pub goal_contexts_max: u32,
    /// Mean drop of a goal's performance after a new relevant feature.
    pub drop_mean: f64,
    /// New relevant features the drop is averaged over.
    pub drop_events: usize,
    /// Transfers per run (mean, rounded down).
    pub transfers: u64,
    /// Copies per run (mean, rounded down).
    pub copies: u64,
    /// Learning steps of all its runs.
    pub steps: u64,
    /// What the paper reports for this system.
    pub paper: &'static str,
    /// When each seed's slowest goal holds 0.9, and the tail over seeds.
    pub holds_0_9: Holds,
}

/// One of the five claims.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// 1 to 5.
    pub claim: u8,
    /// What is claimed.
    pub statement: String,
    /// Whether it holds on these runs.
    pub holds: bool,
    /// The numbers it was judged on.
    pub detail: String,
}

/// The claims table of a set of runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// Trials of every run.
    pub trials: u64,
    /// Trials between two curve points.
    pub every: u64,
    /// Runs in all.
    pub runs: usize,
    /// The seeds (the same for every system).
    pub seeds: Vec<u64>,
    /// Learning steps of all runs.
    pub steps: u64,
    /// One line per system present, in the paper's order.
    pub systems: Vec<SystemRow>,
    /// The claims whose systems are present, in order.
    pub claims: Vec<Claim>,
}

fn mean_curve(runs: &[&RunSummary]) -> Vec<[f64; SPHERES]> {
    let n = runs.iter().map(|r| r.curve.len()).min().unwrap_or(0);
    (0..n)
        .map(|i| {
            let mut m = [0.0; SPHERES];
            for r in runs {
                for (m, x) in m.iter_mut().zip(&r.curve[i]) {
                    *m += x;
                }
            }
            m.map(|x| x / runs.len() as f64)
        })
        .collect()
}

/// Trials to reach `th` on sphere `k`: the first curve point from which the
/// curve stays >= `th` for the next [`SPAN`] trials (or to the end), so that
/// a lucky first attempt (a window of one success) does not count.
pub fn reach(curve: &[[f64; SPHERES]], every: u64, k: usize, th: f64) -> Option<u64> {
    let span = (SPAN / every) as usize;
    (0..curve.len())
        .find(|&i| {
            curve[i..(i + span + 1).min(curve.len())]
                .iter()
                .all(|p| p[k] >= th)
        })
        .map(|i| (i as u64 + 1) * every)
}

/// The drop after each new relevant feature of run `r` (see the module doc).
pub fn drops(r: &RunSummary, horizon: u64) -> Vec<f64> {
    let mut out = Vec::new();
    if r.curve.is_empty() {
        return out;
    }
    for &(t, sph, _) in &r.rcf_events {
        if sph as usize >= SPHERES {
            continue;
        }
        let i0 = (t / r.every) as usize;
        let i1 = (((t + horizon) / r.every) as usize).min(r.curve.len() - 1);
        if i0 >= r.curve.len() {
            continue;
        }
        let before = r.curve[i0.saturating_sub(1)][sph as usize];
        let low = (i0..=i1)
            .map(|i| r.curve[i][sph as usize])
            .fold(f64::INFINITY, f64::min);
        out.push((before - low).max(0.0));
    }
    out
}

pub(super) fn fmt_reach(x: Option<u64>) -> String {
    x.map(|t| t.to_string()).unwrap_or_else(|| "never".into())
}

pub(super) fn triple(p: &[f64; SPHERES]) -> String {
    format!("{:.2}/{:.2}/{:.2}", p[0], p[1], p[2])
}

/// The table of `runs` (all of `trials` trials with a point every `every`).
/// Refuses runs whose curves are shorter than one point.
pub fn table(runs: &[RunSummary], trials: u64, every: u64) -> Result<Table> {
    if runs.is_empty() {
        return Err(Error::Invalid("no runs to judge the claims on".into()));
    }
    if let Some(r) = runs.iter().find(|r| r.curve.is_empty()) {
        return Err(Error::parameter(
            "every",
            r.every,
            format!(
                "{} seed {}: {} trials give no curve point every {} trials: give a smaller \
                 interval",
                r.system, r.seed, r.trials, r.every
            ),
        ));
    }
    let at = |c: &[[f64; SPHERES]], trial: u64| c[((trial / every) as usize).clamp(1, c.len()) - 1];
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let mut rows = Vec::new();
    for (i, &s) in System::ALL.iter().enumerate() {
        let rs: Vec<&RunSummary> = runs.iter().filter(|r| r.system == s).collect();
        if rs.is_empty() {
            continue;
        }
        let c = mean_curve(&rs);
        let d: Vec<f64> = rs.iter().flat_map(|r| drops(r, SPAN)).collect();
        let i10 = ((PERF_AT / every) as usize)
            .saturating_sub(1)
            .min(c.len() - 1);
        let n = rs.len() as u64;
        let mut run_seeds: Vec<u64> = rs.iter().map(|r| r.seed).collect();
        run_seeds.sort_unstable();
        rows.push(SystemRow {
            system: s,
            seeds: run_seeds,
            perf_at_10k: at(&c, PERF_AT.min(trials)),
            final_perf: *c.last().expect("a curve point"),
            lowest_after_10k: std::array::from_fn(|k| {
                c[i10..].iter().map(|p| p[k]).fold(f64::INFINITY, f64::min)
            }),
            trials_to_0_9: std::array::from_fn(|k| reach(&c, every, k, 0.9)),
            goal_contexts_mean: rs.iter().map(|r| r.contexts_total as f64).sum::<f64>()
                / rs.len() as f64,
            goal_contexts_max: rs.iter().map(|r| r.contexts_total).max().unwrap_or(0),
            drop_mean: if d.is_empty() {
                0.0
            } else {
                d.iter().sum::<f64>() / d.len() as f64
            },
            drop_events: d.len(),
            transfers: rs.iter().map(|r| r.transfers).sum::<u64>() / n,
            copies: rs.iter().map(|r| r.copies).sum::<u64>() / n,
            steps: rs.iter().map(|r| r.steps).sum(),
            paper: PAPER[i],
            holds_0_9: holds(&rs, PERF_AT.min(trials)),
        });
    }
    let claims = judge(&rows, trials, every);
    Ok(Table {
        trials,
        every,
        runs: runs.len(),
        seeds,
        steps: runs.iter().map(|r| r.steps).sum(),
        systems: rows,
        claims,
    })
}

/// The claims whose systems are among `rows`.
fn judge(rows: &[SystemRow], trials: u64, every: u64) -> Vec<Claim> {
    let g = |s: System| rows.iter().find(|r| r.system == s);
    let mut out = Vec::new();
    let mut claim = |n: u8, statement: &str, holds: bool, detail: String| {
        out.push(Claim {
            claim: n,
            statement: statement.into(),
            holds,
            detail,
        })
    };
    if let Some(cg) = g(System::CGrail) {
        let ok = (0..SPHERES).all(|k| cg.perf_at_10k[k] >= 0.9 && cg.lowest_after_10k[k] >= 0.9);
        claim(
            1,
            "C-GRAIL >= 0.9 on every goal by trial 10,000 and holding",
            ok,
            format!(
                "at 10k {}; lowest after 10k {}",
                triple(&cg.perf_at_10k),
                triple(&cg.lowest_after_10k)
            ),
        );
    }
    if let (Some(cg), Some(ct), Some(sb)) = (
        g(System::CGrail),
        g(System::CTransfer),
        g(System::SmartCBandit),
    ) {
        let horizon = trials + every;
        let mut ok = true;
        let mut parts = Vec::new();
        for (k, name) in crate::metrics::SPHERE_NAMES.iter().enumerate() {
            let c = cg.trials_to_0_9[k].unwrap_or(u64::MAX);
            let t = ct.trials_to_0_9[k].unwrap_or(horizon);
            let b = sb.trials_to_0_9[k].unwrap_or(horizon);
            ok &= c != u64::MAX && 2 * c <= t && 2 * c <= b;
            parts.push(format!(
                "{name}: {} vs {} / {}",
                fmt_reach(cg.trials_to_0_9[k]),
                fmt_reach(ct.trials_to_0_9[k]),
                fmt_reach(sb.trials_to_0_9[k])
            ));
        }
        claim(
            2,
            "C-GRAIL reaches 0.9 at least 2x sooner than C-Transfer and Smart C-Bandit",
            ok,
            parts.join("; "),
        );
    }
    if let Some(b) = g(System::Bandit) {
        let m = b.final_perf.iter().sum::<f64>() / SPHERES as f64;
        claim(
            3,
            "Bandit final mean performance < 0.7",
            m < 0.7,
            format!("{m:.2}"),
        );
    }
    if let (Some(cg), Some(ct)) = (g(System::CGrail), g(System::CTransfer)) {
        claim(
            4,
            "C-GRAIL <= 32 goal-contexts in every run, C-Transfer > 100",
            cg.goal_contexts_max <= 32 && ct.goal_contexts_mean > 100.0,
            format!(
                "C-GRAIL at most {}, C-Transfer {:.0} on average",
                cg.goal_contexts_max, ct.goal_contexts_mean
            ),
        );
    }
    if let (Some(cg), Some(sb)) = (g(System::CGrail), g(System::SmartCBandit)) {
        claim(
            5,
            "C-GRAIL's drop after a new relevant context < half of Smart C-Bandit's",
            cg.drop_mean < 0.5 * sb.drop_mean,
            format!("{:.3} vs {:.3}", cg.drop_mean, sb.drop_mean),
        );
    }
    out
}

/// Seeds as a range (`0..10`) when they are consecutive, else listed.
pub fn seeds_text(seeds: &[u64]) -> String {
    match (seeds.first(), seeds.last()) {
        (Some(&a), Some(&b)) if b - a + 1 == seeds.len() as u64 => format!("{a}..{}", b + 1),
        _ => seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(","),
    }
}
