//! The world of Section IV-A: two 4-DoF arms, three target spheres, nine box
//! obstacles, a touch sensor at each scoop and a fixed camera.
//!
//! - [`arm`]: forward kinematics of the iCub-like arms (DH chain).
//! - [`scene`]: spheres, obstacles, contexts, the touch sensor.
//! - [`camera`]: the 80x60 camera and the change detector.
//! - [`plan`]: a reach planner that proves solvability (tests and drawings only).
//! - [`svg`]: the drawing behind `cgrail scene`.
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
mod file;
pub mod plan;
pub mod scene;
pub mod svg;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::validate::{check_range, check_range_u};

pub use arm::{ArmModel, ArmPose};
pub use camera::{Camera, ChangeMap, Frame, HEIGHT, PIXELS, PixelClass, WIDTH};
pub use file::SHORTHANDS;
pub use scene::{
    ContextDraw, Scene, Touch, draw_context, draw_context_as, obstacle_index, obstacle_present,
    parse_context,
};

/// Number of box obstacles (three per target), the context's bits
/// ([`crate::percept`]).
pub use crate::percept::{N_CONTEXTS, N_OBSTACLES};
/// Number of target spheres.
pub const N_SPHERES: usize = 3;

/// One of the two arms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Arm {
    /// The robot's left arm (at `y > 0`).
    Left = 0,
    /// The robot's right arm (at `y < 0`).
    Right = 1,
}

impl Arm {
    /// Both arms, in index order.
    pub const ALL: [Arm; 2] = [Arm::Left, Arm::Right];

