//! The seeded world: kinematics, limits, touch, contexts, camera and change
//! detection, determinism, and that every context is solvable while the
//! obstacle-free reach is not.

use cgrail::rng::{Stream, StreamId};
use cgrail::sim::plan::{PlanOptions, direct_reach, plan_reach, replay};
use cgrail::sim::svg::REACHING_ARMS;
use cgrail::sim::*;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::util::{TempDir, cgrail};

fn world() -> World {
    World::new(&WorldConfig::default()).unwrap()
}

/// The first default world (`docs/lab/screens/legacy.toml`): plates across the
/// direct reaches, for the tests of blocking.
fn legacy_config() -> WorldConfig {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens/legacy.toml");
    cgrail::Config::from_toml_file(&path).unwrap().world
}

fn legacy() -> World {
    World::new(&legacy_config()).unwrap()
}

fn deg(q: [f64; 4]) -> [f64; 4] {
    q.map(f64::to_radians)
}

fn assert_close(a: &Point3<f64>, b: &Point3<f64>, tol: f64, what: &str) {
    assert!((a - b).norm() < tol, "{what}: {a:?} vs {b:?}");
}

// ---------------------------------------------------------------------------
// Forward kinematics

/// iKin's iCubArm (v1) table, typed in again here: (A, D, alpha, offset).
/// Three torso links held at zero, four actuated, the forearm (wrist at zero).
fn icub_table(arm: Arm) -> [(f64, f64, f64, f64); 8] {
    use std::f64::consts::FRAC_PI_2 as H;
    let d = std::f64::consts::PI / 180.0;
    match arm {
        Arm::Left => [
            (0.032, 0.0, H, 0.0),
            (0.0, -0.0055, H, -H),
            (0.0233647, -0.1433, -H, 105.0 * d),
            (0.0, 0.10774, -H, H),
            (0.0, 0.0, H, -H),
            (0.015, 0.15228, -H, 75.0 * d),
            (-0.015, 0.0, H, 0.0),
            (0.0, 0.1373, H, -H),
        ],
        Arm::Right => [
            (0.032, 0.0, H, 0.0),
            (0.0, -0.0055, H, -H),
            (-0.0233647, -0.1433, H, -105.0 * d),
            (0.0, -0.10774, H, -H),
            (0.0, 0.0, -H, -H),
            (-0.015, -0.15228, -H, -105.0 * d),
            (0.015, 0.0, H, 0.0),
            (0.0, -0.1373, H, -H),
        ],
    }
}

/// Forward kinematics written differently from `sim::arm`: isometries
/// composed from axis rotations and translations instead of a 4x4 DH matrix.
/// Returns (shoulder, elbow, wrist, scoop) in cgrail's world frame.
fn fk_by_isometries(arm: Arm, q: [f64; 4], scoop: f64) -> [Point3<f64>; 4] {
    let rz = |t: f64| {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), t),
        )
    };
    let rx = |t: f64| {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), t),
        )
    };
    let tz = |d: f64| Isometry3::translation(0.0, 0.0, d);
    let tx = |a: f64| Isometry3::translation(a, 0.0, 0.0);
    // World frame (x forward, y left, z up) = iKin root turned half a turn about z;
    // iKin's H0 maps the torso base into the root frame.
    let world_from_root = rz(std::f64::consts::PI);
    let h0 = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_matrix(&nalgebra::Matrix3::new(
            0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0,
        )),
    );
    let table = icub_table(arm);
    let angles = [0.0, 0.0, 0.0, q[0], q[1], q[2], q[3], 0.0];
    let mut t = world_from_root * h0;
    let mut origins = Vec::new();
    let mut z_axes = Vec::new();
    for (i, &(a, d, alpha, offset)) in table.iter().enumerate() {
        t = t * rz(angles[i] + offset) * tz(d) * tx(a) * rx(alpha);
        origins.push(t * Point3::origin());
        z_axes.push(t * Vector3::z());
    }
    // Link 4 ends at the shoulder centre, 5 at the elbow, 7 at the wrist;
    // the scoop continues the forearm (the direction of link 7's D).
    let wrist = origins[7];
    let forearm = (wrist - origins[6]).normalize();
    [origins[4], origins[5], wrist, wrist + forearm * scoop]
}

#[test]
fn fk_matches_an_independent_dh_product() {
    let mut w = world();
    let mut s = Stream::new(99, StreamId::World);
    let lim = w.joint_limits();
    for arm in Arm::ALL {
        for _ in 0..200 {
            let q: [f64; 4] =
                std::array::from_fn(|j| lim[j].0 + s.uniform() * (lim[j].1 - lim[j].0));
            w.set_joints(arm, q);
            let p = w.pose(arm);
            let e = fk_by_isometries(arm, q, 0.06);
            assert_close(&p.shoulder, &e[0], 1e-12, "shoulder");
            assert_close(&p.elbow, &e[1], 1e-12, "elbow");
            assert_close(&p.wrist, &e[2], 1e-12, "wrist");
            assert_close(&p.scoop, &e[3], 1e-12, "scoop");
        }
    }
}

#[test]
fn fk_matches_hand_derived_postures() {
    let w = world();
    for arm in Arm::ALL {
        let side = if arm == Arm::Left { 1.0 } else { -1.0 };
        // All joints at zero: the arm hangs straight down; the upper arm's
        // 15 mm offset goes forward, the forearm's comes back.
        // (The model itself; the world would clamp the elbow to 5.5 degrees.)
        let p = w.arm_model(arm).pose(&[0.0; 4]);
        assert!(
            p.shoulder.y * side > 0.10 && p.shoulder.z > 0.15,
            "{:?}",
            p.shoulder
        );
        assert_close(
            &p.elbow,
            &(p.shoulder + Vector3::new(0.015, 0.0, -0.15228)),
            1e-12,
            "elbow at 0",
        );
        assert_close(
            &p.wrist,
            &(p.elbow + Vector3::new(-0.015, 0.0, -0.1373)),
            1e-12,
            "wrist at 0",
        );
        assert_close(
            &p.scoop,
            &(p.wrist + Vector3::new(0.0, 0.0, -0.06)),
            1e-12,
            "scoop at 0",
        );
        // Elbow at 90 degrees: the forearm points straight forward.
        let p = w.arm_model(arm).pose(&deg([0.0, 0.0, 0.0, 90.0]));
        assert_close(
            &p.wrist,
            &(p.elbow + Vector3::new(0.1373, 0.0, -0.015)),
            1e-12,
            "wrist at elbow 90",
        );
        assert_close(
            &p.scoop,
            &(p.wrist + Vector3::new(0.06, 0.0, 0.0)),
            1e-12,
            "scoop at elbow 90",
        );
        // Shoulder roll abducts the arm sideways, away from the body.
        let p = w.arm_model(arm).pose(&deg([0.0, 90.0, 0.0, 5.5]));
        assert!(
            (p.elbow.y - p.shoulder.y) * side > 0.14,
            "roll 90: {:?}",
            p.elbow
        );
        assert!(
            (p.elbow.z - p.shoulder.z).abs() < 0.02,
            "roll 90: {:?}",
            p.elbow
        );
    }
}

