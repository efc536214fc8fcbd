//! `cgrail eval`: what a trained agent can really do, in all 512 contexts.
//!
//! The paper's metric ([`crate::metrics`]: success over the last 30
//! attempts at a goal in a context, averaged over contexts) lags, is noisy,
//! and averages only the contexts the agent met. An evaluation instead tries
//! every discovered goal in every one of the 512 contexts, `episodes` times,
//! with the agent acting as a trial of Algorithm 1 would and learning
//! nothing:
//!
//! - **Goal-context** by the agent's own context matching: `phi = x & rcf^g`
//!   (Eq. 6). A goal-context the agent has never created (a trial would
//!   create it now, blank or as a copy) is evaluated with blank experts
//!   (actor output 0.5) and counted in `unseen_contexts`.
//! - **Expert** greedy over the expert-selector values (ties: the left
//!   arm), instead of the softmax draw; no teacher.
//! - **Noise** `agent`: the expert's own level `noise_sd (1 - d_e)` through
//!   the agent's EMA (Eq. 14-15); `none`: the actor output alone.
//! - **Success** is goal matching (GM) of the change map with the goal's
//!   representation, as in a trial; any touch ends the episode.
//!
//! Nothing of the agent changes (it is borrowed immutably). Noise comes from
//! the [`StreamId::Eval`] stream, one stream per (goal, context) seeded from
//! the run's seed and that pair, so the recording's streams are untouched
//! and the result does not depend on the thread count.
//!
//! What an evaluation finds ([`Evaluation`], [`goal_eval`]) lies in
//! `eval/score.rs`, below this file and [`policy`], which both use it.

use serde::Serialize;

pub mod policy;
mod score;

pub use score::{CSV_HEADER, Counts, Evaluation, Failures, GoalEval, goal_eval};

use crate::agent::Agent;
use crate::agent::expert::{Expert, JOINTS, Noise, UNITS, to_delta};
use crate::error::{Error, Result};
use crate::rng::{Stream, StreamId};
use crate::sim::{Arm, ChangeMap, N_CONTEXTS, N_SPHERES, Touch, World, WorldConfig};

/// The format tag of the JSON output.
pub const FORMAT: &str = "cgrail-eval/1";

/// Which exploration noise the evaluated experts act with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EvalNoise {
    /// Each expert's own noise level, as in a trial.
    Agent,
    /// No noise: the actor output alone (deterministic).
    None,
}

/// How to evaluate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalOptions {
    /// Episodes per (goal, context) (default: `10`).
    pub episodes: u32,
    /// The noise (default: [`EvalNoise::Agent`]).
    pub noise: EvalNoise,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            episodes: 10,
            noise: EvalNoise::Agent,
        }
    }
}

/// Evaluate `agent` (after `trials` trials) in the world of `world_cfg`.
/// `seed` is the run's seed (the eval stream is derived from it) and
/// `spheres[g]` the sphere goal `g` stands for, where known.
pub fn evaluate(
    agent: &Agent<ChangeMap>,
    world_cfg: &WorldConfig,
    seed: u64,
    trials: u64,
    spheres: &[Option<u8>],
    opts: &EvalOptions,
) -> Result<Evaluation> {
    evaluate_with_progress(agent, world_cfg, seed, trials, spheres, opts, &|_, _| {})
}

