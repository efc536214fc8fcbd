//! `cgrail eval`: a scripted agent whose one reach a plate blocks fails
//! exactly where the plate is, on that plate; the evaluation changes
//! nothing, does not depend on the thread count, and reads from the CLI.

use cgrail::agent::expert::Expert;
use cgrail::agent::{Agent, AgentConfig, System};
use cgrail::eval::{self, EvalNoise, EvalOptions, EvalPlan};
use cgrail::sim::{Arm, ChangeMap, N_CONTEXTS, Touch, World, WorldConfig};

use crate::util::{TempDir, cgrail, succeed};

/// A constant-output expert: zero weights, biases at the logits of `o`
/// (`+-40` saturates to exactly 0 or 1 as a command).
fn constant(o: [f64; 4]) -> Expert {
    let mut e = Expert::new();
    for (b, &x) in e.actor_bias.iter_mut().zip(&o) {
        *b = if x == 0.5 {
            0.0
        } else if x > 0.5 {
            40.0
        } else {
            -40.0
        };
    }
    e
}

const REACH: [f64; 4] = [0.5, 0.5, 0.0, 1.0];

/// The default world with every plate out of reach except the left
/// sphere's middle plate, put across the left arm's constant reach REACH
/// (where it is ten steps before touching the sphere), and the change map
/// of that touch.
fn blocked_world() -> (WorldConfig, ChangeMap) {
    let mut cfg = WorldConfig {
        sphere_obstacle_offsets: [[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.3, 1.0]]; 3],
        sphere_obstacle_half_extents: [WorldConfig::default().sphere_obstacle_half_extents[0]; 3],
        ..Default::default()
    };
    let mut w = World::new(&cfg).unwrap();
    let d = cgrail::agent::expert::to_delta(&REACH, &w.max_delta());
    let mut path = Vec::new();
    let map = loop {
        let r = w.step(Arm::Left, d);
        path.push(w.scoop_centre(Arm::Left));
        if let Some(t) = r.touch {
            assert_eq!(t, Touch::Sphere(0), "the reach touches the left sphere");
            break r.change.expect("a touched sphere lights up");
        }
        assert!(path.len() < 200, "the reach touches something");
    };
    let p = path[path.len() - 10];
    let c = w.scene().spheres[0];
    for t in 0..3 {
        cfg.sphere_obstacle_offsets[t][1] = [p.x - c.x, p.y - c.y, p.z - c.z];
        cfg.sphere_obstacle_half_extents[t][1] = [0.01, 0.01, 0.003];
    }
    World::new(&cfg).unwrap();
    (cfg, map)
}

fn scripted(cfg: &WorldConfig, map: ChangeMap) -> Agent<ChangeMap> {
    let w = World::new(cfg).unwrap();
    let mut agent = Agent::new(
        System::CGrail,
        &AgentConfig::default(),
        w.joint_limits(),
        w.max_delta(),
    );
    // rcf: the left sphere's middle plate; both goal-contexts use the same
    // reach on the left arm (the selector prefers it), as if the blocked
    // context had not been learned yet.
    let contexts = [0u16, 1 << 1]
        .map(|phi| (phi, [0.9, 0.1], [Some(constant(REACH)), None]))
        .to_vec();
    agent.add_scripted_goal(map, 1 << 1, contexts);
    agent
}

