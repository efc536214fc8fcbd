//! The four systems of Section IV-B ([`System`]) and the switches that
//! make each ([`Switches`]): the only place the systems differ.

use serde::{Deserialize, Serialize};

use super::context;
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
