//! The fixed camera: an 80x60 image of colour classes, and the change
//! detector of the paper's Appendix ("Visual Input and Change Recognition").
//!
//! A [`Frame`] holds one colour class per pixel: background, arm (the
//! paper's blue arms and scoops), each sphere unlit or lit, each obstacle.
//! [`ChangeMap::between`] marks the pixels whose class differs between two
//! frames, except pixels that are arm-coloured in either frame, and
//! normalises the map to norm 1 (every active pixel has value `1/sqrt(n)`).
//!
//! # Design
//!
//! - The image is ray cast: one ray per pixel centre from a pinhole camera
//!   at [`WorldConfig::camera_position`](super::WorldConfig::camera_position)
//!   looking at `camera_target`, against balls (spheres), boxes (obstacles)
//!   and capsules (arm links), with closed-form intersections (a few dozen
//!   flops each; parry's generic capsule ray cast was ~20x slower). Each
//!   object only casts rays inside the screen rectangle that bounds the
//!   projection of its bounding box.
//! - When a sphere lights up, only the sphere's screen rectangle can hold a
//!   change (elsewhere both frames show the same static objects, and arm
//!   pixels do not count), so [`World::step`](super::World::step) renders
//!   just that rectangle of the two frames.
//! - Depth ties go to the object drawn first (spheres, obstacles, then the
//!   arms), so a frame is a pure function of the world's state.
//! - Arm pixels are excluded from change detection, so the arms' motion
//!   never makes a change by itself; only a sphere lighting up does. The
//!   world therefore renders the two frames around a step only when a
//!   sphere lit up in it (see [`World::step`](super::World::step)); a test
//!   checks this equals rendering every step.

use nalgebra::{Point3, Vector3};

use super::arm::ArmPose;
use super::config::{N_SPHERES, WorldConfig};
use super::context::obstacle_present;
use super::scene::Scene;
use crate::percept::N_OBSTACLES;

use crate::percept::WORDS;
pub use crate::percept::{ChangeMap, HEIGHT, PIXELS, WIDTH};

/// The colour class of one pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PixelClass {
    /// Nothing (the far background).
    Background,
    /// Any arm or scoop (the paper's blue).
    Arm,
    /// Target sphere `i`, not yet touched in this trial.
    Sphere(u8),
    /// Target sphere `i`, lit by a touch.
    LitSphere(u8),
    /// Obstacle `i`.
    Obstacle(u8),
}

const CODE_BACKGROUND: u8 = 0;
const CODE_ARM: u8 = 1;
const CODE_SPHERE: u8 = 2;
const CODE_LIT: u8 = CODE_SPHERE + N_SPHERES as u8;
const CODE_OBSTACLE: u8 = CODE_LIT + N_SPHERES as u8;

impl PixelClass {
    fn code(self) -> u8 {
        match self {
            PixelClass::Background => CODE_BACKGROUND,
            PixelClass::Arm => CODE_ARM,
            PixelClass::Sphere(i) => CODE_SPHERE + i,
            PixelClass::LitSphere(i) => CODE_LIT + i,
            PixelClass::Obstacle(i) => CODE_OBSTACLE + i,
        }
    }

    fn from_code(c: u8) -> Self {
        match c {
            CODE_BACKGROUND => PixelClass::Background,
            CODE_ARM => PixelClass::Arm,
            c if c < CODE_LIT => PixelClass::Sphere(c - CODE_SPHERE),
            c if c < CODE_OBSTACLE => PixelClass::LitSphere(c - CODE_LIT),
            c => PixelClass::Obstacle(c - CODE_OBSTACLE),
        }
    }
}

/// One 80x60 camera image: a colour class per pixel, row-major from the
/// top-left corner.
#[derive(Clone, PartialEq, Eq)]
pub struct Frame {
    px: [u8; PIXELS],
}

impl Default for Frame {
    fn default() -> Self {
        Frame {
            px: [CODE_BACKGROUND; PIXELS],
        }
    }
}

impl std::fmt::Debug for Frame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let arm = self.px.iter().filter(|&&c| c == CODE_ARM).count();
        let bg = self.px.iter().filter(|&&c| c == CODE_BACKGROUND).count();
        write!(
            f,
            "Frame {{ background: {bg}, arm: {arm}, other: {} }}",
            PIXELS - arm - bg
        )
    }
}

impl Frame {
    /// An all-background frame.
    pub fn new() -> Self {
        Self::default()
    }

    /// The class of pixel (`x`, `y`), `x < 80` from the left, `y < 60` from the top.
    pub fn get(&self, x: usize, y: usize) -> PixelClass {
        PixelClass::from_code(self.px[y * WIDTH + x])
    }

    /// The class of pixel number `i` (row-major).
    pub fn at(&self, i: usize) -> PixelClass {
        PixelClass::from_code(self.px[i])
    }

    fn is_arm(&self, i: usize) -> bool {
        self.px[i] == CODE_ARM
    }
}

