//! The simulated world of one trial ([`World`]): both arms, the objects,
//! the camera and the context, stepped by the trial loop; and the check of
//! its config ([`WorldConfig::validate`]), which builds the arms and the
//! scene to see what they must not do together.

use nalgebra::Point3;

use super::arm::{Arm, ArmModel, ArmPose};
use super::camera::{Camera, ChangeMap, Frame};
use super::config::{N_SPHERES, WorldConfig};
use super::scene::{Scene, Touch};
use crate::error::{Error, Result};
use crate::percept::N_CONTEXTS;
use crate::validate::{check_range, check_range_u};

impl WorldConfig {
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
