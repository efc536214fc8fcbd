//! The objects of the world (three target spheres, nine box obstacles), the
//! 9-bit context that says which obstacles are present, and the touch sensor.
//!
//! # Design
//!
//! - Obstacle `3 t + k` belongs to target `t` (0 left, 1 centre, 2 right
//!   sphere) and sits at the sphere's centre plus
//!   [`WorldConfig::sphere_obstacle_offsets`](super::WorldConfig::sphere_obstacle_offsets)`[t][k]`
//!   (`k`: 0 left of it, 1 middle, 2 right of it;
//!   [`WorldConfig::obstacle_geometry`](super::WorldConfig::obstacle_geometry)). Boxes are axis-aligned.
//! - Touch is a parry3d-f64 intersection test between the sensor ball and
//!   each *present* object (`Ball`–`Ball` for spheres, a point projection on
//!   the `Cuboid` for boxes), each pruned first by a bounding-sphere test so
//!   that the usual step (nothing near) costs a dozen subtractions.
//! - If the sensor touches an obstacle and a sphere in the same step, the
//!   obstacle wins: a reach that grazes an obstacle is a failure. The
//!   default geometry keeps every obstacle more than a sensor diameter from
//!   its sphere, so this only decides ties in other geometries.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query::details::{
    intersection_test_ball_ball, intersection_test_point_query_ball,
};
use parry3d_f64::shape::{Ball, Cuboid};
use serde::{Deserialize, Serialize};

use super::config::{N_SPHERES, WorldConfig};
pub use super::context::{
    ContextDraw, draw_context, draw_context_as, obstacle_index, obstacle_present, parse_context,
};
use crate::percept::N_OBSTACLES;

/// What the touch sensor touched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Touch {
    /// Target sphere `i` (0 left, 1 centre, 2 right).
    Sphere(u8),
    /// Obstacle `i` (`3 t + k`, see [`obstacle_index`]).
    Obstacle(u8),
}

/// One axis-aligned box obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxObstacle {
    /// Centre, world frame (metres).
    pub centre: Point3<f64>,
    /// Half extents along x, y, z (metres).
    pub half: Vector3<f64>,
}

/// The fixed objects and the touch sensor's shape.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Sphere centres (world frame).
    pub spheres: [Point3<f64>; N_SPHERES],
    /// Sphere radius.
    pub sphere_radius: f64,
    /// The nine obstacles, indexed as in [`obstacle_index`].
    pub obstacles: [BoxObstacle; N_OBSTACLES],
    sensor: Ball,
    sphere_ball: Ball,
    cuboids: [Cuboid; N_OBSTACLES],
    /// Squared bounding distance sensor-centre to object-centre, per obstacle.
    bound2: [f64; N_OBSTACLES],
}

impl Scene {
    /// The scene of `cfg` (geometry only; presence comes with the context).
    pub fn new(cfg: &WorldConfig) -> Self {
        let p = |a: [f64; 3]| Point3::new(a[0], a[1], a[2]);
        let spheres = cfg.sphere_centres.map(p);
        let obstacles: [BoxObstacle; N_OBSTACLES] = std::array::from_fn(|i| {
            let (t, k) = (i / 3, i % 3);
            let (o, h) = cfg.obstacle_geometry(t, k);
            BoxObstacle {
                centre: spheres[t] + Vector3::new(o[0], o[1], o[2]),
                half: Vector3::new(h[0], h[1], h[2]),
            }
        });
        let cuboids = obstacles.map(|o| Cuboid::new(o.half));
        let bound2 = obstacles.map(|o| {
            let r = o.half.norm() + cfg.sensor_radius;
            r * r
        });
        Scene {
            spheres,
            sphere_radius: cfg.sphere_radius,
            obstacles,
            sensor: Ball::new(cfg.sensor_radius),
            sphere_ball: Ball::new(cfg.sphere_radius),
            cuboids,
            bound2,
        }
    }

    /// The sensor's radius.
    pub fn sensor_radius(&self) -> f64 {
        self.sensor.radius
    }

    /// Whether the sensor at `p` touches obstacle `i` (present or not).
    pub fn touches_obstacle(&self, p: &Point3<f64>, i: usize) -> bool {
        let rel = p - self.obstacles[i].centre;
        if rel.norm_squared() > self.bound2[i] {
            return false;
        }
        let pos12 = Isometry3::translation(rel.x, rel.y, rel.z);
        intersection_test_point_query_ball(&pos12, &self.cuboids[i], &self.sensor)
    }

    /// Whether the sensor at `p` touches sphere `i`.
    pub fn touches_sphere(&self, p: &Point3<f64>, i: usize) -> bool {
        let rel = self.spheres[i] - p;
        let r = self.sensor.radius + self.sphere_radius;
        if rel.norm_squared() > r * r {
            return false;
        }
        intersection_test_ball_ball(&Point3::from(rel), &self.sensor, &self.sphere_ball)
    }

    /// What the sensor at `p` touches among the objects present in
    /// `context`: obstacles first (in index order), then spheres.
    pub fn touch(&self, p: &Point3<f64>, context: u16) -> Option<Touch> {
        for i in 0..N_OBSTACLES {
            if obstacle_present(context, i) && self.touches_obstacle(p, i) {
                return Some(Touch::Obstacle(i as u8));
            }
        }
        for i in 0..N_SPHERES {
            if self.touches_sphere(p, i) {
                return Some(Touch::Sphere(i as u8));
            }
        }
        None
    }
}