/// The change detector (Appendix): the [`ChangeMap`] a world's camera
/// reports between two consecutive frames.
impl ChangeMap {
    /// The change map between two consecutive frames, or `None` if no
    /// pixel changed. Pixels arm-coloured in either frame never count.
    pub fn between(prev: &Frame, next: &Frame) -> Option<ChangeMap> {
        let mut words = [0u64; WORDS];
        for i in 0..PIXELS {
            if prev.px[i] != next.px[i] && !prev.is_arm(i) && !next.is_arm(i) {
                words[i / 64] |= 1 << (i % 64);
            }
        }
        ChangeMap::from_words(&words)
    }
}

/// A screen rectangle of pixels, inclusive (empty when `x0 > x1` or `y0 > y1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Rect {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl Rect {
    fn intersect(&self, other: &Rect) -> Rect {
        Rect {
            x0: self.x0.max(other.x0),
            x1: self.x1.min(other.x1),
            y0: self.y0.max(other.y0),
            y1: self.y1.min(other.y1),
        }
    }
}

const FULL: Rect = Rect {
    x0: 0,
    x1: WIDTH - 1,
    y0: 0,
    y1: HEIGHT - 1,
};

/// The pinhole camera and the static objects' screen rectangles.
#[derive(Clone, Debug)]
pub struct Camera {
    eye: Point3<f64>,
    forward: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    tan_h: f64,
    tan_v: f64,
    sphere_rects: [Rect; N_SPHERES],
    obstacle_rects: [Rect; N_OBSTACLES],
    arm_radius: [f64; 3],
}

impl Camera {
    /// The camera of `cfg`, with the screen rectangles of `scene`'s objects.
    pub fn new(cfg: &WorldConfig, scene: &Scene) -> Self {
        let p = |a: [f64; 3]| Point3::new(a[0], a[1], a[2]);
        let eye = p(cfg.camera_position);
        let forward = (p(cfg.camera_target) - eye).normalize();
        let right = forward.cross(&Vector3::z()).normalize();
        let up = right.cross(&forward);
        let tan_v = libm::tan(cfg.camera_fov_deg.to_radians() / 2.0);
        let tan_h = tan_v * WIDTH as f64 / HEIGHT as f64;
        let mut cam = Camera {
            eye,
            forward,
            right,
            up,
            tan_h,
            tan_v,
            sphere_rects: [FULL; N_SPHERES],
            obstacle_rects: [FULL; N_OBSTACLES],
            arm_radius: cfg.arm_radius,
        };
        let r = Vector3::repeat(scene.sphere_radius);
        cam.sphere_rects = scene.spheres.map(|c| cam.rect(&(c - r), &(c + r)));
        cam.obstacle_rects = scene
            .obstacles
            .map(|o| cam.rect(&(o.centre - o.half), &(o.centre + o.half)));
        cam
    }

    /// Where the camera is (world frame).
    pub fn eye(&self) -> Point3<f64> {
        self.eye
    }

