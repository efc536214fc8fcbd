//! Forward kinematics of the two 4-DoF arms (shoulder pitch, roll, yaw and
//! elbow), from the iCub's Denavit–Hartenberg chain.
//!
//! The chain is iKin's `iCubArm` (hardware before v3): three torso links held
//! at zero, the four actuated links, and the forearm link with the wrist held
//! at zero. The scoop continues the forearm straight ahead by
//! [`WorldConfig::scoop_length`](super::WorldConfig::scoop_length); its touch
//! sensor sits at the scoop's centre.
//!
//! # Design
//!
//! - Each link is standard DH, `Rz(q + offset) Tz(d) Tx(a) Rx(alpha)`, as in
//!   iKin. The fixed part (world frame, iKin's root frame `H0`, the torso) is
//!   multiplied out once in [`ArmModel::new`]; a step only multiplies the five
//!   link matrices.
//! - cgrail's world frame is iKin's root frame turned half a turn about the
//!   vertical: `x` forward (away from the robot), `y` to the robot's left, `z`
//!   up, origin at the root (waist). So the left arm lives at `y > 0`.
//! - The right arm uses iKin's own right-arm links (mirrored signs), not a
//!   reflection of the left arm; a test checks that the two are mirror
//!   images, which is a check on both tables.
//! - Sines and cosines go through `libm` (the determinism contract).

use nalgebra::{Matrix4, Point3, Vector3};

use super::Arm;

/// One standard Denavit–Hartenberg link: lengths in metres, angles in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhLink {
    /// Common normal length (along the new x axis).
    pub a: f64,
    /// Offset along the previous z axis.
    pub d: f64,
    /// Twist about the new x axis.
    pub alpha: f64,
    /// Added to the joint angle.
    pub offset: f64,
    sin_alpha: f64,
    cos_alpha: f64,
}

impl DhLink {
    /// A link; the twist's sine and cosine are computed once here.
    pub fn new(a: f64, d: f64, alpha: f64, offset: f64) -> Self {
        DhLink {
            a,
            d,
            alpha,
            offset,
            sin_alpha: libm::sin(alpha),
            cos_alpha: libm::cos(alpha),
        }
    }

