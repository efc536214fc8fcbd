//! `cgrail probe`: a rollout's trace gives its exact outcome in every
//! context, plates block exactly where they are present, plates out of reach
//! are never touched, and the report does not depend on the thread count.

use cgrail::agent::AgentConfig;
use cgrail::probe::{self, End, ProbeOptions, Trace, rollout};
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{Arm, N_CONTEXTS, Touch, World, WorldConfig};

use crate::util::{SMALL_PROBE, TempDir, cgrail};

fn small() -> ProbeOptions {
    ProbeOptions {
        explore_rollouts: 150,
        grid: 3,
        reach_rollouts: 2,
        reach_sd: 1.0,
        early_rollouts: 8,
        seed: 3,
    }
}

/// Step the same noisy rollout through `World::step` in `context`: the
/// reference the trace must agree with.
fn stepped(
    cfg: &WorldConfig,
    arm: Arm,
    o: [f64; 4],
    sd: f64,
    seed: u64,
    context: u16,
) -> (End, u32) {
    let mut w = World::new(cfg).unwrap();
    w.reset(context);
    let md = w.max_delta();
    let mut rng = Stream::new(seed, StreamId::Probe);
    let mut n = [0.0f64; 4];
    for step in 1..=cfg.max_steps {
        let z = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
        for j in 0..4 {
            n[j] += 0.08 * (sd * z[j] - n[j]);
        }
        let d: [f64; 4] =
            std::array::from_fn(|j| (2.0 * (o[j] + n[j]).clamp(0.0, 1.0) - 1.0) * md[j]);
        match w.step(arm, d).touch {
            Some(Touch::Sphere(s)) => return (End::Sphere(s), step),
            Some(Touch::Obstacle(i)) => return (End::Plate(i), step),
            None => {}
        }
    }
    (End::Timeout, cfg.max_steps)
}

fn trace(cfg: &WorldConfig, arm: Arm, o: [f64; 4], sd: f64, seed: u64) -> Trace {
    let w = World::new(cfg).unwrap();
    let mut rng = Stream::new(seed, StreamId::Probe);
    rollout(&w, cfg.max_steps, arm, o, sd, 0.08, &mut rng)
}

#[test]
fn a_trace_gives_the_outcome_of_world_step_in_every_context() {
    // Noisy rollouts of a few commands in the legacy world, which has
    // plates across many of them: the one trace, read in each of the 512
    // contexts, must equal stepping the world in that context.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens/legacy.toml");
    let cfg = cgrail::Config::from_toml_file(&path).unwrap().world;
    let mut plate_ends = 0;
    for (k, o) in [
        [0.5; 4],
        [0.0, 0.0, 0.17, 0.0],
        [0.5, 0.5, 0.0, 1.0],
        [1.0, 0.5, 0.33, 1.0],
    ]
    .into_iter()
    .enumerate()
    {
        for arm in Arm::ALL {
            let seed = 40 + k as u64;
            let t = trace(&cfg, arm, o, 1.0, seed);
            for ctx in 0..N_CONTEXTS as u16 {
                let want = stepped(&cfg, arm, o, 1.0, seed, ctx);
                assert_eq!(t.in_context(ctx), want, "{arm:?} {o:?} context {ctx:#011b}");
                plate_ends += matches!(want.0, End::Plate(_)) as usize;
            }
        }
    }
    assert!(
        plate_ends > 100,
        "the rollouts must meet plates: {plate_ends}"
    );
}

#[test]
fn a_plate_across_a_reach_blocks_it_exactly_where_it_is_present() {
    // A noiseless reach of the left sphere with the left arm; put every
    // sphere's middle plate across it (centred on where the reach is ten
    // steps before the touch), the side plates out of reach.
    let mut cfg = WorldConfig {
        sphere_obstacle_offsets: [[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.3, 1.0]]; 3],
        sphere_obstacle_half_extents: [WorldConfig::default().sphere_obstacle_half_extents[0]; 3],
        ..Default::default()
    };
    let o = [0.5, 0.5, 0.0, 1.0];
    let free = trace(&cfg, Arm::Left, o, 0.0, 1);
    assert_eq!(free.sphere, Some(0), "the reach touches the left sphere");
    let mut w = World::new(&cfg).unwrap();
    let md = w.max_delta();
    let d = cgrail::agent::expert::to_delta(&o, &md);
    for _ in 0..free.end - 10 {
        w.step(Arm::Left, d);
    }
    let p = w.scoop_centre(Arm::Left);
    let c = w.scene().spheres[0];
    for t in 0..3 {
        cfg.sphere_obstacle_offsets[t][1] = [p.x - c.x, p.y - c.y, p.z - c.z];
        cfg.sphere_obstacle_half_extents[t][1] = [0.01, 0.01, 0.003];
    }
    let t = trace(&cfg, Arm::Left, o, 0.0, 1);
    assert_eq!(t.sphere, Some(0));
    for i in (0..9).filter(|&i| i != 1) {
        assert_eq!(t.first[i], u32::MAX, "plate {i} is not on the reach");
    }
    assert!(t.first[1] < t.end, "the plate is met before the sphere");
    for ctx in 0..N_CONTEXTS as u16 {
        let (end, _) = t.in_context(ctx);
        if ctx & (1 << 1) != 0 {
            assert_eq!(end, End::Plate(1), "context {ctx:#011b}");
        } else {
            assert_eq!(end, End::Sphere(0), "context {ctx:#011b}");
        }
    }
    // The probe sees the same: without noise the blocked command (on the
    // 3-value grid) succeeds in every setting without the plate and is
    // never the best reach of a setting with it.
    let opts = ProbeOptions {
        reach_sd: 0.0,
        ..small()
    };
    let report = probe::probe(&cfg, &AgentConfig::default(), &opts).unwrap();
    let left = &report.spheres[0];
    for c in 0..8 {
        if c & 2 == 0 {
            assert_eq!(left.b[c], 1.0, "setting {c}: {:?}", left.b);
        } else {
            assert_ne!(left.best[c].command, o, "setting {c}");
        }
    }
}

