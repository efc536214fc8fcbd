//! `cgrail summarize`: what a run learned, from its trial records alone.
//!
//! Per run: the per-goal performance curve ([`crate::metrics`], the one
//! definition of Section IV-B), trials until performance first reaches 0.5
//! and 0.9, when each goal was discovered, its relevant features (the rcf
//! bits the smart context detector set) and contexts, experts created,
//! transfers, and the total learning steps (the sum of every trial's steps).
//! Several runs (seeds) of one experiment add the mean, spread and a
//! bootstrap confidence interval of its curves per trial.
//!
//! # Which runs are seeds of one experiment
//!
//! Runs are grouped ([`group`]) by system *and* every setting: the whole
//! config (world and agent, compared as [`crate::Config::to_toml`], the
//! dump that says each thing one way) and the number of trials requested.
//! Only the runs of one group are pooled, and they must differ in seed:
//! the same run given twice (the same file, or the same system, settings
//! and seed) is an error, since it would count as two seeds. Groups are
//! shown side by side, each labelled by its system and the settings that
//! differ between the groups (`world.max_steps = 700`, array elements as
//! `world.sphere_centres[1][2] = 0.09`), as `cgrail diff` names a changed
//! setting. A group whose runs hold different trials (a cut, damaged or
//! unfinished recording) is aggregated over the curve points every run
//! holds, and [`Aggregate::cut`] says so (also on stderr).
//!
//! # Design
//!
//! Goals are reported by target sphere (left, centre, right), as the metric
//! does, so runs whose goals were discovered in different orders line up.
//! Thresholds are read from the curve after every trial (exact), the
//! printed curve every `every` trials. Spread is the sample standard
//! deviation (n - 1) with min and max; all sums run in file order.
//!
//! A cut or damaged recording is summarised over its intact trials
//! ([`RunSummary::intact`], [`RunSummary::lost`]): every count (attempts,
//! contexts, transfers, steps) is over the intact trials, the curve has no
//! points inside a gap (each 30-attempt window holds the intact attempts),
//! "trials to 0.5 / 0.9" is the first intact point at or above the
//! threshold (so an upper bound when a gap comes before it), and a goal
//! discovered in a lost trial is not attributed to its sphere (its attempts
//! are not counted). Aggregates use the curve points every run has.
//! `cgrail repair` restores the lost trials exactly.
//!
//! The machine formats are stable: JSON is [`Summary`] serialised (its
//! `format` field names the version, `cgrail-summary/2`); CSV has the
//! columns [`CSV_HEADER`], one row per curve point of every run, then for
//! every group with several runs the rows `mean`, `sd`, `min`, `max`,
//! `ci_low`, `ci_high` (the 95% percentile-bootstrap interval of the mean
//! over runs, [`BOOTSTRAP_RESAMPLES`] resamples from a fixed seed, so it is
//! reproducible).
//!
//! The files use each other one way (`tests/modules.rs` checks it):
//! [`group`] (runs grouped by system and settings), `model.rs` (what a
//! summary holds), `text.rs` (its text, CSV and JSON forms), and this
//! file, which computes it.

pub mod group;
mod model;
mod text;

use crate::error::{Error, Result};
use crate::metrics::{self, CurvePoint, SPHERES};
use crate::record::Recording;
use crate::record::reader::ranges_text;

pub use group::{Group, Setting};
pub use model::{
    Aggregate, CSV_HEADER, FORMAT, GoalSummary, Interval, ReachSpread, RunSummary, Spread,
    SpreadPoint, Summary, THRESHOLDS,
};
pub use text::{to_csv, to_json, to_text};

/// Names of the target spheres, by index.
pub use crate::metrics::SPHERE_NAMES;

/// Bootstrap resamples behind each confidence interval.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Seed of the bootstrap's random stream (`Statistics`): fixed, so the same
/// files always give the same intervals.
pub const BOOTSTRAP_SEED: u64 = 0;

/// The default curve spacing for runs of up to `trials` trials: 1,000, or
/// fewer so that there are at least 50 points.
pub fn default_every(trials: u64) -> u64 {
    (trials / 50).clamp(1, 1000)
}

/// Summarise recordings already read; `every` as in [`default_every`] when `None`.
///
/// Refuses the same run given twice ([`group::group`]).
pub fn summarize(recordings: &[Recording], every: Option<u64>) -> Result<Summary> {
    if recordings.is_empty() {
        return Err(Error::Invalid("summarize: no recordings given".into()));
    }
    let (groups, of) = group::group(recordings)?;
    let longest = recordings.iter().map(Recording::end).max().unwrap_or(0);
    let every = every.unwrap_or_else(|| default_every(longest)).max(1);
    let runs: Vec<RunSummary> = recordings
        .iter()
        .zip(&of)
        .map(|(r, &g)| run_summary(r, g, every))
        .collect();
    let aggregates = groups
        .iter()
        .enumerate()
        .map(|(g, grp)| {
            let members: Vec<RunSummary> = runs.iter().filter(|r| r.group == g).cloned().collect();
            (g, grp, members)
        })
        .filter(|(_, _, members)| members.len() > 1)
        .map(|(g, grp, members)| aggregate(g, &grp.label, &members))
        .collect();
    Ok(Summary {
        format: FORMAT,
        window: metrics::WINDOW,
        every,
        groups,
        runs,
        aggregates,
    })
}

