//! Transfer learning between contexts of the same goal (Section III-B7;
//! Appendix "Transfer Learning"; Algorithm 1 l. 18-19).
//!
//! After a goal has been selected, if the competence `chi(g, phi^g_k)` of
//! the current context is below the learning threshold (0.4), the agent
//! looks for teaching experts: the experts of the same goal in *other*
//! contexts `phi^g_j` whose competence `chi(g, phi^g_j)` is at least the
//! transfer threshold (0.7). If there are any, with the transfer probability
//! (0.5) one is picked uniformly (both draws from the `Transfer` stream).
//! The teacher then drives the arm for the whole trial; the learner (the
//! current context's expert for the teacher's arm) receives the same joint
//! input and is trained only on the teacher's outputs; if the trial achieves
//! the goal, every parameter of the teacher is copied into the learner.
//!
//! # Design
//!
//! - **Which teacher in a context.** A context has one expert per arm, but
//!   competence is per goal-context. The teacher of context `j` is its
//!   expert with the larger expert-selector value (the arm the selector
//!   mostly uses there; ties go to the left arm); that arm moves, and the
//!   learner is the current context's expert for that same arm, whose
//!   joint space matches the teacher's.
//! - **How the teacher acts.** Greedily from its actor plus its own
//!   exploration noise (sd `2.0 (1 - d_teacher)`, the noise of Eq. 14) —
//!   the teacher behaves as it does in its own context. The teacher is not
//!   trained and its `d` does not change.
//! - **How the learner is trained.** Supervised, with the learner's own
//!   learning rates, toward the teacher's noise-free outputs at the same
//!   state: critic `w += lr_c (V_T - V_L) y`, actor
//!   `u_j += lr_a (o^T_j - o^L_j) o^L_j (1 - o^L_j) y` (the actor rule of
//!   the experts with the teacher's output as the target and a unit error
//!   signal), biases likewise.
//! - **Copy.** On success the critic, actor and the noise-decrease level
//!   `d` of the teacher are copied into the learner (all of the teacher's
//!   parameters); the learner's `d` then takes this trial's success like any
//!   selected expert's.
//! - **Algorithm 1 l. 18-19 and Section III-A: initialising a new
//!   context.** When a context `phi^g_{n+1}` is created for a goal, "with a
//!   certain probability" (the transfer probability) one of the goal's other
//!   contexts with competence at least the transfer threshold is drawn
//!   uniformly (`Transfer` stream, in goal order, before goal selection),
//!   and "the selected policy is then used to initialize the new policy":
//!   both of its experts (weights and noise-decrease level `d`) and its
//!   expert-selector values are copied into the new context's; its
//!   competence predictor starts at 0 as for any new context. The record's
//!   `new_contexts[].initialised_from` names the source context. Without a
//!   competent context (or when the draw says no) the new experts are
//!   fresh. This is in addition to, not instead of, the teacher trials
//!   above: a new context starts at `chi = 0`, below the learning
//!   threshold, so its first selections may also be teacher trials. An
//!   earlier cgrail reading implemented l. 18-19 only through those trials
//!   (new experts always fresh), which left a new context no better off
//!   than in Smart C-Bandit until a teacher trial succeeded.
//!
use super::expert::{Expert, Forward, JOINTS};

/// Supervised learning steps of a learner toward a teacher at one state:
/// `(gc, ga)` to pass to [`Expert::learn_and_forward`] / [`Expert::learn`].
pub fn teaching_steps(
    lr_critic: f64,
    lr_actor: f64,
    teacher: &Forward,
    learner: &Forward,
) -> (f64, [f64; JOINTS]) {
    let gc = lr_critic * (teacher.value - learner.value);
    let mut ga = [0.0; JOINTS];
    for ((g, &o), &t) in ga.iter_mut().zip(&learner.action).zip(&teacher.action) {
        *g = lr_actor * (t - o) * o * (1.0 - o);
    }
    (gc, ga)
}

/// The candidate teaching contexts: `(context, competence)` pairs of the
/// goal's other contexts whose competence is at least `threshold`, in
/// context order.
pub fn candidates(
    contexts: impl Iterator<Item = (u16, f64)>,
    current: u16,
    threshold: f64,
) -> Vec<u16> {
    contexts
        .filter(|&(c, chi)| c != current && chi >= threshold)
        .map(|(c, _)| c)
        .collect()
}

/// Copy every parameter of `teacher` into `learner`.
pub fn copy(teacher: &Expert, learner: &mut Expert) {
    learner.clone_from(teacher);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::expert::{Rbf, UNITS};

    #[test]
    fn candidates_need_the_transfer_threshold_and_another_context() {
        let ctx = vec![(0u16, 0.9), (1, 0.69), (2, 0.7), (3, 0.95)];
        assert_eq!(candidates(ctx.clone().into_iter(), 3, 0.7), vec![0, 2]);
        assert_eq!(candidates(ctx.into_iter(), 5, 0.96), Vec::<u16>::new());
    }

    #[test]
    fn learner_converges_to_teacher_outputs() {
        let rbf = Rbf::new([(-1.0, 1.0); 4]);
        let mut y = [0.0; UNITS];
        rbf.encode(&[0.1, -0.3, 0.5, 0.0], &mut y);
        let mut teacher = Expert::new();
        teacher.critic[100] = 2.0;
        teacher.actor_bias = [1.0, -1.0, 0.5, 0.0];
        let mut learner = Expert::new();
        let t = teacher.forward(&y);
        for _ in 0..3000 {
            let l = learner.forward(&y);
            let (gc, ga) = teaching_steps(0.02, 0.4, &t, &l);
            learner.learn(&y, gc, ga);
        }
        let l = learner.forward(&y);
        assert!(
            (l.value - t.value).abs() < 1e-3,
            "{} vs {}",
            l.value,
            t.value
        );
        for j in 0..4 {
            assert!((l.action[j] - t.action[j]).abs() < 1e-2, "{j}");
        }
    }

    #[test]
    fn copying_transfers_every_parameter() {
        let mut teacher = Expert::new();
        teacher.critic[3] = 1.5;
        teacher.critic_bias = -0.2;
        teacher.actor[17] = 0.4;
        teacher.actor_bias[2] = 0.1;
        let mut learner = Expert::new();
        learner.actor[5] = -9.0;
        copy(&teacher, &mut learner);
        assert_eq!(learner, teacher);
    }
}