    /// The link's homogeneous transform for joint angle `q`:
    /// `Rz(q + offset) Tz(d) Tx(a) Rx(alpha)`.
    pub fn matrix(&self, q: f64) -> Matrix4<f64> {
        let theta = q + self.offset;
        let (st, ct) = (libm::sin(theta), libm::cos(theta));
        let (sa, ca) = (self.sin_alpha, self.cos_alpha);
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            self.a * ct,
            st,
            ct * ca,
            -ct * sa,
            self.a * st,
            0.0,
            sa,
            ca,
            self.d,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

const DEG: f64 = core::f64::consts::PI / 180.0;
const HALF_PI: f64 = core::f64::consts::FRAC_PI_2;

/// iKin's torso links (pitch, roll, yaw; held at zero) for `arm`.
pub fn torso_links(arm: Arm) -> [DhLink; 3] {
    match arm {
        Arm::Left => [
            DhLink::new(0.032, 0.0, HALF_PI, 0.0),
            DhLink::new(0.0, -0.0055, HALF_PI, -HALF_PI),
            DhLink::new(0.0233647, -0.1433, -HALF_PI, 105.0 * DEG),
        ],
        Arm::Right => [
            DhLink::new(0.032, 0.0, HALF_PI, 0.0),
            DhLink::new(0.0, -0.0055, HALF_PI, -HALF_PI),
            DhLink::new(-0.0233647, -0.1433, HALF_PI, -105.0 * DEG),
        ],
    }
}

/// The actuated links (shoulder pitch, roll, yaw, elbow) and then the fixed
/// forearm link (wrist pronosupination at zero) for `arm`.
pub fn arm_links(arm: Arm) -> [DhLink; 5] {
    match arm {
        Arm::Left => [
            DhLink::new(0.0, 0.10774, -HALF_PI, HALF_PI),
            DhLink::new(0.0, 0.0, HALF_PI, -HALF_PI),
            DhLink::new(0.015, 0.15228, -HALF_PI, 75.0 * DEG),
            DhLink::new(-0.015, 0.0, HALF_PI, 0.0),
            DhLink::new(0.0, 0.1373, HALF_PI, -HALF_PI),
        ],
        Arm::Right => [
            DhLink::new(0.0, -0.10774, HALF_PI, -HALF_PI),
            DhLink::new(0.0, 0.0, -HALF_PI, -HALF_PI),
            DhLink::new(-0.015, -0.15228, -HALF_PI, -105.0 * DEG),
            DhLink::new(0.015, 0.0, HALF_PI, 0.0),
            DhLink::new(0.0, -0.1373, HALF_PI, -HALF_PI),
        ],
    }
}

/// iKin's `H0`: the root frame of the torso chain.
fn h0() -> Matrix4<f64> {
    Matrix4::new(
        0.0, -1.0, 0.0, 0.0, //
        0.0, 0.0, -1.0, 0.0, //
        1.0, 0.0, 0.0, 0.0, //
        0.0, 0.0, 0.0, 1.0,
    )
}

/// cgrail's world frame from iKin's root frame: half a turn about `z`.
fn world_from_root() -> Matrix4<f64> {
    Matrix4::new(
        -1.0, 0.0, 0.0, 0.0, //
        0.0, -1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0, //
        0.0, 0.0, 0.0, 1.0,
    )
}

/// The points of one arm that the touch sensor and the camera need, in the
/// world frame (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPose {
    /// Centre of the shoulder (where the pitch, roll and yaw axes meet).
    pub shoulder: Point3<f64>,
    /// The elbow joint.
    pub elbow: Point3<f64>,
    /// The wrist (end of the forearm).
    pub wrist: Point3<f64>,
    /// The scoop's centre, where the touch sensor is.
    pub scoop: Point3<f64>,
}

/// The kinematic model of one arm.
#[derive(Clone, Debug)]
pub struct ArmModel {
    base: Matrix4<f64>,
    links: [DhLink; 4],
    /// The forearm link at wrist angle zero.
    forearm: Matrix4<f64>,
    /// Signed scoop length along the elbow frame's z axis.
    scoop_along_z: f64,
}

impl ArmModel {
    /// The model of `arm` with its scoop reaching `scoop_length` metres past
    /// the wrist along the forearm.
    pub fn new(arm: Arm, scoop_length: f64) -> Self {
        let mut base = world_from_root() * h0();
        for link in torso_links(arm) {
            base *= link.matrix(0.0);
        }
        let [l0, l1, l2, l3, forearm] = arm_links(arm);
        let sign = if forearm.d < 0.0 { -1.0 } else { 1.0 };
        ArmModel {
            base,
            links: [l0, l1, l2, l3],
            forearm: forearm.matrix(0.0),
            scoop_along_z: sign * scoop_length,
        }
    }

    /// Forward kinematics for joint angles `q` (radians; not clamped here).
    pub fn pose(&self, q: &[f64; 4]) -> ArmPose {
        let t1 = self.base * self.links[0].matrix(q[0]);
        let t2 = t1 * self.links[1].matrix(q[1]);
        let t3 = t2 * self.links[2].matrix(q[2]);
        let t4 = t3 * self.links[3].matrix(q[3]);
        let t5 = t4 * self.forearm;
        let origin = |t: &Matrix4<f64>| Point3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        let wrist = origin(&t5);
        // The forearm runs along z of the elbow frame (the forearm link's d).
        let dir = Vector3::new(t4[(0, 2)], t4[(1, 2)], t4[(2, 2)]);
        ArmPose {
            shoulder: origin(&t2),
            elbow: origin(&t3),
            wrist,
            scoop: wrist + dir * self.scoop_along_z,
        }
    }
}
