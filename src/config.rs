//! Every parameter of a run, with documented defaults and validation.
//!
//! [`Config`] gathers the world's parameters ([`crate::sim::WorldConfig`])
//! and the agent's ([`crate::agent::AgentConfig`]); defaults are the paper's
//! appendix values where the paper gives one, and cgrail's documented choice
//! where it does not. A config file is TOML with the same shape; fields left
//! out keep their defaults.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::{Error, Result};

/// All parameters of an experiment except the system, the seed and the
/// number of trials (which a recording stores beside it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The simulated world: arms, objects, sensors, camera.
    pub world: crate::sim::WorldConfig,
    /// The learning agent.
    pub agent: crate::agent::AgentConfig,
}

impl Config {
    /// Check every field; the error names the first bad field and its range.
    pub fn validate(&self) -> Result<()> {
        self.world.validate()?;
        self.agent.validate()?;
        Ok(())
    }

    /// Parse a TOML config and validate it.
    ///
    /// A `[world]` table that gives the shared plate layout
    /// (`obstacle_offsets`, `obstacle_half_extents`) but not its per-sphere
    /// counterpart means that layout for every sphere: the default world's
    /// per-sphere placement never overrides what the file says.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self> {
        let bad = |e: toml::de::Error| Error::ConfigFile {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        };
        let mut cfg: Config = toml::from_str(text).map_err(bad)?;
        let table: toml::Table = toml::from_str(text).map_err(bad)?;
        let world = table.get("world").and_then(|w| w.as_table());
        let given = |key: &str| world.is_some_and(|w| w.contains_key(key));
        if given("obstacle_offsets") && !given("sphere_obstacle_offsets") {
            cfg.world.sphere_obstacle_offsets = None;
        }
        if given("obstacle_half_extents") && !given("sphere_obstacle_half_extents") {
            cfg.world.sphere_obstacle_half_extents = None;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read, parse and validate a TOML config file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        // A value out of range names the file it came from.
        Self::from_toml_str(&text, path).map_err(|e| match e {
            Error::Config { .. } => Error::ConfigFile {
                path: path.to_path_buf(),
                message: e.to_string().trim_start_matches("config: ").to_string(),
            },
            e => e,
        })
    }

    /// The config as TOML text (what `record` attaches to a recording).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a Config always serialises to TOML")
    }
}
