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

use serde::{Deserialize, Serialize};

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
        let (st, ct) = libm::sincos(theta);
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
/// A rigid transform as the top three rows of a 4x4 homogeneous matrix
/// (the bottom row is `0 0 0 1`). Products sum in index order and leave out
/// the bottom row's zero terms, which gives the same bits as the full 4x4
/// product of `nalgebra` (tested), at a third of the work.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Affine([[f64; 4]; 3]);

impl Affine {
    fn from(m: &Matrix4<f64>) -> Self {
        let mut a = [[0.0; 4]; 3];
        for (r, row) in a.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = m[(r, c)];
            }
        }
        Affine(a)
    }

    /// `self * b`.
    fn times(&self, b: &Affine) -> Affine {
        let (t, b) = (&self.0, &b.0);
        let mut o = [[0.0; 4]; 3];
        for r in 0..3 {
            for c in 0..3 {
                o[r][c] = (t[r][0] * b[0][c] + t[r][1] * b[1][c]) + t[r][2] * b[2][c];
            }
            o[r][3] = ((t[r][0] * b[0][3] + t[r][1] * b[1][3]) + t[r][2] * b[2][3]) + t[r][3];
        }
        Affine(o)
    }

    /// `self * link.matrix(q)`.
    fn then(&self, link: &DhLink, q: f64) -> Affine {
        let (st, ct) = libm::sincos(q + link.offset);
        let (sa, ca) = (link.sin_alpha, link.cos_alpha);
        let m = Affine([
            [ct, -st * ca, st * sa, link.a * ct],
            [st, ct * ca, -ct * sa, link.a * st],
            [0.0, sa, ca, link.d],
        ]);
        self.times(&m)
    }

    fn origin(&self) -> Point3<f64> {
        Point3::new(self.0[0][3], self.0[1][3], self.0[2][3])
    }
}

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
        let base = Affine::from(&self.base);
        let t1 = base.then(&self.links[0], q[0]);
        let t2 = t1.then(&self.links[1], q[1]);
        let t3 = t2.then(&self.links[2], q[2]);
        let t4 = t3.then(&self.links[3], q[3]);
        let t5 = t4.times(&Affine::from(&self.forearm));
        let wrist = t5.origin();
        // The forearm runs along z of the elbow frame (the forearm link's d).
        let dir = Vector3::new(t4.0[0][2], t4.0[1][2], t4.0[2][2]);
        ArmPose {
            shoulder: t2.origin(),
            elbow: t3.origin(),
            wrist,
            scoop: wrist + dir * self.scoop_along_z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pose from full `nalgebra` 4x4 products (the reference).
    fn pose_4x4(m: &ArmModel, q: &[f64; 4]) -> ArmPose {
        let t1 = m.base * m.links[0].matrix(q[0]);
        let t2 = t1 * m.links[1].matrix(q[1]);
        let t3 = t2 * m.links[2].matrix(q[2]);
        let t4 = t3 * m.links[3].matrix(q[3]);
        let t5 = t4 * m.forearm;
        let origin = |t: &Matrix4<f64>| Point3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        let wrist = origin(&t5);
        let dir = Vector3::new(t4[(0, 2)], t4[(1, 2)], t4[(2, 2)]);
        ArmPose {
            shoulder: origin(&t2),
            elbow: origin(&t3),
            wrist,
            scoop: wrist + dir * m.scoop_along_z,
        }
    }

    #[test]
    fn affine_pose_has_the_bits_of_the_4x4_products() {
        let mut x = 12345u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for arm in [Arm::Left, Arm::Right] {
            let m = ArmModel::new(arm, 0.06);
            for _ in 0..20_000 {
                let q = [
                    -1.67 + 1.76 * next(),
                    2.8 * next(),
                    -0.65 + 2.4 * next(),
                    0.1 + 1.75 * next(),
                ];
                assert_eq!(m.pose(&q), pose_4x4(&m, &q), "{arm:?} at {q:?}");
            }
        }
    }

    #[test]
    fn sincos_has_the_bits_of_sin_and_cos() {
        for i in -200_000..200_000 {
            let x = i as f64 * 1.37e-4;
            let (s, c) = libm::sincos(x);
            assert_eq!(s.to_bits(), libm::sin(x).to_bits(), "sin {x}");
            assert_eq!(c.to_bits(), libm::cos(x).to_bits(), "cos {x}");
        }
    }
}
