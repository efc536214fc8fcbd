//! The world's parameters ([`WorldConfig`]), as a config file may write
//! them ([`WorldConfigFile`]: every field, plus the shared plate layout as
//! input shorthand; there is one way to say each thing, so the shorthand
//! and the per-sphere field it abbreviates may not both be given). Checked
//! by [`WorldConfig::validate`], in `world.rs`, where the objects it
//! describes are built.

use serde::{Deserialize, Serialize};

use super::context::ContextDraw;

/// Number of target spheres.
pub const N_SPHERES: usize = 3;

/// World parameters: geometry, limits, sensors, camera. Lengths in metres,
/// angles in degrees, in the world frame (`x` forward, `y` to the robot's
/// left, `z` up, origin at the robot's waist; the shoulders are at
/// `(0.011, ±0.110, 0.175)`).
///
/// # Why this geometry
///
/// The defaults were designed with `cgrail probe` and screened with the
/// whole agent (`docs/world.md`; `docs/lab/screens/`); the world before
/// them is `docs/lab/screens/legacy.toml`. `tests/world.rs` checks them:
///
/// - **Reach is learnable.** At the start posture both scoops are low in
///   front of the belly, 4.6 cm either side of the midline. The sphere on an
///   arm's side is 17.2 cm from its scoop (centre to centre), the centre
///   sphere, further out and higher, 23.9 cm from both. The iCub's shoulder
///   cannot adduct past the body (roll >= 0), which is what keeps the side
///   spheres within 10 cm of the midline: further out the far arm could not
///   touch them.
/// - **No retreat (P1).** Each sphere's three plates stand on its left, in
///   the middle and on its right, as in Section IV-A, small and where
///   random exploration seldom meets them: a side sphere's outer plate
///   (3 cm) 5 cm in front of, beside and above it, its inner plate (3 cm)
///   5 cm behind it, 3 cm to the side and 5 cm above, every middle plate
///   (3 cm) 4.5 cm below its sphere, the centre sphere's left and right
///   plates (2 cm) 4 cm above its left and right. Random exploration of an
///   arm touches the spheres about 2.5 times as often as all plates (0.28
///   vs 0.11), so the -1 plate reward does not teach a blank expert to stop
///   moving, which it did in the legacy world (plates 0.32 vs spheres
///   0.21). The side spheres' inner plates stood in front of them until
///   they were found to be on the way to the centre sphere, where they
///   made the centre's young experts retreat in about one run in ten
///   (`docs/lab/screens/seeds/README.md`: 88 of seeds 100..199 learned every
///   goal by 10,000 trials then, 99 now). The centre sphere is touched in
///   8% of each arm's trials, its own plates in 1%.
/// - **Every context is easy for some arm (P2)** and solvable: a reach
///   avoids every plate.
/// - **Parsimony (P4).** An expert at the smart context detector's gate
///   (`agent.scd_expert_level`: success level 0.2, noise sd 1.6) that heads
///   for a sphere ends its failures on that sphere's own plates: the
///   centre's left and right plates are where such an expert passes on its
///   way to the centre (other spheres' plates take 0.07 of its plate
///   touches), and the side spheres' plates where it passes on the way to
///   theirs (0.17 and 0.09; `cgrail probe`).
/// - **What it does not have.** One reach serves all 8 settings of a
///   sphere's plates (P3 fails), so a context-blind Bandit learns every
///   goal. `docs/lab/reproduction.md` ("The frontier of claim 3") shows the
///   measured trade-off (claim 3 against claim 1) and what was tried.
/// - **No tunnelling.** A step moves the sensor at most about 1 cm, less than
///   a plate's thickness plus the sensor's diameter (2.8 cm), so a touch is
///   never skipped between two steps.
///
/// # One way to say each thing
///
/// Every field is printed by `cgrail config` and stored in a recording, and
/// none overrides another. The plates are given per sphere
/// (`sphere_obstacle_offsets`, `sphere_obstacle_half_extents`). A config
/// file may instead give the shared layout `obstacle_offsets` /
/// `obstacle_half_extents` (`[k]`, the same for every sphere): shorthand
/// for the per-sphere field with that layout three times, never printed
/// ([`SHORTHANDS`]). A file that gives a shorthand and its per-sphere field
/// is refused, naming both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "WorldConfigFile")]
pub struct WorldConfig {
    /// Steps after which a trial ends without touch (default: `800`).
    pub max_steps: u32,
    /// Largest change of any joint in one step, degrees; an action is a
    /// per-joint delta clamped to `±max_delta_deg`. At full speed the scoop
    /// moves ~5 mm a step, so the direct reach takes 26–29 steps and a
    /// detour 80–130 (default: `0.75`).
    pub max_delta_deg: f64,
    /// Per-joint scale of `max_delta_deg` (shoulder pitch, roll, yaw,
    /// elbow): joint `j` moves at most `max_delta_deg * joint_delta_scale[j]`
    /// a step. The paper remaps the commands "into a movement range specific
    /// for each joint" without giving the ranges. Ours: the shoulder pitch
    /// 1.5 times the others (1.125 degrees a step), because a centre reach
    /// driven to the pitch's lower limit is slowed there by clamped noise,
    /// which left about 1 seed in 25 late at 10,000 trials; with it none of
    /// 500 fresh seeds was, and the claims and P1, P2, P4 hold
    /// (docs/lab/screens/seeds, "Per-joint movement ranges"; default:
    /// `[1.5, 1.0, 1.0, 1.0]`; before cgrail 0.2.0 `[1.0, 1.0, 1.0, 1.0]`).
    pub joint_delta_scale: [f64; 4],
    /// Lower joint limits (shoulder pitch, roll, yaw, elbow), degrees; the
    /// iCub's (default: `[-95.5, 0.0, -37.0, 5.5]`).
    pub joint_min_deg: [f64; 4],
    /// Upper joint limits, degrees; the iCub's (default: `[5.0, 160.8, 100.0, 106.0]`).
    pub joint_max_deg: [f64; 4],
    /// Posture of both arms at the start of every trial, degrees: upper arms
    /// down, forearms forward and inward, scoops low in front of the belly
    /// at `(0.192, ±0.046, -0.093)`, below and in front of the spheres
    /// (default: `[-10.0, 10.0, 40.0, 50.0]`).
    pub start_posture_deg: [f64; 4],
    /// How far the scoop's centre (and the touch sensor) lies past the
    /// wrist along the forearm, metres (default: `0.06`).
    pub scoop_length: f64,
    /// Radius of the touch sensor ball at the scoop's centre, metres (default: `0.01`).
    pub sensor_radius: f64,
    /// Radius of the three target spheres, metres (default: `0.03`).
    pub sphere_radius: f64,
    /// Centres of the left, centre and right target spheres, metres
    /// (default: `[[0.25, 0.1, 0.06], [0.35, 0.0, 0.08], [0.25, -0.1, 0.06]]`).
    pub sphere_centres: [[f64; 3]; 3],
    /// Where each sphere's three obstacles are: `[t][k]` is the offset of
    /// obstacle `k` of sphere `t` from that sphere's centre, metres, for
    /// k = 0 (left of it), 1 (middle: under it), 2 (right of it). A side
    /// sphere's outer plate stands in front of, beside and above it, its
    /// inner plate behind it, 3 cm to the side and above (off the way to the
    /// centre sphere), every middle plate under its sphere, the centre's
    /// left and right plates above its left and right. A config file may
    /// give `obstacle_offsets = X` (`[k]`) instead, meaning `[X, X, X]`, but
    /// not both (default: `[[[0.05, 0.05, 0.05], [0.0, 0.0, -0.045],
    /// [-0.05, -0.03, 0.05]], [[0.01, 0.04, 0.07], [0.0, 0.0, -0.045],
    /// [0.01, -0.04, 0.07]], [[-0.05, 0.03, 0.05], [0.0, 0.0, -0.045],
    /// [0.05, -0.05, 0.05]]]`).
    pub sphere_obstacle_offsets: [[[f64; 3]; 3]; 3],
    /// Half extents (x, y, z) of each sphere's obstacles, metres, `[t][k]`
    /// as `sphere_obstacle_offsets`: the side spheres' left and right
    /// plates 3 cm long, 8 mm thick and 3 cm tall, every middle plate 3 cm
    /// square and 8 mm thick, the centre's left and right plates 2 cm
    /// square. Larger plates, or plates nearer the reaches, catch so many
    /// exploratory movements that an actor-critic learns to avoid moving at
    /// all (`docs/world.md`). A config file may give
    /// `obstacle_half_extents = X` (`[k]`) instead, meaning `[X, X, X]`, but
    /// not both (default: the side spheres `[[0.015, 0.004, 0.015], [0.015,
    /// 0.015, 0.004], [0.015, 0.004, 0.015]]`, the centre `[[0.01, 0.01,
    /// 0.004], [0.015, 0.015, 0.004], [0.01, 0.01, 0.004]]`).
    pub sphere_obstacle_half_extents: [[[f64; 3]; 3]; 3],
    /// Where the camera is: about the robot's eyes (default: `[0.0, 0.0, 0.42]`).
    pub camera_position: [f64; 3],
    /// The point the camera looks at (default: `[0.28, 0.0, 0.06]`).
    pub camera_target: [f64; 3],
    /// Vertical field of view of the camera, degrees (default: `50.0`).
    pub camera_fov_deg: f64,
    /// Radii with which the camera sees the upper arm, the forearm and the
    /// scoop (capsules), metres. Only the sensor collides; these only
    /// decide which pixels are arm-coloured (default: `[0.02, 0.017, 0.015]`).
    pub arm_radius: [f64; 3],
    /// How each trial's context is drawn: `"by-count"` (the number of
    /// obstacles uniform in 0..=9, then which ones uniformly) or
    /// `"independent"` (every obstacle present with probability 1/2, all
    /// 512 contexts equally likely). The paper says only that "the number
    /// of the obstacles changes" at every trial; by count, the obstacle-free
    /// context comes in one trial of ten, its experts learn early and teach
    /// the others, and C-Transfer reaches the paper's level, which it never
    /// does with independent draws (docs/lab/screens/c-transfer) (default:
    /// `"by-count"`).
    pub context_draw: ContextDraw,
}