/// [`evaluate`], calling `progress(done, total)` as (goal, context) pairs
/// finish (from the worker threads, in any order). Goals come out in
/// sphere order (left, centre, right, then goals of no known sphere), each
/// one's numbers independent of that order.
pub fn evaluate_with_progress(
    agent: &Agent<ChangeMap>,
    world_cfg: &WorldConfig,
    seed: u64,
    trials: u64,
    spheres: &[Option<u8>],
    opts: &EvalOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Evaluation> {
    use rayon::prelude::*;
    if opts.episodes == 0 || opts.episodes > 100_000 {
        return Err(Error::parameter(
            "episodes",
            opts.episodes,
            "out of range: give 1..=100000",
        ));
    }
    let world = World::new(world_cfg)?;
    let n_goals = agent.goals().len();
    let jobs: Vec<(usize, u16)> = (0..n_goals)
        .flat_map(|g| (0..N_CONTEXTS as u16).map(move |x| (g, x)))
        .collect();
    let blank = Expert::new();
    let done = std::sync::atomic::AtomicU64::new(0);
    let total = jobs.len() as u64;
    let counts: Vec<(Counts, bool)> = jobs
        .par_iter()
        .map(|&(g, x)| {
            let job = (g as u64) << 16 | x as u64;
            let mut rng = Stream::for_job(seed, StreamId::Eval, job);
            let pair = run_pair(
                agent,
                &world,
                world_cfg.max_steps,
                g,
                x,
                &blank,
                opts,
                &mut rng,
            );
            progress(
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                total,
            );
            pair
        })
        .collect();
    let mut goals = Vec::with_capacity(n_goals);
    for g in 0..n_goals {
        let pairs = &counts[g * N_CONTEXTS..(g + 1) * N_CONTEXTS];
        goals.push(goal_eval(
            g,
            spheres.get(g).copied().flatten(),
            agent.goals()[g].rcf,
            pairs,
            opts.episodes,
        ));
    }
    goals.sort_by_key(|g| (g.sphere.unwrap_or(u8::MAX), g.goal));
    Ok(Evaluation { trials, goals })
}

/// Run the episodes of goal `g` in context `x`; also says whether the
/// goal-context is unseen.
#[allow(
    clippy::too_many_arguments,
    reason = "what every pair shares (agent, world, steps, blank expert, options) and the \
              pair itself (goal, context, its stream), passed as the parallel loop has them"
)]
fn run_pair(
    agent: &Agent<ChangeMap>,
    world: &World,
    max_steps: u32,
    g: usize,
    x: u16,
    blank: &Expert,
    opts: &EvalOptions,
    rng: &mut Stream,
) -> (Counts, bool) {
    let goal = &agent.goals()[g];
    let phi = crate::agent::context::goal_context(x, goal.rcf);
    let entry = goal.contexts.get(&phi);
    let (arm, expert, d) = match entry {
        Some(e) => {
            let arm = usize::from(e.selector[1] > e.selector[0]);
            let slot = &agent.experts()[e.experts[arm] as usize];
            (arm, slot.params.as_ref().unwrap_or(blank), slot.d)
        }
        None => (0, blank, 0.0),
    };
    let cfg = agent.config();
    let sd = match opts.noise {
        EvalNoise::Agent => cfg.noise_sd * (1.0 - d),
        EvalNoise::None => 0.0,
    };
    let arm_w = if arm == 0 { Arm::Left } else { Arm::Right };
    let mut w = world.clone();
    let md = w.max_delta();
    let memory = agent.goal_memory();
    let mut y = Box::new([0.0; UNITS]);
    let mut c = Counts::default();
    for _ in 0..opts.episodes {
        w.reset(x);
        agent.rbf().encode(&w.joints(arm_w), &mut y);
        let mut out: [f64; JOINTS] = expert.forward(&y).action;
        let mut noise = Noise::default();
        let mut ended = false;
        for step in 1..=max_steps {
            if sd > 0.0 {
                let z = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
                noise.advance(sd, cfg.noise_ema, z);
            }
            let delta = to_delta(&noise.apply(&out), &md);
            let r = w.step(arm_w, delta);
            if r.change.as_ref().is_some_and(|m| memory.matches(g, m)) {
                c.success += 1;
                c.steps_success += step as u64;
                ended = true;
                break;
            }
            match r.touch {
                Some(Touch::Obstacle(i)) => {
                    c.plates[i as usize] += 1;
                    ended = true;
                    break;
                }
                Some(Touch::Sphere(_)) => {
                    c.other += 1;
                    ended = true;
                    break;
                }
                None => {}
            }
            agent.rbf().encode(&w.joints(arm_w), &mut y);
            out = expert.forward(&y).action;
        }
        if !ended {
            c.timeouts += 1;
        }
    }
    (c, entry.is_none())
}

