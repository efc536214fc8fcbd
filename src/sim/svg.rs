//! A picture of the world for people: the camera image, a top view and a
//! side view, with the arms at their current posture, the present obstacles
//! filled and the absent ones dashed, and optionally planned reaches (the
//! `cgrail scene` command).

use std::fmt::Write;

use nalgebra::Point3;

use super::arm::Arm;
use super::camera::Frame;
use super::camera::{HEIGHT, PixelClass, WIDTH};
use super::config::WorldConfig;
use super::context::obstacle_present;
use super::plan::{PlanOptions, plan_reach};
use super::world::World;
use crate::percept::N_OBSTACLES;

const ARM: &str = "#1f5fbf";
const SPHERE: &str = "#d62728";
const LIT: &str = "#2ca02c";
const OBSTACLE: &str = "#8c6d31";
const BACKGROUND: &str = "#f2f2f2";
const TRUNK: &str = "#dddddd";
const TRUNK_EDGE: &str = "#999999";
const PATH: [&str; 3] = ["#e377c2", "#17becf", "#ff7f0e"];

/// One reach to draw: which arm, which target, the scoop's positions.
#[derive(Clone, Debug)]
pub struct DrawnPath {
    /// The arm that moves.
    pub arm: Arm,
    /// The target sphere.
    pub target: usize,
    /// Scoop positions along the reach.
    pub points: Vec<Point3<f64>>,
}

fn class_colour(c: PixelClass) -> &'static str {
    match c {
        PixelClass::Background => BACKGROUND,
        PixelClass::Arm => ARM,
        PixelClass::Sphere(_) => SPHERE,
        PixelClass::LitSphere(_) => LIT,
        PixelClass::Obstacle(_) => OBSTACLE,
    }
}

/// A 2-D view: world point -> SVG point.
struct View {
    ox: f64,
    oy: f64,
    scale: f64,
    /// Which world axes go right and up on the page, with sign.
    right: (usize, f64),
    up: (usize, f64),
}

impl View {
    fn map(&self, p: &Point3<f64>) -> (f64, f64) {
        (
            self.ox + self.right.1 * p[self.right.0] * self.scale,
            self.oy - self.up.1 * p[self.up.0] * self.scale,
        )
    }
}

/// The SVG of `world` in its current state, with `paths` drawn on the top
/// and side views.
pub fn scene_svg(world: &World, paths: &[DrawnPath]) -> String {
    let context = world.context();
    let mut s = String::new();
    let (w, h) = (1460.0, 620.0);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let bits: String = (0..N_OBSTACLES)
        .rev()
        .map(|i| {
            if obstacle_present(context, i) {
                '1'
            } else {
                '0'
            }
        })
        .collect();
    let _ = writeln!(
        s,
        r#"<text x="20" y="28" font-size="18">cgrail world, context 0b{bits} ({context}): obstacles present {:?}</text>"#,
        (0..N_OBSTACLES)
            .filter(|&i| obstacle_present(context, i))
            .collect::<Vec<_>>()
    );

    // Camera image, 6 px per pixel.
    let (cx, cy, px) = (20.0, 60.0, 6.0);
    let mut frame = Frame::new();
    world.render(&mut frame);
    let _ = writeln!(
        s,
        r#"<text x="{cx}" y="{}">camera (80x60): arms blue, spheres red (green when lit), obstacles brown</text>"#,
        cy - 8.0
    );
    for y in 0..HEIGHT {
        let mut x = 0;
        while x < WIDTH {
            let c = frame.get(x, y);
            let mut e = x + 1;
            while e < WIDTH && frame.get(e, y) == c {
                e += 1;
            }
            let _ = writeln!(
                s,
                r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}"/>"#,
                cx + x as f64 * px,
                cy + y as f64 * px,
                (e - x) as f64 * px,
                px,
                class_colour(c)
            );
            x = e;
        }
    }

    // Top view: forward is up the page, the robot's left on the left.
    let top = View {
        ox: 720.0,
        oy: 545.0,
        scale: 1000.0,
        right: (1, -1.0),
        up: (0, 1.0),
    };
    // Side view (from the robot's right): forward to the right, up is up.
    let side = View {
        ox: 1050.0,
        oy: 510.0,
        scale: 1000.0,
        right: (0, 1.0),
        up: (2, 1.0),
    };
    let _ = writeln!(
        s,
        r#"<text x="540" y="52">top view (1 px = 1 mm, forward is up)</text><text x="990" y="52">side view from the right (forward to the right)</text>"#
    );
    for (view, depth_axis) in [(&top, 2usize), (&side, 1usize)] {
        draw_view(&mut s, world, view, depth_axis, paths);
    }
    for (i, line) in [
        "Obstacle 3t+k belongs to sphere t (0 left L, 1 centre C, 2 right R);",
        "k: 0 left of it, 1 middle (the plate under it), 2 right of it.",
        "Filled: present in this context; dashed: absent.",
        "Black rings: the touch sensors at the start posture.",
        "Dotted lines: planned collision-free reaches of the scoop.",
    ]
    .iter()
    .enumerate()
    {
        let _ = writeln!(
            s,
            r#"<text x="20" y="{}">{line}</text>"#,
            455.0 + 20.0 * i as f64
        );
    }
    s.push_str("</svg>\n");
    s
}

