//! What a summary holds ([`Summary`]): each run's goals and curve, and
//! each group's aggregates with their spreads and intervals; its JSON
//! format tag and CSV columns. Below the driver (`mod.rs`) and the text
//! forms (`text.rs`), which both use it.

use std::path::PathBuf;

use serde::Serialize;

use super::group::Group;
use crate::metrics::CurvePoint;
use crate::record::TrialRange;

/// Version tag of the JSON format (2: runs are grouped by system and
/// settings; `groups`, `runs[].group` and the aggregates' `group`, `label`,
/// `up_to` and `cut`).
pub const FORMAT: &str = "cgrail-summary/2";

/// The CSV columns (`group`: the label of the run's group).
pub const CSV_HEADER: &str = "series,system,seed,trials,left,centre,right,group";

/// Performance thresholds reported as "trials to reach".
pub const THRESHOLDS: [f64; 2] = [0.5, 0.9];

/// One goal (target sphere) of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalSummary {
    /// Target sphere index (0 left, 1 centre, 2 right).
    pub sphere: usize,
    /// `left`, `centre` or `right`.
    pub name: &'static str,
    /// The agent's goal index for this sphere, once discovered.
    pub goal: Option<u8>,
    /// The trial in which it was discovered.
    pub discovered_at: Option<u64>,
    /// Performance after the last trial.
    pub final_performance: f64,
    /// Trials until performance reached 0.5 and held it for 1,000 trials
    /// ([`crate::metrics::trials_to_reach`]; `None`: never).
    pub trials_to_0_5: Option<u64>,
    /// Trials until performance reached 0.9 and held it for 1,000 trials
    /// (`None`: never).
    pub trials_to_0_9: Option<u64>,
    /// Obstacle features (0..9) found relevant (rcf bits set), ascending.
    pub relevant_features: Vec<u8>,
    /// Goal-specific contexts created.
    pub contexts: u64,
    /// Experts created for it.
    pub experts: u64,
    /// Trials that selected it.
    pub attempts: u64,
    /// Of those, trials that achieved it.
    pub successes: u64,
}

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The file.
    pub file: PathBuf,
    /// The system (an outside agent's own name when [`RunSummary::outside`]).
    pub system: String,
    /// An outside agent's recording ([`crate::record::outside`]): a goal is
    /// "discovered" by the first episode that declares it, and it has no
    /// contexts, experts or transfers of cgrail's. Only written when true.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub outside: bool,
    /// The seed.
    pub seed: u64,
    /// Index of its group in [`Summary::groups`].
    pub group: usize,
    /// Intact trials summarised.
    pub trials: u64,
    /// Trials the run asked for.
    pub requested: u64,
    /// The intact trial ranges summarised (end exclusive).
    pub intact: Vec<TrialRange>,
    /// Trial ranges the file should hold but lost to damage or a cut; the
    /// metrics are computed on the intact trials only.
    pub lost: Vec<TrialRange>,
    /// The cgrail version that recorded it.
    pub cgrail_version: String,
    /// A cut or unfinished recording's warning.
    pub warning: Option<String>,
    /// Per target sphere.
    pub goals: Vec<GoalSummary>,
    /// Contexts created, all goals.
    pub contexts_created: u64,
    /// Experts created, all goals.
    pub experts_created: u64,
    /// Trials with transfer learning.
    pub transfers: u64,
    /// Of those, transfers whose teacher's parameters were copied.
    pub transfers_copied: u64,
    /// The sum of every trial's steps.
    pub learning_steps: u64,
    /// The performance curve, every [`Summary::every`] trials.
    pub curve: Vec<CurvePoint>,
    /// With `summarize --eval`: the eval curve (`cgrail eval
    /// --checkpoints`: each sphere's success over all 512 contexts at every
    /// checkpoint and the end); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eval: Option<Vec<CurvePoint>>,
}

/// Mean and spread of one quantity over runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one run).
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `v` (not empty).
    pub fn of(v: &[f64]) -> Self {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let ss: f64 = v.iter().map(|x| (x - mean) * (x - mean)).sum();
        let sd = if v.len() > 1 {
            libm::sqrt(ss / (n - 1.0))
        } else {
            0.0
        };
        Spread {
            mean,
            sd,
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// A bootstrap confidence interval of a mean over runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// One aggregated curve point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpreadPoint {
    /// Trials done.
    pub trials: u64,
    /// Per target sphere.
    pub perf: Vec<Spread>,
    /// Per target sphere: the 95% bootstrap confidence interval of the mean.
    pub ci: Vec<Interval>,
}

/// Trials to a threshold over runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReachSpread {
    /// Target sphere.
    pub sphere: usize,
    /// The threshold.
    pub threshold: f64,
    /// Runs that reached it.
    pub reached: usize,
    /// Over the runs that reached it (`None` if none did).
    pub trials: Option<Spread>,
}

/// The runs of one group (seeds of one system and settings) together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aggregate {
    /// Index of the group in [`Summary::groups`].
    pub group: usize,
    /// The group's label ([`Group::label`]).
    pub label: String,
    /// The system all these runs are of.
    pub system: String,
    /// Number of runs.
    pub runs: usize,
    /// The last point of the aggregated curve (trials).
    pub up_to: u64,
    /// When the runs hold different trials (a cut, damaged or unfinished
    /// recording): that the curve was cut to the points every run holds,
    /// and which runs hold fewer; `None` when every run holds every point.
    pub cut: Option<String>,
    /// Mean and spread per curve point (over the points all runs have).
    pub curve: Vec<SpreadPoint>,
    /// Trials to each threshold, per sphere.
    pub reach: Vec<ReachSpread>,
}

/// The whole summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Format version, [`FORMAT`].
    pub format: &'static str,
    /// The metric's window (attempts per goal and context).
    pub window: u32,
    /// Trials between two curve points.
    pub every: u64,
    /// Runs with the same system and settings, in order of first appearance.
    pub groups: Vec<Group>,
    /// One entry per file, in the order given.
    pub runs: Vec<RunSummary>,
    /// Mean, spread and bootstrap confidence intervals per group that has
    /// more than one run, in group order.
    pub aggregates: Vec<Aggregate>,
}