    /// Where `p` projects, in continuous pixel coordinates (pixel `i` spans
    /// `[i, i + 1)`), or `None` if it is not in front of the camera.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        let v = p - self.eye;
        let depth = v.dot(&self.forward);
        if depth <= 1e-6 {
            return None;
        }
        let sx = v.dot(&self.right) / depth / self.tan_h;
        let sy = v.dot(&self.up) / depth / self.tan_v;
        Some((
            (sx + 1.0) * 0.5 * WIDTH as f64,
            (1.0 - sy) * 0.5 * HEIGHT as f64,
        ))
    }

    /// The screen rectangle bounding the projection of the axis-aligned box
    /// `lo..hi` (the projection of a convex set lies in the hull of the
    /// projected corners when all are in front); the whole screen if a
    /// corner is behind the camera, empty if off screen.
    fn rect(&self, lo: &Point3<f64>, hi: &Point3<f64>) -> Rect {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for c in 0..8 {
            let corner = Point3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            );
            let Some((x, y)) = self.project(&corner) else {
                return FULL;
            };
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let clamp = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        if x1 < 0.0 || y1 < 0.0 || x0 >= WIDTH as f64 || y0 >= HEIGHT as f64 {
            // Off screen: an empty rectangle.
            return Rect {
                x0: 1,
                x1: 0,
                y0: 1,
                y1: 0,
            };
        }
        Rect {
            x0: clamp(x0, WIDTH),
            x1: clamp(x1, WIDTH),
            y0: clamp(y0, HEIGHT),
            y1: clamp(y1, HEIGHT),
        }
    }

    /// The unit direction of the ray through the centre of pixel (`x`, `y`).
    fn ray_dir(&self, x: usize, y: usize) -> Vector3<f64> {
        let sx = ((x as f64 + 0.5) / WIDTH as f64 * 2.0 - 1.0) * self.tan_h;
        let sy = (1.0 - (y as f64 + 0.5) / HEIGHT as f64 * 2.0) * self.tan_v;
        (self.forward + self.right * sx + self.up * sy).normalize()
    }

    /// The screen rectangle in which sphere `i` can appear.
    pub(super) fn sphere_rect(&self, i: usize) -> Rect {
        self.sphere_rects[i]
    }

    /// Render the scene: spheres (lit or not), the obstacles present in
    /// `context`, and both arms at `poses`.
    pub fn render(
        &self,
        scene: &Scene,
        context: u16,
        lit: &[bool; N_SPHERES],
        poses: &[ArmPose; 2],
        frame: &mut Frame,
    ) {
        self.render_region(scene, context, lit, poses, FULL, frame);
    }

    /// Render only the pixels inside `region` (the rest of `frame` is left
    /// as it was).
    pub(super) fn render_region(
        &self,
        scene: &Scene,
        context: u16,
        lit: &[bool; N_SPHERES],
        poses: &[ArmPose; 2],
        region: Rect,
        frame: &mut Frame,
    ) {
        let mut depth = [f64::INFINITY; PIXELS];
        for y in region.y0..=region.y1 {
            for x in region.x0..=region.x1 {
                frame.px[y * WIDTH + x] = CODE_BACKGROUND;
            }
        }
        let eye = self.eye;
        let mut draw = |rect: Rect, code: u8, cast: &dyn Fn(&Vector3<f64>) -> Option<f64>| {
            let r = rect.intersect(&region);
            for y in r.y0..=r.y1 {
                for x in r.x0..=r.x1 {
                    if let Some(t) = cast(&self.ray_dir(x, y)) {
                        let i = y * WIDTH + x;
                        if t < depth[i] {
                            depth[i] = t;
                            frame.px[i] = code;
                        }
                    }
                }
            }
        };
        for (i, c) in scene.spheres.iter().enumerate() {
            let code = if lit[i] {
                PixelClass::LitSphere(i as u8)
            } else {
                PixelClass::Sphere(i as u8)
            }
            .code();
            let r = scene.sphere_radius;
            draw(self.sphere_rects[i], code, &|d| ray_ball(&eye, d, c, r));
        }
        for (i, o) in scene.obstacles.iter().enumerate() {
            if !obstacle_present(context, i) {
                continue;
            }
            let (lo, hi) = (o.centre - o.half, o.centre + o.half);
            draw(
                self.obstacle_rects[i],
                PixelClass::Obstacle(i as u8).code(),
                &|d| ray_box(&eye, d, &lo, &hi),
            );
        }
        for pose in poses {
            let links = [
                (pose.shoulder, pose.elbow, self.arm_radius[0]),
                (pose.elbow, pose.wrist, self.arm_radius[1]),
                (pose.wrist, pose.scoop, self.arm_radius[2]),
            ];
            for (a, b, radius) in links {
                let rv = Vector3::repeat(radius);
                let lo = a.inf(&b) - rv;
                let hi = a.sup(&b) + rv;
                draw(self.rect(&lo, &hi), CODE_ARM, &|d| {
                    ray_capsule(&eye, d, &a, &b, radius)
                });
            }
        }
    }
}

/// Distance along the unit ray `o + t d` to the ball (`c`, `r`), if hit in front.
fn ray_ball(o: &Point3<f64>, d: &Vector3<f64>, c: &Point3<f64>, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = d.dot(&oc);
    let h = b * b - (oc.dot(&oc) - r * r);
    if h < 0.0 {
        return None;
    }
    let s = libm::sqrt(h);
    let t = -b - s;
    if t >= 0.0 {
        Some(t)
    } else if -b + s >= 0.0 {
        Some(0.0)
    } else {
        None
    }
}

/// Distance along the ray `o + t d` to the axis-aligned box `lo..hi` (slab test).
fn ray_box(o: &Point3<f64>, d: &Vector3<f64>, lo: &Point3<f64>, hi: &Point3<f64>) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[a];
        let (mut near, mut far) = ((lo[a] - o[a]) * inv, (hi[a] - o[a]) * inv);
        if near > far {
            std::mem::swap(&mut near, &mut far);
        }
        t0 = t0.max(near);
        t1 = t1.min(far);
        if t0 > t1 {
            return None;
        }
    }
    Some(t0)
}

/// Distance along the unit ray `o + t d` to the capsule around segment
/// `a`–`b` with radius `r`, if hit in front (closed form: the cylinder,
/// then the end balls).
fn ray_capsule(
    o: &Point3<f64>,
    d: &Vector3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    r: f64,
) -> Option<f64> {
    let ba = b - a;
    let oa = o - a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(d);
    let baoa = ba.dot(&oa);
    let k2 = baba - bard * bard;
    let mut best: Option<f64> = None;
    if k2 > 1e-12 * baba {
        let k1 = baba * d.dot(&oa) - baoa * bard;
        let k0 = baba * oa.dot(&oa) - baoa * baoa - r * r * baba;
        let h = k1 * k1 - k2 * k0;
        if h >= 0.0 {
            let t = (-k1 - libm::sqrt(h)) / k2;
            let y = baoa + t * bard;
            if t >= 0.0 && y > 0.0 && y < baba {
                best = Some(t);
            }
        }
    }
    for c in [a, b] {
        if let Some(t) = ray_ball(o, d, c, r)
            && best.is_none_or(|bt| t < bt)
        {
            best = Some(t);
        }
    }
    best
}