    /// 0 for the left arm, 1 for the right.
    pub const fn index(self) -> usize {
        self as usize
    }
}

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
#[serde(try_from = "file::WorldConfigFile")]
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

    /// Check every field; the error names the first bad field and its range.
    ///
    /// In order: the step and the joints, the objects' sizes and places,
    /// the camera (and the arms' radii), then what they must not do
    /// together: overlap, or touch at the start posture.
    pub fn validate(&self) -> Result<()> {
        check_range_u("world.max_steps", self.max_steps as u64, 1, 1_000_000)?;
        check_range("world.max_delta_deg", self.max_delta_deg, 1e-6, 45.0)?;
        self.validate_joints()?;
        self.validate_objects()?;
        self.validate_camera()?;
        let scene = Scene::new(self);
        self.validate_clear(&scene)?;
        self.validate_start_posture(&scene)
    }

    /// Each joint's movement scale, range and start angle.
    fn validate_joints(&self) -> Result<()> {
        for j in 0..4 {
            check_range(
                &format!("world.joint_delta_scale[{j}]"),
                self.joint_delta_scale[j],
                1e-3,
                10.0,
            )?;
            check_range(
                &format!("world.joint_min_deg[{j}]"),
                self.joint_min_deg[j],
                -180.0,
                180.0,
            )?;
            check_range(
                &format!("world.joint_max_deg[{j}]"),
                self.joint_max_deg[j],
                self.joint_min_deg[j],
                180.0,
            )?;
            check_range(
                &format!("world.start_posture_deg[{j}]"),
                self.start_posture_deg[j],
                self.joint_min_deg[j],
                self.joint_max_deg[j],
            )?;
        }
        Ok(())
    }

    /// The scoop, the sensor, the spheres and every sphere's plates.
    fn validate_objects(&self) -> Result<()> {
        check_range("world.scoop_length", self.scoop_length, 0.0, 0.3)?;
        check_range("world.sensor_radius", self.sensor_radius, 1e-4, 0.1)?;
        check_range("world.sphere_radius", self.sphere_radius, 1e-3, 0.2)?;
        for (i, v) in self.sphere_centres.iter().enumerate() {
            for (a, x) in v.iter().enumerate() {
                check_range(&format!("world.sphere_centres[{i}][{a}]"), *x, -2.0, 2.0)?;
            }
        }
        for (name, per, lo, hi) in [
            (
                "sphere_obstacle_offsets",
                &self.sphere_obstacle_offsets,
                -2.0,
                2.0,
            ),
            (
                "sphere_obstacle_half_extents",
                &self.sphere_obstacle_half_extents,
                1e-3,
                0.5,
            ),
        ] {
            for (t, ks) in per.iter().enumerate() {
                for (k, v) in ks.iter().enumerate() {
                    for (a, x) in v.iter().enumerate() {
                        check_range(&format!("world.{name}[{t}][{k}][{a}]"), *x, lo, hi)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The camera's position, target and field of view (and the arms'
    /// radii, checked axis by axis with them).
    fn validate_camera(&self) -> Result<()> {
        for a in 0..3 {
            check_range(
                &format!("world.camera_position[{a}]"),
                self.camera_position[a],
                -5.0,
                5.0,
            )?;
            check_range(
                &format!("world.camera_target[{a}]"),
                self.camera_target[a],
                -5.0,
                5.0,
            )?;
            check_range(
                &format!("world.arm_radius[{a}]"),
                self.arm_radius[a],
                0.0,
                0.1,
            )?;
        }
        check_range("world.camera_fov_deg", self.camera_fov_deg, 1.0, 150.0)?;
        let view = nalgebra::Vector3::from(self.camera_target)
            - nalgebra::Vector3::from(self.camera_position);
        let horizontal = (view.x * view.x + view.y * view.y).sqrt();
        if horizontal < 1e-3 {
            return Err(Error::config(
                "world.camera_target",
                format!("{:?}", self.camera_target),
                "a point not straight above or below world.camera_position",
            ));
        }
        Ok(())
    }

    /// Objects must not overlap: a sphere inside a box would make touch ambiguous.
    fn validate_clear(&self, scene: &Scene) -> Result<()> {
        for (i, o) in scene.obstacles.iter().enumerate() {
            for (s, c) in scene.spheres.iter().enumerate() {
                let rel = c - o.centre;
                let outside = rel.abs() - o.half;
                let gap = outside.map(|v| v.max(0.0)).norm();
                if gap <= self.sphere_radius {
                    let (t, k) = (i / 3, i % 3);
                    return Err(Error::config(
                        &format!("world.sphere_obstacle_offsets[{t}][{k}]"),
                        format!("{:?}", self.sphere_obstacle_offsets[t][k]),
                        format!(
                            "offsets that keep obstacle {i} clear of sphere {s} (in a file that \
                             gives the shared layout: world.obstacle_offsets[{k}])"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The start posture must not touch anything, or every trial ends at once.
    fn validate_start_posture(&self, scene: &Scene) -> Result<()> {
        for arm in Arm::ALL {
            let model = ArmModel::new(arm, self.scoop_length);
            let q = self.start_posture_deg.map(f64::to_radians);
            let p = model.pose(&q).scoop;
            if let Some(t) = scene.touch(&p, (N_CONTEXTS - 1) as u16) {
                return Err(Error::config(
                    "world.start_posture_deg",
                    format!("{:?}", self.start_posture_deg),
                    format!("a posture whose {arm:?} scoop touches nothing (it touches {t:?})"),
                ));
            }
        }
        Ok(())
    }
}

/// What one step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// The present object the moving arm's sensor touches after the step.
    pub touch: Option<Touch>,
    /// The camera's change map between the frames before and after the step,
    /// if any pixel changed (a sphere lit up).
    pub change: Option<ChangeMap>,
}

/// The simulated world of one trial: both arms, the objects, the context.
#[derive(Clone, Debug)]
pub struct World {
    arms: [ArmModel; 2],
    scene: Scene,
    camera: Camera,
    limits: [(f64, f64); 4],
    max_delta: [f64; 4],
    start: [f64; 4],
    q: [[f64; 4]; 2],
    poses: [ArmPose; 2],
    lit: [bool; N_SPHERES],
    context: u16,
}

impl World {
    /// The world of `cfg` (validated here), reset to the empty context.
    pub fn new(cfg: &WorldConfig) -> Result<World> {
        cfg.validate()?;
        let arms = Arm::ALL.map(|a| ArmModel::new(a, cfg.scoop_length));
        let scene = Scene::new(cfg);
        let camera = Camera::new(cfg, &scene);
        let limits = std::array::from_fn(|j| {
            (
                cfg.joint_min_deg[j].to_radians(),
                cfg.joint_max_deg[j].to_radians(),
            )
        });
        let start = cfg.start_posture_deg.map(f64::to_radians);
        let poses = [arms[0].pose(&start), arms[1].pose(&start)];
        let mut w = World {
            arms,
            scene,
            camera,
            limits,
            max_delta: std::array::from_fn(|j| {
                (cfg.max_delta_deg * cfg.joint_delta_scale[j]).to_radians()
            }),
            start,
            q: [start; 2],
            poses,
            lit: [false; N_SPHERES],
            context: 0,
        };
        w.reset(0);
        Ok(w)
    }

    /// Start a trial in `context` (its low 9 bits): both arms to the start
    /// posture, spheres unlit.
    pub fn reset(&mut self, context: u16) {
        self.context = context & (N_CONTEXTS as u16 - 1);
        self.q = [self.start; 2];
        self.poses = [
            self.arms[0].pose(&self.start),
            self.arms[1].pose(&self.start),
        ];
        self.lit = [false; N_SPHERES];
    }

    /// The current context (9 bits, bit `i` = obstacle `i` present).
    pub fn context(&self) -> u16 {
        self.context
    }

    /// Joint angles of `arm`, radians (shoulder pitch, roll, yaw, elbow).
    pub fn joints(&self, arm: Arm) -> [f64; 4] {
        self.q[arm.index()]
    }

    /// Joint limits, radians, the same for both arms.
    pub fn joint_limits(&self) -> [(f64, f64); 4] {
        self.limits
    }

    /// The start posture, radians.
    pub fn start_posture(&self) -> [f64; 4] {
        self.start
    }

    /// Largest `|delta|` per joint per step, radians.
    pub fn max_delta(&self) -> [f64; 4] {
        self.max_delta
    }

    /// Which spheres are lit.
    pub fn lit(&self) -> [bool; N_SPHERES] {
        self.lit
    }

    /// Light the spheres as `lit` says (restoring a saved world: a reset
    /// unlights them all, a touch lights one).
    pub fn set_lit(&mut self, lit: [bool; N_SPHERES]) {
        self.lit = lit;
    }

    /// The scene (object geometry), for tests, plots and tools.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The camera, for tests, plots and tools.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The kinematic model of `arm`.
    pub fn arm_model(&self, arm: Arm) -> &ArmModel {
        &self.arms[arm.index()]
    }

    /// The current pose of `arm` (world positions; for tests and plots).
    pub fn pose(&self, arm: Arm) -> ArmPose {
        self.poses[arm.index()]
    }

    /// The centre of `arm`'s scoop (the touch sensor), world frame.
    pub fn scoop_centre(&self, arm: Arm) -> Point3<f64> {
        self.poses[arm.index()].scoop
    }

    /// Put `arm` at joint angles `q` (clamped to the limits) without a
    /// step: no touch test, no lighting. For tests and tools.
    pub fn set_joints(&mut self, arm: Arm, q: [f64; 4]) {
        let a = arm.index();
        self.q[a] = std::array::from_fn(|j| q[j].clamp(self.limits[j].0, self.limits[j].1));
        self.poses[a] = self.arms[a].pose(&self.q[a]);
    }

    /// What the sensor of a scoop at `p` would touch in the current context.
    pub fn touch_at(&self, p: &Point3<f64>) -> Option<Touch> {
        self.scene.touch(p, self.context)
    }

    /// Apply a joint delta to `arm` (each component clamped to
    /// `±max_delta`, then the angles to the limits), run the kinematics,
    /// test the arm's touch sensor against every present object, light a
    /// touched sphere, and report. `change` is `Some` exactly when the
    /// camera's change detector sees a change between the frames before and
    /// after this step, i.e. when a sphere lit up; the frames are only
    /// rendered then (arm pixels never count as change).
    pub fn step(&mut self, arm: Arm, delta: [f64; 4]) -> StepResult {
        let a = arm.index();
        let before = self.poses;
        let lit_before = self.lit;
        self.q[a] = Self::advance(&self.q[a], &delta, &self.max_delta, &self.limits);
        self.poses[a] = self.arms[a].pose(&self.q[a]);
        let touch = self.scene.touch(&self.poses[a].scoop, self.context);
        let mut change = None;
        if let Some(Touch::Sphere(i)) = touch
            && !self.lit[i as usize]
        {
            self.lit[i as usize] = true;
            // Only the lit sphere's rectangle can change (see `camera`).
            let region = self.camera.sphere_rect(i as usize);
            let mut prev = Frame::new();
            let mut next = Frame::new();
            self.camera.render_region(
                &self.scene,
                self.context,
                &lit_before,
                &before,
                region,
                &mut prev,
            );
            self.camera.render_region(
                &self.scene,
                self.context,
                &self.lit,
                &self.poses,
                region,
                &mut next,
            );
            change = ChangeMap::between(&prev, &next);
        }
        StepResult { touch, change }
    }

    /// One step's joint update: each delta clamped to `±max_delta` (NaN
    /// counts as 0), added, and the sum clamped to the limits.
    pub fn advance(
        q: &[f64; 4],
        delta: &[f64; 4],
        max_delta: &[f64; 4],
        limits: &[(f64, f64); 4],
    ) -> [f64; 4] {
        std::array::from_fn(|j| {
            let d = if delta[j].is_nan() {
                0.0
            } else {
                delta[j].clamp(-max_delta[j], max_delta[j])
            };
            (q[j] + d).clamp(limits[j].0, limits[j].1)
        })
    }

    /// Render the current camera image into `frame`.
    pub fn render(&self, frame: &mut Frame) {
        self.camera
            .render(&self.scene, self.context, &self.lit, &self.poses, frame);
    }
}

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
