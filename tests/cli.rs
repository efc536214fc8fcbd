//! The `record`, `replay`, `diff` and `summarize` commands through the real
//! binary: exit codes, determinism across processes, tampered files.

use std::path::Path;
use std::process::Output;

use cgrail::record;

use crate::util::{PYTHON_MCAP, TempDir, cgrail, code, json, run, stderr, stdout};

const TRIALS: &str = "400";
const EVERY: &str = "100";

fn record_file(path: &Path, seed: u64, extra: &[&str]) {
    let trials = TRIALS.parse().unwrap();
    let o = crate::util::record(
        path,
        seed,
        trials,
        &[&["--checkpoint-every", EVERY], extra].concat(),
    );
    // Off a terminal: no progress bar, one closing line.
    let e = stderr(&o);
    assert!(
        e.starts_with("cgrail: recorded ") && e.lines().count() == 1,
        "{e:?}"
    );
    assert!(!e.contains('\r') && !e.contains('\x1b'), "{e:?}");
}

fn no_panic(o: &Output) {
    let e = stderr(o);
    assert!(!e.contains("panicked"), "{e}");
    assert!(matches!(code(o), 0..=2), "exit {}: {e}", code(o));
}

#[test]
fn the_same_seed_twice_gives_byte_identical_files() {
    let dir = TempDir::new("cli-identical");
    record_file(&dir.path("a.mcap"), 11, &[]);
    record_file(&dir.path("b.mcap"), 11, &[]);
    record_file(&dir.path("c.mcap"), 12, &[]);
    let a = std::fs::read(dir.path("a.mcap")).unwrap();
    assert!(a == std::fs::read(dir.path("b.mcap")).unwrap());
    assert!(a != std::fs::read(dir.path("c.mcap")).unwrap());
}

