//! What a probe measures and how precisely ([`ProbeOptions`]; checked by
//! [`ProbeOptions::validate`], beside [`super::probe`]), and the bounds its
//! verdicts on P2-P4 hold the world to: below the report, the rollouts
//! and the driver.

use serde::Serialize;

/// P2: a setting is easy when some reach succeeds at least this often.
pub const EASY: f64 = 0.9;
/// P2: easy settings needed out of [`LOCAL_SETTINGS`](crate::metrics::LOCAL_SETTINGS), per sphere.
pub const EASY_SETTINGS: usize = 7;
/// P3: the best single reach may succeed at most this often.
pub const ONE_REACH_BOUND: f64 = 0.6;
/// P4: the largest share of plate touches on other spheres' plates.
pub const OTHER_PLATES_BOUND: f64 = 0.25;
/// What to measure and how precisely.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProbeOptions {
    /// Exploration rollouts per arm (default: `2000`).
    pub explore_rollouts: u32,
    /// Grid values per joint for the constant commands, `grid^4` per arm (default: `7`).
    pub grid: u32,
    /// Noisy rollouts per (arm, command) (default: `8`).
    pub reach_rollouts: u32,
    /// Noise sd of the reaches: `noise_sd (1 - d)` of an expert whose noise
    /// has come down by `d` (default: `1.0`, i.e. `d = 0.5` at the
    /// appendix's 2.0).
    pub reach_sd: f64,
    /// Rollouts per level of the expert at the detector's threshold (default: `64`).
    pub early_rollouts: u32,
    /// Seed of the probe's noise (default: `0`).
    pub seed: u64,
}

impl Default for ProbeOptions {
    fn default() -> Self {
        ProbeOptions {
            explore_rollouts: 2000,
            grid: 7,
            reach_rollouts: 8,
            reach_sd: 1.0,
            early_rollouts: 64,
            seed: 0,
        }
    }
}
