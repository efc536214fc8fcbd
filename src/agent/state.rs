//! The agent's learnable state ([`Agent`]): its goals, their
//! goal-contexts ([`ContextEntry`]) and its experts ([`ExpertSlot`]), with
//! the accessors and the allocation of experts that the phases of a trial
//! (`trial.rs`, which adds their methods to [`Agent`]) build on.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::competence::Competence;
use super::config::AgentConfig;
use super::expert::{Expert, JOINTS, Rbf};
use super::expert_selector::ARMS;
use super::goals::{GoalImage, GoalMemory};
use super::system::{Switches, System};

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
    pub(super) system: System,
    pub(super) cfg: AgentConfig,
    pub(super) switches: Switches,
    #[serde(skip, default = "default_rbf")]
    pub(super) rbf: Rbf,
    pub(super) limits: [(f64, f64); JOINTS],
    pub(super) max_delta: [f64; JOINTS],
    pub(super) memory: GoalMemory<M>,
    pub(super) goals: Vec<Goal>,
    pub(super) experts: Vec<ExpertSlot>,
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
    pub(super) fn new_experts(&mut self, goal: u8, context: u16) -> [u32; ARMS] {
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
    pub(super) fn teacher(&self, id: u32) -> &Expert {
        // A teacher has competence >= the transfer threshold, so it has been
        // trained; an untrained one (all zeros) is the fresh expert.
        static ZERO: std::sync::OnceLock<Expert> = std::sync::OnceLock::new();
        self.experts[id as usize]
            .params
            .as_ref()
            .unwrap_or_else(|| ZERO.get_or_init(Expert::new))
    }
}
