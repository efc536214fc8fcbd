//! What the figures share besides their drawing tools: the goals' markers
//! and names, the performance axis's caption, the options and panels of
//! the learning curves, and the spread of a goal's curve over seeds.

use super::svg::Marker;
use crate::metrics::{CurvePoint, SPHERES, WINDOW};

/// Markers of the three goals (left, centre, right sphere) in every figure.
pub(super) const GOAL_MARKERS: [Marker; SPHERES] =
    [Marker::Circle, Marker::Square, Marker::Triangle];

/// Names of the three goals by target sphere.
pub const GOAL_NAMES: [&str; SPHERES] = [
    "goal 1 (left sphere)",
    "goal 2 (centre sphere)",
    "goal 3 (right sphere)",
];

/// What the performance axis means (Section IV-B; [`crate::metrics`]).
pub(super) fn performance_caption() -> String {
    format!(
        "performance: success over the last {WINDOW} attempts per context, mean over contexts \
         (a context: one of the 8 settings of the goal's own three obstacles)"
    )
}

/// Options shared by the learning-curve figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PlotOptions {
    /// Draw the trial axis on a log scale (ticks at powers of ten), which
    /// spreads out the early trials where the curves rise (default: `false`).
    pub log_trials: bool,
}

/// One panel of [`learning_curves_svg`](super::learning_curves_svg): a group of runs with the same
/// system and settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// What the group is (its system and the settings that differ).
    pub label: String,
    /// The seeds of its runs, in the order of `curves`.
    pub seeds: Vec<u64>,
    /// The learning curve of each run.
    pub curves: Vec<Vec<CurvePoint>>,
    /// The eval curve of each run (`cgrail summarize --eval`), or empty.
    pub evals: Vec<Vec<CurvePoint>>,
}

/// Mean, min and max over seeds of one goal's curve, point by point, at
/// the trial counts every curve has (a cut or damaged run has fewer).
pub fn spread(seeds: &[Vec<CurvePoint>], sphere: usize) -> Vec<(u64, f64, f64, f64)> {
    let Some(first) = seeds.first() else {
        return vec![];
    };
    first
        .iter()
        .filter_map(|p| {
            let vals: Vec<f64> = seeds
                .iter()
                .map(|c| {
                    c.binary_search_by_key(&p.trials, |q| q.trials)
                        .ok()
                        .map(|i| c[i].perf[sphere])
                })
                .collect::<Option<Vec<f64>>>()?;
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Some((p.trials, mean, lo, hi))
        })
        .collect()
}
