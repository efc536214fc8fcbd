//! The C-GRAIL agent (Section III, Algorithm 1, Appendix) and its three
//! ablations (Section IV-B), as one architecture with switches.
//!
//! One module per concept of the paper:
//!
//! - [`goals`]: goal discovery (GR-M) and goal matching (GM), III-B2 / III-B8;
//! - [`context`]: the smart context detector, rcf masks and CM (Eq. 6), III-B3;
//! - [`goal_selector`]: the contextual softmax bandit (Eq. 8-9), III-B4;
//! - [`competence`]: the predictor chi and the CB-IM Delta C (Eq. 10), III-B9;
//! - [`expert_selector`]: which arm's expert controls the robot, III-B5;
//! - [`expert`]: the RBF actor-critic experts (Eq. 11-15), III-B6;
//! - [`transfer`]: transfer learning between contexts, III-B7.
//!
//! This module holds the agent's state ([`Agent`]), its parameters
//! ([`AgentConfig`]) and the system switches ([`Switches`]), and exposes the
//! phases of one trial of Algorithm 1 that [`crate::experiment`] calls in
//! order: [`Agent::begin_trial`] (l. 10-22: context matching, new contexts,
//! goal selection, transfer or expert selection), then per step
//! [`Agent::act`] and [`Agent::learn`] (l. 23-28) with
//! [`Agent::obstacle_failure`] (l. 29-33), then [`Agent::finish_trial`]
//! (l. 35-37, plus goal discovery).
//!
//! # Design
//!
//! - **What the agent sees.** Joint angles of the moving arm, the 9-bit
//!   context vector, the camera's change maps, and — when a trial fails by
//!   touching an obstacle — which obstacle it was (its index is its
//!   feature). Never the world's ground truth (which sphere was touched is
//!   kept by the experiment for metrics only).
//! - **No simulator inside.** Those inputs are the types of
//!   [`crate::percept`]; the agent imports nothing from [`crate::sim`]
//!   (`tests/modules.rs` checks it). Another world that produces the same
//!   percepts (a Gazebo bridge, a real robot) could drive the agent
//!   unchanged, through [`crate::experiment::Env`] or its own loop over the
//!   phases below.
//! - **Before any goal is known** the agent explores freely: an arm is
//!   drawn uniformly (`ExpertSelection` stream), and the arm moves with
//!   noise only, through the same noise EMA with sd `agent.noise_sd` (the
//!   actor output is fixed at 0.5, a zero delta); nothing is trained.
//! - **Goal-contexts and experts.** A context entry for `(g, phi^g)` is
//!   created when `phi^g` is first seen at the start of a trial (l. 15-17),
//!   with two expert ids (one per arm) allocated at once; the experts'
//!   weights are allocated when first trained (all-zero until then, which is
//!   what a fresh expert is), so a `c-transfer` run does not hold 3,000 unused
//!   weight sets. With transfer on, a new context may instead be initialised
//!   from a competent context of the same goal (l. 18-19, see
//!   [`transfer`]).
//! - **Rewards.** +1 when GM says the pursued goal was achieved, -1 on an
//!   obstacle, -0.5 when the trial times out, and `agent.reward_other_sphere`
//!   (default 0: the paper's "0 otherwise") when another sphere is touched;
//!   every touch ends the trial (a terminal step, `V(s') = 0`).
//! - **Who learns what after a trial.** The pursued `(g, phi^g)`'s
//!   predictor, Delta C, Q, and the moving arm's selector value; the
//!   trained expert's noise-decrease level `d` (the learner, when
//!   transferring).
//!
//! The four systems differ only in [`Switches`]: the initial rcf mask, the
//! smart context detector on/off, transfer on/off.

pub mod competence;
pub mod context;
pub mod expert;
pub mod expert_selector;
pub mod goal_selector;
pub mod goals;
pub mod transfer;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::rng::Stream;
use crate::validate::{check_range, check_range_u};

use competence::{Competence, ImSignal};
use expert::{Expert, Factors, Forward, JOINTS, Noise, Rbf, UNITS};
use expert_selector::ARMS;
use goals::{GoalImage, GoalMemory};

/// The four compared systems of Section IV-B: one architecture with switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum System {
    /// One blank context per goal, no smart context detector, no transfer.
    Bandit,
    /// Contextual goal selection over all 512 contexts (rcf all ones), transfer.
    CTransfer,
    /// Contextual goal selection with the smart context detector, no transfer.
    SmartCBandit,
    /// The full architecture.
    CGrail,
}

