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
//! - **Occlusion.** The arm's pixels never count as change (Appendix), and
//!   the arm is at the sphere when it touches it, so a change map is often
//!   only part of the sphere, split by the arm's silhouette. Two partial
//!   views of one sphere can share no pixel (seen in cgrail runs: 2 of 144
//!   runs stored the left sphere twice, as its left and its right half,
//!   diagonally adjacent), and GM then missed touches of the pursued goal.
//!   Two rules make GM and discovery robust to this: (1) "overlap" allows
//!   one pixel (a changed pixel on or 8-adjacent to the representation:
//!   [`GoalImage::near`]); in cgrail's camera the spheres' images are at
//!   least 7 pixels apart, so this never merges two spheres; (2) every
//!   change map that matches a stored goal is added (union) to its
//!   representation, which so grows toward the whole sphere and later
//!   partial views overlap it. A change near no representation is new.
//!   (Before, the representation was the first change map, never updated,
//!   and overlap was exact.)
//! - The memory is generic over [`GoalImage`] so the mechanism can be tested
//!   on hand-built images; the experiment uses the world's change maps
//!   ([`crate::percept::ChangeMap`]).
//! - Discovery happens with or without a pursued goal: during free
//!   exploration (no goal known yet) and while pursuing a known goal, when a
//!   different, never-seen change happens (that trial is a failure for the
//!   pursued goal).

use serde::{Deserialize, Serialize};

/// A binary change image as the agent sees it.
pub trait GoalImage {
    /// Do the two images share at least one changed pixel?
    fn overlaps(&self, other: &Self) -> bool;
    /// Does `other` overlap `self` with a tolerance of one pixel (GM)?
    fn near(&self, other: &Self) -> bool;
    /// The image of the pixels changed in either.
    fn union(&self, other: &Self) -> Self;
    /// Number of changed pixels (for the state digest).
    fn size(&self) -> u32;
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

    /// GM: 1 (true) if `change` overlaps the representation of goal `g`
    /// (with the one-pixel tolerance, see the module doc).
    pub fn matches(&self, g: usize, change: &M) -> bool {
        self.reps[g].near(change)
    }

    /// GR-M: if `change` matches a stored goal, add it to the first such
    /// goal's representation and return `None`; otherwise store it as a new
    /// goal and return its index.
    pub fn discover(&mut self, change: &M) -> Option<usize> {
        if let Some(r) = self.reps.iter_mut().find(|r| r.near(change)) {
            *r = r.union(change);
            None
        } else {
            self.reps.push(change.clone());
            Some(self.reps.len() - 1)
        }
    }

    /// Store `image` as a new goal's representation, unconditionally (for
    /// agents built by hand; discovery goes through [`Self::discover`]).
    pub fn push(&mut self, image: M) -> usize {
        self.reps.push(image);
        self.reps.len() - 1
    }

    /// Changed pixels over all representations (for the state digest).
    pub fn total_size(&self) -> u64 {
        self.reps.iter().map(|r| r.size() as u64).sum()
    }
}

impl GoalImage for crate::percept::ChangeMap {
    fn overlaps(&self, other: &Self) -> bool {
        crate::percept::ChangeMap::overlaps(self, other)
    }
    fn near(&self, other: &Self) -> bool {
        crate::percept::ChangeMap::touches(self, other)
    }
    fn union(&self, other: &Self) -> Self {
        crate::percept::ChangeMap::union(self, other)
    }
    fn size(&self) -> u32 {
        self.count()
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
        /// One bit of tolerance on a line of 64 pixels.
        fn near(&self, other: &Self) -> bool {
            (self.0 | self.0 << 1 | self.0 >> 1) & other.0 != 0
        }
        fn union(&self, other: &Self) -> Self {
            Bits(self.0 | other.0)
        }
        fn size(&self) -> u32 {
            self.0.count_ones()
        }
    }

    #[test]
    fn new_changes_become_goals_and_known_ones_do_not() {
        let mut m = GoalMemory::default();
        assert!(m.is_empty());
        assert_eq!(m.discover(&Bits(0b0011)), Some(0));
        assert_eq!(m.discover(&Bits(0b0110)), None, "overlaps goal 0");
        assert_eq!(m.representation(0), &Bits(0b0111), "and joins it");
        assert_eq!(m.discover(&Bits(0b1_0000_0000)), Some(1));
        assert_eq!(m.len(), 2);
        assert!(m.matches(0, &Bits(0b0010)));
        assert!(!m.matches(1, &Bits(0b0010)));
        assert!(m.matches(1, &Bits(0b11_0000_0000)));
    }

    #[test]
    fn partial_views_of_one_goal_merge_instead_of_becoming_new_goals() {
        // Goal 0 first seen as its left half (bits 8-10); a later view of its
        // right half (bits 11-13) shares no bit but is adjacent: it is the
        // same goal, GM matches it, and it joins the representation, so a
        // view of the far right alone (bit 13) then overlaps too.
        let mut m = GoalMemory::default();
        assert_eq!(m.discover(&Bits(0b111 << 8)), Some(0));
        assert!(!Bits(0b111 << 8).overlaps(&Bits(0b111 << 11)));
        assert!(m.matches(0, &Bits(0b111 << 11)));
        assert_eq!(m.discover(&Bits(0b111 << 11)), None);
        assert_eq!(m.representation(0), &Bits(0b11_1111 << 8));
        assert!(m.representation(0).overlaps(&Bits(1 << 13)));
        assert_eq!(m.total_size(), 6);
        // Two bits away is another goal.
        assert!(!m.matches(0, &Bits(1 << 15)));
        assert_eq!(m.discover(&Bits(1 << 15)), Some(1));
    }

    #[test]
    fn change_maps_match_with_one_pixel_of_tolerance() {
        use crate::percept::{ChangeMap, WIDTH};
        let px = |pts: &[(usize, usize)]| {
            ChangeMap::from_pixels(pts.iter().map(|&(x, y)| y * WIDTH + x)).unwrap()
        };
        // The left sphere's two halves of the run that stored it twice:
        // (24, 36) and (25, 37) are diagonal neighbours.
        let left = px(&[(23, 35), (24, 36), (23, 37)]);
        let right = px(&[(25, 37), (26, 36), (27, 35)]);
        assert!(!left.overlaps(&right));
        assert!(GoalImage::near(&left, &right) && GoalImage::near(&right, &left));
        let both = GoalImage::union(&left, &right);
        assert_eq!(both.count(), 6);
        assert!(both.overlaps(&left) && both.overlaps(&right));
        // Two pixels apart is not near.
        let far = px(&[(29, 35)]);
        assert!(!GoalImage::near(&right, &far) && !GoalImage::near(&far, &right));
        // Image borders.
        let corner = px(&[(0, 0)]);
        assert!(GoalImage::near(&corner, &px(&[(1, 1)])));
        assert!(!GoalImage::near(&px(&[(WIDTH - 1, 0)]), &px(&[(0, 1)])));
    }
}
