//! The agent's parameters (Appendix of the paper): [`AgentConfig`], its
//! defaults and their validation. Where the paper leaves a detail open, the
//! field says so ("open detail") and names cgrail's choice.

use serde::{Deserialize, Serialize};

use super::competence::ImSignal;
use crate::error::Result;
use crate::validate::{check_range, check_range_u};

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
    /// the noise reaches, other spheres' plates included. Measured
    /// (`docs/lab/world-design.md`): ungated, C-GRAIL kept 38-48 goal-contexts and was at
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
