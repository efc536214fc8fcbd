//! `cgrail export`: CSV and JSON lines with the documented columns, and a
//! Foxglove MCAP whose schemas are valid JSON Schema and whose every message
//! validates against its schema.

use std::collections::BTreeMap;

use crate::util::{TempDir, cgrail, succeed};

fn record(t: &TempDir, trials: u32) -> std::path::PathBuf {
    let path = t.path("run.mcap");
    succeed(
        cgrail()
            .args([
                "record",
                "--trials",
                &trials.to_string(),
                "--checkpoint-every",
                "20",
                "-o",
            ])
            .arg(&path),
    );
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