impl System {
    /// All four, in the paper's order.
    pub const ALL: [System; 4] = [
        System::Bandit,
        System::CTransfer,
        System::SmartCBandit,
        System::CGrail,
    ];

    /// The command-line name (`bandit`, `c-transfer`, `smart-c-bandit`, `c-grail`).
    pub fn name(self) -> &'static str {
        match self {
            System::Bandit => "bandit",
            System::CTransfer => "c-transfer",
            System::SmartCBandit => "smart-c-bandit",
            System::CGrail => "c-grail",
        }
    }

    /// Does the goal selector see goal-specific contexts?
    pub fn contextual(self) -> bool {
        !matches!(self, System::Bandit)
    }

    /// Is the smart context detector on (rcf starts at zeros and grows)?
    pub fn smart_context_detector(self) -> bool {
        matches!(self, System::SmartCBandit | System::CGrail)
    }

    /// Is transfer learning on?
    pub fn transfer(self) -> bool {
        matches!(self, System::CTransfer | System::CGrail)
    }

    /// The switches that make this system (the only place systems differ).
    pub fn switches(self) -> Switches {
        Switches {
            initial_rcf: if matches!(self, System::CTransfer) {
                context::ALL_FEATURES
            } else {
                0
            },
            smart_context_detector: self.smart_context_detector(),
            transfer: self.transfer(),
        }
    }
}

/// The mechanisms that tell the four systems apart (Section IV-B table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Switches {
    /// rcf^g of a newly discovered goal: 0 (blank context) or all nine bits.
    pub initial_rcf: u16,
    /// Does the smart context detector add features to rcf on failures?
    pub smart_context_detector: bool,
    /// Is transfer learning between contexts on?
    pub transfer: bool,
}

impl std::fmt::Display for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for System {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<Self> {
        System::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .ok_or_else(|| {
                crate::Error::Invalid(format!(
                    "unknown system '{s}': expected one of bandit, c-transfer, smart-c-bandit, c-grail"
                ))
            })
    }
}

/// Agent parameters. Defaults are the paper's appendix values; where the
/// paper is silent the default is cgrail's documented choice (marked
/// "open detail").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// Goal-selector softmax temperature tau of Eq. 8 (default: `0.01`).
    pub goal_tau: f64,
    /// EMA factor of the goal values Q(g | phi^g), Eq. 9 (default: `0.3`).
    pub goal_value_ema: f64,
    /// Window PT of Eq. 10, in attempts at a goal-context (default: `20`).
    pub im_window: u32,
    /// Which Delta C: `windowed` (Eq. 10) or `posterior-minus-prior`
    /// (Algorithm 1 l. 37) (default: `"windowed"`).
    pub im_signal: ImSignal,
    /// Use |Delta C| (competence change) instead of the signed improvement;
    /// open detail, see `agent::competence` (default: `true`).
    pub im_absolute: bool,
    /// EMA rate of the competence predictor chi toward the 0/1 outcome;
    /// open detail (default: `0.1`).
    pub competence_rate: f64,
    /// Prior competence above which a failure may add a relevant contextual
    /// feature (default: `0.4`).
    pub competence_threshold: f64,
    /// Expert-selector softmax temperature (default: `0.05`).
    pub expert_tau: f64,
    /// EMA factor of the expert-selector values (default: `0.3`).
    pub expert_value_ema: f64,
    /// Critic learning rate (default: `0.02`).
    pub critic_lr: f64,
    /// Actor learning rate (default: `0.4`).
    pub actor_lr: f64,
    /// TD discount factor (default: `0.99`).
    pub discount: f64,
    /// Reward for achieving the pursued goal (default: `1.0`).
    pub reward_goal: f64,
    /// Reward for touching an obstacle (default: `-1.0`).
    pub reward_obstacle: f64,
    /// Reward when the trial ends at the step limit without touch (default: `-0.5`).
    pub reward_timeout: f64,
    /// Reward for touching a sphere that is not the pursued goal; open
    /// detail, the paper's "0 otherwise" (default: `0.0`).
    pub reward_other_sphere: f64,
    /// Exploration noise sd before noise decrease (default: `2.0`).
    pub noise_sd: f64,
    /// EMA factor smoothing the noise over steps (default: `0.08`).
    pub noise_ema: f64,
    /// EMA factor of an expert's noise-decrease level d (default: `0.0005`).
    pub noise_decrease_ema: f64,
    /// Competence below which transfer is considered (default: `0.4`).
    pub learning_threshold: f64,
    /// Competence a teaching context needs (default: `0.7`).
    pub transfer_threshold: f64,
    /// Probability of transferring when a teacher exists (default: `0.5`).
    pub transfer_probability: f64,
    /// Open detail of the smart context detector: the success level `d_e`
    /// (the slow EMA of its successes that lowers its noise) that the expert
    /// which moved in a failed trial must have, above this value, for the
    /// touched obstacle to become a relevant feature; `0` turns the gate
    /// off. Section III-B3 lets a failure add a feature when "the predicted
    /// performance level" is above the threshold; the goal-context's
    /// predictor chi passes 0.4 on lucky streaks while its expert is still
    /// exploring at nearly full noise, and those failures end on whatever
    /// the noise reaches, other spheres' plates included. Measured (README,
    /// "The world"): ungated, C-GRAIL kept 38-48 goal-contexts and was at
    /// 0.40-0.91 at 10k trials; at 0.2, 8-12 and 1.00; at 0.4 Smart C-Bandit
    /// learned as fast as C-GRAIL (default: `0.2`).
    pub scd_expert_level: f64,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            goal_tau: 0.01,
            goal_value_ema: 0.3,
            im_window: 20,
            im_signal: ImSignal::Windowed,
            im_absolute: true,
            competence_rate: 0.1,
            competence_threshold: 0.4,
            expert_tau: 0.05,
            expert_value_ema: 0.3,
            critic_lr: 0.02,
            actor_lr: 0.4,
            discount: 0.99,
            reward_goal: 1.0,
            reward_obstacle: -1.0,
            reward_timeout: -0.5,
            reward_other_sphere: 0.0,
            noise_sd: 2.0,
            noise_ema: 0.08,
            noise_decrease_ema: 0.0005,
            learning_threshold: 0.4,
            transfer_threshold: 0.7,
            transfer_probability: 0.5,
            scd_expert_level: 0.2,
        }
    }
}

