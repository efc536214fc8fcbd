//! The trial loop of Algorithm 1: world + agent -> one [`TrialRecord`] per
//! trial, handed to a [`Sink`]. The loop never does I/O itself.
//!
//! (Skeleton: the record type is the contract between the trial loop and the
//! record/replay/diff/summarize tools; the loop is being built.)

use serde::{Deserialize, Serialize};

use crate::agent::System;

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

/// A running experiment: world, agent and random streams, one trial at a time.
///
/// PLACEHOLDER until the agent lands: it draws the context sequence from the
/// `Contexts` stream (the real one) and reports every trial as a time-out.
/// The API is the contract the record/replay tools use.
#[derive(Debug, Clone)]
pub struct Experiment {
    spec: RunSpec,
    state: PlaceholderState,
    contexts: crate::rng::Stream,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct PlaceholderState {
    next_trial: u64,
    digest: u64,
    contexts: crate::rng::StreamState,
}

impl Experiment {
    /// A fresh experiment at trial 0. Validates the config.
    pub fn new(spec: &RunSpec) -> crate::Result<Self> {
        spec.config.validate()?;
        let contexts = crate::rng::Stream::new(spec.seed, crate::rng::StreamId::Contexts);
        Ok(Experiment {
            spec: spec.clone(),
            state: PlaceholderState {
                next_trial: 0,
                digest: 0,
                contexts: contexts.state(),
            },
            contexts,
        })
    }

    /// The spec this experiment runs.
    pub fn spec(&self) -> &RunSpec {
        &self.spec
    }

    /// Index of the next trial to run (= trials done).
    pub fn next_trial_index(&self) -> u64 {
        self.state.next_trial
    }

    /// Run one trial and return its record.
    pub fn step_trial(&mut self) -> TrialRecord {
        let context = (self.contexts.next_u64() & 0x1ff) as u16;
        let trial = self.state.next_trial;
        self.state.next_trial += 1;
        let mut h = blake3::Hasher::new();
        h.update(&self.state.digest.to_le_bytes());
        h.update(&trial.to_le_bytes());
        h.update(&context.to_le_bytes());
        self.state.digest = u64::from_le_bytes(h.finalize().as_bytes()[..8].try_into().unwrap());
        self.state.contexts = self.contexts.state();
        TrialRecord {
            trial,
            context,
            goal_contexts: vec![],
            new_contexts: vec![],
            goal_probabilities: vec![],
            goal: None,
            arm: 0,
            expert: None,
            expert_probabilities: vec![],
            prior: 0.0,
            posterior: 0.0,
            delta_c: 0.0,
            transfer: None,
            outcome: Outcome::Timeout,
            success: false,
            steps: self.spec.config.world.max_steps,
            rcf_added: vec![],
            discovered_goals: vec![],
            noise_sd: 0.0,
            state_digest: self.state.digest,
        }
    }

    /// The whole state, postcard-encoded: restoring it continues bit-identically.
    pub fn checkpoint(&self) -> Vec<u8> {
        postcard::to_stdvec(&self.state).expect("state serialises")
    }

    /// An experiment restored from [`Experiment::checkpoint`] bytes of a run of `spec`.
    pub fn restore(spec: &RunSpec, checkpoint: &[u8]) -> crate::Result<Self> {
        spec.config.validate()?;
        let state: PlaceholderState = postcard::from_bytes(checkpoint)
            .map_err(|e| crate::Error::Invalid(format!("checkpoint does not decode: {e}")))?;
        let contexts =
            crate::rng::Stream::restore(spec.seed, crate::rng::StreamId::Contexts, state.contexts);
        Ok(Experiment {
            spec: spec.clone(),
            state,
            contexts,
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
