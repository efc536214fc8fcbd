//! One way to say each thing in a config.
//!
//! `cgrail config` prints every field a config file may set (except the
//! documented input shorthands, each refused beside the field it
//! abbreviates), no field of the dump is overridden by another, and the
//! dump reads back to itself. Tested as a property over every leaf of the
//! dump: changed, it changes the config's fingerprint and what the world
//! or the agent does, or the config is refused, naming a field.

use std::path::Path;

use cgrail::Config;
use cgrail::agent::System;
use cgrail::experiment::{Experiment, RunSpec, TrialRecord};

use crate::util::{TempDir, cgrail};

/// Trials of the run that shows an agent field's effect (the run stops at
/// the first record that differs, so only slow fields run this long).
const RUN_TRIALS: u64 = 2000;

/// The input shorthands a config file may give instead of a dump field:
/// (shorthand, the dump field it abbreviates).
const SHORTHANDS: [(&str, &str); 2] = [
    ("obstacle_offsets", "sphere_obstacle_offsets"),
    ("obstacle_half_extents", "sphere_obstacle_half_extents"),
];

fn parse(text: &str) -> cgrail::Result<Config> {
    Config::from_toml_str(text, Path::new("x.toml"))
}

/// The fields a `[table]` of a config file accepts, as the deserializer
/// names them when it refuses an unknown one.
fn accepted_fields(table: &str) -> Vec<String> {
    let e = parse(&format!("[{table}]\nno_such_field = 1\n"))
        .unwrap_err()
        .to_string();
    let list = e
        .split("expected one of")
        .nth(1)
        .unwrap_or_else(|| panic!("no field list in: {e}"));
    let mut v: Vec<String> = list
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    v.sort();
    v
}

/// Every leaf of a TOML value with its path (`world.sphere_centres[0][1]`).
fn leaves(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&p, x, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(&format!("{prefix}[{i}]"), x, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

/// The leaf at `path` of `root`.
fn leaf_mut<'a>(root: &'a mut toml::Value, path: &str) -> &'a mut toml::Value {
    let mut v = root;
    for part in path.split('.') {
        let mut it = part.split('[');
        let key = it.next().unwrap();
        v = v.get_mut(key).unwrap();
        for idx in it {
            let i: usize = idx.trim_end_matches(']').parse().unwrap();
            v = v.get_mut(i).unwrap();
        }
    }
    v
}

/// A changed value for the leaf at `path`: small for the world's geometry
/// (so that most changes stay valid), large enough for the agent's
/// parameters to act within [`RUN_TRIALS`].
fn changed(path: &str, v: &toml::Value) -> toml::Value {
    let world = path.starts_with("world.");
    match v {
        toml::Value::Float(x) if world => toml::Value::Float(x + 0.003 * x.abs().max(1.0)),
        toml::Value::Float(x) if *x == 0.0 => toml::Value::Float(0.25),
        toml::Value::Float(x) => toml::Value::Float(x / 4.0),
        toml::Value::Integer(n) if world => toml::Value::Integer(n - 1),
        toml::Value::Integer(n) => toml::Value::Integer((n / 4).max(1)),
        toml::Value::Boolean(b) => toml::Value::Boolean(!b),
        toml::Value::String(s) => toml::Value::String(
            match s.as_str() {
                "windowed" => "posterior-minus-prior",
                "posterior-minus-prior" => "windowed",
                "by-count" => "independent",
                "independent" => "by-count",
                other => panic!("{path}: name another value of '{other}' here"),
            }
            .into(),
        ),
        other => panic!("{path}: no rule to change {other}"),
    }
}

/// What the world is, derived from its config (geometry, limits, camera,
/// arms: not the config itself), and the picture of the start posture
/// with every obstacle present.
fn world_signature(c: &Config) -> String {
    let mut w = cgrail::sim::World::new(&c.world).unwrap();
    w.reset((cgrail::sim::N_CONTEXTS - 1) as u16);
    let mut frame = cgrail::sim::Frame::default();
    w.render(&mut frame);
    let pixels: Vec<String> = (0..cgrail::sim::PIXELS)
        .map(|i| format!("{:?}", frame.at(i)))
        .collect();
    format!("{w:?}\n{}", pixels.join(","))
}

/// C-GRAIL's records under `c`, up to the first that differs from `base`
/// (`None`: the first `base.len()` records are the same).
fn first_difference(c: &Config, base: &[TrialRecord]) -> Option<u64> {
    let spec = RunSpec {
        system: System::CGrail,
        seed: 0,
        trials: base.len() as u64,
        config: c.clone(),
    };
    let mut exp = Experiment::new(&spec).unwrap();
    base.iter()
        .find(|b| exp.step_trial() != **b)
        .map(|b| b.trial)
}