#[test]
fn right_arm_is_the_mirror_image_of_the_left() {
    // The two DH tables are separate (iKin's own right arm); mirror symmetry
    // about the sagittal plane checks them against each other.
    let mut w = world();
    let mut s = Stream::new(5, StreamId::World);
    let lim = w.joint_limits();
    let m = |p: Point3<f64>| Point3::new(p.x, -p.y, p.z);
    for _ in 0..200 {
        let q: [f64; 4] = std::array::from_fn(|j| lim[j].0 + s.uniform() * (lim[j].1 - lim[j].0));
        w.set_joints(Arm::Left, q);
        w.set_joints(Arm::Right, q);
        let (l, r) = (w.pose(Arm::Left), w.pose(Arm::Right));
        assert_close(&m(l.elbow), &r.elbow, 1e-12, "elbow");
        assert_close(&m(l.scoop), &r.scoop, 1e-12, "scoop");
    }
}

#[test]
fn link_lengths_are_constant() {
    let mut w = world();
    let mut s = Stream::new(6, StreamId::World);
    let lim = w.joint_limits();
    let upper = (0.15228f64 * 0.15228 + 0.015 * 0.015).sqrt();
    let fore = (0.1373f64 * 0.1373 + 0.015 * 0.015).sqrt();
    let sh = w.pose(Arm::Left).shoulder;
    for _ in 0..100 {
        let q: [f64; 4] = std::array::from_fn(|j| lim[j].0 + s.uniform() * (lim[j].1 - lim[j].0));
        w.set_joints(Arm::Left, q);
        let p = w.pose(Arm::Left);
        assert_close(&p.shoulder, &sh, 1e-12, "the shoulder does not move");
        assert!(((p.elbow - p.shoulder).norm() - upper).abs() < 1e-12);
        assert!(((p.wrist - p.elbow).norm() - fore).abs() < 1e-12);
        assert!(((p.scoop - p.wrist).norm() - 0.06).abs() < 1e-12);
    }
}

// ---------------------------------------------------------------------------
// Joint limits and steps

#[test]
fn steps_are_clamped_to_max_delta_and_joint_limits() {
    let mut w = world();
    let md = w.max_delta();
    let lim = w.joint_limits();
    // The shoulder pitch 1.5 times the others (world.joint_delta_scale).
    assert!((md[0] - (0.75f64 * 1.5).to_radians()).abs() < 1e-15);
    assert!((md[1] - 0.75f64.to_radians()).abs() < 1e-15);
    assert_eq!(lim[0], ((-95.5f64).to_radians(), 5.0f64.to_radians()));
    assert_eq!(lim[3], (5.5f64.to_radians(), 106.0f64.to_radians()));
    for arm in Arm::ALL {
        for sign in [1.0, -1.0] {
            w.reset(0);
            let mut prev = w.joints(arm);
            let mut reached = [false; 4];
            for _ in 0..2000 {
                let r = w.step(arm, [sign * 10.0; 4]);
                let q = w.joints(arm);
                for j in 0..4 {
                    assert!(
                        q[j] >= lim[j].0 && q[j] <= lim[j].1,
                        "joint {j} left its limits: {q:?}"
                    );
                    assert!(
                        (q[j] - prev[j]).abs() <= md[j] * (1.0 + 1e-12),
                        "joint {j} moved too far"
                    );
                    let bound = if sign > 0.0 { lim[j].1 } else { lim[j].0 };
                    reached[j] |= q[j] == bound;
                }
                prev = q;
                if r.touch.is_some() {
                    break;
                }
            }
            // Moving all joints one way ends on a touch or at every limit.
            assert!(
                reached.iter().all(|&x| x) || w.step(arm, [0.0; 4]).touch.is_some(),
                "{arm:?} {sign}: {reached:?}"
            );
        }
    }
    // A NaN delta is no move; the other arm never moves.
    w.reset(0);
    let q0 = w.joints(Arm::Left);
    w.step(Arm::Left, [f64::NAN, 0.0, 0.0, 0.0]);
    assert_eq!(w.joints(Arm::Left), q0);
    w.step(Arm::Left, [0.01, 0.01, 0.01, 0.01]);
    assert_eq!(w.joints(Arm::Right), w.start_posture());
}

