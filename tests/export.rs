//! `cgrail export`: CSV and JSON lines with the documented columns, and a
//! Foxglove MCAP whose schemas are valid JSON Schema and whose every message
//! validates against its schema.

use std::collections::BTreeMap;

use crate::util::{TempDir, cgrail, succeed};

fn record(t: &TempDir, trials: u32) -> std::path::PathBuf {
    let path = t.path("run.mcap");
    crate::util::record(&path, 0, trials.into(), &["--checkpoint-every", "20"]);
    path
}

#[test]
fn csv_and_jsonl_have_one_row_per_trial_with_the_documented_columns() {
    let t = TempDir::new("export-csv");
    let run = record(&t, 30);
    let csv = t.path("run.csv");
    succeed(
        cgrail()
            .arg("export")
            .arg(&run)
            .args(["--format", "csv", "-o"])
            .arg(&csv),
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), cgrail::export::CSV_COLUMNS.join(","));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 30);
    for (i, row) in rows.iter().enumerate() {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(
            cells.len(),
            cgrail::export::CSV_COLUMNS.len(),
            "row {i}: {row}"
        );
        assert_eq!(cells[0], i.to_string());
        let perf: f64 = cells[22].parse().unwrap();
        assert!((0.0..=1.0).contains(&perf));
    }

    let jsonl = t.path("run.jsonl");
    succeed(
        cgrail()
            .arg("export")
            .arg(&run)
            .args(["--format", "jsonl", "-o"])
            .arg(&jsonl),
    );
    let text = std::fs::read_to_string(&jsonl).unwrap();
    let objs: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(objs.len(), 30);
    for (i, o) in objs.iter().enumerate() {
        assert_eq!(o["trial"], i as u64);
        for key in [
            "context",
            "goal",
            "prior",
            "posterior",
            "delta_c",
            "outcome",
            "steps",
            "state_digest",
            "perf_left",
            "perf_centre",
            "perf_right",
        ] {
            assert!(o.get(key).is_some(), "line {i} lacks {key}");
        }
    }

    // Nothing is overwritten without --force.
    let out = cgrail()
        .arg("export")
        .arg(&run)
        .args(["--format", "csv", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
}

#[test]
fn foxglove_export_validates_against_its_schemas() {
    let t = TempDir::new("export-foxglove");
    let run = record(&t, 45);
    let view = t.path("view.mcap");
    succeed(
        cgrail()
            .arg("export")
            .arg(&run)
            .args(["--trajectories", "3,44", "--trajectories-every", "25", "-o"])
            .arg(&view),
    );

    let recording = cgrail::record::read(&run).unwrap();
    let steps_of = |t: usize| recording.records[t].steps as usize;
    let traced_steps = steps_of(0) + steps_of(3) + steps_of(25) + steps_of(44);

    let bytes = std::fs::read(&view).unwrap();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut validators: BTreeMap<String, jsonschema::Validator> = BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let schema = msg
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(msg.channel.message_encoding, "json");
        let v = validators.entry(schema.name.clone()).or_insert_with(|| {
            let s: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
            assert!(
                jsonschema::meta::is_valid(&s),
                "{} is not a valid JSON Schema",
                schema.name
            );
            // What Foxglove asks of JSON schemas (docs/plots.md): an
            // object at the top level, no external references.
            assert_eq!(s["type"], "object", "{}", schema.name);
            assert!(
                !String::from_utf8_lossy(&schema.data).contains("$ref"),
                "{} has references",
                schema.name
            );
            jsonschema::validator_for(&s).unwrap()
        });
        let m: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        if let Err(e) = v.validate(&m) {
            panic!(
                "{} message on {} does not validate: {e}\n{m}",
                schema.name, msg.channel.topic
            );
        }
        *counts.entry(msg.channel.topic.clone()).or_default() += 1;
    }
    assert_eq!(counts["/trial"], 45);
    assert_eq!(counts["/performance"], 45);
    assert_eq!(counts["/scene"], traced_steps);
    assert_eq!(counts["/scoop"], 2 * traced_steps);
    let names: Vec<String> = validators.keys().cloned().collect();
    assert_eq!(
        names,
        [
            "cgrail.Performance",
            "cgrail.TrialRecord",
            "foxglove.FrameTransform",
            "foxglove.SceneUpdate"
        ]
    );
}

