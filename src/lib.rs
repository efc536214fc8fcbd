//! cgrail: the C-GRAIL experiment, reproducible to the bit.
//!
//! - [`sim`]: the seeded world (two arms, spheres, obstacles, touch, camera).
//! - [`agent`]: the C-GRAIL architecture and its ablations.
//! - [`percept`]: what the agent perceives (joint angles, context bits,
//!   change maps), the base that `agent` and `sim` share.
//! - [`experiment`]: the trial loop (Algorithm 1), emitting [`experiment::TrialRecord`]s.
//! - [`metrics`]: the performance metric of Section IV-B.
//! - [`open`]: the open-ended experiment without cgrail's agent, one
//!   episode (trial) at a time, for an agent of your own.
//! - [`claims`]: the paper's five claims, judged on runs of the four systems.
//! - [`record`]: MCAP recordings of those records; reading what survives damage,
//!   and `repair` by re-execution.
//! - [`plot`], [`png`]: the paper's figures as SVG, and SVG as PNG.
//! - [`doctor`]: what in a recording is intact and what is damaged.
//! - [`config`], [`rng`], [`error`]: parameters, named random streams, the error type.
//!
//! [`compare`] holds the field-by-field comparison of two trial records
//! (`replay`, `diff`, `record --resume`); [`validate`] the config range checks.
//!
//! The library never parses command lines and never prints; the `cgrail`
//! binary does both.

pub mod agent;
pub mod claims;
pub mod compare;
pub mod config;
pub mod diff;
pub mod error;
pub mod eval;
pub mod experiment;
pub mod export;
pub mod metrics;
pub mod open;
pub mod paper;
pub mod percept;
pub mod plot;
pub mod png;
pub mod probe;
pub mod record;
pub mod replay;
pub mod rng;
pub mod sim;
pub mod summary;
pub mod sweep;
pub mod validate;

pub use config::Config;
pub use error::{Error, Result};
