//! What an agent perceives of a world: the types [`crate::agent`] takes
//! from whatever world drives it, and nothing about how a world makes them.
//!
//! Section III of the paper gives the agent four inputs, and this module
//! holds their shapes: the joint angles of the moving arm ([`JOINTS`] per
//! arm, radians), the context ([`N_OBSTACLES`] presence bits, one per
//! obstacle: [`ALL_FEATURES`]), the camera's [`ChangeMap`] (an 80x60 binary
//! map normalised to norm 1, Appendix "Visual Input and Change
//! Recognition"), and, when a trial fails on an obstacle, which obstacle it
//! was (its index below [`N_OBSTACLES`], which is also its context bit).
//!
//! # Design
//!
//! [`crate::sim`] (the simulated world) and [`crate::agent`] are siblings
//! over this module: the simulator makes percepts (its camera builds change
//! maps with `ChangeMap::between`, in `sim::camera`), the agent consumes
//! them, and neither imports the other. Another world (a Gazebo bridge, a
//! real robot) can drive the agent by producing the same types
//! ([`ChangeMap::from_pixels`], [`ChangeMap::from_words`]).

use serde::{Deserialize, Serialize};

/// Actuated joints per arm (shoulder pitch, roll, yaw, elbow).
pub const JOINTS: usize = 4;
/// Obstacles, and so bits of a context (bit `i`: obstacle `i` present).
pub const N_OBSTACLES: usize = 9;
/// Number of contexts (obstacle presence vectors).
pub const N_CONTEXTS: usize = 1 << N_OBSTACLES;
/// All contextual features (every obstacle bit).
pub const ALL_FEATURES: u16 = (N_CONTEXTS - 1) as u16;
/// Change-map (camera image) width in pixels.
pub const WIDTH: usize = 80;
/// Change-map height in pixels.
pub const HEIGHT: usize = 60;
/// Pixels in a change map.
pub const PIXELS: usize = WIDTH * HEIGHT;
/// 64-bit words holding a change map's pixels.
pub const WORDS: usize = PIXELS.div_ceil(64);

/// Binary change map (80x60), normalised to norm 1: each active pixel has
/// value `1/sqrt(n)` for `n` active pixels. Never empty.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeMap {
    /// 4,800 bits, pixel `i` in bit `i % 64` of word `i / 64` (75 words).
    words: Vec<u64>,
    count: u32,
}

impl ChangeMap {
    /// The map whose active pixels are the set bits of `words` (pixel `i`
    /// in bit `i % 64` of word `i / 64`; bits past pixel 4,799 must be
    /// clear), or `None` if there are none.
    pub fn from_words(words: &[u64; WORDS]) -> Option<ChangeMap> {
        let count: u32 = words.iter().map(|w| w.count_ones()).sum();
        (count > 0).then(|| ChangeMap {
            words: words.to_vec(),
            count,
        })
    }

    /// A map with exactly the given pixels active (row-major indices below
    /// 4,800), or `None` if there are none. For tests and for tools that
    /// build maps by hand.
    pub fn from_pixels(pixels: impl IntoIterator<Item = usize>) -> Option<ChangeMap> {
        let mut words = vec![0u64; WORDS];
        for i in pixels {
            if i < PIXELS {
                words[i / 64] |= 1 << (i % 64);
            }
        }
        let count: u32 = words.iter().map(|w| w.count_ones()).sum();
        (count > 0).then_some(ChangeMap { words, count })
    }

    /// Number of active pixels (at least 1).
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The value of each active pixel, `1/sqrt(count)`.
    pub fn value(&self) -> f64 {
        1.0 / libm::sqrt(self.count as f64)
    }

    /// Whether pixel `i` (row-major) is active.
    pub fn is_active(&self, i: usize) -> bool {
        i < PIXELS && (self.words[i / 64] >> (i % 64)) & 1 == 1
    }

    /// Whether pixel (`x`, `y`) is active.
    pub fn is_active_xy(&self, x: usize, y: usize) -> bool {
        x < WIDTH && y < HEIGHT && self.is_active(y * WIDTH + x)
    }

    /// The active pixels in row-major order.
    pub fn active(&self) -> impl Iterator<Item = usize> + '_ {
        (0..PIXELS).filter(|&i| self.is_active(i))
    }

    fn shared(&self, other: &ChangeMap) -> u32 {
        self.words
            .iter()
            .zip(&other.words)
            .map(|(a, b)| (a & b).count_ones())
            .sum()
    }

    /// The inner product of the two normalised maps:
    /// `shared / sqrt(count_a * count_b)`, 1 for equal maps, 0 for disjoint.
    /// (The sum over pixels is an integer count, so it has no order.)
    pub fn dot(&self, other: &ChangeMap) -> f64 {
        self.shared(other) as f64 * (self.value() * other.value())
    }

    /// Whether the maps share at least one active pixel (goal matching).
    pub fn overlaps(&self, other: &ChangeMap) -> bool {
        self.words.iter().zip(&other.words).any(|(a, b)| a & b != 0)
    }

    /// Whether some active pixel of `other` is active in `self` or one of
    /// its eight neighbours is: overlap with a one-pixel tolerance.
    pub fn touches(&self, other: &ChangeMap) -> bool {
        other.active().any(|i| {
            let (x, y) = ((i % WIDTH) as isize, (i / WIDTH) as isize);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && self.is_active_xy(u as usize, v as usize)
                })
            })
        })
    }

    /// The map of the pixels active in either map.
    pub fn union(&self, other: &ChangeMap) -> ChangeMap {
        let words: Vec<u64> = self
            .words
            .iter()
            .zip(&other.words)
            .map(|(a, b)| a | b)
            .collect();
        let count = words.iter().map(|w| w.count_ones()).sum();
        ChangeMap { words, count }
    }
}