impl AgentConfig {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        check_range("agent.goal_tau", self.goal_tau, 1e-6, 100.0)?;
        check_range("agent.goal_value_ema", self.goal_value_ema, 0.0, 1.0)?;
        check_range_u("agent.im_window", self.im_window as u64, 1, 10_000)?;
        check_range("agent.competence_rate", self.competence_rate, 0.0, 1.0)?;
        check_range(
            "agent.competence_threshold",
            self.competence_threshold,
            0.0,
            1.0,
        )?;
        check_range("agent.expert_tau", self.expert_tau, 1e-6, 100.0)?;
        check_range("agent.expert_value_ema", self.expert_value_ema, 0.0, 1.0)?;
        check_range("agent.critic_lr", self.critic_lr, 0.0, 10.0)?;
        check_range("agent.actor_lr", self.actor_lr, 0.0, 10.0)?;
        check_range("agent.discount", self.discount, 0.0, 1.0)?;
        check_range("agent.reward_goal", self.reward_goal, -100.0, 100.0)?;
        check_range("agent.reward_obstacle", self.reward_obstacle, -100.0, 100.0)?;
        check_range("agent.reward_timeout", self.reward_timeout, -100.0, 100.0)?;
        check_range(
            "agent.reward_other_sphere",
            self.reward_other_sphere,
            -100.0,
            100.0,
        )?;
        check_range("agent.noise_sd", self.noise_sd, 0.0, 100.0)?;
        check_range("agent.noise_ema", self.noise_ema, 0.0, 1.0)?;
        check_range(
            "agent.noise_decrease_ema",
            self.noise_decrease_ema,
            0.0,
            1.0,
        )?;
        check_range(
            "agent.learning_threshold",
            self.learning_threshold,
            0.0,
            1.0,
        )?;
        check_range(
            "agent.transfer_threshold",
            self.transfer_threshold,
            0.0,
            1.0,
        )?;
        check_range(
            "agent.transfer_probability",
            self.transfer_probability,
            0.0,
            1.0,
        )?;
        check_range("agent.scd_expert_level", self.scd_expert_level, 0.0, 1.0)?;
        Ok(())
    }
}

/// One goal-context couple `(g, phi^g)`: predictor, goal value, expert
/// selector and its two experts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextEntry {
    /// chi(g, phi^g) and its recent predictions.
    pub competence: Competence,
    /// Q(g | phi^g) (Eq. 9).
    pub value: f64,
    /// Expert-selector values, one per arm.
    pub selector: [f64; ARMS],
    /// Expert ids, one per arm.
    pub experts: [u32; ARMS],
}

/// What the agent knows about one discovered goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Goal {
    /// rcf^g: the relevant contextual features found so far.
    pub rcf: u16,
    /// Phi^g: the goal's contexts, by phi^g.
    pub contexts: BTreeMap<u16, ContextEntry>,
}

