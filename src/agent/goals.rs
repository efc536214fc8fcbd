//! Goal discovery into the goal-representation memory (GR-M) and goal
//! matching (GM) (Section III-B2 and III-B8, Appendix "Visual Input and
//! Change Recognition").
//!
//! The agent is not told how many goals exist. Whenever the camera's change
//! detector reports a change (here: a sphere lighting up when touched), the
//! change map is compared with every stored representation; a map that
//! overlaps none of them is new, is stored, and is associated with the next
//! free unit of the goal selector (its index is the goal's index). Goal
//! matching for the pursued goal `g` is 1 when the change map overlaps
//! `g`'s representation, 0 otherwise (no change at all is also 0).
//!
//! # Design
//!
//! - The stored representation is the first change map that discovered the
//!   goal; it is never averaged or updated (the paper stores it once).
//! - The memory is generic over [`GoalImage`] so the mechanism can be tested
//!   on hand-built images; the experiment uses the world's change maps.
//! - Discovery happens with or without a pursued goal: during free
//!   exploration (no goal known yet) and while pursuing a known goal, when a
//!   different, never-seen change happens (that trial is a failure for the
//!   pursued goal).

use serde::{Deserialize, Serialize};

/// A binary change image as the agent sees it.
pub trait GoalImage {
    /// Do the two images share at least one changed pixel?
    fn overlaps(&self, other: &Self) -> bool;
}

/// The goal-representation memory: one stored change image per discovered goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalMemory<M> {
    reps: Vec<M>,
}

impl<M> Default for GoalMemory<M> {
    fn default() -> Self {
        GoalMemory { reps: Vec::new() }
    }
}

impl<M: GoalImage + Clone> GoalMemory<M> {
    /// Number of known goals.
    pub fn len(&self) -> usize {
        self.reps.len()
    }

    /// Is no goal known yet?
    pub fn is_empty(&self) -> bool {
        self.reps.is_empty()
    }

    /// The stored representation of goal `g`.
    pub fn representation(&self, g: usize) -> &M {
        &self.reps[g]
    }

    /// GM: 1 (true) if `change` overlaps the representation of goal `g`.
    pub fn matches(&self, g: usize, change: &M) -> bool {
        self.reps[g].overlaps(change)
    }

    /// GR-M: store `change` as a new goal if it overlaps no stored one;
    /// returns the new goal's index.
    pub fn discover(&mut self, change: &M) -> Option<usize> {
        if self.reps.iter().any(|r| r.overlaps(change)) {
            None
        } else {
            self.reps.push(change.clone());
            Some(self.reps.len() - 1)
        }
    }
}

impl GoalImage for crate::sim::ChangeMap {
    fn overlaps(&self, other: &Self) -> bool {
        crate::sim::ChangeMap::overlaps(self, other)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A hand-built image: the set bits of a u64.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct Bits(pub u64);
    impl GoalImage for Bits {
        fn overlaps(&self, other: &Self) -> bool {
            self.0 & other.0 != 0
        }
    }

    #[test]
    fn new_changes_become_goals_and_known_ones_do_not() {
        let mut m = GoalMemory::default();
        assert!(m.is_empty());
        assert_eq!(m.discover(&Bits(0b0011)), Some(0));
        assert_eq!(m.discover(&Bits(0b0110)), None, "overlaps goal 0");
        assert_eq!(m.discover(&Bits(0b1000)), Some(1));
        assert_eq!(m.len(), 2);
        assert!(m.matches(0, &Bits(0b0010)));
        assert!(!m.matches(1, &Bits(0b0010)));
        assert!(m.matches(1, &Bits(0b1100)));
    }
}
