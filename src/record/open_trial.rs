//! An outside agent's trial record ([`OpenTrial`]), as its recording
//! (format 5) holds it, and the limits on it: the lowest layer of
//! `record/`, below the schema that encodes it and the caps derived from
//! it ([`super::outside`] records and re-simulates such trials).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::experiment::{Outcome, TrialRecord};
use crate::open::{Commands, End};
use crate::sim::Touch;

/// Largest blob of the agent's own fields one trial may carry.
pub const MAX_FIELDS_BYTES: usize = 4096;

/// Most steps an episode of a recorded outside agent may take
/// (`world.max_steps` of its config): it bounds a trial record's size, and
/// so what a reader of such a file must be ready to hold (see
/// [`crate::record::caps`]).
pub const MAX_RECORDED_STEPS: u32 = 10_000;

/// Every step's commands of one trial, to the bit: as float32 when every
/// one of them is exactly a float32 (Python's actions are), which halves
/// what is stored and compressed, else as given (float64).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CommandLog {
    /// Each command exactly a float32: 32 bytes a step, little-endian, in
    /// the order of [`Commands`] (left arm's pitch, roll, yaw, elbow, then
    /// the right arm's), stored as one byte string (encoded by copying,
    /// not number by number).
    F32(#[serde(with = "serde_bytes")] Vec<u8>),
    /// As given.
    F64(Vec<Commands>),
}

/// Bytes of one step of [`CommandLog::F32`].
const F32_STEP: usize = 32;

impl Default for CommandLog {
    fn default() -> Self {
        CommandLog::F32(Vec::new())
    }
}

impl CommandLog {
    /// The log of `commands`: float32 when that loses no bit.
    pub fn of(commands: Vec<Commands>) -> Self {
        Self::f32_of(&commands).unwrap_or(CommandLog::F64(commands))
    }

    /// [`CommandLog::of`] a slice (copied only when it must be float64).
    pub fn of_slice(commands: &[Commands]) -> Self {
        Self::f32_of(commands).unwrap_or_else(|| CommandLog::F64(commands.to_vec()))
    }

    fn f32_of(commands: &[Commands]) -> Option<Self> {
        let exact = |x: f64| f64::from(x as f32).to_bits() == x.to_bits();
        if !commands.iter().flatten().flatten().all(|&x| exact(x)) {
            return None;
        }
        let mut bytes = Vec::with_capacity(commands.len() * F32_STEP);
        for &x in commands.iter().flatten().flatten() {
            bytes.extend_from_slice(&(x as f32).to_le_bytes());
        }
        Some(CommandLog::F32(bytes))
    }

    /// Steps logged.
    pub fn len(&self) -> usize {
        match self {
            CommandLog::F32(b) => b.len() / F32_STEP,
            CommandLog::F64(v) => v.len(),
        }
    }

    /// No step logged?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Step `k`'s commands, as the world took them.
    pub fn get(&self, k: usize) -> Option<Commands> {
        match self {
            CommandLog::F32(b) => {
                let step = b.get(k * F32_STEP..(k + 1) * F32_STEP)?;
                let x = |i: usize| {
                    let w = [
                        step[4 * i],
                        step[4 * i + 1],
                        step[4 * i + 2],
                        step[4 * i + 3],
                    ];
                    f64::from(f32::from_le_bytes(w))
                };
                Some(std::array::from_fn(|arm| {
                    std::array::from_fn(|j| x(4 * arm + j))
                }))
            }
            CommandLog::F64(v) => v.get(k).copied(),
        }
    }

    /// Every step's commands, in order.
    pub fn to_vec(&self) -> Vec<Commands> {
        (0..self.len()).filter_map(|k| self.get(k)).collect()
    }
}

/// How an episode of an outside agent ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OpenEnd {
    /// What ended it: a sphere or an obstacle touched, or the step limit.
    pub outcome: Outcome,
    /// The arm that touched (0 left, 1 right); 0 for a time-out.
    pub arm: u8,
}

