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
//! The agent's state ([`Agent`]) lies in `state.rs` and the four systems
//! and their switches ([`System`], [`Switches`]) in `system.rs`; this file
//! declares the modules and re-exports them. The files use each other one
//! way (`tests/modules.rs` checks it): the concepts above, `system.rs`,
//! `state.rs`, then [`trial`], which adds the phases to [`Agent`]; none
//! uses this file.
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
mod state;
mod system;
pub mod transfer;
pub mod trial;

pub use config::AgentConfig;
pub use state::{Agent, ContextEntry, ExpertSlot, Goal};
pub use system::{Switches, System};
pub use trial::{Created, Episode, StepEvent, TrialEnd, TrialPlan};

#[cfg(test)]
mod tests;