#[test]
fn a_blocked_reach_fails_exactly_where_its_plate_is_and_on_that_plate() {
    let (cfg, map) = blocked_world();
    let agent = scripted(&cfg, map);
    let opts = EvalOptions {
        episodes: 2,
        noise: EvalNoise::None,
    };
    let e = eval::evaluate(&agent, &cfg, 5, 0, &[Some(0)], &opts).unwrap();
    let g = &e.goals[0];
    for x in 0..N_CONTEXTS {
        let want = if x & (1 << 1) != 0 { 0.0 } else { 1.0 };
        assert_eq!(g.by_context[x], want, "context {x:#011b}");
    }
    assert_eq!(g.success_all, 0.5);
    assert_eq!(g.failures.plates[1], 0.5, "{:?}", g.failures);
    assert_eq!(g.failures.own_plates, 0.5);
    assert_eq!(
        g.failures.other_plates + g.failures.other_spheres + g.failures.timeouts,
        0.0
    );
    // Per own-obstacle setting (bit 1 = middle plate): fails with it.
    assert_eq!(g.success_own, vec![1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
    assert_eq!(g.unseen_contexts, 0);
    assert!(g.mean_steps_to_success.unwrap() > 10.0);
    // Without noise a second evaluation is the same.
    assert_eq!(
        eval::evaluate(&agent, &cfg, 5, 0, &[Some(0)], &opts).unwrap(),
        e
    );
    // With the agent's noise (d = 0: sd 2.0) some episodes still end on
    // the plate.
    let noisy = eval::evaluate(
        &agent,
        &cfg,
        5,
        0,
        &[Some(0)],
        &EvalOptions {
            episodes: 4,
            noise: EvalNoise::Agent,
        },
    )
    .unwrap();
    assert!(
        noisy.goals[0].failures.plates[1] > 0.0,
        "{:?}",
        noisy.goals[0].failures
    );
}

#[test]
fn unseen_goal_contexts_are_evaluated_with_blank_experts() {
    let (cfg, map) = blocked_world();
    let w = World::new(&cfg).unwrap();
    let mut agent = Agent::new(
        System::CGrail,
        &AgentConfig::default(),
        w.joint_limits(),
        w.max_delta(),
    );
    // Only the context without the plate exists.
    agent.add_scripted_goal(
        map,
        1 << 1,
        vec![(0, [0.9, 0.1], [Some(constant(REACH)), None])],
    );
    let opts = EvalOptions {
        episodes: 1,
        noise: EvalNoise::None,
    };
    let g = &eval::evaluate(&agent, &cfg, 1, 0, &[Some(0)], &opts)
        .unwrap()
        .goals[0];
    assert_eq!(g.unseen_contexts, 256);
    // A blank expert without noise does not move: it times out.
    assert_eq!(g.failures.timeouts, 0.5);
    assert_eq!(g.success_all, 0.5);
}

#[test]
fn eval_is_the_same_on_one_and_two_threads_and_changes_nothing() {
    let dir = TempDir::new("eval");
    let f = dir.path("run.mcap");
    let world =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens/w0-close.toml");
    succeed(
        cgrail()
            .args([
                "record",
                "--trials",
                "1500",
                "--checkpoint-every",
                "500",
                "--config",
            ])
            .arg(&world)
            .arg("-o")
            .arg(&f),
    );
    let before = std::fs::read(&f).unwrap();
    let run = |threads: &str, episodes: &str, extra: &[&str]| {
        let out = succeed(
            cgrail()
                .arg("eval")
                .arg(&f)
                .args([
                    "--episodes",
                    episodes,
                    "--format",
                    "json",
                    "--threads",
                    threads,
                ])
                .args(extra),
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let one = run("1", "2", &[]);
    assert_eq!(one, run("2", "2", &[]));
    let j: serde_json::Value = serde_json::from_str(&one).unwrap();
    assert_eq!(j["format"], "cgrail-eval/1");
    let evals = j["evaluations"].as_array().unwrap();
    assert_eq!(evals.len(), 1);
    assert_eq!(evals[0]["trials"], 1500);
    let goals = evals[0]["goals"].as_array().unwrap();
    assert!(!goals.is_empty(), "1,500 trials discover a goal: {one}");
    for g in goals {
        assert_eq!(g["by_context"].as_array().unwrap().len(), 512);
        let s = g["success_all"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&s));
    }
    // At every checkpoint (500, 1000) and the end.
    let cps: serde_json::Value = serde_json::from_str(&run("2", "1", &["--checkpoints"])).unwrap();
    let trials: Vec<u64> = cps["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["trials"].as_u64().unwrap())
        .collect();
    assert_eq!(trials, vec![500, 1000, 1500]);
    // The same state restored by library calls: its checkpoint bytes are
    // the same before and after an evaluation.
    let rec = cgrail::record::read(&f).unwrap();
    let (exp, _) = cgrail::replay::experiment_at(&rec, &f, 1000).unwrap();
    let state = exp.checkpoint();
    let plan = EvalPlan {
        path: f.clone(),
        at: Some(1000),
        checkpoints: false,
        options: EvalOptions {
            episodes: 1,
            noise: EvalNoise::Agent,
        },
        partial: false,
    };
    eval::run(&plan).unwrap();
    eval::evaluate(
        exp.agent(),
        &rec.header.spec.config.world,
        rec.header.spec.seed,
        1000,
        &eval::goal_spheres(&rec.records),
        &plan.options,
    )
    .unwrap();
    assert_eq!(exp.checkpoint(), state);
    // The recording is untouched and still replays.
    assert_eq!(std::fs::read(&f).unwrap(), before);
    succeed(cgrail().arg("replay").arg(&f));
    // CSV: a header and one row per goal and context; the heatmap is an SVG.
    let svg = dir.path("heat.svg");
    let csv = succeed(
        cgrail()
            .arg("eval")
            .arg(&f)
            .args(["--episodes", "1", "--format", "csv", "--plot"])
            .arg(&svg),
    );
    let csv = String::from_utf8(csv.stdout).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(eval::CSV_HEADER));
    assert_eq!(lines.count(), 512 * goals.len());
    let heat = std::fs::read_to_string(&svg).unwrap();
    assert!(heat.starts_with("<svg") && heat.contains(r#"class="colour-bar""#));
    summarize_eval_and_bad_input(&dir, &f);
}

/// The recording `f` (in `dir`) of the test above: `summarize --eval`
/// draws the eval curve, with `eval --checkpoints`' numbers; bad input to
/// `eval` exits 2 naming the problem.
fn summarize_eval_and_bad_input(dir: &TempDir, f: &std::path::Path) {
    // summarize --eval: the eval curve at the checkpoints and the end,
    // the same numbers as eval --checkpoints, and drawn in --plot.
    let fig = dir.path("fig.svg");
    let sum = succeed(
        cgrail()
            .args([
                "summarize",
                "--format",
                "json",
                "--eval",
                "--eval-episodes",
                "1",
                "--plot",
            ])
            .arg(&fig)
            .arg(f),
    );
    let sum: serde_json::Value = serde_json::from_slice(&sum.stdout).unwrap();
    let ev = sum["runs"][0]["eval"].as_array().unwrap();
    let at: Vec<u64> = ev.iter().map(|p| p["trials"].as_u64().unwrap()).collect();
    assert_eq!(at, vec![500, 1000, 1500]);
    let full = eval::run(&EvalPlan {
        path: f.to_path_buf(),
        at: None,
        checkpoints: true,
        options: EvalOptions {
            episodes: 1,
            noise: EvalNoise::Agent,
        },
        partial: false,
    })
    .unwrap();
    for (p, q) in ev.iter().zip(full.curve()) {
        for s in 0..3 {
            assert_eq!(p["perf"][s].as_f64().unwrap(), q.perf[s]);
        }
    }
    assert!(
        std::fs::read_to_string(&fig)
            .unwrap()
            .contains("dashed: eval")
    );
    // Without --eval the summary has no eval field (the format is unchanged).
    let plain = succeed(cgrail().args(["summarize", "--format", "json"]).arg(f));
    let plain: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert!(plain["runs"][0].get("eval").is_none());
    // Bad input: exit 2 naming the problem.
    let bad = cgrail()
        .arg("eval")
        .arg(f)
        .args(["--at", "99999"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--at 99999"));
    let bad = cgrail()
        .arg("eval")
        .arg(f)
        .args(["--episodes", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--episodes"));
}
