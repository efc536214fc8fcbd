//! The trial loop of Algorithm 1: world + agent -> one [`TrialRecord`] per
//! trial, handed to a [`Sink`]. The loop never does I/O itself.
//!
//! One trial ([`run_trial`]): draw the context from the `Contexts` stream and
//! reset the world; the agent matches contexts, creates new ones, selects a
//! goal and an expert (or a teacher) (Algorithm 1 l. 10-22); then up to
//! `world.max_steps` steps of act / world step / learn (l. 23-28), where a
//! touch of any object ends the trial and an obstacle touch may add a
//! relevant feature (l. 29-33); then the predictor, Delta C, Q, expert
//! selector and noise decrease are updated and a new change becomes a goal
//! (l. 35-37, III-B2). The record holds every decision.
//!
//! # Design
//!
//! - **Streams.** Contexts, noise, goal selection, expert selection and
//!   transfer each draw from their own [`crate::rng`] stream, so the context
//!   sequence of a seed is the same for all four systems.
//! - **State digest.** Each record's `state_digest` is the first 8 bytes
//!   (little-endian) of blake3 over: the previous digest, the trial index,
//!   the context, what the trial changed in the agent
//!   ([`crate::agent::Agent::hash_trial`]: the trained expert's weights and
//!   noise level, the pursued goal-context's predictor, value and selector,
//!   the goal's rcf, the number of goals and experts, the goal memory's size), and the positions of
//!   every stream. Chained, so a divergence anywhere in the past shows in
//!   every later digest, at the cost of hashing one expert per trial.
//! - **Checkpoints** are the postcard encoding of the whole state: trial
//!   index, digest, every stream position and the whole agent (the world is
//!   reset at every trial and holds nothing between trials).
//! - The loop is generic over [`Env`] so its mechanics can be tested on a
//!   hand-built world; [`Experiment`] runs it on [`crate::sim::World`].

use serde::{Deserialize, Serialize};

use crate::agent::expert::JOINTS;
use crate::agent::goals::GoalImage;
use crate::agent::{Agent, StepEvent, System};
use crate::rng::{Stream, StreamId, StreamState};

/// What ended a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Outcome {
    /// The scoop's sensor touched sphere `sphere` (0 left, 1 centre, 2 right).
    Sphere(u8),
    /// The scoop's sensor touched obstacle `obstacle` (0..9, see `sim`).
    Obstacle(u8),
    /// The step limit was reached without touching anything.
    #[default]
    Timeout,
}

/// A context (and its experts) created for a goal in this trial (Alg. 1 l. 15-19).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewContext {
    /// The goal.
    pub goal: u8,
    /// The goal-specific context phi^g (9-bit, masked by rcf^g).
    pub context: u16,
    /// Ids of the experts created for it (one per arm).
    pub experts: Vec<u32>,
    /// The context of the same goal whose experts (and expert-selector
    /// values) initialised them (Algorithm 1 l. 18-19), if any.
    pub initialised_from: Option<u16>,
}

/// Transfer learning in this trial (Section III-B7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transfer {
    /// The teaching expert that drove the arm.
    pub teacher: u32,
    /// The teacher's goal-specific context.
    pub teacher_context: u16,
    /// Whether the goal was reached and the teacher's parameters copied.
    pub copied: bool,
}

