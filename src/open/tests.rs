//! [`super::OpenEnded`] against the experiment and the world it wraps.

use super::*;
use crate::agent::System;
use crate::experiment::{Experiment, Outcome, RunSpec, TraceStep};

fn spec(seed: u64) -> RunSpec {
    RunSpec {
        system: System::CGrail,
        seed,
        trials: 1_000,
        config: Config::default(),
    }
}

fn arm_of(i: u8) -> Arm {
    if i == 0 { Arm::Left } else { Arm::Right }
}

#[test]
fn episodes_are_in_the_contexts_of_cgrail_record_s_trials() {
    let mut exp = Experiment::new(&spec(7)).unwrap();
    let mut env = OpenEnded::new(&Config::default(), 7).unwrap();
    for _ in 0..50 {
        let rec = exp.step_trial();
        assert_eq!(
            env.reset(Reset::default()).unwrap(),
            rec.context,
            "trial {}",
            rec.trial
        );
    }
    // A fixed context draws nothing: the next drawn one is trial 50's.
    env.reset(Reset {
        context: Some(0b1_0000_0001),
        goal: None,
    })
    .unwrap();
    assert_eq!(env.world().context(), 0b1_0000_0001);
    assert_eq!(
        env.reset(Reset::default()).unwrap(),
        exp.step_trial().context
    );
}

/// C-GRAIL's own trials, their moving arm's deltas fed to the open-ended
/// world (the other arm still): every step's joint angles to the bit, the
/// touch that ended it, its length, and the paper's rewards for each goal.
#[test]
fn c_grail_s_trials_replay_step_for_step_with_the_paper_s_rewards() {
    let mut exp = Experiment::new(&spec(0)).unwrap();
    let mut env = OpenEnded::new(&Config::default(), 0).unwrap();
    let mut ends = [0usize; 3];
    for _ in 0..150 {
        let mut trace: Vec<TraceStep> = Vec::new();
        let rec = exp.step_trial_traced(&mut trace);
        for declared in [None, Some(0), Some(1), Some(2)] {
            let mut e = env.clone();
            let context = e
                .reset(Reset {
                    context: None,
                    goal: declared,
                })
                .unwrap();
            assert_eq!(context, rec.context);
            let mut last = None;
            for (i, t) in trace.iter().enumerate() {
                let mut d = [[0.0; 4]; 2];
                d[usize::from(t.arm)] = t.delta;
                let step = e.step_deltas(&d).unwrap();
                let arm = arm_of(t.arm);
                let got = e.world().joints(arm);
                assert!(
                    got.iter()
                        .zip(&t.joints)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "trial {} step {i}: {got:?} vs {:?}",
                    rec.trial,
                    t.joints
                );
                assert_eq!(step.steps as usize, i + 1);
                assert_eq!(
                    step.end.is_some(),
                    i + 1 == trace.len(),
                    "trial {} step {i}",
                    rec.trial
                );
                last = Some(step);
            }
            let last = last.unwrap();
            let arm = arm_of(rec.arm);
            let (end, reward) = (last.end.unwrap(), last.reward);
            let r = &Config::default().agent;
            match rec.outcome {
                Outcome::Sphere(s) => {
                    assert_eq!(
                        end,
                        End::Touch(arm, Touch::Sphere(s)),
                        "trial {}",
                        rec.trial
                    );
                    let want = match declared {
                        None => 0.0,
                        Some(g) if g == s => r.reward_goal,
                        Some(_) => r.reward_other_sphere,
                    };
                    assert_eq!(reward, want);
                    assert!(last.change.is_some(), "a sphere lit up");
                    ends[0] += 1;
                }
                Outcome::Obstacle(k) => {
                    assert_eq!(
                        end,
                        End::Touch(arm, Touch::Obstacle(k)),
                        "trial {}",
                        rec.trial
                    );
                    assert_eq!(
                        reward,
                        if declared.is_some() {
                            r.reward_obstacle
                        } else {
                            0.0
                        }
                    );
                    ends[1] += 1;
                }
                Outcome::Timeout => {
                    assert_eq!(end, End::Timeout, "trial {}", rec.trial);
                    assert_eq!(
                        reward,
                        if declared.is_some() {
                            r.reward_timeout
                        } else {
                            0.0
                        }
                    );
                    ends[2] += 1;
                }
            }
            assert_eq!(last.steps, rec.steps);
            assert!(!e.running());
        }
        env.reset(Reset::default()).unwrap();
    }
    // Every kind of end was met (a test of all three, not of one).
    assert!(ends.iter().all(|&n| n > 0), "{ends:?}");
}