#[test]
fn joint_delta_scale_gives_each_joint_its_own_movement_range() {
    let mut cfg = WorldConfig {
        joint_delta_scale: [1.0, 0.5, 2.0, 0.25],
        ..Default::default()
    };
    let mut w = World::new(&cfg).unwrap();
    let md = w.max_delta();
    for (j, (&m, &scale)) in md.iter().zip(&cfg.joint_delta_scale).enumerate() {
        assert_eq!(m, (0.75 * scale).to_radians(), "joint {j}");
    }
    let q0 = w.joints(Arm::Left);
    w.step(Arm::Left, [1.0; 4]);
    let q1 = w.joints(Arm::Left);
    for j in 0..4 {
        assert!(
            (q1[j] - q0[j] - md[j]).abs() < 1e-15,
            "joint {j}: {q0:?} -> {q1:?}"
        );
    }
    // The default moves the shoulder pitch 1.5 times as far as the scalar
    // range; the dump prints it (every field); a user's config without it
    // gets today's default, a recording's config written before it existed
    // moved every joint alike.
    let d = 0.75f64.to_radians();
    assert_eq!(world().max_delta(), [(0.75f64 * 1.5).to_radians(), d, d, d]);
    let text = ::cgrail::Config::default().to_toml();
    assert!(
        text.contains("joint_delta_scale = [1.5, 1.0, 1.0, 1.0]"),
        "{text}"
    );
    let partial = ::cgrail::Config::from_toml_str(
        "[world]\nmax_steps = 700\n",
        std::path::Path::new("x.toml"),
    )
    .unwrap();
    assert_eq!(partial.world.joint_delta_scale, [1.5, 1.0, 1.0, 1.0]);
    let mut recorded = toml::Table::from(
        ::cgrail::Config::default()
            .to_toml()
            .parse::<toml::Table>()
            .unwrap(),
    );
    recorded["world"]
        .as_table_mut()
        .unwrap()
        .remove("joint_delta_scale");
    let old = ::cgrail::Config::from_recorded_toml(
        &toml::to_string(&recorded).unwrap(),
        std::path::Path::new("x.toml"),
    )
    .unwrap();
    assert_eq!(old.world.joint_delta_scale, [1.0; 4]);
    let scaled = ::cgrail::Config {
        world: cfg.clone(),
        ..Default::default()
    };
    let back: ::cgrail::Config = toml::from_str(&scaled.to_toml()).unwrap();
    assert_eq!(back.world.joint_delta_scale, cfg.joint_delta_scale);
    cfg.joint_delta_scale[2] = 0.0;
    let e = World::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("world.joint_delta_scale[2]"), "{e}");
}

#[test]
fn per_sphere_obstacle_fields_place_each_spheres_plates() {
    let mut cfg = WorldConfig::default();
    let side = cfg.sphere_obstacle_offsets[0];
    let side_half = cfg.sphere_obstacle_half_extents[0];
    cfg.set_shared_plates(side, side_half);
    // The shared layout is the per-sphere fields with it three times, and
    // the dump says it that way (there is no other).
    let text = ::cgrail::Config {
        world: cfg.clone(),
        ..Default::default()
    }
    .to_toml();
    assert!(text.contains("sphere_obstacle_offsets"), "{text}");
    assert!(!text.contains("\nobstacle_offsets"), "{text}");
    let shared = Scene::new(&cfg);
    let mut offsets = [side; 3];
    let mut halves = [side_half; 3];
    // One sphere's plate moved and resized: only that obstacle changes.
    offsets[1][1] = [-0.03, 0.0, -0.05];
    halves[1][1] = [0.02, 0.02, 0.004];
    cfg.sphere_obstacle_offsets = offsets;
    cfg.sphere_obstacle_half_extents = halves;
    let scene = Scene::new(&cfg);
    for i in 0..N_OBSTACLES {
        if i == obstacle_index(1, 1) {
            let want = scene.spheres[1] + Vector3::new(-0.03, 0.0, -0.05);
            assert_eq!(scene.obstacles[i].centre, want);
            assert_eq!(scene.obstacles[i].half, Vector3::new(0.02, 0.02, 0.004));
        } else {
            assert_eq!(scene.obstacles[i], shared.obstacles[i], "obstacle {i}");
        }
    }
    World::new(&cfg).unwrap();
    // It round-trips through a config file.
    let c = ::cgrail::Config {
        world: cfg.clone(),
        ..Default::default()
    };
    let back: ::cgrail::Config = toml::from_str(&c.to_toml()).unwrap();
    assert_eq!(back.world, cfg);
    // A plate inside its sphere is refused, naming the per-sphere field.
    offsets[2][0] = [0.0, 0.0, 0.0];
    cfg.sphere_obstacle_offsets = offsets;
    let e = World::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("world.sphere_obstacle_offsets[2][0]"), "{e}");
    offsets[2][0] = [0.0, 0.0, 9.0];
    cfg.sphere_obstacle_offsets = offsets;
    let e = World::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("world.sphere_obstacle_offsets[2][0][2]"), "{e}");
}

#[test]
fn reset_restores_the_start_posture_and_unlights_spheres() {
    let mut w = world();
    let plan = plan_reach(&w, Arm::Left, 1, 0, &PlanOptions::default()).unwrap();
    assert!(matches!(
        replay(&mut w, Arm::Left, 0, &plan.deltas),
        Some((Touch::Sphere(1), _))
    ));
    assert_eq!(w.lit(), [false, true, false]);
    w.reset(0b1_0000_0001);
    assert_eq!(w.lit(), [false; 3]);
    assert_eq!(w.context(), 0b1_0000_0001);
    for arm in Arm::ALL {
        assert_eq!(w.joints(arm), w.start_posture());
    }
    // Only the low 9 bits are a context.
    w.reset(0xffff);
    assert_eq!(w.context(), 0x1ff);
}

#[test]
fn a_step_moves_the_sensor_less_than_an_obstacle_is_thick() {
    // No tunnelling: a full-speed step moves the sensor less than the
    // thinnest obstacle plus the sensor's diameter, so no touch is skipped.
    let cfg = WorldConfig::default();
    let thinnest = cfg
        .sphere_obstacle_half_extents
        .iter()
        .flatten()
        .flat_map(|h| h.iter())
        .fold(f64::MAX, |a, &b| a.min(2.0 * b));
    let bound = thinnest + 2.0 * cfg.sensor_radius;
    let w = world();
    let md = w.max_delta();
    let lim = w.joint_limits();
    let mut s = Stream::new(8, StreamId::World);
    let mut largest = 0.0f64;
    for arm in Arm::ALL {
        let m = w.arm_model(arm);
        for _ in 0..20_000 {
            let q: [f64; 4] =
                std::array::from_fn(|j| lim[j].0 + s.uniform() * (lim[j].1 - lim[j].0));
            let d: [f64; 4] =
                std::array::from_fn(|j| if s.uniform() < 0.5 { -md[j] } else { md[j] });
            let q2 = World::advance(&q, &d, &md, &lim);
            largest = largest.max((m.pose(&q2).scoop - m.pose(&q).scoop).norm());
        }
    }
    assert!(largest < 0.012, "a step moved the sensor {largest:.4} m");
    assert!(largest < bound, "{largest} >= {bound}");
}

// ---------------------------------------------------------------------------
// Contexts and touch