/// One episode of an outside agent, as its recording holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OpenTrial {
    /// Trial (episode) index, from 0.
    pub trial: u64,
    /// Its context (9 bits).
    pub context: u16,
    /// `Some(n)`: the context is the `n`-th (from 0) drawn from the seed's
    /// contexts stream; `None`: fixed by the agent (which draws nothing).
    pub draw: Option<u64>,
    /// The chained world-state digest before it (after the previous
    /// trial), so that every trial can be re-simulated on its own.
    pub start_digest: u64,
    /// The sphere it pursued (0 left, 1 centre, 2 right), if it declared one.
    pub goal: Option<u8>,
    /// Is it the first episode of the recording that declared its goal?
    /// (Where the goal's performance curve starts, as a goal's discovery
    /// starts C-GRAIL's.)
    pub first_declared: bool,
    /// How it ended; `None`: reset before it ended.
    pub end: Option<OpenEnd>,
    /// Steps taken.
    pub steps: u32,
    /// The reward of its last step (the paper's, for the declared goal; 0
    /// without one).
    pub reward: f64,
    /// Both arms' commands at every step, exactly as given to
    /// [`crate::open::OpenEnded::step`] (`[left, right]`, each pitch, roll, yaw, elbow).
    pub commands: CommandLog,
    /// The chained world-state digest after its last step
    /// ([`crate::open::OpenEnded::digest`]).
    pub digest: u64,
    /// The agent's own fields, opaque to cgrail (at most
    /// [`MAX_FIELDS_BYTES`]).
    pub fields: Vec<u8>,
}

impl OpenTrial {
    /// Did it touch its declared goal's sphere?
    pub fn success(&self) -> bool {
        matches!(
            (self.goal, self.end),
            (Some(g), Some(OpenEnd { outcome: Outcome::Sphere(s), .. })) if s == g
        )
    }

    /// The trial as cgrail's commands read every trial: its context, goal
    /// (by sphere: goal `g` is sphere `g`, discovered the first time an
    /// episode declares it), outcome, success, steps, and the world digest
    /// as its state digest. What an outside agent does not have (goal
    /// contexts, probabilities, experts) is empty or 0. An episode reset
    /// before it ended reads as a time-out that failed.
    pub fn view(&self) -> TrialRecord {
        let end = self.end.unwrap_or(OpenEnd {
            outcome: Outcome::Timeout,
            arm: 0,
        });
        TrialRecord {
            trial: self.trial,
            context: self.context,
            goal: self.goal,
            arm: end.arm,
            outcome: end.outcome,
            success: self.success(),
            steps: self.steps,
            discovered_goals: match (self.first_declared, self.goal) {
                (true, Some(g)) => vec![(g, g)],
                _ => vec![],
            },
            state_digest: self.digest,
            ..TrialRecord::default()
        }
    }
}

/// Is `name` usable as an outside agent's system name? (Not one of
/// cgrail's four, 1 to 64 characters of letters, digits, `-`, `_`, `.`.)
pub fn check_agent_name(name: &str) -> Result<()> {
    if crate::agent::System::ALL.iter().any(|s| s.name() == name) {
        return Err(Error::Invalid(format!(
            "system '{name}' is one of cgrail's own systems: give your agent a name of its own"
        )));
    }
    let ok = (1..=64).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if !ok {
        return Err(Error::Invalid(format!(
            "system {name:?}: give 1 to 64 letters, digits, '-', '_' or '.'"
        )));
    }
    Ok(())
}
/// The [`OpenEnd`] of an [`End`].
pub fn open_end(end: End) -> OpenEnd {
    match end {
        End::Timeout => OpenEnd {
            outcome: Outcome::Timeout,
            arm: 0,
        },
        End::Touch(arm, t) => OpenEnd {
            outcome: match t {
                Touch::Sphere(s) => Outcome::Sphere(s),
                Touch::Obstacle(o) => Outcome::Obstacle(o),
            },
            arm: arm.index() as u8,
        },
    }
}