#[test]
fn foxglove_export_names_a_trial_that_is_not_recorded() {
    let t = TempDir::new("export-missing");
    let run = record(&t, 10);
    let out = cgrail()
        .arg("export")
        .arg(&run)
        .args(["--trajectories", "10", "-o"])
        .arg(t.path("v.mcap"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("trial 10 is not in the recording"), "{err}");
    assert!(!t.path("v.mcap").exists());
}

#[test]
fn a_traced_trial_is_the_trial() {
    // Tracing must not change what happens: same records, same digests.
    let spec = cgrail::experiment::RunSpec {
        system: cgrail::agent::System::CGrail,
        seed: 3,
        trials: 20,
        config: cgrail::Config::default(),
    };
    let mut a = cgrail::experiment::Experiment::new(&spec).unwrap();
    let mut b = cgrail::experiment::Experiment::new(&spec).unwrap();
    for _ in 0..20 {
        let mut trace = Vec::new();
        let ra = a.step_trial();
        let rb = b.step_trial_traced(&mut trace);
        assert_eq!(ra, rb);
        assert_eq!(trace.len(), ra.steps as usize);
        assert!(trace.iter().all(|s| s.arm == ra.arm));
    }
}

#[test]
fn foxglove_log_times_play_steps_at_10_ms_and_keep_trials_apart() {
    // As documented in `cgrail export --help` and export::timeline: a trial
    // takes 1 ms, a step 10 ms, a traced trial 8 s (800 steps) after its
    // 1 ms; trial t starts at t ms + 8 s per traced trial before it.
    let t = TempDir::new("export-times");
    let run = record(&t, 45);
    let view = t.path("view.mcap");
    let out = succeed(
        cgrail()
            .arg("export")
            .arg(&run)
            .args(["--trajectories", "3,44", "--trajectories-every", "25", "-o"])
            .arg(&view),
    );
    let traced = [0u64, 3, 25, 44];
    let ms = 1_000_000u64;
    let slot = 800 * 10 * ms;
    let start =
        |trial: u64| trial * ms + traced.iter().filter(|&&x| x < trial).count() as u64 * slot;
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("traced trial 0 at 0:00.000, 3 at 0:08.003, 25 at 0:16.025, 44 at 0:24.044"),
        "{e}"
    );

    let recording = cgrail::record::read(&run).unwrap();
    let bytes = std::fs::read(&view).unwrap();
    let mut scenes: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    let mut trial_times = Vec::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        match msg.channel.topic.as_str() {
            "/trial" | "/performance" => {
                let trial = v["trial"].as_u64().unwrap();
                assert_eq!(msg.log_time, start(trial), "{} {trial}", msg.channel.topic);
                if msg.channel.topic == "/trial" {
                    trial_times.push(msg.log_time);
                }
            }
            "/scene" => {
                // The traced trial whose slot holds this step.
                let trial = *traced
                    .iter()
                    .rev()
                    .find(|&&x| start(x) < msg.log_time)
                    .unwrap();
                let stamp = &v["entities"][0]["timestamp"];
                let ns = stamp["sec"].as_u64().unwrap() * 1_000_000_000
                    + stamp["nsec"].as_u64().unwrap();
                assert_eq!(ns, msg.log_time);
                scenes.entry(trial).or_default().push(msg.log_time);
            }
            _ => {}
        }
    }
    // Trials in order, 1 ms apart except after a traced one.
    assert_eq!(trial_times.len(), 45);
    assert!(trial_times.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(scenes.keys().copied().collect::<Vec<_>>(), traced);
    for (&trial, times) in &scenes {
        let steps = recording.records[trial as usize].steps as u64;
        let want: Vec<u64> = (1..=steps).map(|s| start(trial) + s * 10 * ms).collect();
        assert_eq!(times, &want, "trial {trial}");
        // The last step comes before the next trial starts.
        assert!(*times.last().unwrap() < start(trial + 1), "trial {trial}");
    }
}
