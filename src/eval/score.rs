//! What an evaluation finds: how one (goal, context) pair's episodes
//! ended ([`Counts`]), one goal's figures from its 512 pairs
//! ([`goal_eval`], [`GoalEval`]), and the [`Evaluation`] with its text and
//! CSV forms. Below both [`super::evaluate`] (a recorded agent) and
//! [`super::policy`] (a policy of your own).

use serde::Serialize;

use crate::sim::{N_CONTEXTS, N_OBSTACLES, N_SPHERES};

/// How a goal's failed episodes end, as shares of all its episodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Failures {
    /// On each obstacle.
    pub plates: [f64; N_OBSTACLES],
    /// On the target sphere's own three obstacles.
    pub own_plates: f64,
    /// On other spheres' obstacles.
    pub other_plates: f64,
    /// On another sphere (or a touch the goal's representation does not match).
    pub other_spheres: f64,
    /// At the step limit.
    pub timeouts: f64,
}

/// One goal's evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GoalEval {
    /// The goal's index.
    pub goal: usize,
    /// The sphere it stands for (from the recording's discovery records), if known.
    pub sphere: Option<u8>,
    /// Its name (`left`, `centre`, `right`, or `goal N`).
    pub name: String,
    /// Its relevant contextual features rcf^g.
    pub rcf: u16,
    /// Success over all 512 contexts (the honest metric).
    pub success_all: f64,
    /// Success per setting of the target's own three obstacles (bit k =
    /// obstacle k of the sphere present), each over the 64 settings of the
    /// others; empty when the sphere is unknown.
    pub success_own: Vec<f64>,
    /// Success in each context 0..512.
    pub by_context: Vec<f64>,
    /// How the failures end.
    pub failures: Failures,
    /// Mean steps of the successful episodes (`null` without one).
    pub mean_steps_to_success: Option<f64>,
    /// Contexts whose goal-context the agent has never created.
    pub unseen_contexts: u32,
}

/// The evaluation of one agent state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// Trials the agent had learned from.
    pub trials: u64,
    /// One entry per discovered goal.
    pub goals: Vec<GoalEval>,
}

/// How one (goal, context) pair's episodes ended, counted.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Episodes that reached the goal.
    pub success: u32,
    /// Their steps, summed.
    pub steps_success: u64,
    /// Episodes that ended on each obstacle.
    pub plates: [u32; N_OBSTACLES],
    /// Episodes that ended on another sphere (or a touch that is not the goal).
    pub other: u32,
    /// Episodes that reached the step limit.
    pub timeouts: u32,
}

fn sphere_name(sphere: Option<u8>, goal: usize) -> String {
    match sphere {
        Some(s) if (s as usize) < N_SPHERES => crate::probe::SPHERE_NAMES[s as usize].to_string(),
        _ => format!("goal {goal}"),
    }
}

/// One goal's evaluation from its 512 (goal, context) pairs' counts, in
/// context order, each with whether its goal-context is unseen (always
/// `false` for a policy that has no goal-contexts), `episodes` episodes
/// each: the figures of [`GoalEval`].
pub fn goal_eval(
    g: usize,
    sphere: Option<u8>,
    rcf: u16,
    pairs: &[(Counts, bool)],
    episodes: u32,
) -> GoalEval {
    let k = f64::from(episodes);
    let by_context: Vec<f64> = pairs.iter().map(|(c, _)| c.success as f64 / k).collect();
    let total = k * N_CONTEXTS as f64;
    let mut sum = Counts::default();
    for (c, _) in pairs {
        sum.success += c.success;
        sum.steps_success += c.steps_success;
        for i in 0..N_OBSTACLES {
            sum.plates[i] += c.plates[i];
        }
        sum.other += c.other;
        sum.timeouts += c.timeouts;
    }
    let own = |i: usize| sphere.is_some_and(|s| i / 3 == s as usize);
    let plates = sum.plates.map(|c| c as f64 / total);
    let failures = Failures {
        plates,
        own_plates: (0..N_OBSTACLES)
            .filter(|&i| own(i))
            .map(|i| plates[i])
            .sum(),
        other_plates: (0..N_OBSTACLES)
            .filter(|&i| !own(i))
            .map(|i| plates[i])
            .sum(),
        other_spheres: sum.other as f64 / total,
        timeouts: sum.timeouts as f64 / total,
    };
    let success_own = match sphere {
        Some(s) if (s as usize) < N_SPHERES => (0..8)
            .map(|c| {
                let (mut acc, mut n) = (0.0, 0.0);
                for (x, v) in by_context.iter().enumerate() {
                    if crate::probe::local_setting(x as u16, s as usize) == c {
                        acc += v;
                        n += 1.0;
                    }
                }
                acc / n
            })
            .collect(),
        _ => Vec::new(),
    };
    GoalEval {
        goal: g,
        sphere,
        name: sphere_name(sphere, g),
        rcf,
        success_all: sum.success as f64 / total,
        success_own,
        by_context,
        failures,
        mean_steps_to_success: (sum.success > 0)
            .then(|| sum.steps_success as f64 / sum.success as f64),
        unseen_contexts: pairs.iter().filter(|(_, unseen)| *unseen).count() as u32,
    }
}

impl Evaluation {
    /// A person's reading.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(o, "after {} trials:", self.trials);
        for g in &self.goals {
            let f = &g.failures;
            let _ = writeln!(
                o,
                "  {} (goal {}, rcf {:09b}): success {:.3} over all 512 contexts{}; failures: own plates {:.3}, other plates {:.3}, other spheres {:.3}, time-outs {:.3}; {} steps to success; {} contexts unseen",
                g.name,
                g.goal,
                g.rcf,
                g.success_all,
                if g.success_own.is_empty() {
                    String::new()
                } else {
                    format!(
                        ", per own-obstacle setting {}",
                        g.success_own
                            .iter()
                            .map(|v| format!("{v:.2}"))
                            .collect::<Vec<_>>()
                            .join(" ")
                    )
                },
                f.own_plates,
                f.other_plates,
                f.other_spheres,
                f.timeouts,
                g.mean_steps_to_success
                    .map_or("no".to_string(), |s| format!("{s:.0}")),
                g.unseen_contexts
            );
        }
        o
    }

    /// CSV rows (no header): `trials,goal,sphere,context,success`.
    pub fn csv_rows(&self, out: &mut String) {
        use std::fmt::Write;
        for g in &self.goals {
            for (x, v) in g.by_context.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{}",
                    self.trials,
                    g.goal,
                    g.sphere.map_or(String::new(), |s| s.to_string()),
                    x,
                    v
                );
            }
        }
    }
}

/// The CSV header of [`Evaluation::csv_rows`].
pub const CSV_HEADER: &str = "trials,goal,sphere,context,success";
