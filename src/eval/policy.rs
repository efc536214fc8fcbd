//! Evaluating a goal-conditioned policy of your own on the paper's ground
//! truth, as `cgrail eval` evaluates a recorded agent: [`evaluate`] (what
//! Python's `cgrail.evaluate` runs), in the world of [`crate::open`].

use super::score::{Counts, Evaluation, goal_eval};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::open::{Commands, End, OpenEnded, Reset};
use crate::sim::{Arm, N_CONTEXTS, N_SPHERES, Touch};

/// The episodes of an evaluation batch as its policy sees them, one entry
/// per episode in each field: the goal it pursues (a sphere), its context,
/// the steps taken, both arms' joint angles, which spheres are lit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Batch {
    /// The sphere each episode pursues (0 left, 1 centre, 2 right).
    pub goal: Vec<u8>,
    /// Its context.
    pub context: Vec<u16>,
    /// Steps taken so far.
    pub steps: Vec<u32>,
    /// Both arms' joint angles, radians.
    pub joints: Vec<[[f64; 4]; 2]>,
    /// Which spheres are lit.
    pub lit: Vec<[bool; N_SPHERES]>,
}

/// Evaluate a goal-conditioned policy on the paper's ground truth, as
/// `cgrail eval` evaluates a recorded agent: every goal (sphere) in every
/// one of the 512 contexts, `episodes` times, with the episode's goal
/// declared. Success is touching the goal's sphere (what its change map
/// shows); a touch of another sphere or an obstacle, or the step limit,
/// fails. `policy` is called with up to `batch` running episodes at a time
/// and returns each one's commands (in `[-1, 1]`), in order; a wrong
/// number of commands or a command that is not finite is an error naming
/// the episode's goal, context and step. The result is an
/// [`Evaluation`] after `trials` (what the caller's agent had
/// learned from), its goals in sphere order with `rcf` 0 and no unseen
/// contexts (a policy has no goal-contexts). The world draws nothing: the
/// result is a function of the policy's answers.
pub fn evaluate(
    config: &Config,
    episodes: u32,
    batch: usize,
    trials: u64,
    policy: &mut dyn FnMut(&Batch) -> Result<Vec<Commands>>,
) -> Result<Evaluation> {
    if episodes == 0 || episodes > 100_000 {
        return Err(Error::Invalid(format!(
            "episodes={episodes}: give 1..=100000 episodes per goal and context"
        )));
    }
    if batch == 0 {
        return Err(Error::Invalid("batch=0: give a positive batch size".into()));
    }
    let template = OpenEnded::new(config, 0)?;
    let jobs = N_SPHERES * N_CONTEXTS * episodes as usize;
    let job_of = |i: usize| {
        let pair = i / episodes as usize;
        ((pair / N_CONTEXTS) as u8, (pair % N_CONTEXTS) as u16)
    };
    let mut counts = vec![Counts::default(); N_SPHERES * N_CONTEXTS];
    let mut next = 0usize;
    let mut slots: Vec<(usize, OpenEnded)> = Vec::new();
    let start = |i: usize| -> Result<(usize, OpenEnded)> {
        let (goal, context) = job_of(i);
        let mut env = template.clone();
        env.reset(Reset {
            context: Some(context),
            goal: Some(goal),
        })?;
        Ok((i, env))
    };
    while next < jobs && slots.len() < batch {
        slots.push(start(next)?);
        next += 1;
    }
    let mut b = Batch::default();
    while !slots.is_empty() {
        b.goal.clear();
        b.context.clear();
        b.steps.clear();
        b.joints.clear();
        b.lit.clear();
        for (i, env) in &slots {
            let (goal, context) = job_of(*i);
            b.goal.push(goal);
            b.context.push(context);
            b.steps.push(env.steps());
            let w = env.world();
            b.joints.push([w.joints(Arm::Left), w.joints(Arm::Right)]);
            b.lit.push(w.lit());
        }
        let commands = policy(&b)?;
        if commands.len() != slots.len() {
            let (goal, context) = job_of(slots[0].0);
            return Err(Error::Invalid(format!(
                "the policy gave {} commands for {} episodes (the first: goal {goal}, context \
                 {context}, step {}): give one (2, 4) command per episode",
                commands.len(),
                slots.len(),
                slots[0].1.steps() + 1
            )));
        }
        let mut finished = vec![false; slots.len()];
        for (k, c) in commands.iter().enumerate() {
            let (i, env) = &mut slots[k];
            let (goal, context) = job_of(*i);
            if c.iter().flatten().any(|v| !v.is_finite()) {
                return Err(Error::Invalid(format!(
                    "the policy gave a command that is not finite for goal {goal}, context \
                     {context}, step {}: {c:?}",
                    env.steps() + 1
                )));
            }
            let step = env.step(c)?;
            let Some(end) = step.end else {
                continue;
            };
            let n = &mut counts[usize::from(goal) * N_CONTEXTS + usize::from(context)];
            match end {
                End::Touch(_, Touch::Sphere(s)) if s == goal => {
                    n.success += 1;
                    n.steps_success += u64::from(step.steps);
                }
                End::Touch(_, Touch::Sphere(_)) => n.other += 1,
                End::Touch(_, Touch::Obstacle(o)) => n.plates[usize::from(o)] += 1,
                End::Timeout => n.timeouts += 1,
            }
            if next < jobs {
                slots[k] = start(next)?;
                next += 1;
            } else {
                finished[k] = true;
            }
        }
        let mut k = 0;
        slots.retain(|_| {
            k += 1;
            !finished[k - 1]
        });
    }
    let goals = (0..N_SPHERES)
        .map(|g| {
            let pairs: Vec<(Counts, bool)> = counts[g * N_CONTEXTS..(g + 1) * N_CONTEXTS]
                .iter()
                .map(|&c| (c, false))
                .collect();
            goal_eval(g, Some(g as u8), 0, &pairs, episodes)
        })
        .collect();
    Ok(Evaluation { trials, goals })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A goal-conditioned policy whose commands depend on the goal, the step
    /// and the joints.
    fn scripted(goal: u8, steps: u32, joints: &[[f64; 4]; 2]) -> Commands {
        const BIAS: [f64; 4] = [0.6, 0.3, -0.2, 0.5];
        let side = if goal == 2 { 1 } else { 0 };
        let mut c = [[0.0; 4]; 2];
        c[side] = std::array::from_fn(|j| {
            let n = (steps * 7 + j as u32 * 13 + side as u32 * 5 + u32::from(goal) * 3) % 41;
            // Slower where the arm has gone far from the start (it uses the joints).
            let far = if joints[side][0].abs() > 1.2 {
                0.5
            } else {
                1.0
            };
            ((f64::from(n) / 20.0 - 1.0) * 0.5 + BIAS[j]) * far
        });
        c
    }

    #[test]
    fn evaluate_counts_every_goal_and_context_as_episodes_run_one_by_one() {
        let cfg = Config::default();
        let episodes = 2;
        // Batches of 7 (refilled as episodes end, a short last one).
        let ev = evaluate(&cfg, episodes, 7, 1234, &mut |b: &Batch| {
            Ok((0..b.goal.len())
                .map(|i| scripted(b.goal[i], b.steps[i], &b.joints[i]))
                .collect())
        })
        .unwrap();
        assert_eq!(ev.trials, 1234);
        assert_eq!(ev.goals.len(), 3);
        // The same episodes one at a time.
        let mut env = OpenEnded::new(&cfg, 0).unwrap();
        for (g, ge) in ev.goals.iter().enumerate() {
            assert_eq!(
                (ge.goal, ge.sphere, ge.rcf, ge.unseen_contexts),
                (g, Some(g as u8), 0, 0)
            );
            let mut pairs = Vec::new();
            for x in 0..N_CONTEXTS as u16 {
                let mut n = Counts::default();
                for _ in 0..episodes {
                    env.reset(Reset {
                        context: Some(x),
                        goal: Some(g as u8),
                    })
                    .unwrap();
                    let end = loop {
                        let q = [
                            env.world().joints(Arm::Left),
                            env.world().joints(Arm::Right),
                        ];
                        let s = env.step(&scripted(g as u8, env.steps(), &q)).unwrap();
                        if let Some(e) = s.end {
                            break (e, s.steps);
                        }
                    };
                    match end {
                        (End::Touch(_, Touch::Sphere(s)), k) if usize::from(s) == g => {
                            n.success += 1;
                            n.steps_success += u64::from(k);
                        }
                        (End::Touch(_, Touch::Sphere(_)), _) => n.other += 1,
                        (End::Touch(_, Touch::Obstacle(o)), _) => n.plates[usize::from(o)] += 1,
                        (End::Timeout, _) => n.timeouts += 1,
                    }
                }
                pairs.push((n, false));
            }
            let want = goal_eval(g, Some(g as u8), 0, &pairs, episodes);
            assert_eq!(ge, &want, "goal {g}");
            let f = &ge.failures;
            let shares =
                ge.success_all + f.plates.iter().sum::<f64>() + f.other_spheres + f.timeouts;
            assert!((shares - 1.0).abs() < 1e-12, "goal {g}: {shares}");
        }
        // The policy reaches some goals and misses others: both are counted.
        let s: Vec<f64> = ev.goals.iter().map(|g| g.success_all).collect();
        assert!(
            s.iter().any(|&v| v > 0.0) && s.iter().any(|&v| v < 1.0),
            "{s:?}"
        );
    }

    #[test]
    fn evaluate_names_the_episode_of_a_bad_command() {
        let cfg = Config::default();
        let err = evaluate(&cfg, 1, 16, 0, &mut |b: &Batch| {
            Ok(vec![[[0.0; 4]; 2]; b.goal.len() - 1])
        })
        .unwrap_err();
        assert!(
            err.to_string().contains("gave 15 commands for 16 episodes"),
            "{err}"
        );
        assert!(
            err.to_string().contains("goal 0, context 0, step 1"),
            "{err}"
        );
        let err = evaluate(&cfg, 1, 16, 0, &mut |b: &Batch| {
            let mut c = vec![[[0.0; 4]; 2]; b.goal.len()];
            if b.steps[3] == 4 {
                c[3][1][2] = f64::NAN;
            }
            Ok(c)
        })
        .unwrap_err();
        assert!(
            err.to_string()
                .contains("not finite for goal 0, context 3, step 5"),
            "{err}"
        );
        assert!(evaluate(&cfg, 0, 16, 0, &mut |_| Ok(vec![])).is_err());
    }
}
