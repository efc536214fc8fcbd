//! The C-GRAIL agent (Section III) and its ablations (Section IV-B).
//!
//! (Skeleton: the agent is being built; see issue "The C-GRAIL agent".)

use serde::{Deserialize, Serialize};

use crate::error::Result;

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
            .ok_or_else(|| crate::Error::Invalid(format!(
                "unknown system '{s}': expected one of bandit, c-transfer, smart-c-bandit, c-grail"
            )))
    }
}

/// Agent parameters (defaults: the paper's appendix).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// Goal-selector softmax temperature (default: `0.01`).
    pub goal_tau: f64,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig { goal_tau: 0.01 }
    }
}

impl AgentConfig {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        crate::config::check_range("agent.goal_tau", self.goal_tau, 1e-6, 100.0)
    }
}
