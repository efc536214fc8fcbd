//! Tests of the agent's state and trial phases (transfer, context
//! creation, the one-pass TD step, the switches).

use super::competence::Competence;
use super::expert::{Expert, JOINTS, UNITS};
use super::expert_selector::ARMS;
use super::goals::tests::Bits;
use super::*;
use crate::rng::{Stream, StreamId};

#[test]
fn systems_differ_only_in_their_switches() {
    let s: Vec<Switches> = System::ALL.iter().map(|s| s.switches()).collect();
    assert_eq!(
        s[0],
        Switches {
            initial_rcf: 0,
            smart_context_detector: false,
            transfer: false
        }
    );
    assert_eq!(
        s[1],
        Switches {
            initial_rcf: 0x1ff,
            smart_context_detector: false,
            transfer: true
        }
    );
    assert_eq!(
        s[2],
        Switches {
            initial_rcf: 0,
            smart_context_detector: true,
            transfer: false
        }
    );
    assert_eq!(
        s[3],
        Switches {
            initial_rcf: 0,
            smart_context_detector: true,
            transfer: true
        }
    );
}

fn agent_with_teacher(system: System) -> Agent<Bits> {
    agent_with_teacher_cfg(system, &AgentConfig::default())
}

fn agent_with_teacher_cfg(system: System, cfg: &AgentConfig) -> Agent<Bits> {
    let mut a: Agent<Bits> = Agent::new(system, cfg, [(-1.0, 1.0); 4], [0.01; 4]);
    // Discover one goal (a change while exploring), then give it two
    // contexts: 0b01 competent (chi 0.9, a trained right-arm expert) and
    // the current one 0b10 (chi 0, untrained).
    let plan = a.begin_trial(0, &mut s(3), &mut s(4), &mut s(5));
    let ep = a.start_episode(&plan, &[0.0; 4]);
    assert_eq!(
        a.finish_trial(&plan, ep, false, Some(&Bits(1))).discovered,
        Some(0)
    );
    a.goals[0].rcf = 0b11;
    for phi in [0b01u16, 0b10] {
        let experts = a.new_experts(0, phi);
        a.goals[0].contexts.insert(
            phi,
            ContextEntry {
                competence: Competence::default(),
                value: 0.0,
                selector: [0.0; ARMS],
                experts,
            },
        );
    }
    let teacher_ctx = a.goals[0].contexts.get_mut(&0b01).unwrap();
    teacher_ctx.competence.chi = 0.9;
    teacher_ctx.selector = [0.2, 0.8];
    let t = teacher_ctx.experts[1];
    let mut p = Expert::new();
    p.actor_bias = [2.0, -2.0, 1.0, 0.5];
    p.critic[100] = 0.7;
    a.experts[t as usize].params = Some(p);
    a.experts[t as usize].d = 0.6;
    a
}

fn s(id: u64) -> Stream {
    let id = match id {
        3 => StreamId::GoalSelection,
        4 => StreamId::ExpertSelection,
        _ => StreamId::Transfer,
    };
    Stream::new(1, id)
}