/// One expert: its place, its noise-decrease level and its weights
/// (`None` while it has never been trained: all zeros).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpertSlot {
    /// The goal it serves.
    pub goal: u8,
    /// The goal-specific context it serves.
    pub context: u16,
    /// Its arm (0 left, 1 right).
    pub arm: u8,
    /// Noise-decrease level d: EMA of its success (Eq. 14).
    pub d: f64,
    /// The weights, once trained.
    pub params: Option<Expert>,
}

/// The whole learnable state of the agent (checkpointed by the experiment).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agent<M> {
    system: System,
    cfg: AgentConfig,
    switches: Switches,
    #[serde(skip, default = "default_rbf")]
    rbf: Rbf,
    limits: [(f64, f64); JOINTS],
    max_delta: [f64; JOINTS],
    memory: GoalMemory<M>,
    goals: Vec<Goal>,
    experts: Vec<ExpertSlot>,
}

fn default_rbf() -> Rbf {
    Rbf::new([(0.0, 1.0); JOINTS])
}

/// A context created in a trial: `(goal, phi^g, expert ids)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Created {
    /// The goal.
    pub goal: u8,
    /// phi^g.
    pub context: u16,
    /// Its two experts.
    pub experts: [u32; ARMS],
    /// The competent context of the same goal whose experts initialised
    /// the new ones (Algorithm 1 l. 18-19), if any.
    pub initialised_from: Option<u16>,
}

/// The decisions of the first half of a trial (Algorithm 1 l. 10-22).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialPlan {
    /// I-Phi: phi^g of every known goal.
    pub goal_contexts: Vec<u16>,
    /// Contexts created this trial.
    pub created: Vec<Created>,
    /// Goal-selection probabilities (Eq. 8).
    pub goal_probabilities: Vec<f64>,
    /// The pursued goal (`None`: free exploration).
    pub goal: Option<u8>,
    /// phi^g of the pursued goal.
    pub goal_context: u16,
    /// chi(g | phi^g) before the trial.
    pub prior: f64,
    /// The arm that moves.
    pub arm: u8,
    /// The expert trained this trial (the learner when transferring).
    pub expert: Option<u32>,
    /// The teaching expert and its context, when transferring.
    pub teacher: Option<(u32, u16)>,
    /// Expert-selector probabilities of the pursued goal-context.
    pub expert_probabilities: Vec<f64>,
    /// Exploration noise sd of the expert that moves.
    pub noise_sd: f64,
}

/// What happened at one step, as the agent judges it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepEvent {
    /// Nothing touched, time left.
    None,
    /// GM: the pursued goal was achieved.
    Goal,
    /// A change that is not the pursued goal (another sphere).
    OtherChange,
    /// An obstacle was touched.
    Obstacle,
    /// The step limit was reached.
    Timeout,
}

/// The per-trial working state of the moving arm's controller.
#[derive(Debug, Clone)]
pub struct Episode {
    /// Activations at the current state, and their per-joint factors.
    y: Box<[f64; UNITS]>,
    f: Factors,
    /// Scratch for the next state's activations.
    y_next: Box<[f64; UNITS]>,
    /// Activations at the previous state, where the pending update applies.
    y_prev: Box<[f64; UNITS]>,
    /// The previous step's TD weight update (critic gain, actor gains), not
    /// yet added to the weights: it is added in the same pass that reads the
    /// weights at the next state (see [`Agent::learn`]).
    pending: Option<(f64, [f64; JOINTS])>,
    /// The trained expert (taken out of its slot for the trial).
    learner: Option<Expert>,
    /// Learner's forward pass at the current state.
    cur: Forward,
    /// Teacher's forward pass at the current state (transfer trials).
    teacher_cur: Forward,
    cmd: [f64; JOINTS],
    noise: Noise,
    sd: f64,
}

/// Add a pending TD weight update (see [`Agent::learn`]) to `learner`.
fn flush(learner: &mut Expert, y_prev: &[f64; UNITS], pending: &mut Option<(f64, [f64; JOINTS])>) {
    if let Some((gc, ga)) = pending.take() {
        learner.add_weights(y_prev, gc, ga);
    }
}

/// What the end of a trial changed (Algorithm 1 l. 35-37 and goal discovery).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialEnd {
    /// chi(g | phi^g) after the trial.
    pub posterior: f64,
    /// The CB-IM signal.
    pub delta_c: f64,
    /// Q(g | phi^g) after its update.
    pub value: f64,
    /// Whether the teacher's parameters were copied into the learner.
    pub copied: bool,
    /// The index of a goal discovered this trial.
    pub discovered: Option<u8>,
}