#[test]
fn the_dump_holds_every_field_once_and_reads_back_to_itself() {
    let dump = Config::default().to_toml();
    let table: toml::Table = toml::from_str(&dump).unwrap();
    for section in ["world", "agent"] {
        let mut printed: Vec<String> = table[section].as_table().unwrap().keys().cloned().collect();
        printed.sort();
        let accepted = accepted_fields(section);
        let missing: Vec<&String> = accepted.iter().filter(|f| !printed.contains(f)).collect();
        let mut expected: Vec<&str> = if section == "world" {
            SHORTHANDS.iter().map(|(s, _)| *s).collect()
        } else {
            vec![]
        };
        expected.sort();
        assert_eq!(
            missing, expected,
            "[{section}]: fields a config file may set but `cgrail config` does not print \
             (only the documented shorthands may be missing)"
        );
        for f in &printed {
            assert!(
                accepted.contains(f),
                "[{section}] prints {f}, which no file may set"
            );
        }
    }
    // dump -> load -> dump is identical, and so is the config.
    let back = parse(&dump).unwrap();
    assert_eq!(back, Config::default());
    assert_eq!(back.to_toml(), dump);
    // The binary prints the same dump.
    let out = cgrail().arg("config").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8(out.stdout).unwrap(), dump);
}

