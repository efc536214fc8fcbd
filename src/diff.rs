//! Comparing two recordings (`cgrail diff`).
//!
//! [`diff`] aligns the decoded records of two recordings on trial index and
//! reports the settings that differ (system, seed, trials, every config
//! field by dotted path; not the checkpoint policy, which changes no result), the first divergent trial
//! and field, how many trials differ, and what that did to the learning
//! curves ([`crate::metrics`]): per goal, the final performance of each,
//! the largest gap and where, and trials to 0.5 and 0.9 of each. Provenance
//! (cgrail version, target) is shown but never counts as a difference.
//!
//! A cut or damaged recording is compared over the trials both files hold
//! (`common`); the trials either lost are listed (`lost`), and the curves'
//! effect is computed on the common trials only. Two files are identical
//! only when they hold the same trials and neither lost any.
//!
//! # Design
//!
//! Two trial records are compared field by field by
//! [`crate::compare::first_field_difference`], as `replay` and
//! `record --resume` compare them.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Serialize;
use serde_json::Value;

use crate::compare::{CONTEXT_TRIALS, FieldDifference, describe, first_field_difference};
use crate::experiment::TrialRecord;
use crate::metrics;
use crate::record::{Recording, TrialRange};

/// A setting that differs between two recordings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettingDifference {
    /// `system`, `seed`, `trials`, or a config field's dotted path, e.g.
    /// `agent.actor_lr`. (Checkpoint spacing changes no result and is not compared.)
    pub key: String,
    /// The value in A (`null` when absent).
    pub a: Option<String>,
    /// The value in B.
    pub b: Option<String>,
}

/// The first trial where two recordings' records differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialDivergence {
    /// The trial index.
    pub trial: u64,
    /// The first differing field (`a` in A, `b` in B).
    pub field: FieldDifference,
    /// A's decisions just before it (up to [`CONTEXT_TRIALS`]).
    pub before: Vec<TrialRecord>,
    /// The target sphere of each goal index A discovered before it
    /// (`u8::MAX`: not seen), to name the goals of `before`.
    pub goal_spheres: Vec<u8>,
}

/// What the divergence did to one goal's learning curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalEffect {
    /// Target sphere (0 left, 1 centre, 2 right).
    pub sphere: usize,
    /// `left`, `centre` or `right`.
    pub name: &'static str,
    /// Performance after the last common trial, in A.
    pub final_a: f64,
    /// ... and in B.
    pub final_b: f64,
    /// `final_b - final_a`.
    pub delta: f64,
    /// The largest `|B - A|` over the common trials...
    pub max_abs_delta: f64,
    /// ...and the trial count where it occurs (first such).
    pub max_at: u64,
    /// Trials to performance 0.5 in A and in B (`None`: never).
    pub to_0_5: (Option<u64>, Option<u64>),
    /// Trials to performance 0.9 in A and in B.
    pub to_0_9: (Option<u64>, Option<u64>),
}

/// The result of comparing two recordings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiffReport {
    /// File A.
    pub a: PathBuf,
    /// File B.
    pub b: PathBuf,
    /// Warnings about cut or unfinished recordings.
    pub warnings: Vec<String>,
    /// Provenance of A and B (`cgrail <version> on <target>`): shown, not compared.
    pub provenance: (String, String),
    /// Settings that differ (system, seed, trials, config fields).
    pub settings: Vec<SettingDifference>,
    /// Intact trials in A and in B.
    pub trials: (u64, u64),
    /// Trials both hold (the ones compared).
    pub common: u64,
    /// Trial ranges A and B lost to damage or a cut (end exclusive).
    pub lost: (Vec<TrialRange>, Vec<TrialRange>),
    /// The first divergent trial in the common range, if any.
    pub first_divergence: Option<TrialDivergence>,
    /// Trials in the common range whose records differ.
    pub differing_trials: u64,
    /// Per-goal effect on the learning curves (when any record differs).
    pub curves: Vec<GoalEffect>,
}