/// Every decision of one trial of Algorithm 1.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Trial index, from 0.
    pub trial: u64,
    /// The 9-bit obstacle presence vector f^phi drawn for this trial.
    pub context: u16,
    /// I-Phi: the goal-specific context phi^g of every known goal, by goal index.
    pub goal_contexts: Vec<u16>,
    /// Contexts and experts created in this trial.
    pub new_contexts: Vec<NewContext>,
    /// Goal-selection probabilities, by goal index (empty before any goal is known).
    pub goal_probabilities: Vec<f64>,
    /// The selected goal (`None` while no goal is known: free exploration).
    pub goal: Option<u8>,
    /// The arm that moved (0 left, 1 right).
    pub arm: u8,
    /// The expert that was trained (the learner when transferring).
    pub expert: Option<u32>,
    /// Expert-selector probabilities (one per arm).
    pub expert_probabilities: Vec<f64>,
    /// chi(g | phi^g) before the trial.
    pub prior: f64,
    /// chi(g | phi^g) after the trial.
    pub posterior: f64,
    /// The CB-IM signal Delta C that updated Q(g | phi^g).
    pub delta_c: f64,
    /// Transfer learning, if it happened.
    pub transfer: Option<Transfer>,
    /// What ended the trial.
    pub outcome: Outcome,
    /// Whether the selected goal was achieved (goal matching said 1).
    pub success: bool,
    /// Steps taken.
    pub steps: u32,
    /// rcf^g bits set in this trial: (goal, new bits).
    pub rcf_added: Vec<(u8, u16)>,
    /// Goals discovered in this trial: (goal index, sphere whose change it is).
    pub discovered_goals: Vec<(u8, u8)>,
    /// Exploration noise sd of the expert that moved.
    pub noise_sd: f64,
    /// Chained digest of the agent's learnable state after the trial.
    pub state_digest: u64,
    /// Q(g | phi^g) of the pursued goal-context after its update (0 while exploring).
    pub goal_value: f64,
    /// Goal-contexts known after the trial, over all goals.
    pub contexts_total: u32,
    /// Experts allocated after the trial (two per goal-context).
    pub experts_total: u32,
}

/// Where the trial loop sends its records.
pub trait Sink {
    /// Take one trial's record. An error stops the run.
    fn trial(&mut self, record: &TrialRecord) -> crate::Result<()>;
}

impl Sink for Vec<TrialRecord> {
    fn trial(&mut self, record: &TrialRecord) -> crate::Result<()> {
        self.push(record.clone());
        Ok(())
    }
}

/// What to run: the system, the seed, how many trials, and the config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Which of the four systems.
    pub system: System,
    /// The seed every random stream derives from.
    pub seed: u64,
    /// Number of trials.
    pub trials: u64,
    /// All parameters.
    pub config: crate::config::Config,
}

/// The world as the trial loop needs it. [`crate::sim::World`] is the real
/// one; tests may build small ones.
pub trait Env {
    /// The change map type the camera produces.
    type Map: GoalImage + Clone + Serialize + serde::de::DeserializeOwned;
    /// Draw one trial's 9-bit context from the `Contexts` stream.
    fn draw_context(&self, stream: &mut Stream) -> u16;
    /// Start a trial in `context` (arms at their start posture).
    fn reset(&mut self, context: u16);
    /// The joint angles of `arm` (0 left, 1 right).
    fn joints(&self, arm: u8) -> [f64; JOINTS];
    /// Move `arm` by `delta`; what was touched (if anything) and the
    /// camera's change map (if anything changed).
    fn step(&mut self, arm: u8, delta: [f64; JOINTS]) -> (Option<Outcome>, Option<Self::Map>);
    /// Joint limits (the same for both arms).
    fn joint_limits(&self) -> [(f64, f64); JOINTS];
    /// Largest joint change per step.
    fn max_delta(&self) -> [f64; JOINTS];
    /// The step limit of a trial.
    fn max_steps(&self) -> u32;
}

/// The named random streams of a run.
#[derive(Debug, Clone)]
pub struct Streams {
    /// Context per trial.
    pub contexts: Stream,
    /// Exploration noise.
    pub noise: Stream,
    /// Goal selection.
    pub goal: Stream,
    /// Expert selection.
    pub expert: Stream,
    /// Transfer decisions.
    pub transfer: Stream,
}

const STREAM_IDS: [StreamId; 5] = [
    StreamId::Contexts,
    StreamId::Noise,
    StreamId::GoalSelection,
    StreamId::ExpertSelection,
    StreamId::Transfer,
];

impl Streams {
    /// The streams of `seed` at their start.
    pub fn new(seed: u64) -> Self {
        let s = |id| Stream::new(seed, id);
        Streams {
            contexts: s(StreamId::Contexts),
            noise: s(StreamId::Noise),
            goal: s(StreamId::GoalSelection),
            expert: s(StreamId::ExpertSelection),
            transfer: s(StreamId::Transfer),
        }
    }

    /// Every stream's position, in [`StreamId`] order.
    pub fn state(&self) -> [StreamState; 5] {
        [
            self.contexts.state(),
            self.noise.state(),
            self.goal.state(),
            self.expert.state(),
            self.transfer.state(),
        ]
    }