fn draw_view(s: &mut String, world: &World, view: &View, depth_axis: usize, paths: &[DrawnPath]) {
    let scene = world.scene();
    let context = world.context();
    // The robot's trunk (waist to shoulders) and head, for orientation.
    let (l, r) = (
        world.pose(Arm::Left).shoulder,
        world.pose(Arm::Right).shoulder,
    );
    let trunk = [
        Point3::new(-0.03, r.y, -0.1),
        Point3::new(0.04, l.y, l.z + 0.02),
    ];
    let (x0, y0) = view.map(&trunk[0]);
    let (x1, y1) = view.map(&trunk[1]);
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{TRUNK}" stroke="{TRUNK_EDGE}"/>"##,
        x0.min(x1),
        y0.min(y1),
        (x1 - x0).abs(),
        (y1 - y0).abs()
    );
    let (ex, ey) = view.map(&world.camera().eye());
    let _ = writeln!(
        s,
        r#"<circle cx="{ex:.1}" cy="{ey:.1}" r="5" fill="black"/><text x="{:.1}" y="{:.1}" font-size="11">camera</text>"#,
        ex + 8.0,
        ey + 4.0
    );
    // Obstacles, far ones first.
    let mut order: Vec<usize> = (0..N_OBSTACLES).collect();
    order.sort_by(|&a, &b| {
        scene.obstacles[a].centre[depth_axis].total_cmp(&scene.obstacles[b].centre[depth_axis])
    });
    if depth_axis == 1 {
        order.reverse();
    }
    for i in order {
        let o = &scene.obstacles[i];
        let (x0, y0) = view.map(&(o.centre - o.half));
        let (x1, y1) = view.map(&(o.centre + o.half));
        let (l, t, r, b) = (x0.min(x1), y0.min(y1), x0.max(x1), y0.max(y1));
        let style = if obstacle_present(context, i) {
            format!(r#"fill="{OBSTACLE}" fill-opacity="0.55" stroke="{OBSTACLE}""#)
        } else {
            format!(r#"fill="none" stroke="{OBSTACLE}" stroke-dasharray="4 3""#)
        };
        let _ = writeln!(
            s,
            r#"<rect x="{l:.1}" y="{t:.1}" width="{:.1}" height="{:.1}" {style}/>"#,
            r - l,
            b - t
        );
        if depth_axis == 2 {
            let (mx, my) = view.map(&o.centre);
            let _ = writeln!(
                s,
                r#"<text x="{mx:.1}" y="{:.1}" font-size="11" text-anchor="middle">{i}</text>"#,
                my + 4.0
            );
        }
    }
    let lit = world.lit();
    for (i, c) in scene.spheres.iter().enumerate() {
        let (x, y) = view.map(c);
        let fill = if lit[i] { LIT } else { SPHERE };
        let _ = writeln!(
            s,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="{fill}" fill-opacity="0.8"/>"#,
            scene.sphere_radius * view.scale
        );
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" fill="white" text-anchor="middle" font-weight="bold">{}</text>"#,
            y + 5.0,
            ["L", "C", "R"][i]
        );
    }
    for arm in Arm::ALL {
        let p = world.pose(arm);
        let pts: Vec<(f64, f64)> = [p.shoulder, p.elbow, p.wrist, p.scoop]
            .iter()
            .map(|q| view.map(q))
            .collect();
        let line: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{ARM}" stroke-width="8" stroke-linecap="round" stroke-linejoin="round" stroke-opacity="0.8"/>"#,
            line.join(" ")
        );
        let (sx, sy) = pts[3];
        let _ = writeln!(
            s,
            r#"<circle cx="{sx:.1}" cy="{sy:.1}" r="{:.1}" fill="none" stroke="black"/>"#,
            scene.sensor_radius() * view.scale
        );
    }
    for path in paths {
        let line: Vec<String> = path
            .points
            .iter()
            .map(|q| {
                let (x, y) = view.map(q);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2" stroke-dasharray="2 2"/>"#,
            line.join(" "),
            PATH[path.target % 3]
        );
    }
}

/// What `cgrail scene` draws.
#[derive(Clone, Debug)]
pub struct ScenePlan {
    /// The world's geometry.
    pub world: WorldConfig,
    /// The context to show.
    pub context: u16,
    /// Whether to plan and draw a reach of every sphere.
    pub paths: bool,
    /// The SVG file to write.
    pub output: std::path::PathBuf,
}

/// The arms that reach each target in drawings and in the solvability
/// check: the arm on the sphere's side, both for the centre sphere.
pub const REACHING_ARMS: [&[Arm]; 3] = [&[Arm::Left], &[Arm::Left, Arm::Right], &[Arm::Right]];

/// Draw `plan` to its output file.
pub fn write_scene(plan: &ScenePlan) -> crate::Result<()> {
    let ext = plan
        .output
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("");
    if !ext.eq_ignore_ascii_case("svg") {
        return Err(crate::Error::Invalid(format!(
            "{}: scene writes SVG only; name the output *.svg (convert it with e.g. `rsvg-convert -o scene.png scene.svg`)",
            plan.output.display()
        )));
    }
    let mut world = World::new(&plan.world)?;
    world.reset(plan.context);
    let mut paths = Vec::new();
    if plan.paths {
        let opts = PlanOptions::default();
        for (target, arms) in REACHING_ARMS.iter().enumerate() {
            for &arm in arms.iter() {
                if let Some(p) = plan_reach(&world, arm, target, plan.context, &opts) {
                    let mut w = world.clone();
                    let mut points = vec![w.scoop_centre(arm)];
                    for d in &p.deltas {
                        w.step(arm, *d);
                        points.push(w.scoop_centre(arm));
                    }
                    paths.push(DrawnPath {
                        arm,
                        target,
                        points,
                    });
                }
            }
        }
    }
    let svg = scene_svg(&world, &paths);
    std::fs::write(&plan.output, svg).map_err(|e| crate::Error::io(&plan.output, e))
}