impl DiffReport {
    /// Identical settings and records, the same trials in both, none lost.
    pub fn identical(&self) -> bool {
        self.settings.is_empty()
            && self.first_divergence.is_none()
            && self.trials.0 == self.trials.1
            && self.common == self.trials.0
            && self.lost.0.is_empty()
            && self.lost.1.is_empty()
    }
}

/// Compare recordings `a` and `b` (decoded records aligned on trial index;
/// trials that one of them lost to damage are left out of the comparison).
pub fn diff(a: &Recording, b: &Recording) -> DiffReport {
    let settings = settings_difference(a, b);
    // The trials both hold, in order.
    let mut common: Vec<(&TrialRecord, &TrialRecord)> = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < a.records.len() && j < b.records.len() {
        let (x, y) = (&a.records[i], &b.records[j]);
        match x.trial.cmp(&y.trial) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                common.push((x, y));
                i += 1;
                j += 1;
            }
        }
    }
    let mut first = None;
    let mut differing = 0;
    for (x, y) in &common {
        if let Some(field) = first_field_difference(x, y) {
            differing += 1;
            if first.is_none() {
                let t = x.trial;
                let before = a
                    .records
                    .iter()
                    .filter(|r| r.trial < t && r.trial + CONTEXT_TRIALS as u64 >= t)
                    .cloned()
                    .collect();
                first = Some(TrialDivergence {
                    trial: t,
                    field,
                    before,
                    goal_spheres: crate::compare::goal_spheres_before(&a.records, t),
                });
            }
        }
    }
    let curves = if first.is_some() {
        let (ca, cb): (Vec<TrialRecord>, Vec<TrialRecord>) = common
            .iter()
            .map(|(x, y)| ((*x).clone(), (*y).clone()))
            .unzip();
        curve_effects(&ca, &cb)
    } else {
        vec![]
    };
    let prov = |r: &Recording| {
        let target = r
            .header
            .provenance
            .get("target")
            .map_or("unknown", |s| s.as_str());
        format!("cgrail {} on {target}", r.header.cgrail_version)
    };
    DiffReport {
        a: a.path.clone(),
        b: b.path.clone(),
        warnings: [a.warning(), b.warning()].into_iter().flatten().collect(),
        provenance: (prov(a), prov(b)),
        settings,
        trials: (a.trials(), b.trials()),
        common: common.len() as u64,
        lost: (a.lost.clone(), b.lost.clone()),
        first_divergence: first,
        differing_trials: differing,
        curves,
    }
}

fn settings_difference(a: &Recording, b: &Recording) -> Vec<SettingDifference> {
    let flat = |r: &Recording| {
        let h = &r.header;
        let mut m = BTreeMap::new();
        m.insert("system".to_string(), h.system_name().to_string());
        m.insert("seed".to_string(), h.spec.seed.to_string());
        m.insert("trials".to_string(), h.spec.trials.to_string());
        m.extend(h.spec.config.settings());
        m
    };
    let (ma, mb) = (flat(a), flat(b));
    let keys: std::collections::BTreeSet<&String> = ma.keys().chain(mb.keys()).collect();
    // Run settings first, then config fields in sorted order.
    let order = ["system", "seed", "trials"];
    let mut out: Vec<SettingDifference> = Vec::new();
    let mut push = |k: &str| {
        let (x, y) = (ma.get(k), mb.get(k));
        if x != y {
            out.push(SettingDifference {
                key: k.to_string(),
                a: x.cloned(),
                b: y.cloned(),
            });
        }
    };
    for k in order {
        push(k);
    }
    for k in keys {
        if !order.contains(&k.as_str()) {
            push(k);
        }
    }
    out
}

