//! One row per trial, in trial order: the CSV columns and JSON lines of
//! the module doc, and what every export of the trials adds to them
//! ([`Tracker`]).

use std::collections::BTreeMap;

use serde_json::{Value, json};

use crate::experiment::{Outcome, TrialRecord};
use crate::metrics::Performance;
use crate::record::Recording;
use crate::sim::N_SPHERES;

/// The CSV columns, in order.
pub const CSV_COLUMNS: [&str; 26] = [
    "trial",
    "context",
    "goal",
    "sphere",
    "arm",
    "expert",
    "prior",
    "posterior",
    "delta_c",
    "goal_value",
    "transfer_teacher",
    "transfer_copied",
    "outcome",
    "object",
    "success",
    "steps",
    "new_contexts",
    "rcf_added",
    "discovered_sphere",
    "noise_sd",
    "contexts_total",
    "experts_total",
    "perf_left",
    "perf_centre",
    "perf_right",
    "state_digest",
];

/// The columns an outside agent's trials do not have (what C-GRAIL's
/// agent decides: its predictions, values, contexts, experts, noise): in an
/// outside agent's recording they are empty in CSV, null in JSON lines and
/// in `cgrail.read`'s table, never a 0 that reads as a value.
pub const OWN_ONLY_COLUMNS: [&str; 8] = [
    "prior",
    "posterior",
    "delta_c",
    "goal_value",
    "new_contexts",
    "noise_sd",
    "contexts_total",
    "experts_total",
];

/// The `outcome` column of trial `r` of a recording: [`outcome_parts`],
/// and `abandoned` for an outside agent's episode that was reset before it
/// ended (its view reads as a time-out of fewer than `world.max_steps`
/// steps).
pub fn outcome_text(header: &crate::record::RecordingHeader, r: &TrialRecord) -> &'static str {
    if header.is_open()
        && r.outcome == Outcome::Timeout
        && r.steps < header.spec.config.world.max_steps
    {
        return "abandoned";
    }
    outcome_parts(r.outcome).0
}

/// The CSV's `outcome` and `object` columns of a trial's outcome: what
/// ended it, and which sphere or obstacle (none for a time-out).
pub fn outcome_parts(o: Outcome) -> (&'static str, Option<u8>) {
    match o {
        Outcome::Sphere(i) => ("sphere", Some(i)),
        Outcome::Obstacle(i) => ("obstacle", Some(i)),
        Outcome::Timeout => ("timeout", None),
    }
}

/// The CSV's `rcf_added` column: the `goal:bits` pairs, separated by spaces.
pub fn rcf_text(rcf_added: &[(u8, u16)]) -> String {
    rcf_added
        .iter()
        .map(|(g, b)| format!("{g}:{b}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The CSV's `state_digest` column: 16 hexadecimal digits.
pub fn digest_text(digest: u64) -> String {
    format!("{digest:016x}")
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// What the CSV and JSON exports add to each trial, computed in trial
/// order: the target sphere of each goal, as discovered so far, and the
/// running Section IV-B performance. Other exports of the trials (the
/// Python package's Arrow tables) use it so that every export agrees.
pub struct Tracker {
    perf: Performance,
    goal_sphere: BTreeMap<u8, u8>,
}

impl Default for Tracker {
    fn default() -> Self {
        Self::new()
    }
}

impl Tracker {
    /// Before trial 0.
    pub fn new() -> Self {
        Tracker {
            perf: Performance::new(),
            goal_sphere: BTreeMap::new(),
        }
    }
    /// Take the next trial's record (in trial order); the performance
    /// (left, centre, right) after it.
    pub fn observe(&mut self, r: &TrialRecord) -> [f64; N_SPHERES] {
        for &(g, s) in &r.discovered_goals {
            self.goal_sphere.insert(g, s);
        }
        self.perf.observe(r);
        self.perf.values()
    }
    /// The target sphere of `goal`, once discovered.
    pub fn sphere(&self, goal: Option<u8>) -> Option<u8> {
        goal.and_then(|g| self.goal_sphere.get(&g).copied())
    }
}

/// One CSV row per trial, with the header [`CSV_COLUMNS`] (an outside
/// agent's: [`OWN_ONLY_COLUMNS`] empty, `abandoned` outcomes).
pub fn to_csv(rec: &Recording) -> String {
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    let mut tr = Tracker::new();
    let own = !rec.header.is_open();
    let mine = |x: String| if own { x } else { String::new() };
    for r in &rec.records {
        let perf = tr.observe(r);
        let (_, object) = outcome_parts(r.outcome);
        let row = [
            r.trial.to_string(),
            r.context.to_string(),
            opt(r.goal),
            opt(tr.sphere(r.goal)),
            r.arm.to_string(),
            opt(r.expert),
            mine(r.prior.to_string()),
            mine(r.posterior.to_string()),
            mine(r.delta_c.to_string()),
            mine(r.goal_value.to_string()),
            opt(r.transfer.as_ref().map(|t| t.teacher)),
            opt(r.transfer.as_ref().map(|t| t.copied)),
            outcome_text(&rec.header, r).to_string(),
            opt(object),
            r.success.to_string(),
            r.steps.to_string(),
            mine(r.new_contexts.len().to_string()),
            rcf_text(&r.rcf_added),
            opt(r.discovered_goals.first().map(|&(_, s)| s)),
            mine(r.noise_sd.to_string()),
            mine(r.contexts_total.to_string()),
            mine(r.experts_total.to_string()),
            perf[0].to_string(),
            perf[1].to_string(),
            perf[2].to_string(),
            digest_text(r.state_digest),
        ];
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// One JSON object per line per trial: the record's fields plus `perf_*`
/// (an outside agent's: [`OWN_ONLY_COLUMNS`] null, and its `outcome` says
/// `"abandoned"` for an episode reset before it ended).
pub fn to_jsonl(rec: &Recording) -> String {
    let mut out = String::new();
    let mut tr = Tracker::new();
    for r in &rec.records {
        let perf = tr.observe(r);
        let mut v = serde_json::to_value(r).expect("a trial record is JSON");
        if let Value::Object(m) = &mut v {
            if rec.header.is_open() {
                for k in OWN_ONLY_COLUMNS {
                    m.insert(k.into(), Value::Null);
                }
                if outcome_text(&rec.header, r) == "abandoned" {
                    m.insert("outcome".into(), json!("abandoned"));
                }
            }
            m.insert("perf_left".into(), json!(perf[0]));
            m.insert("perf_centre".into(), json!(perf[1]));
            m.insert("perf_right".into(), json!(perf[2]));
        }
        out.push_str(&v.to_string());
        out.push('\n');
    }
    out
}
