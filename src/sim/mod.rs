//! The world of Section IV-A: two 4-DoF arms, three target spheres, nine box
//! obstacles, a touch sensor at each scoop and a fixed camera.
//!
//! - [`arm`]: the two arms ([`Arm`]) and their forward kinematics (DH chain).
//! - `context.rs`: the 9-bit context, how a trial's is drawn ([`ContextDraw`]).
//! - `config.rs`: the world's parameters ([`WorldConfig`]) and their file form.
//! - [`scene`]: spheres, obstacles, the touch sensor.
//! - [`camera`]: the 80x60 camera and the change detector.
//! - `world.rs`: [`World`], and the check of its config.
//! - [`plan`]: a reach planner that proves solvability (tests and drawings only).
//! - [`svg`]: the drawing behind `cgrail scene`.
//!
//! Each uses only those before it (`tests/modules.rs` checks that the files
//! of `sim/` use each other one way); this file declares and re-exports
//! them.
//!
//! [`World`] ties them together for the trial loop: [`World::reset`] at the
//! start of a trial with the context drawn by [`draw_context`], then one
//! [`World::step`] per time step for the arm that moves. The agent only sees
//! what [`StepResult`] and the joint angles tell it; positions are exposed
//! ([`World::scoop_centre`]) for tests and plots only.
//!
//! # Design
//!
//! - The world holds no state that survives a trial beyond what
//!   [`World::reset`] sets, so it is re-derived from the config and the
//!   context every trial, and it is never checkpointed. It is small and
//!   `Clone` (no heap data).
//! - A step never allocates unless a sphere lights up (then the
//!   [`ChangeMap`] holds its 75 words on the heap, once per trial at most).
//! - Only the touch sensor collides; the arms' links pass through objects,
//!   as in the paper.

pub mod arm;
pub mod camera;
mod config;
mod context;
pub mod plan;
pub mod scene;
pub mod svg;
mod world;

pub use arm::{Arm, ArmModel, ArmPose};
pub use camera::{Camera, ChangeMap, Frame, HEIGHT, PIXELS, PixelClass, WIDTH};
pub use config::{N_SPHERES, SHORTHANDS, WorldConfig};
pub use context::{
    ContextDraw, draw_context, draw_context_as, obstacle_index, obstacle_present, parse_context,
};
pub use scene::{Scene, Touch};
pub use world::{StepResult, World};

/// Number of box obstacles (three per target), the context's bits
/// ([`crate::percept`]).
pub use crate::percept::{N_CONTEXTS, N_OBSTACLES};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_world_builds_and_a_step_is_clamped() {
        let mut w = World::new(&WorldConfig::default()).unwrap();
        let q0 = w.joints(Arm::Left);
        let r = w.step(Arm::Left, [1.0, -1.0, 0.0, 0.0]);
        let q1 = w.joints(Arm::Left);
        let md = w.max_delta();
        assert!((q1[0] - q0[0] - md[0]).abs() < 1e-15, "{q0:?} -> {q1:?}");
        assert!((q1[1] - q0[1] + md[1]).abs() < 1e-15, "{q0:?} -> {q1:?}");
        assert_eq!(
            r,
            StepResult {
                touch: None,
                change: None
            }
        );
        assert_eq!(w.joints(Arm::Right), w.start_posture());
    }
}
