//! The expert selector: which arm's expert controls the robot for the
//! selected goal in its current context (Section III-B5; Appendix "Expert
//! Selector").
//!
//! Each goal-context couple `(g, phi^g)` owns one expert per arm and one
//! value per arm: an EMA (`agent.expert_value_ema`, 0.3) of the goal-matching
//! outcome (1 success, 0 failure) of the trials that arm's expert
//! controlled. The arm is drawn by a softmax (Eq. 8 rule, temperature
//! `agent.expert_tau`, 0.05) over the two values, from the
//! `ExpertSelection` stream. Values start at 0 (both arms equally likely).

use super::goal_selector::softmax;

/// Arms per goal-context couple.
pub const ARMS: usize = 2;

/// The arm probabilities for values `v` (Eq. 8 at temperature `tau`).
pub fn probabilities(v: &[f64; ARMS], tau: f64) -> Vec<f64> {
    softmax(v, tau)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arm_probabilities() {
        let p = probabilities(&[0.0, 0.0], 0.05);
        assert_eq!(p, vec![0.5, 0.5]);
        let p = probabilities(&[0.3, 0.0], 0.05);
        let e6 = libm::exp(6.0);
        assert!((p[0] - e6 / (1.0 + e6)).abs() < 1e-15);
    }
}