#[test]
fn context_encoding_places_each_obstacle_by_its_target() {
    assert_eq!(N_CONTEXTS, 512);
    let w = world();
    let scene = w.scene();
    for t in 0..3 {
        for k in 0..3 {
            let i = obstacle_index(t, k);
            assert_eq!(i, 3 * t + k);
            let o = scene.obstacles[i].centre;
            let c = scene.spheres[t];
            // The obstacle is near its own sphere (within 9 cm; the side
            // spheres' inner plates stand 3 cm to their side, behind and
            // above, 7.7 cm from the sphere's centre).
            assert!((o - c).norm() < 0.09, "obstacle {i} is not by sphere {t}");
            match k {
                0 => assert!(o.y > c.y + 0.025, "obstacle {i} is not left of its sphere"),
                2 => assert!(o.y < c.y - 0.025, "obstacle {i} is not right of its sphere"),
                _ => {
                    // Middle: under the sphere, between it and the start scoops.
                    let start = w.scoop_centre(Arm::Left);
                    assert!(
                        (o.y - c.y).abs() < 0.01 && o.z < c.z - 0.03 && o.z > start.z,
                        "obstacle {i} is not in the middle"
                    );
                }
            }
        }
    }
    for ctx in 0..N_CONTEXTS as u16 {
        let present: Vec<usize> = (0..N_OBSTACLES)
            .filter(|&i| obstacle_present(ctx, i))
            .collect();
        let rebuilt: u16 = present.iter().map(|&i| 1 << i).sum();
        assert_eq!(rebuilt, ctx);
    }
    assert!(obstacle_present(0b101000011, obstacle_index(0, 0)));
    assert!(obstacle_present(0b101000011, obstacle_index(0, 1)));
    assert!(!obstacle_present(0b101000011, obstacle_index(0, 2)));
    assert!(obstacle_present(0b101000011, obstacle_index(2, 0)));
    assert!(obstacle_present(0b101000011, obstacle_index(2, 2)));
}

#[test]
fn parse_context_accepts_binary_hex_decimal_and_rejects_the_rest() {
    assert_eq!(parse_context("0b101000011").unwrap(), 0b101000011);
    assert_eq!(parse_context("0x143").unwrap(), 0x143);
    assert_eq!(parse_context("323").unwrap(), 323);
    assert_eq!(parse_context("0b1_0100_0011").unwrap(), 0b101000011);
    let e = parse_context("512").unwrap_err().to_string();
    assert!(e.contains("out of range") && e.contains("0..=511"), "{e}");
    let e = parse_context("0b1000000000").unwrap_err().to_string();
    assert!(e.contains("out of range"), "{e}");
    let e = parse_context("many").unwrap_err().to_string();
    assert!(
        e.contains("not a number") && e.contains("0b101000011"),
        "{e}"
    );
    assert!(parse_context("-1").is_err());
}

#[test]
fn draw_context_uses_the_contexts_stream_and_covers_all_contexts() {
    let mut a = Stream::new(42, StreamId::Contexts);
    let mut b = Stream::new(42, StreamId::Contexts);
    let mut raw = Stream::new(42, StreamId::Contexts);
    let mut seen = vec![0u32; N_CONTEXTS];
    for _ in 0..20_000 {
        let c = draw_context(&mut a);
        assert_eq!(c, draw_context(&mut b));
        assert_eq!(c as u64, raw.next_u64() & 0x1ff);
        seen[c as usize] += 1;
    }
    assert!(
        seen.iter().all(|&n| n > 10),
        "some context never drawn: min {}",
        seen.iter().min().unwrap()
    );
    let mut other = Stream::new(43, StreamId::Contexts);
    let xs: Vec<u16> = (0..20).map(|_| draw_context(&mut other)).collect();
    let mut again = Stream::new(42, StreamId::Contexts);
    let ys: Vec<u16> = (0..20).map(|_| draw_context(&mut again)).collect();
    assert_ne!(xs, ys);
}

#[test]
fn the_by_count_draw_makes_every_obstacle_count_equally_likely() {
    let n = 200_000u32;
    let mut a = Stream::new(7, StreamId::Contexts);
    let mut b = Stream::new(7, StreamId::Contexts);
    let mut by_count = [0u32; N_OBSTACLES + 1];
    let mut seen = vec![0u32; N_CONTEXTS];
    for _ in 0..n {
        let c = draw_context_as(ContextDraw::ByCount, &mut a);
        assert_eq!(c, draw_context_as(ContextDraw::ByCount, &mut b));
        assert!((c as usize) < N_CONTEXTS);
        by_count[c.count_ones() as usize] += 1;
        seen[c as usize] += 1;
    }
    // Each count 0..=9 in 1 trial of 10: 20,000 expected, sd ~134.
    for (k, &m) in by_count.iter().enumerate() {
        assert!(
            (m as f64 - 20_000.0).abs() < 800.0,
            "{k} obstacles: {m} of {n}"
        );
    }
    // Within a count, every set equally likely; the empirical frequency
    // agrees with the weight the probe uses, and every context occurs.
    let total = ContextDraw::ByCount.total_weight() as f64;
    for (c, &m) in seen.iter().enumerate() {
        let p = ContextDraw::ByCount.weight(c as u16) as f64 / total;
        let expect = p * n as f64;
        assert!(m > 0, "context {c} never drawn");
        assert!(
            (m as f64 - expect).abs() < 5.0 * expect.sqrt() + 5.0,
            "context {c}: {m} draws, {expect:.0} expected"
        );
    }
    assert!(
        seen[0] as f64 / n as f64 > 0.09,
        "the obstacle-free context in 1 of 10"
    );
    for draw in [ContextDraw::Independent, ContextDraw::ByCount] {
        let sum: u64 = (0..N_CONTEXTS as u16).map(|c| draw.weight(c)).sum();
        assert_eq!(sum, draw.total_weight(), "{draw:?}");
    }
    // The independent draw is one raw u64 per trial, as it always was.
    let mut d = Stream::new(42, StreamId::Contexts);
    let mut raw = Stream::new(42, StreamId::Contexts);
    for _ in 0..100 {
        assert_eq!(
            draw_context_as(ContextDraw::Independent, &mut d) as u64,
            raw.next_u64() & 0x1ff
        );
    }
    assert_eq!(WorldConfig::default().context_draw, ContextDraw::ByCount);
}

