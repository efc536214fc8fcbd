//! Golden learning curves: a change to the learning dynamics shows up here as
//! a reviewed diff of curves.
//!
//! For each system, a short fixed-seed run is recorded through the library,
//! read back, summarised ([`cgrail::summary`], the one performance metric)
//! and compared with `golden/<system>.snap`: the per-goal curve every
//! [`EVERY`] trials (rounded to 4 decimals, one line per point so a diff
//! reads as a curve), the counts (goals and when they were discovered,
//! relevant features, contexts, experts, transfers, learning steps), and two
//! digests: blake3 over every decoded record (postcard) and the last trial's
//! chained state digest. The snapshot's `info` names the command that makes
//! the same run.
//!
//! CI runs with `INSTA_UPDATE=no`: a mismatch fails. To accept an intended
//! change, run `.ci/regen-golden` (it also re-records `fixtures/`) and add a
//! CHANGELOG "Semantic changes" line saying why the curves moved.

use serde::Serialize;

use cgrail::agent::System;
use cgrail::experiment::RunSpec;
use cgrail::record::{self, CheckpointPolicy, RecordPlan};

use crate::util::TempDir;

/// Trials per golden run.
pub const TRIALS: u64 = 5000;
/// Seed of every golden run.
pub const SEED: u64 = 0;
/// Trials between two curve points.
pub const EVERY: u64 = 250;

#[derive(Serialize)]
struct Goal {
    sphere: &'static str,
    discovered_at: Option<u64>,
    final_performance: f64,
    trials_to_0_5: Option<u64>,
    trials_to_0_9: Option<u64>,
    relevant_features: Vec<u8>,
    contexts: u64,
    experts: u64,
    attempts: u64,
    successes: u64,
}

#[derive(Serialize)]
struct Golden {
    system: String,
    seed: u64,
    trials: u64,
    goals: Vec<Goal>,
    contexts_created: u64,
    experts_created: u64,
    transfers: u64,
    transfers_copied: u64,
    learning_steps: u64,
    /// "trials: left centre right".
    curve: Vec<String>,
    records_digest: String,
    final_state_digest: String,
}

fn round4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

/// blake3 over the postcard encoding of every record, in order.
pub fn records_digest(records: &[cgrail::experiment::TrialRecord]) -> String {
    let mut h = blake3::Hasher::new();
    for r in records {
        h.update(&postcard::to_stdvec(r).expect("a record encodes"));
    }
    h.finalize().to_hex().to_string()
}

fn golden(system: System) {
    let t = TempDir::new(&format!("golden-{system}"));
    let plan = RecordPlan {
        spec: RunSpec {
            system,
            seed: SEED,
            trials: TRIALS,
            config: cgrail::Config::default(),
        },
        output: t.path("run.mcap"),
        force: false,
        checkpoints: CheckpointPolicy::default(),
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    record::record(&plan, &stop, &mut |_, _| {}).unwrap();
    let rec = record::read(&plan.output).unwrap();
    assert!(rec.is_complete());
    let s = cgrail::summary::summarize(std::slice::from_ref(&rec), Some(EVERY)).unwrap();
    let run = &s.runs[0];
    let snap = Golden {
        system: run.system.clone(),
        seed: run.seed,
        trials: run.trials,
        goals: run
            .goals
            .iter()
            .map(|g| Goal {
                sphere: g.name,
                discovered_at: g.discovered_at,
                final_performance: round4(g.final_performance),
                trials_to_0_5: g.trials_to_0_5,
                trials_to_0_9: g.trials_to_0_9,
                relevant_features: g.relevant_features.clone(),
                contexts: g.contexts,
                experts: g.experts,
                attempts: g.attempts,
                successes: g.successes,
            })
            .collect(),
        contexts_created: run.contexts_created,
        experts_created: run.experts_created,
        transfers: run.transfers,
        transfers_copied: run.transfers_copied,
        learning_steps: run.learning_steps,
        curve: run
            .curve
            .iter()
            .map(|p| {
                format!(
                    "{:>6}: {:.4} {:.4} {:.4}",
                    p.trials, p.perf[0], p.perf[1], p.perf[2]
                )
            })
            .collect(),
        records_digest: records_digest(&rec.records),
        final_state_digest: format!("{:016x}", rec.records.last().unwrap().state_digest),
    };
    let command = format!(
        "cgrail record --system {system} --seed {SEED} --trials {TRIALS}, then cgrail summarize --every {EVERY}"
    );
    insta::with_settings!({
        snapshot_path => concat!(env!("CARGO_MANIFEST_DIR"), "/golden"),
        prepend_module_to_snapshot => false,
        info => &command,
        omit_expression => true,
    }, {
        insta::assert_json_snapshot!(system.name(), snap);
    });
}

#[test]
fn golden_bandit() {
    golden(System::Bandit);
}

#[test]
fn golden_c_transfer() {
    golden(System::CTransfer);
}

#[test]
fn golden_smart_c_bandit() {
    golden(System::SmartCBandit);
}

#[test]
fn golden_c_grail() {
    golden(System::CGrail);
}