impl<M: GoalImage + Clone> Agent<M> {
    /// A blank agent (no goal known) for `system`, controlling arms whose
    /// joints have `limits` and move at most `max_delta` per step.
    pub fn new(
        system: System,
        cfg: &AgentConfig,
        limits: [(f64, f64); JOINTS],
        max_delta: [f64; JOINTS],
    ) -> Self {
        Agent {
            system,
            cfg: cfg.clone(),
            switches: system.switches(),
            rbf: Rbf::new(limits),
            limits,
            max_delta,
            memory: GoalMemory::default(),
            goals: Vec::new(),
            experts: Vec::new(),
        }
    }

    /// Add a goal by hand: its change-map `image`, its relevant features
    /// `rcf`, and its goal-contexts, each with the expert-selector values and
    /// one expert per arm (`None`: untrained). Returns the goal's index. For
    /// tests and tools that need an agent with known skills (e.g. `eval`'s
    /// tests); a run never calls it.
    pub fn add_scripted_goal(
        &mut self,
        image: M,
        rcf: u16,
        contexts: Vec<(u16, [f64; ARMS], [Option<Expert>; ARMS])>,
    ) -> usize
    where
        M: GoalImage + Clone,
    {
        self.memory.push(image);
        let g = self.goals.len();
        let mut map = BTreeMap::new();
        for (phi, selector, experts) in contexts {
            let ids = self.new_experts(g as u8, phi);
            for (arm, e) in experts.into_iter().enumerate() {
                self.experts[ids[arm] as usize].params = e;
            }
            map.insert(
                phi,
                ContextEntry {
                    competence: Competence::default(),
                    value: 0.0,
                    selector,
                    experts: ids,
                },
            );
        }
        self.goals.push(Goal { rcf, contexts: map });
        g
    }

    /// The RBF encoding of the experts' input.
    pub fn rbf(&self) -> &Rbf {
        &self.rbf
    }

    /// The agent's parameters.
    pub fn config(&self) -> &AgentConfig {
        &self.cfg
    }

    /// Rebuild what a checkpoint does not store (the RBF grid).
    pub fn after_restore(&mut self) {
        self.rbf = Rbf::new(self.limits);
    }

    /// The system.
    pub fn system(&self) -> System {
        self.system
    }

    /// Known goals.
    pub fn goals(&self) -> &[Goal] {
        &self.goals
    }

    /// The goal-representation memory (GR-M).
    pub fn goal_memory(&self) -> &GoalMemory<M> {
        &self.memory
    }

    /// All experts.
    pub fn experts(&self) -> &[ExpertSlot] {
        &self.experts
    }

    /// Total goal-contexts over all goals.
    pub fn context_count(&self) -> usize {
        self.goals.iter().map(|g| g.contexts.len()).sum()
    }

    /// Algorithm 1 l. 10-22 and Section III-B5/7: match contexts, create new
    /// ones, select a goal, then transfer or select an expert.
    pub fn begin_trial(
        &mut self,
        features: u16,
        goal_rng: &mut Stream,
        expert_rng: &mut Stream,
        transfer_rng: &mut Stream,
    ) -> TrialPlan {
        let mut goal_contexts = Vec::with_capacity(self.goals.len());
        let mut created = Vec::new();
        for g in 0..self.goals.len() {
            let phi = context::goal_context(features, self.goals[g].rcf);
            goal_contexts.push(phi);
            if !self.goals[g].contexts.contains_key(&phi) {
                let experts = self.new_experts(g as u8, phi);
                let source = if self.switches.transfer {
                    self.competent_context(g, phi, transfer_rng)
                } else {
                    None
                };
                let mut selector = [0.0; ARMS];
                if let Some(src) = source {
                    let from = self.goals[g].contexts[&src].clone();
                    selector = from.selector;
                    for arm in 0..ARMS {
                        let t = from.experts[arm] as usize;
                        let (params, d) = (self.experts[t].params.clone(), self.experts[t].d);
                        let slot = &mut self.experts[experts[arm] as usize];
                        slot.params = params;
                        slot.d = d;
                    }
                }
                self.goals[g].contexts.insert(
                    phi,
                    ContextEntry {
                        competence: Competence::default(),
                        value: 0.0,
                        selector,
                        experts,
                    },
                );
                created.push(Created {
                    goal: g as u8,
                    context: phi,
                    experts,
                    initialised_from: source,
                });
            }
        }
        if self.goals.is_empty() {
            let arm = expert_rng.below(ARMS as u64) as u8;
            return TrialPlan {
                goal_contexts,
                created,
                goal_probabilities: vec![],
                goal: None,
                goal_context: 0,
                prior: 0.0,
                arm,
                expert: None,
                teacher: None,
                expert_probabilities: vec![],
                noise_sd: self.cfg.noise_sd,
            };
        }
        let values: Vec<f64> = (0..self.goals.len())
            .map(|g| self.goals[g].contexts[&goal_contexts[g]].value)
            .collect();
        let goal_probabilities = goal_selector::softmax(&values, self.cfg.goal_tau);
        let g = goal_rng.categorical(&goal_probabilities);
        let phi = goal_contexts[g];
        let entry = &self.goals[g].contexts[&phi];
        let prior = entry.competence.chi;
        let expert_probabilities =
            expert_selector::probabilities(&entry.selector, self.cfg.expert_tau);

        let mut teacher = None;
        if self.switches.transfer
            && prior < self.cfg.learning_threshold
            && let Some(c) = self.competent_context(g, phi, transfer_rng)
        {
            let te = &self.goals[g].contexts[&c];
            let arm = if te.selector[1] > te.selector[0] {
                1
            } else {
                0
            };
            teacher = Some((te.experts[arm], c, arm as u8));
        }
        let arm = match teacher {
            Some((_, _, arm)) => arm,
            None => expert_rng.categorical(&expert_probabilities) as u8,
        };
        let expert = entry.experts[arm as usize];
        let mover = teacher.map(|t| t.0).unwrap_or(expert);
        let noise_sd = self.cfg.noise_sd * (1.0 - self.experts[mover as usize].d);
        TrialPlan {
            goal_contexts,
            created,
            goal_probabilities,
            goal: Some(g as u8),
            goal_context: phi,
            prior,
            arm,
            expert: Some(expert),
            teacher: teacher.map(|(e, c, _)| (e, c)),
            expert_probabilities,
            noise_sd,
        }
    }

