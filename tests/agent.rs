//! The agent and the trial loop on the real world: determinism, checkpoints,
//! the four systems' switches, and the record's bookkeeping.

use cgrail::agent::System;
use cgrail::experiment::{Experiment, Outcome, RunSpec, TrialRecord, run};

fn spec(system: System, seed: u64, trials: u64) -> RunSpec {
    RunSpec {
        system,
        seed,
        trials,
        config: Default::default(),
    }
}

fn records(s: &RunSpec) -> Vec<TrialRecord> {
    let mut v: Vec<TrialRecord> = Vec::new();
    run(s, &mut v).unwrap();
    v
}

#[test]
fn same_seed_gives_bit_identical_records() {
    let s = spec(System::CGrail, 7, 150);
    let a = records(&s);
    let b = records(&s);
    assert_eq!(a.len(), 150);
    // Compare the canonical encoding so that f64 fields compare by bits.
    assert_eq!(
        postcard::to_stdvec(&a).unwrap(),
        postcard::to_stdvec(&b).unwrap()
    );
    let c = records(&spec(System::CGrail, 8, 150));
    assert_ne!(
        a.last().unwrap().state_digest,
        c.last().unwrap().state_digest
    );
}

#[test]
fn checkpoint_and_restore_continue_bit_identically() {
    for system in [System::CGrail, System::CTransfer] {
        let s = spec(system, 3, 160);
        let whole = records(&s);
        let mut e = Experiment::new(&s).unwrap();
        for _ in 0..90 {
            e.step_trial();
        }
        let bytes = e.checkpoint();
        drop(e);
        let mut r = Experiment::restore(&s, &bytes).unwrap();
        assert_eq!(r.next_trial_index(), 90);
        let rest: Vec<TrialRecord> = (90..160).map(|_| r.step_trial()).collect();
        assert_eq!(
            postcard::to_stdvec(&whole[90..]).unwrap(),
            postcard::to_stdvec(&rest).unwrap(),
            "{system}"
        );
        // The restored state checkpoints to the same bytes as the uncut run.
        let mut u = Experiment::new(&s).unwrap();
        for _ in 0..160 {
            u.step_trial();
        }
        assert_eq!(u.checkpoint(), r.checkpoint());
    }
}

#[test]
fn restore_refuses_another_runs_checkpoint_and_garbage() {
    let s = spec(System::CGrail, 3, 10);
    let mut e = Experiment::new(&s).unwrap();
    e.step_trial();
    let bytes = e.checkpoint();
    let other = spec(System::Bandit, 3, 10);
    let err = Experiment::restore(&other, &bytes).unwrap_err().to_string();
    assert!(err.contains("checkpoint is of system c-grail"), "{err}");
    let err = Experiment::restore(&s, &[1, 2, 3]).unwrap_err().to_string();
    assert!(err.contains("checkpoint does not decode"), "{err}");
}

#[test]
fn systems_share_the_context_sequence_and_differ_in_contexts_kept() {
    let n = 400;
    let runs: Vec<Vec<TrialRecord>> = System::ALL
        .iter()
        .map(|&s| records(&spec(s, 11, n)))
        .collect();
    let ctx = |v: &Vec<TrialRecord>| v.iter().map(|r| r.context).collect::<Vec<_>>();
    for r in &runs[1..] {
        assert_eq!(ctx(r), ctx(&runs[0]), "paired contexts");
    }
    for (sys, recs) in System::ALL.iter().zip(&runs) {
        let last = recs.last().unwrap();
        let goals = last.goal_contexts.len();
        assert!(goals > 0, "{sys}: no goal discovered in {n} trials");
        match sys {
            // One blank context per goal, forever.
            System::Bandit => {
                assert_eq!(last.contexts_total as usize, goals);
                assert!(
                    recs.iter()
                        .all(|r| r.rcf_added.is_empty() && r.transfer.is_none())
                );
                assert!(last.goal_contexts.iter().all(|&c| c == 0));
            }
            // Every context is its own: goal context = full context.
            System::CTransfer => {
                assert!(last.goal_contexts.iter().all(|&c| c == last.context));
                assert!(last.contexts_total as usize > 10 * goals);
                assert!(recs.iter().all(|r| r.rcf_added.is_empty()));
            }
            System::SmartCBandit => {
                assert!(recs.iter().all(|r| r.transfer.is_none()));
            }
            System::CGrail => {}
            System::Outside => unreachable!("System::ALL holds cgrail's own four"),
        }
        assert_eq!(last.experts_total, 2 * last.contexts_total, "{sys}");
    }
}

#[test]
fn records_are_consistent_with_the_rules() {
    let recs = records(&spec(System::CGrail, 5, 400));
    let mut known = 0usize;
    for r in &recs {
        // I-Phi covers exactly the goals known at the start of the trial.
        assert_eq!(r.goal_contexts.len(), known, "trial {}", r.trial);
        for (g, &phi) in r.goal_contexts.iter().enumerate() {
            assert_eq!(
                phi & !r.context,
                0,
                "phi^{g} must be a sub-mask of the context"
            );
        }
        if known == 0 {
            assert!(r.goal.is_none() && r.expert.is_none() && !r.success);
        } else {
            let p: f64 = r.goal_probabilities.iter().sum();
            assert!((p - 1.0).abs() < 1e-12);
            assert!(r.goal.is_some() && r.expert.is_some());
        }
        // rcf grows only on an obstacle touch with prior above 0.4.
        for &(_, bits) in &r.rcf_added {
            assert!(matches!(r.outcome, Outcome::Obstacle(k) if bits == 1 << k));
            assert!(r.prior > 0.4);
        }
        if r.success {
            assert!(matches!(r.outcome, Outcome::Sphere(_)));
        }
        assert!(r.steps >= 1 && r.steps <= 800);
        if r.outcome == Outcome::Timeout {
            assert_eq!(r.steps, 800);
        }
        known += r.discovered_goals.len();
    }
    assert!(known >= 1);
}

#[test]
fn the_detector_gate_is_a_checked_config_field_with_a_default() {
    use cgrail::agent::AgentConfig;
    assert_eq!(AgentConfig::default().scd_expert_level, 0.2);
    let path = std::path::Path::new("gate.toml");
    let off = cgrail::Config::from_toml_str("[agent]\nscd_expert_level = 0.0\n", path).unwrap();
    assert_eq!(off.agent.scd_expert_level, 0.0);
    let default = cgrail::Config::from_toml_str("[agent]\ncritic_lr = 0.02\n", path).unwrap();
    assert_eq!(default.agent.scd_expert_level, 0.2);
    for bad in ["-0.1", "1.5"] {
        let text = format!("[agent]\nscd_expert_level = {bad}\n");
        let e = cgrail::Config::from_toml_str(&text, path)
            .unwrap_err()
            .to_string();
        assert!(e.contains("agent.scd_expert_level"), "{bad}: {e}");
    }
    // A recording's config keeps the field, so a replay uses the gate it ran with.
    assert!(
        off.to_toml().contains("scd_expert_level = 0.0"),
        "{}",
        off.to_toml()
    );
}