#[test]
fn each_sphere_is_touched_on_its_surface_and_not_beyond() {
    let w = world();
    let scene = w.scene();
    let r = scene.sphere_radius + scene.sensor_radius();
    let dirs = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        Vector3::new(-1.0, 0.5, 0.7).normalize(),
    ];
    for (i, c) in scene.spheres.iter().enumerate() {
        for d in dirs {
            for ctx in [0u16, 0x1ff] {
                let on = c + d * (r - 1e-4);
                let off = c + d * (r + 1e-4);
                assert!(scene.touches_sphere(&on, i));
                assert!(!scene.touches_sphere(&off, i));
                let t = scene.touch(&on, ctx);
                // With every obstacle present, a side point may be inside a plate's reach.
                if ctx == 0 {
                    assert_eq!(t, Some(Touch::Sphere(i as u8)), "sphere {i} dir {d:?}");
                }
                assert_ne!(scene.touch(&off, 0), Some(Touch::Sphere(i as u8)));
            }
        }
        // Spheres are always present.
        assert_eq!(scene.touch(c, 0x1ff), Some(Touch::Sphere(i as u8)));
    }
}

#[test]
fn each_obstacle_is_touched_when_present_and_not_when_absent() {
    for w in [world(), legacy()] {
        obstacles_are_touched_when_present(&w);
    }
}

fn obstacles_are_touched_when_present(w: &World) {
    let scene = w.scene();
    let rs = scene.sensor_radius();
    for i in 0..N_OBSTACLES {
        let o = scene.obstacles[i];
        // The centre of each face, and the sensor just inside and just
        // outside its reach of that face.
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut n = Vector3::zeros();
                n[axis] = sign;
                let face = o.centre + n.component_mul(&o.half);
                let near = face + n * (rs - 1e-4);
                let far = face + n * (rs + 1e-4);
                assert!(scene.touches_obstacle(&near, i), "obstacle {i} face {n:?}");
                assert!(
                    !scene.touches_obstacle(&far, i),
                    "obstacle {i} face {n:?} from afar"
                );
                let only = 1u16 << i;
                assert_eq!(scene.touch(&near, only), Some(Touch::Obstacle(i as u8)));
                let without = 0x1ff & !only;
                assert_ne!(scene.touch(&near, without), Some(Touch::Obstacle(i as u8)));
                if scene.touch(&near, 0x1ff) != Some(Touch::Obstacle(i as u8)) {
                    // Only a lower-numbered obstacle may win a shared point.
                    assert!(
                        matches!(scene.touch(&near, 0x1ff), Some(Touch::Obstacle(j)) if (j as usize) < i)
                    );
                }
                // No obstacle present: no obstacle touched (a plate near a
                // sphere may leave the sphere within reach of the point).
                assert!(
                    !matches!(scene.touch(&near, 0), Some(Touch::Obstacle(_))),
                    "no obstacle: none touched at {near:?}"
                );
            }
        }
        // Inside the box counts too.
        assert_eq!(
            scene.touch(&o.centre, 1 << i),
            Some(Touch::Obstacle(i as u8))
        );
        assert_eq!(scene.touch(&o.centre, 0), None);
    }
}

