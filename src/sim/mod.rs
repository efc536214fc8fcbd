//! The world of Section IV-A: two 4-DoF arms, three target spheres, nine box
//! obstacles, a touch sensor at each scoop and a fixed camera.
//!
//! (Skeleton: the world is being built; see issue "The seeded world".)

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// World parameters (geometry, limits, sensors, camera).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Steps after which a trial ends without touch (default: `800`).
    pub max_steps: u32,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig { max_steps: 800 }
    }
}

impl WorldConfig {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        crate::config::check_range_u("world.max_steps", self.max_steps as u64, 1, 1_000_000)
    }
}