    /// The streams of `seed` at positions `st`.
    pub fn restore(seed: u64, st: &[StreamState; 5]) -> Self {
        let r = |i: usize| Stream::restore(seed, STREAM_IDS[i], st[i]);
        Streams {
            contexts: r(0),
            noise: r(1),
            goal: r(2),
            expert: r(3),
            transfer: r(4),
        }
    }
}

/// Run one trial of Algorithm 1 on `env`, advancing `digest`.
pub fn run_trial<E: Env>(
    trial: u64,
    agent: &mut Agent<E::Map>,
    env: &mut E,
    streams: &mut Streams,
    digest: &mut u64,
) -> TrialRecord {
    let context = env.draw_context(&mut streams.contexts);
    env.reset(context);
    let plan = agent.begin_trial(
        context,
        &mut streams.goal,
        &mut streams.expert,
        &mut streams.transfer,
    );
    let arm = plan.arm;
    let mut ep = agent.start_episode(&plan, &env.joints(arm));
    let max_steps = env.max_steps();
    let mut outcome = Outcome::Timeout;
    let mut change = None;
    let mut success = false;
    let mut rcf_added = Vec::new();
    let mut steps = 0;
    while steps < max_steps {
        let delta = agent.act(&plan, &mut ep, &mut streams.noise);
        let (touch, ch) = env.step(arm, delta);
        steps += 1;
        let event = if ch.as_ref().is_some_and(|m| agent.goal_matched(&plan, m)) {
            StepEvent::Goal
        } else {
            match touch {
                Some(Outcome::Obstacle(_)) => StepEvent::Obstacle,
                Some(_) => StepEvent::OtherChange,
                None if steps == max_steps => StepEvent::Timeout,
                None => StepEvent::None,
            }
        };
        agent.learn(&plan, &mut ep, &env.joints(arm), event);
        if let Some(Outcome::Obstacle(k)) = touch
            && let Some(bits) = agent.obstacle_failure(&plan, k)
        {
            rcf_added.push((plan.goal.unwrap_or(0), bits));
        }
        if ch.is_some() {
            change = ch;
        }
        if let Some(t) = touch {
            outcome = t;
        }
        if event != StepEvent::None {
            success = event == StepEvent::Goal;
            break;
        }
    }
    let end = agent.finish_trial(&plan, ep, success, change.as_ref());

    let mut h = blake3::Hasher::new();
    h.update(&digest.to_le_bytes());
    h.update(&trial.to_le_bytes());
    h.update(&context.to_le_bytes());
    agent.hash_trial(&plan, &mut h);
    for st in streams.state() {
        h.update(&st.word_pos.to_le_bytes());
        h.update(&st.spare.unwrap_or(u64::MAX).to_le_bytes());
        h.update(&[st.spare.is_some() as u8]);
    }
    *digest = u64::from_le_bytes(h.finalize().as_bytes()[..8].try_into().expect("8 bytes"));

    let sphere = match outcome {
        Outcome::Sphere(s) => s,
        _ => u8::MAX,
    };
    TrialRecord {
        trial,
        context,
        goal_contexts: plan.goal_contexts.clone(),
        new_contexts: plan
            .created
            .iter()
            .map(|c| NewContext {
                goal: c.goal,
                context: c.context,
                experts: c.experts.to_vec(),
                initialised_from: c.initialised_from,
            })
            .collect(),
        goal_probabilities: plan.goal_probabilities.clone(),
        goal: plan.goal,
        arm,
        expert: plan.expert,
        expert_probabilities: plan.expert_probabilities.clone(),
        prior: plan.prior,
        posterior: end.posterior,
        delta_c: end.delta_c,
        transfer: plan.teacher.map(|(teacher, teacher_context)| Transfer {
            teacher,
            teacher_context,
            copied: end.copied,
        }),
        outcome,
        success,
        steps,
        rcf_added,
        discovered_goals: end
            .discovered
            .map(|g| vec![(g, sphere)])
            .unwrap_or_default(),
        noise_sd: plan.noise_sd,
        state_digest: *digest,
        goal_value: end.value,
        contexts_total: agent.context_count() as u32,
        experts_total: agent.experts().len() as u32,
    }
}