#[test]
fn transfer_trains_the_learner_and_copies_the_teacher_on_success() {
    let mut a = agent_with_teacher(System::CGrail);
    let (mut g, mut e, mut t, mut n) = (s(3), s(4), s(5), Stream::new(1, StreamId::Noise));
    // The transfer probability is 0.5: draw until a trial transfers.
    let plan = loop {
        let p = a.begin_trial(0b10, &mut g, &mut e, &mut t);
        if p.teacher.is_some() {
            break p;
        }
    };
    let (teacher, ctx) = plan.teacher.unwrap();
    assert_eq!(ctx, 0b01);
    assert_eq!(plan.arm, 1, "the teacher context's preferred arm moves");
    assert_eq!(plan.expert, Some(a.goals[0].contexts[&0b10].experts[1]));
    assert!(
        (plan.noise_sd - 2.0 * 0.4).abs() < 1e-12,
        "teacher's own noise"
    );
    let mut ep = a.start_episode(&plan, &[0.1, 0.2, 0.3, 0.4]);
    for k in 0..20 {
        let _ = a.act(&plan, &mut ep, &mut n);
        let q = [0.1 + 0.01 * k as f64, 0.2, 0.3, 0.4];
        a.learn(&plan, &mut ep, &q, StepEvent::None);
    }
    // The learner moved toward the teacher's outputs.
    let l = ep.learner.as_ref().unwrap();
    assert!(
        l.actor_bias[0] > 0.0 && l.actor_bias[1] < 0.0,
        "{:?}",
        l.actor_bias
    );
    assert_ne!(l, a.teacher(teacher));
    a.learn(&plan, &mut ep, &[0.3, 0.2, 0.3, 0.4], StepEvent::Goal);
    let end = a.finish_trial(&plan, ep, true, None);
    assert!(end.copied);
    let learner = &a.experts[plan.expert.unwrap() as usize];
    assert_eq!(learner.params.as_ref(), Some(a.teacher(teacher)));
    // d copied (0.6), then the EMA of this success.
    assert!((learner.d - (0.6 + 0.0005 * 0.4)).abs() < 1e-15);
    // The teacher itself was not trained.
    assert_eq!(a.teacher(teacher).actor_bias, [2.0, -2.0, 1.0, 0.5]);
}

#[test]
fn a_new_context_is_initialised_from_a_competent_one() {
    // Algorithm 1 l. 15-19: context 0b11 appears for the first time; the
    // goal's context 0b01 is competent (chi 0.9 >= 0.7), so with the
    // transfer probability (here 1) its experts, noise levels and
    // expert-selector values initialise the new context's.
    let cfg = AgentConfig {
        transfer_probability: 1.0,
        ..Default::default()
    };
    let mut a = agent_with_teacher_cfg(System::CGrail, &cfg);
    let (mut g, mut e, mut t) = (s(3), s(4), s(5));
    let plan = a.begin_trial(0b11, &mut g, &mut e, &mut t);
    assert_eq!(plan.created.len(), 1);
    let c = &plan.created[0];
    assert_eq!((c.context, c.initialised_from), (0b11, Some(0b01)));
    let src = a.goals[0].contexts[&0b01].clone();
    let new = a.goals[0].contexts[&0b11].clone();
    assert_eq!(new.selector, src.selector);
    assert_eq!(new.competence, Competence::default(), "chi starts at 0");
    for arm in 0..ARMS {
        let (n, t) = (
            &a.experts[new.experts[arm] as usize],
            &a.experts[src.experts[arm] as usize],
        );
        assert_eq!((&n.params, n.d), (&t.params, t.d), "arm {arm}");
        assert_eq!((n.goal, n.context, n.arm), (0, 0b11, arm as u8));
    }
    assert!(a.experts[new.experts[1] as usize].params.is_some());

    // No competent context (chi below the transfer threshold), no
    // transfer switch, or a zero probability: the new experts are fresh.
    let mut a = agent_with_teacher_cfg(System::CGrail, &cfg);
    a.goals[0].contexts.get_mut(&0b01).unwrap().competence.chi = 0.69;
    let plan = a.begin_trial(0b11, &mut g, &mut e, &mut t);
    assert_eq!(plan.created[0].initialised_from, None);
    let zero = AgentConfig {
        transfer_probability: 0.0,
        ..Default::default()
    };
    for (system, cfg) in [(System::SmartCBandit, &cfg), (System::CGrail, &zero)] {
        let mut a = agent_with_teacher_cfg(system, cfg);
        let plan = a.begin_trial(0b11, &mut g, &mut e, &mut t);
        assert_eq!(plan.created[0].initialised_from, None, "{system}");
        let new = &a.goals[0].contexts[&0b11];
        assert_eq!(new.selector, [0.0; ARMS]);
        for id in new.experts {
            assert_eq!(a.experts[id as usize].params, None);
            assert_eq!(a.experts[id as usize].d, 0.0);
        }
    }
}

