//! The experts' sizes, which both [`super`] and its [`super::kernel`]
//! are built on (the leaf of `expert/`).

/// RBF centres per joint.
pub const CENTRES: usize = 5;
/// Actuated joints per arm (the percept's joint angles).
pub use crate::percept::JOINTS;
/// RBF units (5^4).
pub const UNITS: usize = 625;