    /// With the transfer probability, one of goal `g`'s contexts (other
    /// than `phi`) whose competence is at least the transfer threshold,
    /// drawn uniformly; `None` when there is none or the draw says no. The
    /// teacher of a transfer trial (Section III-B7) and the context a new
    /// one is initialised from (Algorithm 1 l. 18-19).
    fn competent_context(&self, g: usize, phi: u16, transfer_rng: &mut Stream) -> Option<u16> {
        let cands = transfer::candidates(
            self.goals[g]
                .contexts
                .iter()
                .map(|(&c, e)| (c, e.competence.chi)),
            phi,
            self.cfg.transfer_threshold,
        );
        if cands.is_empty() || transfer_rng.uniform() >= self.cfg.transfer_probability {
            return None;
        }
        Some(cands[transfer_rng.below(cands.len() as u64) as usize])
    }

    fn new_experts(&mut self, goal: u8, context: u16) -> [u32; ARMS] {
        let mut ids = [0u32; ARMS];
        for (arm, id) in ids.iter_mut().enumerate() {
            *id = self.experts.len() as u32;
            self.experts.push(ExpertSlot {
                goal,
                context,
                arm: arm as u8,
                d: 0.0,
                params: None,
            });
        }
        ids
    }

    /// Start the trial's movement from `joints` (the moving arm's angles).
    pub fn start_episode(&mut self, plan: &TrialPlan, joints: &[f64; JOINTS]) -> Episode {
        let mut y = Box::new([0.0; UNITS]);
        let f = self.rbf.encode(joints, &mut y);
        let learner = plan
            .expert
            .map(|e| self.experts[e as usize].params.take().unwrap_or_default());
        let cur = match &learner {
            Some(l) => l.forward(&y),
            None => Forward {
                value: 0.0,
                action: [0.5; JOINTS],
            },
        };
        let teacher_cur = match plan.teacher {
            Some((t, _)) => self.teacher(t).forward(&y),
            None => cur,
        };
        Episode {
            y,
            f,
            y_next: Box::new([0.0; UNITS]),
            y_prev: Box::new([0.0; UNITS]),
            pending: None,
            learner,
            cur,
            teacher_cur,
            cmd: [0.5; JOINTS],
            noise: Noise::default(),
            sd: plan.noise_sd,
        }
    }

    fn teacher(&self, id: u32) -> &Expert {
        // A teacher has competence >= the transfer threshold, so it has been
        // trained; an untrained one (all zeros) is the fresh expert.
        static ZERO: std::sync::OnceLock<Expert> = std::sync::OnceLock::new();
        self.experts[id as usize]
            .params
            .as_ref()
            .unwrap_or_else(|| ZERO.get_or_init(Expert::new))
    }

