//! cgrail: the C-GRAIL experiment, reproducible to the bit.
//!
//! The public modules, lowest layer first: each uses only modules listed
//! before it (`tests/modules.rs` checks the order, and that every module is
//! here).
//!
//! **The base**, which knows no experiment:
//!
//! - [`error`]: the library's one error type ([`Error`], [`Result`]).
//! - [`rng`]: named, seeded random streams, one per purpose, and a Gaussian sampler.
//! - [`percept`]: what an agent perceives (joint angles, context bits, change maps).
//! - [`validate`]: the range checks of every config section.
//! - [`png`]: SVG as PNG, in-process.
//!
//! **The world and the agent**, which share only the base:
//!
//! - [`sim`]: the seeded world (two arms, spheres, obstacles, touch, camera).
//! - [`agent`]: the C-GRAIL architecture and its ablations.
//!
//! **An experiment**:
//!
//! - [`config`]: every parameter of a run (the world's and the agent's), as TOML ([`Config`]).
//! - [`experiment`]: the trial loop (Algorithm 1), emitting [`experiment::TrialRecord`]s.
//! - [`metrics`]: the performance metric of Section IV-B.
//! - [`open`]: the open-ended experiment without cgrail's agent, one
//!   episode (trial) at a time, for an agent of your own.
//! - [`compare`]: the field-by-field comparison of two trial records
//!   (`replay`, `diff`, `record --resume`).
//! - [`probe`]: the properties of a world that decide whether the paper's
//!   regime can happen in it, measured without training.
//!
//! **Recordings**:
//!
//! - [`record`]: MCAP recordings of those records: writing and resuming
//!   them, reading what survives damage, `doctor` and `repair`.
//!
//! **What is done with recordings**:
//!
//! - [`export`]: CSV, JSON lines and a Foxglove copy with 3D trajectories.
//! - [`replay`]: re-executing a recording and checking every decision.
//! - [`summary`]: what a run learned, per goal and over seeds.
//! - [`sweep`]: one recording per system and seed, in parallel or as a Slurm array.
//! - [`diff`]: comparing two recordings.
//!
//! **Judging runs**:
//!
//! - [`claims`]: the paper's five claims, judged on runs of the four systems.
//! - [`eval`]: what a trained agent (or a policy of your own) can do in all 512 contexts.
//! - [`plot`]: the paper's figures and the eval heatmap as SVG.
//! - [`paper`]: the paper's protocol's results (the claims table, Fig. 3 and 9).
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