#[test]
fn plates_out_of_reach_are_never_touched() {
    let cfg = WorldConfig {
        sphere_obstacle_offsets: [[[0.0, 0.0, 1.0], [0.0, 0.0, 1.2], [0.0, 0.3, 1.0]]; 3],
        sphere_obstacle_half_extents: [WorldConfig::default().sphere_obstacle_half_extents[0]; 3],
        ..Default::default()
    };
    let report = probe::probe(&cfg, &AgentConfig::default(), &small()).unwrap();
    for e in &report.exploration {
        assert_eq!(e.ends.plates, [0.0; 9], "{} arm", e.arm);
        assert!(
            e.ends.spheres.iter().sum::<f64>() > 0.05,
            "{} arm finds spheres",
            e.arm
        );
    }
    for s in &report.spheres {
        assert_eq!(s.misses.own_plates, [0.0; 3]);
        assert_eq!(s.misses.other_plates, 0.0);
        assert_eq!(
            s.early.misses.other_plates + s.early.misses.own_plates.iter().sum::<f64>(),
            0.0
        );
        // With nothing in the way one reach serves every setting.
        assert!(s.one_reach > 0.6, "{}: B = {}", s.name, s.one_reach);
    }
    let p = &report.properties;
    assert!(p.p1.holds && p.p4.holds && !p.p3.holds, "{:?}", p);
}

#[test]
fn the_report_does_not_depend_on_the_thread_count() {
    let cfg = WorldConfig::default();
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| probe::probe(&cfg, &AgentConfig::default(), &small()).unwrap())
    };
    let a = serde_json::to_string(&run(1)).unwrap();
    let b = serde_json::to_string(&run(2)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn probe_command_judges_p1_to_p4_and_check_sets_the_exit_code() {
    let dir = TempDir::new("probe");
    let legacy =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens/legacy.toml");
    let small = SMALL_PROBE;
    let out = cgrail()
        .args(["probe", "--format", "json", "--check", "--config"])
        .arg(&legacy)
        .args(small)
        .output()
        .unwrap();
    // The first default world fails P1 (exploration touches plates more
    // often than spheres): --check says so with exit code 1.
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["format"], "cgrail-probe/1");
    assert_eq!(j["properties"]["P1"]["holds"], false);
    for p in ["P1", "P2", "P3", "P4"] {
        assert!(j["properties"][p]["holds"].is_boolean(), "{p}");
        assert!(
            !j["properties"][p]["figures"].as_array().unwrap().is_empty(),
            "{p}"
        );
    }
    assert_eq!(j["spheres"].as_array().unwrap().len(), 3);
    assert_eq!(j["spheres"][0]["b"].as_array().unwrap().len(), 8);
    // The text report names every property.
    let text = cgrail()
        .args(["probe", "--config"])
        .arg(&legacy)
        .args(small)
        .output()
        .unwrap();
    assert_eq!(text.status.code(), Some(0));
    let t = String::from_utf8(text.stdout).unwrap();
    for p in [
        "P1 no retreat",
        "P2",
        "P3",
        "P4 parsimony",
        "Random exploration",
        "Reaches",
    ] {
        assert!(t.contains(p), "{p} missing from:\n{t}");
    }
    // Bad input: exit 2 with a message naming the option.
    let bad = cgrail().args(["probe", "--grid", "1"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--grid"));
    let cfg = dir.path("bad.toml");
    std::fs::write(&cfg, "[world]\nsphere_radius = -1.0\n").unwrap();
    let bad = cgrail()
        .args(["probe", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("sphere_radius"));
}