/// The serialised state of an [`Experiment`] (a checkpoint).
#[derive(Debug, Serialize, Deserialize)]
struct State<A> {
    system: System,
    seed: u64,
    next_trial: u64,
    digest: u64,
    streams: [StreamState; 5],
    agent: A,
}

/// A running experiment: world, agent and random streams, one trial at a time.
pub struct Experiment {
    spec: RunSpec,
    world: SimEnv,
    agent: Agent<crate::sim::ChangeMap>,
    streams: Streams,
    next_trial: u64,
    digest: u64,
}

impl std::fmt::Debug for Experiment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Experiment")
            .field("system", &self.spec.system)
            .field("seed", &self.spec.seed)
            .field("next_trial", &self.next_trial)
            .finish_non_exhaustive()
    }
}

impl Experiment {
    /// A fresh experiment at trial 0. Validates the config.
    pub fn new(spec: &RunSpec) -> crate::Result<Self> {
        if spec.system == crate::agent::System::Outside {
            return Err(crate::Error::Invalid(
                "an outside agent's recording holds what that agent did, not an agent cgrail \
                 can run: replay re-simulates its world from the recorded commands"
                    .into(),
            ));
        }
        spec.config.validate()?;
        let world = SimEnv::new(&spec.config.world)?;
        let agent = Agent::new(
            spec.system,
            &spec.config.agent,
            Env::joint_limits(&world),
            Env::max_delta(&world),
        );
        Ok(Experiment {
            spec: spec.clone(),
            world,
            agent,
            streams: Streams::new(spec.seed),
            next_trial: 0,
            digest: 0,
        })
    }

    /// The spec this experiment runs.
    pub fn spec(&self) -> &RunSpec {
        &self.spec
    }

    /// Index of the next trial to run (= trials done).
    pub fn next_trial_index(&self) -> u64 {
        self.next_trial
    }

    /// The chained state digest after the trials done (the last trial
    /// record's `state_digest`; 0 before the first trial).
    pub fn state_digest(&self) -> u64 {
        self.digest
    }

    /// The agent (for inspection).
    pub fn agent(&self) -> &Agent<crate::sim::ChangeMap> {
        &self.agent
    }

    /// Run one trial and return its record.
    pub fn step_trial(&mut self) -> TrialRecord {
        let rec = run_trial(
            self.next_trial,
            &mut self.agent,
            &mut self.world,
            &mut self.streams,
            &mut self.digest,
        );
        self.next_trial += 1;
        rec
    }

    /// Run one trial like [`Experiment::step_trial`], and append to `trace`
    /// the moving arm and its joint angles after every step. Tracing does not
    /// change the trial: the record is the one `step_trial` would return.
    pub fn step_trial_traced(&mut self, trace: &mut Vec<TraceStep>) -> TrialRecord {
        let mut env = Traced {
            env: &mut self.world,
            trace,
        };
        let rec = run_trial(
            self.next_trial,
            &mut self.agent,
            &mut env,
            &mut self.streams,
            &mut self.digest,
        );
        self.next_trial += 1;
        rec
    }

    /// The whole state, postcard-encoded: restoring it continues bit-identically.
    pub fn checkpoint(&self) -> Vec<u8> {
        let st = State {
            system: self.spec.system,
            seed: self.spec.seed,
            next_trial: self.next_trial,
            digest: self.digest,
            streams: self.streams.state(),
            agent: &self.agent,
        };
        postcard::to_stdvec(&st).expect("state serialises")
    }

    /// An experiment restored from [`Experiment::checkpoint`] bytes of a run of `spec`.
    pub fn restore(spec: &RunSpec, checkpoint: &[u8]) -> crate::Result<Self> {
        spec.config.validate()?;
        let st: State<Agent<crate::sim::ChangeMap>> =
            postcard::from_bytes(checkpoint).map_err(|e| {
                crate::Error::Invalid(format!(
                    "checkpoint does not decode ({e}): it is damaged or from another cgrail version"
                ))
            })?;
        if st.system != spec.system || st.seed != spec.seed {
            return Err(crate::Error::Invalid(format!(
                "checkpoint is of system {} seed {}, but the run is system {} seed {}: use the checkpoint of the same run",
                st.system, st.seed, spec.system, spec.seed
            )));
        }
        let mut agent = st.agent;
        agent.after_restore();
        let world = SimEnv::new(&spec.config.world)?;
        Ok(Experiment {
            spec: spec.clone(),
            world,
            agent,
            streams: Streams::restore(spec.seed, &st.streams),
            next_trial: st.next_trial,
            digest: st.digest,
        })
    }
}