    /// Algorithm 1 l. 24: the joint deltas of this step (actor of the
    /// controlling expert plus smoothed noise, Eq. 15), four normal draws
    /// from `noise_rng`.
    pub fn act(&self, plan: &TrialPlan, ep: &mut Episode, noise_rng: &mut Stream) -> [f64; JOINTS] {
        let z = [
            noise_rng.normal(),
            noise_rng.normal(),
            noise_rng.normal(),
            noise_rng.normal(),
        ];
        ep.noise.advance(ep.sd, self.cfg.noise_ema, z);
        let out = if plan.teacher.is_some() {
            ep.teacher_cur.action
        } else {
            ep.cur.action
        };
        ep.cmd = ep.noise.apply(&out);
        expert::to_delta(&ep.cmd, &self.max_delta)
    }

    /// The reward of a step event (Appendix "Experts").
    pub fn reward(&self, event: StepEvent) -> f64 {
        match event {
            StepEvent::None => 0.0,
            StepEvent::Goal => self.cfg.reward_goal,
            StepEvent::OtherChange => self.cfg.reward_other_sphere,
            StepEvent::Obstacle => self.cfg.reward_obstacle,
            StepEvent::Timeout => self.cfg.reward_timeout,
        }
    }

    /// GM for the plan's goal: does `change` match the pursued goal?
    pub fn goal_matched(&self, plan: &TrialPlan, change: &M) -> bool {
        match plan.goal {
            Some(g) => self.memory.matches(g as usize, change),
            None => false,
        }
    }

    /// Algorithm 1 l. 28: train on the transition to `joints_next` with
    /// `event` (TD(0), or the teacher's outputs when transferring).
    ///
    /// The TD step needs the critic at the next state with the current
    /// weights, `V_t(s') = w_t . y'`, before its own update
    /// `w_{t+1} = w_t + g_t y` is known, and then the forward pass at `s'`
    /// with `w_{t+1}`. Both come from one pass over the weights: the pass
    /// adds the previous step's pending update and reads the five rows at
    /// `y'` (giving `w_t . y'`); the new update is kept pending, and the
    /// forward pass at `s'` follows from `w_{t+1} . y' = w_t . y' + g_t
    /// (y . y')`, with `y . y'` from the factors ([`expert::overlap`]). A
    /// terminal step (and [`Agent::finish_trial`]) adds what is pending.
    pub fn learn(
        &self,
        plan: &TrialPlan,
        ep: &mut Episode,
        joints_next: &[f64; JOINTS],
        event: StepEvent,
    ) {
        let terminal = event != StepEvent::None;
        let Some(learner) = ep.learner.as_mut() else {
            return;
        };
        let lr_c = self.cfg.critic_lr;
        let lr_a = self.cfg.actor_lr;
        if let Some((t, _)) = plan.teacher {
            flush(learner, &ep.y_prev, &mut ep.pending);
            let (gc, ga) = transfer::teaching_steps(lr_c, lr_a, &ep.teacher_cur, &ep.cur);
            if terminal {
                learner.learn(&ep.y, gc, ga);
            } else {
                ep.f = self.rbf.encode(joints_next, &mut ep.y_next);
                ep.cur = learner.learn_and_forward(&ep.y, gc, ga, &ep.y_next);
                ep.teacher_cur = self.teacher(t).forward(&ep.y_next);
                std::mem::swap(&mut ep.y, &mut ep.y_next);
            }
            return;
        }
        let r = self.reward(event);
        if terminal {
            flush(learner, &ep.y_prev, &mut ep.pending);
            let delta = r - ep.cur.value;
            let ga = Expert::actor_steps(lr_a, delta, &ep.cmd, &ep.cur.action);
            learner.learn(&ep.y, lr_c * delta, ga);
        } else {
            let f_next = self.rbf.encode(joints_next, &mut ep.y_next);
            let d = match ep.pending.take() {
                Some((gc, ga)) => learner.add_weights_and_dot(&ep.y_prev, gc, ga, &ep.y_next),
                None => learner.dots(&ep.y_next),
            };
            let v_next = d[0] + learner.critic_bias;
            let delta = r + self.cfg.discount * v_next - ep.cur.value;
            let ga = Expert::actor_steps(lr_a, delta, &ep.cmd, &ep.cur.action);
            let gc = lr_c * delta;
            learner.add_biases(gc, ga);
            let p = expert::overlap(&ep.f, &f_next);
            let mut d_new = [d[0] + gc * p; 1 + JOINTS];
            for j in 0..JOINTS {
                d_new[1 + j] = d[1 + j] + ga[j] * p;
            }
            ep.cur = learner.forward_from(d_new);
            ep.pending = Some((gc, ga));
            ep.f = f_next;
            // y_prev <- y, y <- y_next; the old y_prev becomes scratch.
            std::mem::swap(&mut ep.y_prev, &mut ep.y);
            std::mem::swap(&mut ep.y, &mut ep.y_next);
        }
    }