fn run_summary(rec: &Recording, group: usize, every: u64) -> RunSummary {
    let records = &rec.records;
    let fine = metrics::curve(records, 1);
    let last = fine.last().map_or([0.0; SPHERES], |p| p.perf);
    let mut goals: Vec<GoalSummary> = (0..SPHERES)
        .map(|s| GoalSummary {
            sphere: s,
            name: SPHERE_NAMES[s],
            goal: None,
            discovered_at: None,
            final_performance: last[s],
            trials_to_0_5: metrics::trials_to_reach(&fine, s, THRESHOLDS[0]),
            trials_to_0_9: metrics::trials_to_reach(&fine, s, THRESHOLDS[1]),
            relevant_features: vec![],
            contexts: 0,
            experts: 0,
            attempts: 0,
            successes: 0,
        })
        .collect();
    // goal index -> sphere, as goals are discovered.
    let mut sphere_of: Vec<Option<usize>> = Vec::new();
    let mut rcf: Vec<u16> = Vec::new();
    let (mut transfers, mut copied, mut steps) = (0u64, 0u64, 0u64);
    for r in records {
        for &(g, s) in &r.discovered_goals {
            let (g, s) = (g as usize, s as usize);
            if sphere_of.len() <= g {
                sphere_of.resize(g + 1, None);
                rcf.resize(g + 1, 0);
            }
            if s < SPHERES {
                sphere_of[g] = Some(s);
                if goals[s].goal.is_none() {
                    goals[s].goal = Some(g as u8);
                    goals[s].discovered_at = Some(r.trial);
                }
            }
        }
        let sphere = |g: u8| sphere_of.get(g as usize).copied().flatten();
        for &(g, bits) in &r.rcf_added {
            if let Some(x) = rcf.get_mut(g as usize) {
                *x |= bits;
            }
        }
        for c in &r.new_contexts {
            if let Some(s) = sphere(c.goal) {
                goals[s].contexts += 1;
                goals[s].experts += c.experts.len() as u64;
            }
        }
        if let Some(s) = r.goal.and_then(sphere) {
            goals[s].attempts += 1;
            goals[s].successes += u64::from(r.success);
        }
        if let Some(t) = &r.transfer {
            transfers += 1;
            copied += u64::from(t.copied);
        }
        steps += u64::from(r.steps);
    }
    for (g, s) in sphere_of.iter().enumerate() {
        if let Some(s) = s {
            goals[*s].relevant_features = (0..9u8).filter(|b| rcf[g] >> b & 1 == 1).collect();
        }
    }
    let contexts_created = records.iter().map(|r| r.new_contexts.len() as u64).sum();
    let experts_created = records
        .iter()
        .flat_map(|r| &r.new_contexts)
        .map(|c| c.experts.len() as u64)
        .sum();
    RunSummary {
        file: rec.path.clone(),
        system: rec.header.system_name().to_string(),
        outside: rec.header.is_open(),
        seed: rec.header.spec.seed,
        group,
        trials: rec.trials(),
        requested: rec.header.spec.trials,
        intact: rec.intact(),
        lost: rec.lost.clone(),
        cgrail_version: rec.header.cgrail_version.clone(),
        warning: rec.warning(),
        goals,
        contexts_created,
        experts_created,
        transfers,
        transfers_copied: copied,
        learning_steps: steps,
        curve: sample(&fine, every),
        eval: None,
    }
}

/// Points of an every-trial curve at multiples of `every` (and the last).
pub fn sample(fine: &[CurvePoint], every: u64) -> Vec<CurvePoint> {
    fine.iter()
        .enumerate()
        .filter(|(i, p)| p.trials % every == 0 || *i + 1 == fine.len())
        .map(|(_, p)| *p)
        .collect()
}