/// Run `spec` from trial 0 to `spec.trials`, sending every record to `sink`.
pub fn run(spec: &RunSpec, sink: &mut dyn Sink) -> crate::Result<()> {
    let mut exp = Experiment::new(spec)?;
    while exp.next_trial_index() < spec.trials {
        let rec = exp.step_trial();
        sink.trial(&rec)?;
    }
    Ok(())
}

/// One step of a traced trial: which arm moved, the joint change it was
/// asked for, and its joint angles after the step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceStep {
    /// The arm that moved (0 left, 1 right).
    pub arm: u8,
    /// The joint change the agent asked for (radians, before the world
    /// clamps it).
    pub delta: [f64; JOINTS],
    /// Its joint angles after the step (radians).
    pub joints: [f64; JOINTS],
}

/// An [`Env`] that passes everything to `env` and records every step.
struct Traced<'a, E> {
    env: &'a mut E,
    trace: &'a mut Vec<TraceStep>,
}

impl<E: Env> Env for Traced<'_, E> {
    type Map = E::Map;
    fn draw_context(&self, stream: &mut Stream) -> u16 {
        self.env.draw_context(stream)
    }
    fn reset(&mut self, context: u16) {
        self.env.reset(context)
    }
    fn joints(&self, arm: u8) -> [f64; JOINTS] {
        self.env.joints(arm)
    }
    fn step(&mut self, arm: u8, delta: [f64; JOINTS]) -> (Option<Outcome>, Option<Self::Map>) {
        let r = self.env.step(arm, delta);
        self.trace.push(TraceStep {
            arm,
            delta,
            joints: self.env.joints(arm),
        });
        r
    }
    fn joint_limits(&self) -> [(f64, f64); JOINTS] {
        self.env.joint_limits()
    }
    fn max_delta(&self) -> [f64; JOINTS] {
        self.env.max_delta()
    }
    fn max_steps(&self) -> u32 {
        self.env.max_steps()
    }
}

fn arm_of(arm: u8) -> crate::sim::Arm {
    if arm == 0 {
        crate::sim::Arm::Left
    } else {
        crate::sim::Arm::Right
    }
}

/// [`crate::sim::World`] with its trial length: the [`Env`] of an [`Experiment`].
#[derive(Debug, Clone)]
pub struct SimEnv {
    /// The world.
    pub world: crate::sim::World,
    /// Steps per trial (`world.max_steps`).
    pub max_steps: u32,
    /// How each trial's context is drawn (`world.context_draw`).
    pub context_draw: crate::sim::ContextDraw,
}

impl SimEnv {
    /// The world of `cfg`.
    pub fn new(cfg: &crate::sim::WorldConfig) -> crate::Result<Self> {
        Ok(SimEnv {
            world: crate::sim::World::new(cfg)?,
            max_steps: cfg.max_steps,
            context_draw: cfg.context_draw,
        })
    }
}

impl Env for SimEnv {
    type Map = crate::sim::ChangeMap;
    fn draw_context(&self, stream: &mut Stream) -> u16 {
        crate::sim::draw_context_as(self.context_draw, stream)
    }
    fn reset(&mut self, context: u16) {
        self.world.reset(context)
    }
    fn joints(&self, arm: u8) -> [f64; JOINTS] {
        self.world.joints(arm_of(arm))
    }
    fn step(&mut self, arm: u8, delta: [f64; JOINTS]) -> (Option<Outcome>, Option<Self::Map>) {
        let r = self.world.step(arm_of(arm), delta);
        let touch = r.touch.map(|t| match t {
            crate::sim::Touch::Sphere(i) => Outcome::Sphere(i),
            crate::sim::Touch::Obstacle(i) => Outcome::Obstacle(i),
        });
        (touch, r.change)
    }
    fn joint_limits(&self) -> [(f64, f64); JOINTS] {
        self.world.joint_limits()
    }
    fn max_delta(&self) -> [f64; JOINTS] {
        self.world.max_delta()
    }
    fn max_steps(&self) -> u32 {
        self.max_steps
    }
}