#[test]
fn every_field_of_the_dump_changed_changes_the_fingerprint_and_the_run_or_is_refused() {
    let base_cfg = Config::default();
    let dump = base_cfg.to_toml();
    let root: toml::Value = toml::from_str(&dump).unwrap();
    let mut paths = Vec::new();
    leaves("", &root, &mut paths);
    assert!(paths.len() > 60, "{paths:?}");
    let base_world = world_signature(&base_cfg);
    let spec = RunSpec {
        system: System::CGrail,
        seed: 0,
        trials: RUN_TRIALS,
        config: base_cfg.clone(),
    };
    let run = |c: &Config| {
        let mut exp = Experiment::new(&RunSpec {
            config: c.clone(),
            ..spec.clone()
        })
        .unwrap();
        (0..RUN_TRIALS)
            .map(|_| exp.step_trial())
            .collect::<Vec<TrialRecord>>()
    };
    let base_run = run(&base_cfg);
    // Some agent fields act only once the smart context detector adds
    // features (the competence threshold it checks, the transfer threshold
    // of a goal's second context), which its gate on the expert's success
    // level delays beyond a short run: those are also tried with the gate
    // open, in both runs.
    let open = |c: &Config| {
        let mut c = c.clone();
        c.agent.scd_expert_level = 0.0;
        c
    };
    let open_run = std::sync::OnceLock::new();

    use rayon::prelude::*;
    let failures: Vec<String> = paths
        .par_iter()
        .filter_map(|path| {
            let mut v = root.clone();
            let leaf = leaf_mut(&mut v, path);
            *leaf = changed(path, leaf);
            let text = toml::to_string(&v).unwrap();
            let c = match parse(&text) {
                Err(e) => {
                    let e = e.to_string();
                    return (!(e.contains("world.") || e.contains("agent.")))
                        .then(|| format!("{path}: refused without naming a field: {e}"));
                }
                Ok(c) => c,
            };
            if c.fingerprint() == base_cfg.fingerprint() {
                return Some(format!("{path}: the fingerprint did not change"));
            }
            let dumped = c.to_toml();
            match parse(&dumped) {
                Ok(back) if back == c && back.to_toml() == dumped => {}
                _ => return Some(format!("{path}: dump -> load -> dump is not the same")),
            }
            if world_signature(&c) != base_world {
                return None;
            }
            if first_difference(&c, &base_run).is_some() {
                return None;
            }
            let gate_open = open_run.get_or_init(|| run(&open(&base_cfg)));
            if path.starts_with("agent.") && first_difference(&open(&c), gate_open).is_some() {
                return None;
            }
            Some(format!(
                "{path}: changing it changed neither the world nor {RUN_TRIALS} trials of C-GRAIL"
            ))
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_file_that_gives_a_shorthand_and_its_per_sphere_field_is_refused_naming_both() {
    let d = Config::default();
    let dir = TempDir::new("config-both");
    let values = [
        "[[0.05, 0.06, 0.05], [0.0, 0.0, -0.05], [0.05, -0.06, 0.05]]",
        "[[0.012, 0.004, 0.012], [0.012, 0.012, 0.004], [0.012, 0.004, 0.012]]",
    ];
    for ((short, per), value) in SHORTHANDS.into_iter().zip(values) {
        // The dump holds the per-sphere field; adding the shorthand to it
        // is the edit that used to be ignored.
        let dump = d.to_toml();
        let both = dump.replace("[world]\n", &format!("[world]\n{short} = {value}\n"));
        assert_ne!(both, dump);
        let e = parse(&both).unwrap_err().to_string();
        assert!(e.contains(&format!("world.{short}")), "{e}");
        assert!(e.contains(&format!("world.{per}")), "{e}");
        // Through the binary: exit 2, no panic, the same names.
        let f = dir.path(&format!("{short}.toml"));
        std::fs::write(&f, &both).unwrap();
        let out = cgrail()
            .args(["scene", "--config"])
            .arg(&f)
            .arg("-o")
            .arg(dir.path("s.svg"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("world.{short}")) && err.contains(&format!("world.{per}")),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        // The shorthand alone means that layout for every sphere.
        let alone = parse(&format!("[world]\n{short} = {value}\n")).unwrap();
        assert_ne!(alone.fingerprint(), d.fingerprint());
        let dumped = toml::from_str::<toml::Table>(&alone.to_toml()).unwrap();
        assert!(!dumped["world"].as_table().unwrap().contains_key(short));
        assert_eq!(parse(&alone.to_toml()).unwrap(), alone);
    }
}

#[test]
fn a_recorded_config_from_before_the_one_way_rule_still_reads() {
    // Recordings made before this rule hold both forms (the per-sphere one
    // won); they must still read, with the world they were recorded in.
    let d = Config::default();
    let shared = "[[0.0, 0.06, 0.0], [0.0, 0.0, -0.05], [0.0, -0.06, 0.0]]";
    let old = d.to_toml().replace(
        "[world]\n",
        &format!("[world]\nobstacle_offsets = {shared}\n"),
    );
    let c = Config::from_recorded_toml(&old, Path::new("<recorded config>")).unwrap();
    assert_eq!(c, d);
    // A user's file saying the same is refused.
    assert!(parse(&old).is_err());
}

#[test]
fn every_screen_config_in_docs_reads() {
    // The screens in docs/lab/screens say their plates one way too.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            Config::from_toml_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n > 10, "{n} screens");
}

#[test]
fn a_recording_with_a_config_in_the_old_form_repairs_to_its_own_bytes() {
    // A recording written before the one-way rule stores the shared plate
    // layout beside the per-sphere one. It reads as it ran, and `repair`
    // writes its config text back unchanged, so it rebuilds byte for byte.
    let t = TempDir::new("config-old-form");
    let new = t.path("new.mcap");
    let o = cgrail()
        .args(["record", "--trials", "40", "--checkpoint-every", "20", "-o"])
        .arg(&new)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = cgrail::record::read(&new).unwrap();
    let mut header = rec.header.clone();
    let side = toml::Value::try_from(header.spec.config.world.sphere_obstacle_offsets[0]).unwrap();
    let old_text = header.config_text().replace(
        "[world]\n",
        &format!("[world]\nobstacle_offsets = {side}\n"),
    );
    header.recorded_config = Some(old_text.clone());
    assert_eq!(header.config_text(), old_text);
    let old = t.path("old.mcap");
    cgrail::record::write_recording(&old, &header, &rec.records, &rec.checkpoints).unwrap();
    let back = cgrail::record::read(&old).unwrap();
    assert_eq!(back.header.spec, rec.header.spec);
    assert_eq!(back.records, rec.records);
    // Damage the first chunk and repair.
    let doctor = cgrail()
        .args(["doctor", "--json"])
        .arg(&old)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&doctor.stdout).unwrap();
    let chunk = v["regions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["part"].as_str().unwrap().starts_with("chunk"))
        .unwrap();
    let at = (chunk["offset"].as_u64().unwrap() + chunk["len"].as_u64().unwrap() / 2) as usize;
    let mut bytes = std::fs::read(&old).unwrap();
    let original = bytes.clone();
    bytes[at] ^= 0x10;
    let bad = t.path("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let fixed = t.path("fixed.mcap");
    let o = cgrail()
        .arg("repair")
        .arg(&bad)
        .arg("-o")
        .arg(&fixed)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        std::fs::read(&fixed).unwrap() == original,
        "repair did not give the original bytes"
    );
}

#[test]
fn a_recording_from_before_context_draw_existed_replays_with_independent_draws() {
    // A config as recordings stored it before the field existed.
    let mut table: toml::Table = toml::from_str(&Config::default().to_toml()).unwrap();
    let world = table.get_mut("world").unwrap().as_table_mut().unwrap();
    world.remove("context_draw");
    let old = toml::to_string(&table).unwrap();
    let path = std::path::Path::new("old.mcap");
    let recorded = Config::from_recorded_toml(&old, path).unwrap();
    assert_eq!(
        recorded.world.context_draw,
        cgrail::sim::ContextDraw::Independent
    );
    // A config file that leaves it out gets today's default.
    let fresh = Config::from_toml_str(&old, path).unwrap();
    assert_eq!(fresh.world.context_draw, cgrail::sim::ContextDraw::ByCount);
    // A recording that says it keeps what it says.
    let new = Config::default().to_toml();
    let back = Config::from_recorded_toml(&new, path).unwrap();
    assert_eq!(back, Config::default());
}
