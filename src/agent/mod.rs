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
//! and around them:
//!
//! - [`trial`]: the phases of one trial of Algorithm 1 that
//!   [`crate::experiment`] calls in order: [`Agent::begin_trial`] (l. 10-22:
//!   context matching, new contexts, goal selection, transfer or expert
//!   selection), then per step [`Agent::act`] and [`Agent::learn`] (l. 23-28)
//!   with [`Agent::obstacle_failure`] (l. 29-33), then
//!   [`Agent::finish_trial`] (l. 35-37, plus goal discovery);
//! - [`config`]: the parameters ([`AgentConfig`]), the Appendix's values.
//!
//! This module holds the agent's state ([`Agent`]) and the system switches
//! ([`Switches`]).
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
//!   phases of [`trial`].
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
pub mod config;
pub mod context;
pub mod expert;
pub mod expert_selector;
pub mod goal_selector;
pub mod goals;
pub mod transfer;
pub mod trial;

pub use config::AgentConfig;
pub use trial::{Created, Episode, StepEvent, TrialEnd, TrialPlan};

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::Result;

use competence::Competence;
use expert::{Expert, JOINTS, Rbf};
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
    /// An agent cgrail does not know, recorded in the open-ended
    /// experiment ([`crate::open`]); its own name is the recording's
    /// [`crate::record::RecordingHeader::agent`]. Not a system cgrail can
    /// run: [`crate::experiment::Experiment::new`] refuses it, and it is
    /// not in [`System::ALL`].
    Outside,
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
            System::Outside => "outside",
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

    /// Allocate the two (untrained) experts of goal-context `(goal, context)`.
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

    /// Expert `id`'s parameters, as a teacher.
    fn teacher(&self, id: u32) -> &Expert {
        // A teacher has competence >= the transfer threshold, so it has been
        // trained; an untrained one (all zeros) is the fresh expert.
        static ZERO: std::sync::OnceLock<Expert> = std::sync::OnceLock::new();
        self.experts[id as usize]
            .params
            .as_ref()
            .unwrap_or_else(|| ZERO.get_or_init(Expert::new))
    }
}

#[cfg(test)]
mod tests;