/// The sphere each goal stands for (by goal index), from a recording's
/// discovery records; `None` where it is not known.
pub fn goal_spheres(records: &[crate::experiment::TrialRecord]) -> Vec<Option<u8>> {
    let mut out: Vec<Option<u8>> = Vec::new();
    for r in records {
        for &(g, s) in &r.discovered_goals {
            let g = g as usize;
            if out.len() <= g {
                out.resize(g + 1, None);
            }
            out[g] = (s != u8::MAX).then_some(s);
        }
    }
    out
}

/// What `cgrail eval` does with a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalPlan {
    /// The recording.
    pub path: std::path::PathBuf,
    /// Evaluate after this many trials (default: all the recording holds).
    pub at: Option<u64>,
    /// Evaluate at every checkpoint of the recording and at its end instead.
    pub checkpoints: bool,
    /// Episodes and noise.
    pub options: EvalOptions,
    /// Accept a damaged or cut recording: evaluate only agent states its
    /// intact trials check (see [`run`]), and say so in
    /// [`EvalReport::partial`]. Without it such a recording is refused.
    pub partial: bool,
}

/// The evaluations of one recording (`--format json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// `"cgrail-eval/1"`.
    pub format: &'static str,
    /// The recording.
    pub file: String,
    /// Its system.
    pub system: String,
    /// Its seed.
    pub seed: u64,
    /// The options used.
    pub options: EvalOptions,
    /// `null`, or (with [`EvalPlan::partial`]) what is damaged or lost in
    /// the recording and what was evaluated despite it.
    pub partial: Option<String>,
    /// One evaluation per evaluated state, in trial order.
    pub evaluations: Vec<Evaluation>,
}

/// Restore the agent(s) the plan asks for from the recording and evaluate
/// each. The recording is only read.
///
/// # Damage
///
/// As `replay`: a damaged or cut recording (or one whose checkpoint turns
/// out not to be the re-executed state) is refused unless
/// [`EvalPlan::partial`]; the error names the damage and the way out. With
/// `partial`, only an agent state that the file checks is evaluated: after
/// `T` trials where trial `T - 1` is intact (its chained state digest,
/// compared with the re-execution, vouches for every trial before it,
/// lost ones included), or `T = 0`. The default `T` is then the end of the
/// intact trials, `--checkpoints` skips the checkpoints that no intact
/// trial checks, and another `--at` is refused, naming the intact ranges.
pub fn run(plan: &EvalPlan) -> Result<EvalReport> {
    run_with_progress(plan, &|_, _| {})
}