#[test]
fn record_refuses_to_overwrite_and_names_the_default_file() {
    let dir = TempDir::new("cli-overwrite");
    let p = dir.path("a.mcap");
    record_file(&p, 0, &[]);
    let o = run(&["record", "--trials", "10", "-o", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    record_file(&p, 0, &["--force"]);
    // Default output name in the working directory.
    let o = cgrail()
        .args([
            "record", "--system", "bandit", "--seed", "4", "--trials", "5",
        ])
        .current_dir(&dir.0)
        .output()
        .unwrap();
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(dir.path("bandit-seed4.mcap").exists());
    // Missing directories of -o are created.
    let nested = dir.path("runs/today/x.mcap");
    let o = run(&["record", "--trials", "5", "-o", nested.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(nested.exists());
}

#[test]
fn replay_verifies_a_fresh_recording() {
    let dir = TempDir::new("cli-replay-ok");
    let p = dir.path("a.mcap");
    record_file(&p, 1, &[]);
    let o = run(&["replay", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("verified:"), "{}", stdout(&o));
    let o = run(&["replay", p.to_str().unwrap(), "--json"]);
    let v = json(&o);
    assert_eq!(v["status"], "verified");
    assert_eq!(v["checked"], 400);
}

/// A copy of the recording at `src` with record `trial` edited by `edit`.
fn tamper(
    src: &Path,
    dst: &Path,
    trial: usize,
    edit: impl Fn(&mut cgrail::experiment::TrialRecord),
) {
    let r = record::read(src).unwrap();
    let mut records = r.records.clone();
    edit(&mut records[trial]);
    record::write_recording(dst, &r.header, &records, &r.checkpoints).unwrap();
}

#[test]
fn replay_fails_at_the_altered_trial_and_field() {
    let dir = TempDir::new("cli-replay-tampered");
    let p = dir.path("a.mcap");
    record_file(&p, 2, &[]);
    let t = dir.path("t.mcap");
    tamper(&p, &t, 237, |r| r.steps += 1);
    let o = run(&["replay", t.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["status"], "diverged");
    let d = &v["divergence"];
    assert_eq!(d["trial"], 237);
    assert_eq!(d["field"]["path"], "steps");
    let recorded: u64 = d["field"]["a"].as_str().unwrap().parse().unwrap();
    let replayed: u64 = d["field"]["b"].as_str().unwrap().parse().unwrap();
    assert_eq!(recorded, replayed + 1);
    let before: Vec<u64> = d["before"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["trial"].as_u64().unwrap())
        .collect();
    assert_eq!(before, vec![234, 235, 236]);
    // The text report names the same things.
    let o = run(&["replay", t.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    let s = stdout(&o);
    assert!(s.contains("trial 237, field `steps`"), "{s}");
    assert!(s.contains("trial 236:"), "{s}");

    // The state digest alone.
    tamper(&p, &t, 99, |r| r.state_digest ^= 1);
    let v = json(&run(&["replay", t.to_str().unwrap(), "--json"]));
    assert_eq!(v["divergence"]["trial"], 99);
    assert_eq!(v["divergence"]["field"]["path"], "state_digest");
}

#[test]
fn replay_from_agrees_with_a_full_replay() {
    let dir = TempDir::new("cli-replay-from");
    let p = dir.path("a.mcap");
    record_file(&p, 3, &[]);
    let t = dir.path("t.mcap");
    tamper(&p, &t, 333, |r| r.context ^= 4);
    let ts = t.to_str().unwrap();
    let full = json(&run(&["replay", ts, "--json"]));
    assert_eq!(full["divergence"]["trial"], 333);
    for from in ["300", "310", "333", "350"] {
        let part = json(&run(&["replay", ts, "--from", from, "--json"]));
        assert_eq!(part["started_at"], 300, "--from {from}");
        assert_eq!(part["divergence"], full["divergence"], "--from {from}");
    }
    // A range that ends before the altered trial verifies.
    let o = run(&["replay", ts, "--from", "120", "--to", "330", "--json"]);
    assert_eq!(code(&o), 0);
    assert_eq!(json(&o)["started_at"], 100);
    let o = run(&["replay", ts, "--to", "401"]);
    assert_eq!(code(&o), 2);
    // A record altered before the checkpoint that --from starts at is not re-executed.
    tamper(&p, &t, 250, |r| r.context ^= 4);
    assert_eq!(
        json(&run(&["replay", ts, "--json"]))["divergence"]["trial"],
        250
    );
    let o = run(&["replay", ts, "--from", "300"]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
}

#[test]
fn replay_fails_where_an_altered_config_first_changes_a_decision() {
    let dir = TempDir::new("cli-replay-config");
    let p = dir.path("a.mcap");
    record_file(&p, 4, &[]);
    // The honest recording of the altered config shows where the first
    // decision changes; replaying the original records under the altered
    // config must report exactly that trial and field.
    let cfg = dir.path("short.toml");
    let mut config = cgrail::Config::default();
    config.world.max_steps -= 100;
    std::fs::write(&cfg, config.to_toml()).unwrap();
    let honest = dir.path("honest.mcap");
    record_file(&honest, 4, &["--config", cfg.to_str().unwrap()]);
    let a = record::read(&p).unwrap();
    let b = record::read(&honest).unwrap();
    let (trial, field) = a
        .records
        .iter()
        .zip(&b.records)
        .find_map(|(x, y)| cgrail::compare::first_field_difference(x, y).map(|d| (x.trial, d)))
        .expect("the altered config changes some decision");

    let t = dir.path("t.mcap");
    let mut header = a.header.clone();
    header.spec.config = config;
    record::write_recording(&t, &header, &a.records, &[]).unwrap();
    let o = run(&["replay", t.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["divergence"]["trial"], trial);
    assert_eq!(v["divergence"]["field"]["path"], field.path.as_str());
    assert_eq!(v["divergence"]["field"]["b"], field.b.as_str());
}

#[test]
fn every_command_survives_cut_and_flipped_files() {
    let dir = TempDir::new("cli-damage");
    let p = dir.path("a.mcap");
    record_file(&p, 5, &[]);
    let bytes = std::fs::read(&p).unwrap();
    let good = p.to_str().unwrap();
    let bad = dir.path("bad.mcap");
    let bs = bad.to_str().unwrap();
    for i in 0..12 {
        let cut = bytes.len() * i / 12 + i * 7;
        std::fs::write(&bad, &bytes[..cut]).unwrap();
        let o = run(&["replay", bs]);
        no_panic(&o);
        // A cut file is never "verified"; --partial verifies what is left.
        assert_eq!(code(&o), 2, "cut {cut}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        let o = run(&["replay", bs, "--partial"]);
        no_panic(&o);
        if code(&o) == 0 {
            assert!(
                stderr(&o).contains("truncated"),
                "cut {cut}: {}",
                stderr(&o)
            );
        }
        let mut flipped = bytes.clone();
        flipped[cut] ^= 0x5a;
        std::fs::write(&bad, &flipped).unwrap();
        let o = run(&["replay", bs]);
        no_panic(&o);
        assert_ne!(code(&o), 0, "flip at {cut}: {}", stdout(&o));
        no_panic(&run(&["doctor", bs]));
        no_panic(&run(&[
            "repair",
            bs,
            "-o",
            dir.path("fixed.mcap").to_str().unwrap(),
            "--force",
        ]));
        no_panic(&run(&[
            "record",
            "--resume",
            bs,
            "-o",
            dir.path("r.mcap").to_str().unwrap(),
            "--force",
        ]));
        let _ = good;
    }
    for (name, content) in [
        ("empty.mcap", &b""[..]),
        ("junk.mcap", &b"hello, world"[..]),
    ] {
        let f = dir.path(name);
        std::fs::write(&f, content).unwrap();
        let o = run(&["replay", f.to_str().unwrap()]);
        assert_eq!(code(&o), 2);
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    }
}

#[test]
fn a_killed_record_leaves_a_resumable_tmp_file() {
    let dir = TempDir::new("cli-killed");
    let out = dir.path("k.mcap");
    let tmp = dir.path("k.mcap.tmp");
    let mut child = cgrail()
        .args([
            "record",
            "--trials",
            "10000000",
            "--checkpoint-every",
            EVERY,
        ])
        .args(["-o", out.to_str().unwrap()])
        .spawn()
        .unwrap();
    // Wait until a few chunks reached the disk, then kill without warning.
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&tmp).map_or(0, |m| m.len()) < 8_000 {
        assert!(t0.elapsed().as_secs() < 120, "no data was flushed in 120 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.exists());
    let cut = record::read(&tmp).unwrap();
    assert!(cut.trials() > 0);
    // Resuming to a total just past what survived equals an uncut run of that total.
    let total = (cut.trials() + 50).to_string();
    let o = run(&[
        "record",
        "--resume",
        tmp.to_str().unwrap(),
        "--trials",
        &total,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(!tmp.exists());
    let uncut = dir.path("uncut.mcap");
    let o = run(&[
        "record",
        "--trials",
        &total,
        "--checkpoint-every",
        EVERY,
        "-o",
        uncut.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&uncut).unwrap());
}

#[test]
fn ctrl_c_closes_a_valid_resumable_file() {
    let dir = TempDir::new("cli-ctrl-c");
    let out = dir.path("c.mcap");
    let tmp = dir.path("c.mcap.tmp");
    let child = cgrail()
        .args([
            "record",
            "--trials",
            "10000000",
            "--checkpoint-every",
            EVERY,
        ])
        .args(["-o", out.to_str().unwrap()])
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&tmp).map_or(0, |m| m.len()) < 8_000 {
        assert!(t0.elapsed().as_secs() < 120, "no data was flushed in 120 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let r = record::read(&out).unwrap();
    assert!(r.damage.is_empty(), "{:?}", r.damage);
    assert!(r.warning().unwrap().contains("interrupted"));
    assert_eq!(r.checkpoints.last().unwrap().trials, r.trials());
}

/// The official Python reader (`pip install mcap`) reads every record and
/// checks every CRC. `.ci/run` installs it and sets
/// `CGRAIL_REQUIRE_PYTHON_MCAP=1`; elsewhere the test is skipped without it
/// ([`PYTHON_MCAP`]).
#[test]
fn the_python_mcap_reader_reads_a_recording() {
    let probe = std::process::Command::new("python3")
        .args(["-c", "import mcap"])
        .output();
    let available = probe.as_ref().is_ok_and(|o| o.status.success());
    if !available {
        PYTHON_MCAP.skip("`python3 -c 'import mcap'` fails");
        return;
    }
    let dir = TempDir::new("cli-python");
    let p = dir.path("a.mcap");
    record_file(&p, 6, &[]);
    let script = r#"
import sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    r = make_reader(f, validate_crcs=True)
    h = r.get_header()
    assert h.profile == "cgrail", h
    n = 0
    for schema, channel, message in r.iter_messages():
        assert channel.topic == "/trial" and schema.name == "cgrail.TrialRecord"
        assert message.log_time == n
        n += 1
    names = [a.name for a in r.iter_attachments()]
    meta = {m.name: m.metadata for m in r.iter_metadata()}
    print(n, ",".join(names), meta["cgrail"]["trials"])
"#;
    let o = std::process::Command::new("python3")
        .args(["-c", script, p.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stdout(&o).trim(),
        "400 config.toml,checkpoint-00000100,checkpoint-00000200,checkpoint-00000300 400"
    );
    // An outside agent's recording (format 5) too.
    let outside = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/outside/sweep-seed0.mcap");
    let script = script.replace("cgrail.TrialRecord", "cgrail.OpenTrial");
    let o = std::process::Command::new("python3")
        .args(["-c", &script, outside.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).trim(), "120 config.toml 0");
}

#[test]
fn diff_of_a_run_with_itself_is_empty() {
    let dir = TempDir::new("cli-diff-self");
    let p = dir.path("a.mcap");
    record_file(&p, 7, &[]);
    let ps = p.to_str().unwrap();
    let o = run(&["diff", ps, ps]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
    assert!(stdout(&o).contains("identical"), "{}", stdout(&o));
    // A second recording of the same run, with other checkpoint spacing, is identical too.
    let q = dir.path("b.mcap");
    let o = run(&[
        "record",
        "--seed",
        "7",
        "--trials",
        TRIALS,
        "--checkpoint-every",
        "150",
        "-o",
        q.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0);
    assert!(std::fs::read(&p).unwrap() != std::fs::read(&q).unwrap());
    let v = json(&run(&["diff", ps, q.to_str().unwrap(), "--json"]));
    assert_eq!(v["identical"], true);
    assert_eq!(v["settings"], serde_json::json!([]));
    assert!(v["first_divergence"].is_null());
    assert_eq!(v["differing_trials"], 0);
}

#[test]
fn diff_against_another_seed_shows_the_first_divergent_trial() {
    let dir = TempDir::new("cli-diff-seed");
    let (a, b) = (dir.path("a.mcap"), dir.path("b.mcap"));
    record_file(&a, 8, &[]);
    record_file(&b, 9, &[]);
    let (ra, rb) = (record::read(&a).unwrap(), record::read(&b).unwrap());
    let expected = ra
        .records
        .iter()
        .zip(&rb.records)
        .position(|(x, y)| cgrail::compare::first_field_difference(x, y).is_some())
        .expect("two seeds differ somewhere");
    let o = run(&["diff", a.to_str().unwrap(), b.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1);
    let v = json(&o);
    assert_eq!(v["identical"], false);
    assert_eq!(v["first_divergence"]["trial"], expected);
    assert_eq!(v["settings"][0]["key"], "seed");
    assert_eq!(v["settings"][0]["a"], "8");
    assert_eq!(v["settings"][0]["b"], "9");
    assert_eq!(v["curves"].as_array().unwrap().len(), 3);
    // The learning-curve effect is computed from the one metric.
    let ca = cgrail::metrics::curve(&ra.records, 1);
    let cb = cgrail::metrics::curve(&rb.records, 1);
    for s in 0..3 {
        let g = &v["curves"][s];
        assert_eq!(g["final_a"].as_f64().unwrap(), ca.last().unwrap().perf[s]);
        assert_eq!(g["final_b"].as_f64().unwrap(), cb.last().unwrap().perf[s]);
        let to9 = cgrail::metrics::trials_to_reach(&ca, s, 0.9);
        assert_eq!(g["to_0_9"][0].as_u64(), to9);
    }
    let o = run(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    let s = stdout(&o);
    assert!(
        s.contains(&format!("first divergent trial: {expected}, field")),
        "{s}"
    );
    assert!(s.contains("seed: 8 -> 9"), "{s}");
}

#[test]
fn diff_names_changed_config_fields() {
    let dir = TempDir::new("cli-diff-config");
    let (a, b) = (dir.path("a.mcap"), dir.path("b.mcap"));
    record_file(&a, 1, &[]);
    let mut config = cgrail::Config::default();
    config.world.max_steps -= 1;
    let cfg = dir.path("c.toml");
    std::fs::write(&cfg, config.to_toml()).unwrap();
    record_file(&b, 1, &["--config", cfg.to_str().unwrap()]);
    let v = json(&run(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--json",
    ]));
    let settings = v["settings"].as_array().unwrap();
    assert_eq!(settings.len(), 1, "{settings:?}");
    assert_eq!(settings[0]["key"], "world.max_steps");
    let max = cgrail::Config::default().world.max_steps;
    assert_eq!(settings[0]["a"], max.to_string());
    assert_eq!(settings[0]["b"], (max - 1).to_string());
    // Unreadable input is an error, not a difference.
    let o = run(&[
        "diff",
        a.to_str().unwrap(),
        dir.path("missing.mcap").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
}

#[test]
fn summarize_reports_in_three_stable_formats() {
    let dir = TempDir::new("cli-summarize");
    let (a, b) = (dir.path("a.mcap"), dir.path("b.mcap"));
    record_file(&a, 10, &[]);
    record_file(&b, 11, &[]);
    let (astr, bstr) = (a.to_str().unwrap(), b.to_str().unwrap());
    let ra = record::read(&a).unwrap();

    let o = run(&["summarize", astr, "--format", "json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["format"], "cgrail-summary/2");
    assert_eq!(v["every"], 8);
    let r = &v["runs"][0];
    assert_eq!(r["trials"], 400);
    let steps: u64 = ra.records.iter().map(|r| u64::from(r.steps)).sum();
    assert_eq!(r["learning_steps"], steps);
    let curve = cgrail::metrics::curve(&ra.records, 8);
    let got = r["curve"].as_array().unwrap();
    assert_eq!(got.len(), curve.len());
    assert_eq!(got[10]["perf"][1].as_f64().unwrap(), curve[10].perf[1]);
    for (s, g) in r["goals"].as_array().unwrap().iter().enumerate() {
        let fine = cgrail::metrics::curve(&ra.records, 1);
        assert_eq!(
            g["trials_to_0_5"].as_u64(),
            cgrail::metrics::trials_to_reach(&fine, s, 0.5)
        );
        let attempts = ra
            .records
            .iter()
            .filter(|x| {
                x.goal
                    .is_some_and(|gi| g["goal"].as_u64() == Some(gi as u64))
            })
            .count();
        assert_eq!(g["attempts"], attempts);
    }
    assert_eq!(v["aggregates"], serde_json::json!([]));

    let o = run(&["summarize", astr, bstr, "--format", "csv", "--every", "100"]);
    let csv = stdout(&o);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], cgrail::summary::CSV_HEADER);
    // 4 points per run, then mean, sd, min, max, ci_low, ci_high rows of 4 points each.
    assert_eq!(lines.len(), 1 + 2 * 4 + 6 * 4, "{csv}");
    let field = |l: &str, i: usize| l.split(',').nth(i).unwrap().to_string();
    assert!(lines[1].starts_with(astr) && field(lines[1], 3) == "100");
    let mean = lines
        .iter()
        .find(|l| l.starts_with("mean,c-grail,,400,"))
        .unwrap();
    let a400 = lines
        .iter()
        .find(|l| l.starts_with(astr) && field(l, 3) == "400")
        .unwrap();
    let b400 = lines
        .iter()
        .find(|l| l.starts_with(bstr) && field(l, 3) == "400")
        .unwrap();
    for col in 4..7 {
        let x: f64 = field(a400, col).parse().unwrap();
        let y: f64 = field(b400, col).parse().unwrap();
        let m: f64 = field(mean, col).parse().unwrap();
        assert_eq!(m, (x + y) / 2.0);
    }

    let svg = dir.path("fig.svg");
    let o = run(&["summarize", astr, bstr, "--plot", svg.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("mean over 2 runs"), "{s}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));

    // A cut file is summarised over its intact prefix, with a warning.
    let bytes = std::fs::read(&a).unwrap();
    let cut = dir.path("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = run(&["summarize", cut.to_str().unwrap(), "--format", "json"]);
    assert_eq!(code(&o), 0);
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
    assert!(json(&o)["runs"][0]["trials"].as_u64().unwrap() < 400);
}

#[test]
fn export_writes_a_json_copy_that_mcap_readers_decode() {
    let dir = TempDir::new("cli-export");
    let p = dir.path("a.mcap");
    record_file(&p, 12, &[]);
    let o = run(&["export", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let copy = dir.path("a.foxglove.mcap");
    let bytes = std::fs::read(&copy).unwrap();
    let rec = record::read(&p).unwrap();
    let mut perf = cgrail::metrics::Performance::new();
    let (mut trials, mut points) = (0, 0);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        assert_eq!(m.channel.schema.as_ref().unwrap().encoding, "jsonschema");
        match m.channel.topic.as_str() {
            "/trial" => {
                let r: cgrail::experiment::TrialRecord = serde_json::from_slice(&m.data).unwrap();
                assert_eq!(r, rec.records[trials]);
                assert_eq!(m.log_time, r.trial * 1_000_000);
                perf.observe(&r);
                trials += 1;
            }
            "/performance" => {
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                let want = perf.values();
                assert_eq!(v["left"].as_f64().unwrap(), want[0]);
                assert_eq!(v["right"].as_f64().unwrap(), want[2]);
                points += 1;
            }
            t => panic!("unexpected topic {t}"),
        }
    }
    assert_eq!((trials, points), (400, 400));
    // The copy is not a recording: replay refuses it instead of misreading it.
    let o = run(&["replay", copy.to_str().unwrap()]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("viewing copy"), "{}", stderr(&o));
    // And it never overwrites.
    assert_eq!(code(&run(&["export", p.to_str().unwrap()])), 2);
}

#[test]
fn a_missing_file_is_named_with_the_os_error_once() {
    let o = crate::util::cgrail()
        .args(["replay", "/nonexistent/cgrail-missing.mcap"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(err.contains("/nonexistent/cgrail-missing.mcap"), "{err}");
}