#[test]
fn step_reports_the_touch_of_a_placed_sensor_through_the_arm() {
    // Drive the real arm onto each sphere (in the default world and the
    // legacy one), and onto an obstacle (in the legacy world, whose middle
    // plates lie across the direct reaches).
    for (mut w, blocking) in [(world(), false), (legacy(), true)] {
        for (t, arms) in REACHING_ARMS.iter().enumerate() {
            for &arm in arms.iter() {
                let plan = plan_reach(&w, arm, t, 0, &PlanOptions::default()).unwrap();
                let (touch, steps) = replay(&mut w, arm, 0, &plan.deltas).unwrap();
                assert_eq!(touch, Touch::Sphere(t as u8));
                assert_eq!(steps, plan.deltas.len());
                if !blocking {
                    continue;
                }
                let direct = direct_reach(&w, arm, t, 4.0).unwrap();
                let middle = obstacle_index(t, 1);
                if t == 1 || arm == REACHING_ARMS[t][0] {
                    let hit = replay(&mut w, arm, 1 << middle, &direct);
                    assert_eq!(
                        hit.map(|h| h.0),
                        Some(Touch::Obstacle(middle as u8)),
                        "target {t} {arm:?}"
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Camera and change detection

fn count(frame: &Frame, class: PixelClass) -> usize {
    (0..PIXELS).filter(|&i| frame.at(i) == class).count()
}

#[test]
fn the_camera_sees_every_object() {
    let mut w = world();
    let mut f = Frame::new();
    w.reset(0x1ff);
    w.render(&mut f);
    for i in 0..3u8 {
        let n = count(&f, PixelClass::Sphere(i));
        assert!(n >= 30, "sphere {i}: {n} pixels");
    }
    for i in 0..N_OBSTACLES as u8 {
        assert!(
            count(&f, PixelClass::Obstacle(i)) >= 3,
            "obstacle {i} hidden"
        );
    }
    assert!(count(&f, PixelClass::Arm) >= 100);
    w.reset(0);
    w.render(&mut f);
    for i in 0..N_OBSTACLES as u8 {
        assert_eq!(
            count(&f, PixelClass::Obstacle(i)),
            0,
            "absent obstacle {i} drawn"
        );
    }
    // The left sphere appears on the left of the image.
    let mean_x = |f: &Frame, c: PixelClass| {
        let xs: Vec<usize> = (0..PIXELS)
            .filter(|&i| f.at(i) == c)
            .map(|i| i % WIDTH)
            .collect();
        xs.iter().sum::<usize>() as f64 / xs.len() as f64
    };
    assert!(mean_x(&f, PixelClass::Sphere(0)) < mean_x(&f, PixelClass::Sphere(1)));
    assert!(mean_x(&f, PixelClass::Sphere(1)) < mean_x(&f, PixelClass::Sphere(2)));
}

#[test]
fn touching_a_sphere_gives_a_change_map_of_that_sphere_only() {
    let mut w = world();
    for ctx in [0u16, 0x1ff, 0b101000011] {
        for (t, arms) in REACHING_ARMS.iter().enumerate() {
            for &arm in arms.iter() {
                let plan = plan_reach(&w, arm, t, ctx, &PlanOptions::default()).unwrap();
                w.reset(ctx);
                let mut before = Frame::new();
                let mut after = Frame::new();
                for (s, d) in plan.deltas.iter().enumerate() {
                    w.render(&mut before);
                    let r = w.step(arm, *d);
                    w.render(&mut after);
                    if s + 1 < plan.deltas.len() {
                        assert_eq!(
                            r,
                            StepResult {
                                touch: None,
                                change: None
                            }
                        );
                        continue;
                    }
                    assert_eq!(r.touch, Some(Touch::Sphere(t as u8)));
                    let map = r.change.expect("a lit sphere is a change");
                    assert!(map.count() >= 10, "only {} pixels changed", map.count());
                    // Every changed pixel went from sphere t unlit to lit, and is
                    // arm-coloured in neither frame.
                    for i in map.active() {
                        assert_eq!(before.at(i), PixelClass::Sphere(t as u8));
                        assert_eq!(after.at(i), PixelClass::LitSphere(t as u8));
                    }
                    // Every pixel of sphere t that is visible in both frames changed.
                    let visible: Vec<usize> = (0..PIXELS)
                        .filter(|&i| {
                            after.at(i) == PixelClass::LitSphere(t as u8)
                                && before.at(i) != PixelClass::Arm
                        })
                        .collect();
                    assert_eq!(visible.len() as u32, map.count());
                    // Overlaps sphere t's region only.
                    let mut empty = world();
                    empty.reset(0);
                    let mut clean = Frame::new();
                    empty.render(&mut clean);
                    for s2 in 0..3u8 {
                        let region = ChangeMap::from_pixels(
                            (0..PIXELS).filter(|&i| clean.at(i) == PixelClass::Sphere(s2)),
                        )
                        .unwrap();
                        assert_eq!(
                            map.overlaps(&region),
                            s2 as usize == t,
                            "sphere {s2} vs target {t}"
                        );
                    }
                    // Normalised: the map's norm is 1.
                    assert!((map.dot(&map) - 1.0).abs() < 1e-12);
                    assert!((map.value() * map.value() * map.count() as f64 - 1.0).abs() < 1e-12);
                }
            }
        }
    }
}

#[test]
fn change_map_excludes_arm_pixels_and_normalises() {
    // A hand-made pair of frames is not possible through the API, so use the
    // world: the arm moving over a static scene is never a change.
    let mut w = world();
    w.reset(0x1ff);
    let mut a = Frame::new();
    let mut b = Frame::new();
    w.render(&mut a);
    for _ in 0..30 {
        w.step(Arm::Left, [0.0, 0.0, -1.0, 1.0]);
    }
    w.render(&mut b);
    assert_ne!(a, b, "the arm moved on screen");
    assert_eq!(ChangeMap::between(&a, &b), None);
    assert_eq!(ChangeMap::between(&a, &a), None);
    // Maps built by hand: dot and overlap.
    let m1 = ChangeMap::from_pixels([1, 2, 3, 4]).unwrap();
    let m2 = ChangeMap::from_pixels([3, 4, 5, 6, 7, 8, 9, 10, 11]).unwrap();
    let m3 = ChangeMap::from_pixels([4000]).unwrap();
    assert_eq!(m1.count(), 4);
    assert_eq!(m1.value(), 0.5);
    assert!((m1.dot(&m2) - 2.0 / (4.0f64 * 9.0).sqrt()).abs() < 1e-15);
    assert!(m1.overlaps(&m2) && !m1.overlaps(&m3));
    assert_eq!(m1.dot(&m3), 0.0);
    assert!(ChangeMap::from_pixels([]).is_none());
    assert!(m3.is_active_xy(4000 % WIDTH, 4000 / WIDTH));
}

#[test]
fn lazy_rendering_equals_rendering_every_step() {
    // The world renders only when a sphere lights up, and then only that
    // sphere's rectangle. Rendering full frames around every step must give
    // exactly the same change maps.
    let mut w = world();
    let mut s = Stream::new(7, StreamId::Noise);
    let mut before = Frame::new();
    let mut after = Frame::new();
    let mut lit_events = 0;
    let mut steps = 0;
    for trial in 0..60u16 {
        let ctx = draw_context(&mut s);
        let arm = Arm::ALL[(trial % 2) as usize];
        let target = (trial % 3) as usize;
        // Half the trials follow a planned reach, half wander.
        let plan = if trial % 2 == 0 {
            plan_reach(&w, arm, target, ctx, &PlanOptions::default()).map(|p| p.deltas)
        } else {
            None
        };
        w.reset(ctx);
        let md = w.max_delta();
        for step in 0..400 {
            let d: [f64; 4] = match &plan {
                Some(p) if step < p.len() => p[step],
                _ => std::array::from_fn(|j| (s.uniform() * 2.0 - 1.0) * md[j] * 1.5),
            };
            w.render(&mut before);
            let r = w.step(arm, d);
            w.render(&mut after);
            steps += 1;
            assert_eq!(
                r.change,
                ChangeMap::between(&before, &after),
                "trial {trial} step {step}"
            );
            if r.change.is_some() {
                lit_events += 1;
            }
            if r.touch.is_some() {
                break;
            }
        }
    }
    assert!(
        lit_events >= 30,
        "only {lit_events} spheres lit in {steps} steps"
    );
}

// ---------------------------------------------------------------------------
// Determinism

#[test]
fn same_seed_gives_bit_identical_worlds_and_draws() {
    let run = |seed: u64| {
        let mut w = world();
        let mut ctx = Stream::new(seed, StreamId::Contexts);
        let mut noise = Stream::new(seed, StreamId::Noise);
        let mut log: Vec<u64> = Vec::new();
        for trial in 0..40 {
            let c = draw_context(&mut ctx);
            w.reset(c);
            log.push(c as u64);
            let arm = Arm::ALL[trial % 2];
            for _ in 0..200 {
                let d: [f64; 4] = std::array::from_fn(|_| noise.normal() * 0.01);
                let r = w.step(arm, d);
                log.extend(w.joints(arm).map(f64::to_bits));
                let p = w.scoop_centre(arm);
                log.extend([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]);
                if let Some(t) = r.touch {
                    log.push(match t {
                        Touch::Sphere(i) => 100 + i as u64,
                        Touch::Obstacle(i) => 200 + i as u64,
                    });
                    if let Some(m) = r.change {
                        log.push(m.count() as u64);
                        log.extend(m.active().map(|i| i as u64));
                    }
                    break;
                }
            }
        }
        let mut f = Frame::new();
        w.render(&mut f);
        (log, f)
    };
    let (a, fa) = run(2024);
    let (b, fb) = run(2024);
    assert_eq!(a, b);
    assert_eq!(fa, fb);
    let (c, _) = run(2025);
    assert_ne!(a, c);
    // A clone behaves exactly like the original.
    let mut w1 = world();
    w1.reset(0b110011001);
    let mut w2 = w1.clone();
    for k in 0..300 {
        let d = [
            0.003 * (k % 7) as f64,
            -0.002,
            0.004,
            0.001 * (k % 3) as f64,
        ];
        assert_eq!(w1.step(Arm::Right, d), w2.step(Arm::Right, d));
        assert_eq!(
            w1.joints(Arm::Right).map(f64::to_bits),
            w2.joints(Arm::Right).map(f64::to_bits)
        );
    }
}

// ---------------------------------------------------------------------------
// Solvability and context dependence

#[test]
fn every_context_is_solvable_for_every_target_with_either_arm() {
    // For each target, each arm and each of the 8 configurations of the
    // target's own three obstacles, plan a reach with the other six
    // obstacles all present; a reach that avoids them all also avoids any
    // subset, and is replayed through `World::step` in each of the 64
    // contexts that share the local configuration: 512 contexts per target
    // and arm, all reaching the target before touching anything else.
    let mut w = world();
    let opts = PlanOptions::default();
    for t in 0..3 {
        for arm in Arm::ALL {
            for local in 0..8u16 {
                let others = 0x1ff & !(0b111 << (3 * t));
                let hardest = others | (local << (3 * t));
                let plan = plan_reach(&w, arm, t, hardest, &opts).unwrap_or_else(|| {
                    panic!("no reach of target {t} with {arm:?} in context {hardest:#011b}")
                });
                for ctx in 0..N_CONTEXTS as u16 {
                    if (ctx >> (3 * t)) & 0b111 != local {
                        continue;
                    }
                    let (touch, steps) =
                        replay(&mut w, arm, ctx, &plan.deltas).expect("the reach touches");
                    assert_eq!(
                        touch,
                        Touch::Sphere(t as u8),
                        "target {t} {arm:?} context {ctx:#011b}"
                    );
                    assert_eq!(steps, plan.deltas.len());
                }
            }
        }
    }
}

#[test]
fn in_the_legacy_world_the_obstacle_free_reach_fails_in_some_contexts() {
    // The direct-reach and blocking machinery, on the world whose plates
    // were placed across the direct reaches. (In the default world one
    // reach serves every context: P3 fails there, docs/world.md.)
    let mut w = legacy();
    for t in 0..3 {
        for arm in Arm::ALL {
            let start = w.scoop_centre(arm);
            let dist = (w.scene().spheres[t] - start).norm();
            assert!(
                (0.15..=0.23).contains(&dist),
                "target {t} is {dist:.3} m from the {arm:?} scoop"
            );
            // The straight joint-space reach at full speed.
            let direct = direct_reach(&w, arm, t, 4.0).unwrap();
            assert!(
                (15..=60).contains(&direct.len()),
                "direct reach of {t} with {arm:?}: {} steps",
                direct.len()
            );
            assert_eq!(
                replay(&mut w, arm, 0, &direct).map(|r| r.0),
                Some(Touch::Sphere(t as u8))
            );
            let blocked: Vec<u16> = (0..N_CONTEXTS as u16)
                .filter(|&c| {
                    replay(&mut w, arm, c, &direct).map(|r| r.0) != Some(Touch::Sphere(t as u8))
                })
                .collect();
            assert!(!blocked.is_empty() && blocked.len() < N_CONTEXTS);
            // Blocked exactly where an obstacle that blocks it alone is present.
            let blockers: u16 = (0..N_OBSTACLES)
                .filter(|&i| {
                    replay(&mut w, arm, 1 << i, &direct).map(|r| r.0)
                        != Some(Touch::Sphere(t as u8))
                })
                .map(|i| 1u16 << i)
                .sum();
            for c in 0..N_CONTEXTS as u16 {
                assert_eq!(blocked.contains(&c), c & blockers != 0, "context {c:#011b}");
            }
            // One of the target's own obstacles alone blocks it.
            let own = (0..3).map(|k| obstacle_index(t, k)).filter(|&i| {
                replay(&mut w, arm, 1 << i, &direct).map(|r| r.0) == Some(Touch::Obstacle(i as u8))
            });
            assert!(
                own.count() >= 1,
                "target {t} {arm:?}: no own obstacle blocks the direct reach"
            );
        }
    }
}

/// Random exploration as an untrained expert of the agent explores: command
/// `o = clamp(0.5 + n, 0, 1)` per joint with `n` an EMA (0.08) of N(0, 2)
/// noise, delta `(2 o - 1) max_delta`. Returns (trials touching a sphere,
/// trials touching an obstacle) out of `n` for `arm`.
fn explore(w: &mut World, arm: Arm, n: usize, contexts: bool, seed: u64) -> (usize, usize) {
    let mut rng = Stream::new(seed, StreamId::Noise);
    let mut ctx_rng = Stream::new(seed, StreamId::Contexts);
    let md = w.max_delta();
    let (mut spheres, mut obstacles) = (0, 0);
    for _ in 0..n {
        w.reset(if contexts {
            draw_context(&mut ctx_rng)
        } else {
            0
        });
        let mut noise = [0.0f64; 4];
        for _ in 0..800 {
            for x in noise.iter_mut() {
                *x += 0.08 * (2.0 * rng.normal() - *x);
            }
            let d: [f64; 4] =
                std::array::from_fn(|j| (2.0 * (0.5 + noise[j]).clamp(0.0, 1.0) - 1.0) * md[j]);
            match w.step(arm, d).touch {
                Some(Touch::Sphere(_)) => {
                    spheres += 1;
                    break;
                }
                Some(Touch::Obstacle(_)) => {
                    obstacles += 1;
                    break;
                }
                None => {}
            }
        }
    }
    (spheres, obstacles)
}

#[test]
fn random_exploration_finds_the_spheres_despite_the_obstacles() {
    // The geometry's no-retreat claim (P1, `WorldConfig` "Why this
    // geometry"): in random contexts an exploring arm touches a sphere about
    // twice as often as it is stopped by a plate (at least 1.6 times in
    // these 1,000 trials), in about a quarter of its trials. The legacy world is the counter-example: there plates
    // stopped exploration more often than spheres rewarded it.
    let mut w = world();
    for arm in Arm::ALL {
        let (s0, o0) = explore(&mut w, arm, 1000, false, 11);
        assert_eq!(o0, 0);
        assert!(
            s0 >= 220,
            "{arm:?}, empty context: {s0}/1000 trials found a sphere"
        );
        let (s, o) = explore(&mut w, arm, 1000, true, 12);
        assert!(
            s >= 200 && 10 * s >= 16 * o,
            "{arm:?}, random contexts: {s}/1000 trials found a sphere, {o} hit a plate"
        );
    }
    let mut w = legacy();
    for arm in Arm::ALL {
        let (s, o) = explore(&mut w, arm, 1000, true, 12);
        assert!(o > s, "legacy, {arm:?}: {s} spheres, {o} plates");
    }
}

// ---------------------------------------------------------------------------
// Config

#[test]
fn bad_world_config_names_the_field() {
    let bad = |f: &dyn Fn(&mut WorldConfig), field: &str| {
        let mut c = WorldConfig::default();
        f(&mut c);
        let e = World::new(&c).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    };
    bad(&|c| c.max_delta_deg = 0.0, "world.max_delta_deg");
    bad(&|c| c.max_delta_deg = f64::NAN, "world.max_delta_deg");
    bad(&|c| c.max_steps = 0, "world.max_steps");
    bad(
        &|c| c.start_posture_deg[3] = 150.0,
        "world.start_posture_deg[3]",
    );
    bad(&|c| c.joint_max_deg[1] = -10.0, "world.joint_max_deg[1]");
    bad(&|c| c.sphere_radius = -0.01, "world.sphere_radius");
    bad(
        &|c| c.sphere_obstacle_offsets[0][1] = [0.0, 0.0, 0.0],
        "world.sphere_obstacle_offsets[0][1]",
    );
    bad(
        &|c| c.camera_target = [0.0, 0.0, 0.0],
        "world.camera_target",
    );
    bad(
        &|c| c.sphere_centres[0] = [0.19, 0.05, -0.09],
        "world.start_posture_deg",
    );
    let text = ::cgrail::Config::default().to_toml();
    let back = cgrail::Config::from_toml_str(&text, std::path::Path::new("x.toml")).unwrap();
    assert_eq!(back.world, WorldConfig::default());
}

#[test]
fn a_config_with_the_shared_plate_layout_uses_it_for_every_sphere() {
    let path = std::path::Path::new("x.toml");
    let parse = |text: &str| cgrail::Config::from_toml_str(text, path).unwrap().world;
    // The default world places the centre's plates on their own.
    let d = WorldConfig::default();
    assert_ne!(d.obstacle_geometry(1, 0), d.obstacle_geometry(0, 0));
    // Only the shared offsets given: they hold for every sphere, with the
    // default per-sphere sizes.
    let w = parse(
        "[world]\nobstacle_offsets = [[0.0, 0.06, 0.0], [0.0, 0.0, -0.05], [0.0, -0.06, 0.0]]\n",
    );
    assert_eq!(
        w.sphere_obstacle_offsets,
        [[[0.0, 0.06, 0.0], [0.0, 0.0, -0.05], [0.0, -0.06, 0.0]]; 3]
    );
    assert_eq!(
        w.sphere_obstacle_half_extents,
        d.sphere_obstacle_half_extents
    );
    for t in 0..3 {
        assert_eq!(w.obstacle_geometry(t, 0).0, [0.0, 0.06, 0.0]);
    }
    // Only the shared sizes given.
    let w = parse(
        "[world]\nobstacle_half_extents = [[0.01, 0.004, 0.01], [0.01, 0.01, 0.004], [0.01, 0.004, 0.01]]\n",
    );
    assert_eq!(w.sphere_obstacle_offsets, d.sphere_obstacle_offsets);
    assert_eq!(w.obstacle_geometry(1, 0).1, [0.01, 0.004, 0.01]);
    // Nothing about plates given: the default per-sphere layout.
    assert_eq!(
        parse("[world]\nmax_steps = 700\n").sphere_obstacle_offsets,
        d.sphere_obstacle_offsets
    );
    // Both given: refused, naming both (tests/config.rs); a recording
    // made before that rule reads with the per-sphere field, as it ran.
    let both = "[world]\nobstacle_offsets = [[0.0, 0.06, 0.0], [0.0, 0.0, -0.05], [0.0, -0.06, 0.0]]\n\
        sphere_obstacle_offsets = [[[0.0, 0.06, 0.0], [0.0, 0.0, -0.05], [0.0, -0.06, 0.0]], \
        [[0.0, 0.07, 0.0], [0.0, 0.0, -0.05], [0.0, -0.07, 0.0]], \
        [[0.0, 0.06, 0.0], [0.0, 0.0, -0.05], [0.0, -0.06, 0.0]]]\n";
    let e = cgrail::Config::from_toml_str(both, path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("world.obstacle_offsets") && e.contains("world.sphere_obstacle_offsets"),
        "{e}"
    );
    let recorded = cgrail::Config::from_recorded_toml(both, path)
        .unwrap()
        .world;
    assert_eq!(recorded.obstacle_geometry(1, 0).0, [0.0, 0.07, 0.0]);
    // The legacy screen keeps its own plates, the same at every sphere.
    let legacy = legacy_config();
    assert_eq!(
        legacy.sphere_obstacle_offsets[0],
        legacy.sphere_obstacle_offsets[1]
    );
    assert_eq!(legacy.obstacle_geometry(1, 1).0, [-0.02, 0.0, -0.055]);
}

// ---------------------------------------------------------------------------
// The scene command

#[test]
fn scene_command_draws_an_svg_and_rejects_bad_contexts() {
    let dir = TempDir::new("scene");
    let out = dir.path("scene.svg");
    let o = cgrail()
        .args(["scene", "--context", "0b101000011", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("0b101000011 (323)"), "the context is named");
    for (arg, msg) in [
        ("512", "out of range"),
        ("0b1111111111", "out of range"),
        ("lots", "not a number"),
    ] {
        let o = cgrail()
            .args(["scene", "--context", arg, "-o"])
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{arg}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.starts_with("cgrail: ") && err.contains(msg),
            "{arg}: {err}"
        );
    }
    let o = cgrail()
        .args(["scene", "-o"])
        .arg(dir.path("scene.png"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("SVG"));
}
