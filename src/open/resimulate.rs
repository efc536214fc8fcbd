//! Re-simulating an outside agent's recorded trials from their commands
//! (for `cgrail replay`, [`crate::replay`], and the trajectories of
//! `cgrail export`).
//!
//! Each trial is re-simulated on its own ([`OpenEnded::seek`]): from its
//! recorded start digest and, for a context drawn from the seed's stream,
//! the draw it names, so a trial after a damaged part is verified as well as
//! one before it. Compared with the file, field by field: the context (a
//! drawn one must be the stream's draw), the start digest (the previous
//! trial's digest, when that trial is intact; 0 for trial 0), whether it is
//! the first to declare its goal, how it ended, its steps, its reward and
//! its digest. A trial's commands are what the world is re-simulated from:
//! commands recorded after the world ended the episode, or an end recorded
//! where the world did not end, are divergences too. Trials lost to damage
//! cannot be re-simulated (their commands are lost) and are reported
//! missing.

use super::record::{OpenTrial, open_end};
use super::{OpenEnded, Reset};
use crate::compare::first_difference;
use crate::error::{Error, Result};
use crate::experiment::TraceStep;
use crate::sim::{Arm, N_SPHERES};

/// Re-simulate `t` in `env` (a world of the recording's config and seed)
/// from its commands: the trial the world makes of them. `declared` (the
/// goals declared before it, `None` when that is not known) says whether it
/// is the first to declare its goal.
pub fn resimulate(
    env: &mut OpenEnded,
    t: &OpenTrial,
    declared: Option<&[bool; N_SPHERES]>,
) -> Result<OpenTrial> {
    resimulate_traced(env, t, declared, None)
}

/// [`resimulate`], pushing to `trace` both arms' joints after every step
/// (two entries a step, the left arm's first).
pub fn resimulate_traced(
    env: &mut OpenEnded,
    t: &OpenTrial,
    declared: Option<&[bool; N_SPHERES]>,
    mut trace: Option<&mut Vec<TraceStep>>,
) -> Result<OpenTrial> {
    env.seek(t.trial, t.draw.unwrap_or(env.draws()), t.start_digest);
    let context = env.reset(Reset {
        context: if t.draw.is_some() {
            None
        } else {
            Some(t.context)
        },
        goal: t.goal,
    })?;
    let mut out = OpenTrial {
        trial: t.trial,
        context,
        draw: t.draw,
        start_digest: t.start_digest,
        goal: t.goal,
        first_declared: match (t.goal, declared) {
            (None, _) => false,
            (Some(g), Some(d)) => !d[usize::from(g)],
            (Some(_), None) => t.first_declared,
        },
        end: None,
        steps: 0,
        reward: 0.0,
        commands: Vec::with_capacity(t.commands.len()),
        digest: env.digest(),
        fields: t.fields.clone(),
    };
    for c in &t.commands {
        if out.end.is_some() {
            break;
        }
        let step = env.step(c)?;
        if let Some(trace) = trace.as_deref_mut() {
            let m = env.world().max_delta();
            for arm in Arm::ALL {
                let i = arm.index();
                trace.push(TraceStep {
                    arm: i as u8,
                    delta: std::array::from_fn(|j| c[i][j] * m[j]),
                    joints: env.world().joints(arm),
                });
            }
        }
        out.commands.push(*c);
        out.steps = step.steps;
        out.reward = step.reward;
        out.end = step.end.map(open_end);
        out.digest = env.digest();
    }
    if out.end.is_some() && out.commands.len() < t.commands.len() {
        // The world ended the episode before the recorded commands did:
        // keep them all, so the difference shows where the ends part.
        out.commands = t.commands.clone();
    }
    Ok(out)
}

/// Re-simulate the trials `wanted` (ascending) of the outside agent's
/// recording `rec` from its file, checking each against the recording, and
/// return their step traces (two entries a step: [`resimulate_traced`]).
pub fn retrace_open(
    rec: &crate::record::Recording,
    wanted: &[u64],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<(u64, Vec<TraceStep>)>> {
    let path = &rec.path;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let index = crate::record::read_index(path, &bytes)?;
    let mut env = OpenEnded::new(&index.header.spec.config, index.header.spec.seed)?;
    let mut out = Vec::new();
    for &t in wanted {
        let Some(i) = index.chunks.iter().position(|u| u.trials.contains(&t)) else {
            return Err(Error::Invalid(format!(
                "{}: trial {t} is not in the recording (it holds trials {})",
                path.display(),
                crate::record::reader::ranges_text(&rec.intact())
            )));
        };
        let trials = index.chunk_open_trials(&bytes, i)?;
        let Some(recorded) = trials.iter().find(|r| r.trial == t) else {
            return Err(Error::Invalid(format!(
                "{}: trial {t} is not in the recording",
                path.display()
            )));
        };
        let mut trace = Vec::new();
        let again = resimulate_traced(&mut env, recorded, None, Some(&mut trace))?;
        if first_difference(recorded, &again).is_some() {
            return Err(Error::Format {
                path: path.clone(),
                message: format!(
                    "re-simulating trial {t} from its commands does not give the recorded \
                     trial: `cgrail replay {}` shows where they part",
                    path.display()
                ),
            });
        }
        out.push((t, trace));
        progress(out.len() as u64, wanted.len() as u64);
    }
    Ok(out)
}