/// [`run`], calling `progress(done, total)` as (goal, context) pairs of all
/// the evaluations finish (`total` counts the goals the records discovered).
pub fn run_with_progress(
    plan: &EvalPlan,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<EvalReport> {
    let rec = crate::record::read(&plan.path)?;
    if rec.header.is_open() {
        return Err(Error::Invalid(format!(
            "{} is the recording of an outside agent ('{}'): `cgrail eval` evaluates cgrail's \
             own agents from their checkpoints; evaluate your policy on the same ground truth \
             with cgrail.evaluate (Python) or cgrail::eval::policy::evaluate (Rust)",
            plan.path.display(),
            rec.header.system_name()
        )));
    }
    let p = plan.path.display();
    // `what` is the reader's warning, which names the file first.
    let damaged = |what: &str| Error::Damaged {
        path: plan.path.clone(),
        message: format!(
            "{}; eval re-executes the run up to the evaluated trial and checks every \
             trial on the way against the file, so only states its intact trials ({}) check \
             can be evaluated",
            crate::record::damage::as_refusal(
                what.strip_prefix(&format!("{}: ", plan.path.display()))
                    .unwrap_or(what)
            ),
            crate::record::reader::ranges_text(&rec.intact())
        ),
        partial: true,
    };
    let mut partial = None;
    if let Some(w) = rec.warning().filter(|_| rec.is_damaged()) {
        if !plan.partial {
            return Err(damaged(&w));
        }
        partial = Some(w);
    }
    let spec = rec.header.spec.clone();
    let spheres = goal_spheres(&rec.records);
    let n = rec.end();
    // Trial T - 1 intact (or T = 0): the file checks the state after T trials.
    let checked = |t: u64| t == 0 || rec.record(t - 1).is_some();
    let mut ats: Vec<u64> = if plan.checkpoints {
        rec.checkpoints
            .iter()
            .map(|c| c.trials)
            .filter(|&t| t > 0 && checked(t))
            .collect()
    } else {
        Vec::new()
    };
    let at = plan.at.unwrap_or(n);
    if !checked(at) && at <= rec.expected {
        return Err(Error::parameter(
            "at",
            at,
            format!(
                "{p} lost trial {} (lost: {}), so the agent after {at} trials cannot be \
                 checked against the file; evaluate at the end of an intact range ({}), or \
                 `cgrail repair {p} -o FIXED.mcap` first",
                at - 1,
                crate::record::reader::ranges_text(&rec.lost),
                crate::record::reader::ranges_text(&rec.intact()),
            ),
        ));
    }
    ats.push(at);
    ats.sort_unstable();
    ats.dedup();
    let mut evaluations = Vec::with_capacity(ats.len());
    let goals_at = |at: u64| {
        let found = rec.records.iter().take_while(|r| r.trial < at);
        found.map(|r| r.discovered_goals.len() as u64).sum::<u64>()
    };
    let total: u64 = ats.iter().map(|&at| goals_at(at) * N_CONTEXTS as u64).sum();
    let mut offset = 0;
    let mut bad: Vec<String> = Vec::new();
    for at in ats {
        let (exp, found) = crate::replay::experiment_at(&rec, &plan.path, at)?;
        for d in found {
            let line = format!("damaged checkpoint: {}: {}", d.part, d.message);
            if !bad.contains(&line) {
                bad.push(line);
            }
        }
        if !bad.is_empty() && !plan.partial {
            return Err(damaged(&format!("{p}: {}", bad.join("; "))));
        }
        let e = evaluate_with_progress(
            exp.agent(),
            &spec.config.world,
            spec.seed,
            at,
            &spheres,
            &plan.options,
            &|d, _| progress(offset + d, total),
        )?;
        offset += (e.goals.len() * N_CONTEXTS) as u64;
        evaluations.push(e);
    }
    if !bad.is_empty() {
        let lines = bad.join("; ");
        partial = Some(match partial {
            Some(w) => format!("{w}; {lines}"),
            None => format!("{p}: {lines}"),
        });
    }
    Ok(EvalReport {
        format: FORMAT,
        file: plan.path.display().to_string(),
        system: spec.system.name().to_string(),
        seed: spec.seed,
        options: plan.options.clone(),
        partial,
        evaluations,
    })
}

impl EvalReport {
    /// The eval learning curve: per evaluated state, each target sphere's
    /// success over all 512 contexts (0 for a sphere no goal stands for
    /// yet: an undiscovered goal cannot be pursued).
    pub fn curve(&self) -> Vec<crate::metrics::CurvePoint> {
        self.evaluations
            .iter()
            .map(|e| {
                let mut perf = [0.0f64; N_SPHERES];
                for g in &e.goals {
                    if let Some(s) = g.sphere.filter(|&s| (s as usize) < N_SPHERES) {
                        perf[s as usize] = perf[s as usize].max(g.success_all);
                    }
                }
                crate::metrics::CurvePoint {
                    trials: e.trials,
                    perf,
                }
            })
            .collect()
    }
}