fn curve_effects(a: &[TrialRecord], b: &[TrialRecord]) -> Vec<GoalEffect> {
    let (ca, cb) = (metrics::curve(a, 1), metrics::curve(b, 1));
    (0..metrics::SPHERES)
        .map(|s| {
            let mut max_abs = 0.0;
            let mut max_at = 0;
            for (p, q) in ca.iter().zip(&cb) {
                let d = (q.perf[s] - p.perf[s]).abs();
                if d > max_abs {
                    max_abs = d;
                    max_at = p.trials;
                }
            }
            let fa = ca.last().map_or(0.0, |p| p.perf[s]);
            let fb = cb.last().map_or(0.0, |p| p.perf[s]);
            let reach = |t| {
                (
                    metrics::trials_to_reach(&ca, s, t),
                    metrics::trials_to_reach(&cb, s, t),
                )
            };
            GoalEffect {
                sphere: s,
                name: crate::summary::SPHERE_NAMES[s],
                final_a: fa,
                final_b: fb,
                delta: fb - fa,
                max_abs_delta: max_abs,
                max_at,
                to_0_5: reach(0.5),
                to_0_9: reach(0.9),
            }
        })
        .collect()
}

/// The report as text for people.
pub fn to_text(r: &DiffReport) -> String {
    let (a, b) = (r.a.display(), r.b.display());
    let mut o = format!("A: {a} ({})\nB: {b} ({})\n", r.provenance.0, r.provenance.1);
    if r.identical() {
        o += &format!(
            "identical: the same settings and the same {} trial records\n",
            r.trials.0
        );
        return o;
    }
    let show = |x: &Option<String>| x.clone().unwrap_or_else(|| "(absent)".into());
    if r.settings.is_empty() {
        o += "settings: identical\n";
    } else {
        o += "settings (A -> B):\n";
        for s in &r.settings {
            o += &format!("  {}: {} -> {}\n", s.key, show(&s.a), show(&s.b));
        }
    }
    for (name, lost) in [("A", &r.lost.0), ("B", &r.lost.1)] {
        if !lost.is_empty() {
            o += &format!(
                "{name} lost trials {} (cut or damaged: `cgrail doctor` shows where)\n",
                crate::record::reader::ranges_text(lost)
            );
        }
    }
    if r.trials.0 != r.trials.1 || r.common != r.trials.0 {
        o += &format!(
            "trials: A has {}, B has {}; comparing the {} both hold\n",
            r.trials.0, r.trials.1, r.common
        );
    }
    match &r.first_divergence {
        None => o += "trial records: identical over the common trials\n",
        Some(d) => {
            o += &format!(
                "first divergent trial: {}, field `{}`: A {}, B {}\n",
                d.trial, d.field.path, d.field.a, d.field.b
            );
            for x in &d.before {
                o += &format!("  before it (A): {}\n", describe(x, &d.goal_spheres));
            }
            o += &format!("differing trials: {} of {}\n", r.differing_trials, r.common);
            o += "learning curves (performance per goal, B - A):\n";
            o += "  goal    final A  final B  delta    max |B-A| (at trial)  to 0.5 A -> B      to 0.9 A -> B\n";
            let t = |x: Option<u64>| x.map_or("never".to_string(), |v| v.to_string());
            for g in &r.curves {
                let gap = format!("{:.3} ({})", g.max_abs_delta, g.max_at);
                let half = format!("{} -> {}", t(g.to_0_5.0), t(g.to_0_5.1));
                let most = format!("{} -> {}", t(g.to_0_9.0), t(g.to_0_9.1));
                o += &format!(
                    "  {:<7} {:<8.3} {:<8.3} {:<+8.3} {gap:<21} {half:<18} {most}\n",
                    g.name, g.final_a, g.final_b, g.delta,
                );
            }
        }
    }
    o
}

/// The `format` tag of [`to_json`].
pub const FORMAT: &str = "cgrail-diff/1";

/// The report as one JSON object: `format` ([`FORMAT`]), the [`DiffReport`]
/// fields and `identical`.
pub fn to_json(r: &DiffReport) -> String {
    let mut v = serde_json::to_value(r).expect("a report serialises");
    v["identical"] = Value::from(r.identical());
    let mut out = serde_json::Map::new();
    out.insert("format".into(), Value::from(FORMAT));
    if let Value::Object(fields) = v {
        out.extend(fields);
    }
    Value::Object(out).to_string()
}