    /// Algorithm 1 l. 29-33: the trial ended early on `obstacle`; returns
    /// the rcf bits added for the pursued goal.
    pub fn obstacle_failure(&mut self, plan: &TrialPlan, obstacle: u8) -> Option<u16> {
        let g = plan.goal? as usize;
        // The expert that moved: the teacher's in a transfer, else the
        // goal-context's own.
        let mover = plan.teacher.map(|t| t.0).or(plan.expert)?;
        let bits = context::relevant_feature(
            self.switches.smart_context_detector,
            self.goals[g].rcf,
            obstacle,
            plan.prior,
            self.cfg.competence_threshold,
            self.experts[mover as usize].d,
            self.cfg.scd_expert_level,
        )?;
        self.goals[g].rcf |= bits;
        Some(bits)
    }

    /// Algorithm 1 l. 35-37 and goal discovery: update predictor, Delta C,
    /// Q, expert selector and noise decrease, copy on a successful
    /// transfer, and store a new goal if `change` is new.
    pub fn finish_trial(
        &mut self,
        plan: &TrialPlan,
        mut ep: Episode,
        success: bool,
        change: Option<&M>,
    ) -> TrialEnd {
        let mut end = TrialEnd {
            posterior: 0.0,
            delta_c: 0.0,
            value: 0.0,
            copied: false,
            discovered: None,
        };
        if let (Some(g), Some(e)) = (plan.goal, plan.expert) {
            let cfg = &self.cfg;
            let pt = cfg.im_window as usize;
            let entry = self.goals[g as usize]
                .contexts
                .get_mut(&plan.goal_context)
                .expect("the pursued context exists");
            entry.competence.update(success, cfg.competence_rate, pt);
            end.posterior = entry.competence.chi;
            end.delta_c = competence::delta_c(
                cfg.im_signal,
                cfg.im_absolute,
                &entry.competence,
                plan.prior,
                pt,
            );
            competence::ema(&mut entry.value, end.delta_c, cfg.goal_value_ema);
            end.value = entry.value;
            let s = if success { 1.0 } else { 0.0 };
            competence::ema(
                &mut entry.selector[plan.arm as usize],
                s,
                cfg.expert_value_ema,
            );
            let mut learner = ep.learner.take().unwrap_or_default();
            flush(&mut learner, &ep.y_prev, &mut ep.pending);
            if let (Some((t, _)), true) = (plan.teacher, success) {
                transfer::copy(self.teacher(t), &mut learner);
                self.experts[e as usize].d = self.experts[t as usize].d;
                end.copied = true;
            }
            let rate = self.cfg.noise_decrease_ema;
            let slot = &mut self.experts[e as usize];
            competence::ema(&mut slot.d, s, rate);
            slot.params = Some(learner);
        }
        if let Some(m) = change
            && let Some(i) = self.memory.discover(m)
        {
            self.goals.push(Goal {
                rcf: self.switches.initial_rcf,
                contexts: BTreeMap::new(),
            });
            end.discovered = Some(i as u8);
        }
        end
    }

    /// Feed what `plan`'s trial changed to the state digest: the trained
    /// expert's weights and d, the pursued goal-context's predictor, value
    /// and selector, the goal's rcf, and the number of goals and experts, and the size of the goal memory.
    pub fn hash_trial(&self, plan: &TrialPlan, h: &mut blake3::Hasher) {
        h.update(&(self.goals.len() as u64).to_le_bytes());
        h.update(&self.memory.total_size().to_le_bytes());
        h.update(&(self.experts.len() as u64).to_le_bytes());
        if let (Some(g), Some(e)) = (plan.goal, plan.expert) {
            let slot = &self.experts[e as usize];
            h.update(&slot.d.to_bits().to_le_bytes());
            if let Some(p) = &slot.params {
                p.hash_into(h);
            }
            let goal = &self.goals[g as usize];
            h.update(&goal.rcf.to_le_bytes());
            let entry = &goal.contexts[&plan.goal_context];
            h.update(&entry.competence.chi.to_bits().to_le_bytes());
            for x in &entry.competence.history {
                h.update(&x.to_bits().to_le_bytes());
            }
            h.update(&entry.value.to_bits().to_le_bytes());
            for x in &entry.selector {
                h.update(&x.to_bits().to_le_bytes());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    use crate::agent::goals::tests::Bits;
    use crate::rng::StreamId;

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
}