/// `Agent::learn` keeps each TD update pending and reads the forward
/// pass from `w . y' + g (y . y')`; it must follow the textbook order
/// (critic at s', update, forward at s') to rounding.
#[test]
fn one_pass_td_step_follows_the_textbook_order() {
    let cfg = AgentConfig::default();
    let mut a = agent_with_teacher_cfg(System::Bandit, &cfg);
    let (mut g, mut e, mut t, mut n) = (s(3), s(4), s(5), Stream::new(2, StreamId::Noise));
    let plan = loop {
        let p = a.begin_trial(0b10, &mut g, &mut e, &mut t);
        if p.goal == Some(0) && p.expert.is_some() {
            break p;
        }
    };
    assert!(plan.teacher.is_none());
    let id = plan.expert.unwrap() as usize;
    // A trained-looking expert, so that every TD error is non-zero.
    let mut start = Expert::new();
    for (i, w) in start.critic.iter_mut().enumerate() {
        *w = 0.5 * libm::sin(0.37 * i as f64);
    }
    for (i, u) in start.actor.iter_mut().enumerate() {
        *u = 0.8 * libm::cos(0.11 * i as f64);
    }
    a.experts[id].params = Some(start.clone());
    let mut reference = start;
    let mut q = [0.1, -0.2, 0.3, 0.4];
    let mut ep = a.start_episode(&plan, &q);
    let mut y = [0.0; UNITS];
    a.rbf.encode(&q, &mut y);
    let mut cur = reference.forward(&y);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + y.abs());
    for k in 0..60 {
        let _ = a.act(&plan, &mut ep, &mut n);
        let cmd = ep.cmd;
        q = [
            q[0] + 0.01,
            q[1] - 0.004 * (k % 3) as f64,
            q[2],
            q[3] + 0.002,
        ];
        let event = if k == 59 {
            StepEvent::Goal
        } else {
            StepEvent::None
        };
        a.learn(&plan, &mut ep, &q, event);
        let mut yn = [0.0; UNITS];
        a.rbf.encode(&q, &mut yn);
        let r = a.reward(event);
        let v_next = if k == 59 { 0.0 } else { reference.value(&yn) };
        let delta = r + cfg.discount * v_next - cur.value;
        let ga = Expert::actor_steps(cfg.actor_lr, delta, &cmd, &cur.action);
        assert!(
            delta.abs() > 1e-6,
            "step {k}: the test needs TD errors ({delta})"
        );
        reference.learn(&y, cfg.critic_lr * delta, ga);
        if k < 59 {
            cur = reference.forward(&yn);
            assert!(
                close(ep.cur.value, cur.value),
                "step {k}: {} vs {}",
                ep.cur.value,
                cur.value
            );
            for j in 0..JOINTS {
                assert!(
                    close(ep.cur.action[j], cur.action[j]),
                    "step {k} output {j}"
                );
            }
            y = yn;
        }
    }
    a.finish_trial(&plan, ep, true, None);
    let learned = a.experts[id].params.as_ref().unwrap();
    assert_ne!(learned, &Expert::new(), "the expert was trained");
    for (x, y) in learned.critic.iter().zip(&reference.critic) {
        assert!(close(*x, *y), "{x} vs {y}");
    }
    for (x, y) in learned.actor.iter().zip(&reference.actor) {
        assert!(close(*x, *y), "{x} vs {y}");
    }
    assert!(close(learned.critic_bias, reference.critic_bias));
}

#[test]
fn no_transfer_without_the_switch_or_above_the_learning_threshold() {
    let mut a = agent_with_teacher(System::SmartCBandit);
    let (mut g, mut e, mut t) = (s(3), s(4), s(5));
    for _ in 0..50 {
        assert!(
            a.begin_trial(0b10, &mut g, &mut e, &mut t)
                .teacher
                .is_none()
        );
    }
    let mut a = agent_with_teacher(System::CGrail);
    a.goals[0].contexts.get_mut(&0b10).unwrap().competence.chi = 0.45;
    for _ in 0..50 {
        assert!(
            a.begin_trial(0b10, &mut g, &mut e, &mut t)
                .teacher
                .is_none()
        );
    }
}

#[test]
fn config_defaults_validate_and_bad_values_are_named() {
    AgentConfig::default().validate().unwrap();
    let bad = AgentConfig {
        transfer_probability: 1.5,
        ..Default::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("agent.transfer_probability"), "{e}");
}
