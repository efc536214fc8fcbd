//! The smart context detector (SCD, Section III-B3; Eq. 6; Algorithm 1 lines
//! 10-19 and 29-33; Appendix "Contextual Features and Competence
//! Threshold").
//!
//! Each goal `g` has a mask `rcf^g` of relevant contextual features over the
//! nine obstacle-presence bits. Context matching (CM) gives the
//! goal-specific context `phi^g = f^phi AND rcf^g` (Eq. 6, the elementwise
//! product of binary vectors). The SCD adds a feature to `rcf^g` when, while
//! training on `g`, a failure ends the trial before the time limit and the
//! prior competence `chi(g | phi^g)` exceeds the competence threshold; the
//! feature added is that of the obstacle at the scoop (the touched
//! obstacle's index is its feature's bit), nothing else.
//!
//! # Design
//!
//! - The only failure that ends a trial early and relates to a contextual
//!   feature is an obstacle touch; touching a non-goal sphere also ends the
//!   trial but involves no obstacle feature, so it never changes `rcf`.
//! - The comparison is strict (`prior > threshold`), as in Algorithm 1 l. 29.
//! - The initial mask is a system switch: zeros for `smart-c-bandit` and
//!   `c-grail` (Ockham: start from one blank context), all ones for
//!   `c-transfer` (every one of the 512 contexts is its own), and zeros that
//!   never grow for `bandit` (the detector is off: one blank context per goal).

/// All nine obstacle features.
pub use crate::percept::ALL_FEATURES;
use crate::percept::N_OBSTACLES;

/// CM (Eq. 6): the goal-specific context of `features` under mask `rcf`.
pub fn goal_context(features: u16, rcf: u16) -> u16 {
    features & rcf & ALL_FEATURES
}

/// The SCD's rcf update (Algorithm 1 l. 29-33): the bits to add to `rcf`
/// after the trial ended early by touching `obstacle`, or `None`.
///
/// Adds only the touched obstacle's bit, only when the detector is
/// `enabled`, the prior competence is above `threshold`, the expert that
/// moved has a success level `mover_level` above `gate` (a `gate` of 0
/// turns this condition off; see [`crate::agent::AgentConfig::scd_expert_level`]),
/// and the bit is not already set.
pub fn relevant_feature(
    enabled: bool,
    rcf: u16,
    obstacle: u8,
    prior: f64,
    threshold: f64,
    mover_level: f64,
    gate: f64,
) -> Option<u16> {
    if !enabled || obstacle as usize >= N_OBSTACLES || prior <= threshold {
        return None;
    }
    if gate > 0.0 && mover_level <= gate {
        return None;
    }
    let bit = 1u16 << obstacle;
    if rcf & bit != 0 { None } else { Some(bit) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cm_masks_the_features() {
        assert_eq!(goal_context(0b1_0110_1011, 0), 0);
        assert_eq!(goal_context(0b1_0110_1011, 0b0000_0011), 0b11);
        assert_eq!(goal_context(0b1_0110_1011, ALL_FEATURES), 0b1_0110_1011);
        assert_eq!(goal_context(0xffff, ALL_FEATURES), ALL_FEATURES);
    }

    #[test]
    fn rcf_grows_only_above_the_competence_threshold() {
        let f =
            |on, rcf, obstacle, prior| relevant_feature(on, rcf, obstacle, prior, 0.4, 0.0, 0.0);
        assert_eq!(f(true, 0, 4, 0.41), Some(1 << 4));
        assert_eq!(f(true, 0, 4, 0.40), None, "not above");
        assert_eq!(f(true, 0, 4, 0.10), None);
        assert_eq!(f(false, 0, 4, 0.9), None, "SCD off");
        assert_eq!(f(true, 1 << 4, 4, 0.9), None, "already set");
        assert_eq!(f(true, 1 << 4, 0, 0.9), Some(1));
    }

    #[test]
    fn the_gate_on_the_moving_expert_needs_its_level_above_the_gate() {
        let f = |level, gate| relevant_feature(true, 0, 4, 0.9, 0.4, level, gate);
        assert_eq!(f(0.21, 0.2), Some(1 << 4));
        assert_eq!(f(0.20, 0.2), None, "not above");
        assert_eq!(f(0.05, 0.2), None);
        assert_eq!(f(0.0, 0.0), Some(1 << 4), "a gate of 0 is off");
        // The gate adds a condition; it never adds a bit the rest refuses.
        assert_eq!(relevant_feature(true, 0, 4, 0.3, 0.4, 0.9, 0.2), None);
        assert_eq!(relevant_feature(false, 0, 4, 0.9, 0.4, 0.9, 0.2), None);
    }
}