/// The percentile bootstrap of the mean: `resamples` index sets (drawn
/// once per aggregate, shared by every point and goal) of the runs, with
/// replacement; the interval holds the middle 95% of the resampled means.
fn bootstrap_ci(values: &[f64], resamples: &[Vec<usize>]) -> Interval {
    let mut means: Vec<f64> = resamples
        .iter()
        .map(|idx| idx.iter().map(|&i| values[i]).sum::<f64>() / idx.len() as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    let b = means.len();
    let low = means[(b as f64 * 0.025) as usize];
    let high = means[((b as f64 * 0.975).ceil() as usize).saturating_sub(1)];
    Interval { low, high }
}

fn resample_sets(n: usize) -> Vec<Vec<usize>> {
    let mut rng = crate::rng::Stream::new(BOOTSTRAP_SEED, crate::rng::StreamId::Statistics);
    (0..BOOTSTRAP_RESAMPLES)
        .map(|_| (0..n).map(|_| rng.below(n as u64) as usize).collect())
        .collect()
}

fn aggregate(group: usize, label: &str, runs: &[RunSummary]) -> Aggregate {
    let sets = resample_sets(runs.len());
    // Only points every run has at the same trial count (a damaged run has
    // none inside its gaps).
    let has = |r: &RunSummary, t: u64| r.curve.binary_search_by_key(&t, |p| p.trials).ok();
    let curve: Vec<SpreadPoint> = runs[0]
        .curve
        .iter()
        .map(|p| p.trials)
        .filter_map(|t| {
            runs.iter()
                .map(|r| has(r, t).map(|i| r.curve[i]))
                .collect::<Option<Vec<CurvePoint>>>()
        })
        .map(|points| {
            let vals: Vec<Vec<f64>> = (0..SPHERES)
                .map(|s| points.iter().map(|p| p.perf[s]).collect())
                .collect();
            SpreadPoint {
                trials: points[0].trials,
                perf: vals.iter().map(|v| Spread::of(v)).collect(),
                ci: vals.iter().map(|v| bootstrap_ci(v, &sets)).collect(),
            }
        })
        .collect();
    let mut reach = Vec::new();
    for s in 0..SPHERES {
        for (k, &threshold) in THRESHOLDS.iter().enumerate() {
            let v: Vec<f64> = runs
                .iter()
                .filter_map(|r| {
                    let g = &r.goals[s];
                    if k == 0 {
                        g.trials_to_0_5
                    } else {
                        g.trials_to_0_9
                    }
                })
                .map(|t| t as f64)
                .collect();
            reach.push(ReachSpread {
                sphere: s,
                threshold,
                reached: v.len(),
                trials: (!v.is_empty()).then(|| Spread::of(&v)),
            });
        }
    }
    let up_to = curve.last().map_or(0, |p| p.trials);
    Aggregate {
        group,
        label: label.to_string(),
        system: runs[0].system.clone(),
        runs: runs.len(),
        up_to,
        cut: cut_note(runs, up_to, curve.len()),
        curve,
        reach,
    }
}

/// What [`Aggregate::cut`] says: `None` when every run holds every point.
fn cut_note(runs: &[RunSummary], up_to: u64, points: usize) -> Option<String> {
    let last = |r: &RunSummary| r.curve.last().map_or(0, |p| p.trials);
    let longest = runs.iter().map(last).max().unwrap_or(0);
    let most = runs.iter().map(|r| r.curve.len()).max().unwrap_or(0);
    if up_to == longest && points == most {
        return None;
    }
    let mut note = if points == 0 {
        "no curve point is held by every run, so there is no mean curve".to_string()
    } else {
        format!("the mean curve is cut to the points every run holds (up to trial {up_to})")
    };
    let short: Vec<String> = runs
        .iter()
        .filter(|r| last(r) < longest || !r.lost.is_empty())
        .map(|r| {
            let mut x = format!("{} holds {} trials", r.file.display(), r.trials);
            if !r.lost.is_empty() {
                x += &format!(" (lost {})", ranges_text(&r.lost));
            }
            x
        })
        .collect();
    if !short.is_empty() {
        note += &format!(
            ": {}; the longest goes to trial {longest}",
            short.join(", ")
        );
    }
    Some(note)
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bootstrap_interval_brackets_the_mean_and_is_reproducible() {
        let v = [0.1, 0.5, 0.9, 0.3, 0.7];
        let sets = resample_sets(v.len());
        assert_eq!(sets.len(), BOOTSTRAP_RESAMPLES);
        assert_eq!(sets, resample_sets(v.len()));
        let ci = bootstrap_ci(&v, &sets);
        let mean = v.iter().sum::<f64>() / 5.0;
        assert!(ci.low < mean && mean < ci.high, "{ci:?}");
        assert!(ci.low >= 0.1 && ci.high <= 0.9);
        // Identical runs: no uncertainty.
        assert_eq!(
            bootstrap_ci(&[0.4; 5], &sets),
            Interval {
                low: 0.4,
                high: 0.4
            }
        );
    }

    #[test]
    fn spread_is_the_sample_sd() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, 2.5);
        assert_eq!(s.sd, libm::sqrt(5.0 / 3.0));
        assert_eq!((s.min, s.max), (1.0, 4.0));
        assert_eq!(Spread::of(&[7.0]).sd, 0.0);
    }

    #[test]
    fn default_every_gives_at_least_50_points_up_to_1000() {
        assert_eq!(default_every(50_000), 1000);
        assert_eq!(default_every(400), 8);
        assert_eq!(default_every(10), 1);
        assert_eq!(default_every(10_000_000), 1000);
    }

    #[test]
    fn sample_keeps_multiples_and_the_last_point() {
        let fine: Vec<CurvePoint> = (1..=7)
            .map(|t| CurvePoint {
                trials: t,
                perf: [t as f64; 3],
            })
            .collect();
        let s: Vec<u64> = sample(&fine, 3).iter().map(|p| p.trials).collect();
        assert_eq!(s, vec![3, 6, 7]);
    }
}