/// The default plates of the side spheres.
/// The left sphere's plates: its outer (left) plate 5 cm in front of,
/// beside and above it; its inner (right) plate 5 cm behind it, 3 cm to its
/// right and 5 cm above, off the way from either arm to the centre sphere
/// (docs/lab/screens/seeds: in front, where it stood before, it was met on that
/// way and made the centre's experts retreat in about one run in ten); its
/// middle plate under it. The right sphere's mirror these.
const LEFT_OFFSETS: [[f64; 3]; 3] = [[0.05, 0.05, 0.05], [0.0, 0.0, -0.045], [-0.05, -0.03, 0.05]];
/// The right sphere's plates: the mirror image of the left sphere's.
const RIGHT_OFFSETS: [[f64; 3]; 3] = [[-0.05, 0.03, 0.05], [0.0, 0.0, -0.045], [0.05, -0.05, 0.05]];
const SIDE_HALF_EXTENTS: [[f64; 3]; 3] = [
    [0.015, 0.004, 0.015],
    [0.015, 0.015, 0.004],
    [0.015, 0.004, 0.015],
];
/// The default plates of the centre sphere: 2 cm flat plates above its
/// left and right, where an expert at the detector's gate passes on its way
/// to the sphere and exploration seldom does; the middle plate as the side
/// spheres'.
const CENTRE_OFFSETS: [[f64; 3]; 3] = [[0.01, 0.04, 0.07], [0.0, 0.0, -0.045], [0.01, -0.04, 0.07]];
const CENTRE_HALF_EXTENTS: [[f64; 3]; 3] = [
    [0.01, 0.01, 0.004],
    [0.015, 0.015, 0.004],
    [0.01, 0.01, 0.004],
];

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            max_steps: 800,
            max_delta_deg: 0.75,
            joint_delta_scale: [1.5, 1.0, 1.0, 1.0],
            joint_min_deg: [-95.5, 0.0, -37.0, 5.5],
            joint_max_deg: [5.0, 160.8, 100.0, 106.0],
            start_posture_deg: [-10.0, 10.0, 40.0, 50.0],
            scoop_length: 0.06,
            sensor_radius: 0.01,
            sphere_radius: 0.03,
            sphere_centres: [[0.25, 0.1, 0.06], [0.35, 0.0, 0.08], [0.25, -0.1, 0.06]],
            sphere_obstacle_offsets: [LEFT_OFFSETS, CENTRE_OFFSETS, RIGHT_OFFSETS],
            sphere_obstacle_half_extents: [
                SIDE_HALF_EXTENTS,
                CENTRE_HALF_EXTENTS,
                SIDE_HALF_EXTENTS,
            ],
            camera_position: [0.0, 0.0, 0.42],
            camera_target: [0.28, 0.0, 0.06],
            camera_fov_deg: 50.0,
            arm_radius: [0.02, 0.017, 0.015],
            context_draw: ContextDraw::ByCount,
        }
    }
}

impl WorldConfig {
    /// Offset (from its sphere's centre) and half extents of obstacle `k`
    /// of sphere `t`.
    pub fn obstacle_geometry(&self, t: usize, k: usize) -> ([f64; 3], [f64; 3]) {
        (
            self.sphere_obstacle_offsets[t][k],
            self.sphere_obstacle_half_extents[t][k],
        )
    }

    /// The same plates, `offsets[k]` and `half_extents[k]`, at every sphere
    /// (what a config file's `obstacle_offsets` / `obstacle_half_extents`
    /// shorthand says).
    pub fn set_shared_plates(&mut self, offsets: [[f64; 3]; 3], half_extents: [[f64; 3]; 3]) {
        self.sphere_obstacle_offsets = [offsets; 3];
        self.sphere_obstacle_half_extents = [half_extents; 3];
    }
}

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
    context_draw: ContextDraw,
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
