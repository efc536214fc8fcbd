//! The `[world]` table as a config file may write it ([`WorldConfigFile`]):
//! every field of [`WorldConfig`], plus the shared plate layout as input
//! shorthand. There is one way to say each thing: the shorthand and the
//! per-sphere field it abbreviates may not both be given.

use serde::Deserialize;

use super::WorldConfig;

/// Input shorthands of a `[world]` table: (shorthand, the per-sphere field
/// it stands for). `obstacle_offsets = X` means `sphere_obstacle_offsets =
/// [X, X, X]`: the same plates at every sphere.
pub const SHORTHANDS: [(&str, &str); 2] = [
    ("obstacle_offsets", "sphere_obstacle_offsets"),
    ("obstacle_half_extents", "sphere_obstacle_half_extents"),
];

/// What a config file's `[world]` table may hold (deserialised, then turned
/// into a [`WorldConfig`] by `TryFrom`, which refuses a shorthand given
/// together with its per-sphere field).
#[derive(Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfigFile {
    max_steps: u32,
    max_delta_deg: f64,
    joint_delta_scale: [f64; 4],
    joint_min_deg: [f64; 4],
    joint_max_deg: [f64; 4],
    start_posture_deg: [f64; 4],
    scoop_length: f64,
    sensor_radius: f64,
    sphere_radius: f64,
    sphere_centres: [[f64; 3]; 3],
    /// Shorthand: the offsets of every sphere's plates.
    obstacle_offsets: Option<[[f64; 3]; 3]>,
    /// Shorthand: the half extents of every sphere's plates.
    obstacle_half_extents: Option<[[f64; 3]; 3]>,
    sphere_obstacle_offsets: Option<[[[f64; 3]; 3]; 3]>,
    sphere_obstacle_half_extents: Option<[[[f64; 3]; 3]; 3]>,
    camera_position: [f64; 3],
    camera_target: [f64; 3],
    camera_fov_deg: f64,
    arm_radius: [f64; 3],
    context_draw: super::ContextDraw,
}

impl Default for WorldConfigFile {
    fn default() -> Self {
        let d = WorldConfig::default();
        WorldConfigFile {
            max_steps: d.max_steps,
            max_delta_deg: d.max_delta_deg,
            joint_delta_scale: d.joint_delta_scale,
            joint_min_deg: d.joint_min_deg,
            joint_max_deg: d.joint_max_deg,
            start_posture_deg: d.start_posture_deg,
            scoop_length: d.scoop_length,
            sensor_radius: d.sensor_radius,
            sphere_radius: d.sphere_radius,
            sphere_centres: d.sphere_centres,
            obstacle_offsets: None,
            obstacle_half_extents: None,
            sphere_obstacle_offsets: None,
            sphere_obstacle_half_extents: None,
            camera_position: d.camera_position,
            camera_target: d.camera_target,
            camera_fov_deg: d.camera_fov_deg,
            arm_radius: d.arm_radius,
            context_draw: d.context_draw,
        }
    }
}

/// `shared` for every sphere, or `per` as given, or the default; both is an error.
fn one_way<T: Copy>(
    (short, per_name): (&str, &str),
    shared: Option<T>,
    per: Option<[T; 3]>,
    default: [T; 3],
) -> Result<[T; 3], String> {
    match (shared, per) {
        (Some(_), Some(_)) => Err(format!(
            "world.{short} and world.{per_name} both describe the same plates: give only \
             one of them (world.{short} = X is shorthand for world.{per_name} = [X, X, X], \
             the same at every sphere; `cgrail config` prints the per-sphere form)"
        )),
        (Some(x), None) => Ok([x; 3]),
        (None, Some(p)) => Ok(p),
        (None, None) => Ok(default),
    }
}

impl TryFrom<WorldConfigFile> for WorldConfig {
    type Error = String;

    fn try_from(f: WorldConfigFile) -> Result<Self, String> {
        let d = WorldConfig::default();
        Ok(WorldConfig {
            max_steps: f.max_steps,
            max_delta_deg: f.max_delta_deg,
            joint_delta_scale: f.joint_delta_scale,
            joint_min_deg: f.joint_min_deg,
            joint_max_deg: f.joint_max_deg,
            start_posture_deg: f.start_posture_deg,
            scoop_length: f.scoop_length,
            sensor_radius: f.sensor_radius,
            sphere_radius: f.sphere_radius,
            sphere_centres: f.sphere_centres,
            sphere_obstacle_offsets: one_way(
                SHORTHANDS[0],
                f.obstacle_offsets,
                f.sphere_obstacle_offsets,
                d.sphere_obstacle_offsets,
            )?,
            sphere_obstacle_half_extents: one_way(
                SHORTHANDS[1],
                f.obstacle_half_extents,
                f.sphere_obstacle_half_extents,
                d.sphere_obstacle_half_extents,
            )?,
            camera_position: f.camera_position,
            camera_target: f.camera_target,
            camera_fov_deg: f.camera_fov_deg,
            arm_radius: f.arm_radius,
            context_draw: f.context_draw,
        })
    }
}