/// Time-varying commands for both arms: the same states as the world
/// stepped by hand (left arm first, scaled by `max_delta`, the right arm's
/// command dropped on the step the left one touches).
#[test]
fn time_varying_commands_give_the_world_s_own_steps() {
    let cfg = Config::default();
    let mut env = OpenEnded::new(&cfg, 3).unwrap();
    let mut world = World::new(&cfg.world).unwrap();
    let mut noise = Stream::new(99, StreamId::Noise);
    let m = world.max_delta();
    let mut touches = 0;
    for _ in 0..40 {
        let c = env.reset(Reset::default()).unwrap();
        world.reset(c);
        let mut k = 0u32;
        loop {
            let commands: Commands = std::array::from_fn(|a| {
                std::array::from_fn(|j| {
                    let phase = f64::from(k) * 0.05 + (a * 4 + j) as f64;
                    libm::sin(phase) * 1.2 - 0.1 + 0.3 * (noise.uniform() - 0.5)
                })
            });
            let step = env.step(&commands).unwrap();
            k += 1;
            let mut end = None;
            for arm in Arm::ALL {
                let c = commands[arm.index()];
                let r = world.step(arm, std::array::from_fn(|j| c[j] * m[j]));
                if let Some(t) = r.touch {
                    end = Some(End::Touch(arm, t));
                    break;
                }
            }
            if end.is_none() && k >= cfg.world.max_steps {
                end = Some(End::Timeout);
            }
            for arm in Arm::ALL {
                let (a, b) = (env.world().joints(arm), world.joints(arm));
                assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
            assert_eq!(step.end, end);
            assert_eq!(step.reward, 0.0, "no goal, no reward");
            if let Some(e) = end {
                touches += usize::from(matches!(e, End::Touch(..)));
                break;
            }
        }
    }
    assert!(touches > 0, "some episodes end at a touch");
}

#[test]
fn the_digest_is_the_same_for_the_same_run_and_sees_one_changed_state() {
    let run = |flip: bool| {
        let mut env = OpenEnded::new(&Config::default(), 11).unwrap();
        let mut digests = Vec::new();
        for e in 0..3 {
            env.reset(Reset::default()).unwrap();
            let mut k = 0;
            while env.running() {
                let mut c: Commands = [[0.4, -0.3, 0.2, 0.9], [-0.5, 0.1, 0.0, -0.7]];
                if flip && e == 1 && k == 5 {
                    // The right elbow 0.01 of its range further: another state.
                    c[1][3] = -0.69;
                }
                env.step(&c).unwrap();
                k += 1;
            }
            digests.push(env.digest());
        }
        digests
    };
    let a = run(false);
    assert_eq!(a, run(false));
    let b = run(true);
    assert_eq!(a[0], b[0]);
    assert_ne!(
        a[1], b[1],
        "a changed state changes the digest from that episode on"
    );
}

#[test]
fn bad_options_and_a_step_after_the_end_are_refused() {
    let mut env = OpenEnded::new(&Config::default(), 0).unwrap();
    let err = env
        .reset(Reset {
            context: Some(512),
            goal: None,
        })
        .unwrap_err();
    assert!(err.to_string().contains("contexts are 0..512"), "{err}");
    let err = env
        .reset(Reset {
            context: None,
            goal: Some(3),
        })
        .unwrap_err();
    assert!(
        err.to_string().contains("0 (left), 1 (centre), 2 (right)"),
        "{err}"
    );
    assert!(env.step(&[[0.0; 4]; 2]).is_err(), "no episode started");
    env.reset(Reset::default()).unwrap();
    while env.running() {
        env.step(&[[0.0; 4]; 2]).unwrap();
    }
    assert_eq!(env.steps(), env.max_steps(), "standing still times out");
    let err = env.step(&[[0.0; 4]; 2]).unwrap_err();
    assert!(err.to_string().contains("call reset first"), "{err}");
}

/// A Rust agent through [`Policy`] and [`run`]: each episode declares a
/// goal in turn and pushes both arms one way; what `run` reports is what
/// stepping by hand gives.
#[test]
fn a_rust_policy_runs_through_run() {
    struct Push {
        observed: u32,
    }
    impl Policy for Push {
        fn begin(&mut self, episode: u64) -> Reset {
            Reset {
                context: None,
                goal: Some((episode % 3) as u8),
            }
        }
        fn act(&mut self, _: &World, steps: u32) -> Commands {
            let s = if steps < 60 { 1.0 } else { -0.3 };
            [[s, 0.5, -0.5, s], [-s, 0.5, 0.5, s]]
        }
        fn observe(&mut self, _: &Step) {
            self.observed += 1;
        }
    }
    let mut env = OpenEnded::new(&Config::default(), 5).unwrap();
    let mut p = Push { observed: 0 };
    let got = run(&mut env, &mut p, 6).unwrap();
    assert_eq!(got.len(), 6);
    assert_eq!(p.observed, got.iter().map(|e| e.steps).sum::<u32>());
    let mut by_hand = OpenEnded::new(&Config::default(), 5).unwrap();
    for (k, e) in got.iter().enumerate() {
        let opts = p.begin(k as u64);
        assert_eq!(by_hand.reset(opts).unwrap(), e.context);
        assert_eq!(e.goal, opts.goal);
        let last = loop {
            let c = p.act(by_hand.world(), by_hand.steps());
            let s = by_hand.step(&c).unwrap();
            if s.end.is_some() {
                break s;
            }
        };
        assert_eq!(
            (last.end, last.steps, last.reward),
            (Some(e.end), e.steps, e.reward)
        );
    }
    assert_eq!(env.digest(), by_hand.digest());
}
