//! An outside agent's recording (format 5): written through the Rust API
//! (`cgrail::open::record`), then every command on it, as a user runs them.

use std::path::{Path, PathBuf};

use cgrail::config::Config;
use cgrail::open::record::{OpenTrial, Recorder, record};
use cgrail::open::{Commands, Policy, Reset, Step};
use cgrail::record::schema::{self, OPEN_FORMAT_VERSION};
use cgrail::sim::World;

use crate::util::{TempDir, cgrail};

/// A scripted agent with time-varying commands: a wandering sweep whose
/// phase depends on the episode and step; every fourth episode declares a
/// goal, every seventh fixes its context.
pub struct Sweep {
    episode: u64,
}

impl Sweep {
    pub fn new() -> Self {
        Sweep { episode: 0 }
    }
}

impl Policy for Sweep {
    fn begin(&mut self, episode: u64) -> Reset {
        self.episode = episode;
        Reset {
            context: (episode % 7 == 3).then_some((episode * 37 % 512) as u16),
            goal: (episode % 4 == 1).then_some((episode / 4 % 3) as u8),
        }
    }

    fn act(&mut self, _world: &World, steps: u32) -> Commands {
        let t = f64::from(steps) * 0.05 + self.episode as f64 * 0.7;
        let a = |k: f64| libm::sin(t * (1.0 + 0.3 * k) + k);
        [
            [a(0.0), a(1.0), -a(2.0), a(3.0)],
            [-a(4.0), a(5.0), a(6.0), -a(7.0)],
        ]
    }

    fn observe(&mut self, _step: &Step) {}
}

pub const EPISODES: u64 = 120;

/// Record [`Sweep`] to `path` (seed 0, the default world).
pub fn record_sweep(path: &Path) -> u64 {
    record(
        path,
        "sweep",
        &Config::default(),
        0,
        &mut Sweep::new(),
        EPISODES,
    )
    .unwrap()
}

fn out(cmd: &mut std::process::Command) -> (i32, String, String) {
    let o = cmd.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn fixture(d: &TempDir) -> PathBuf {
    let p = d.path("sweep.mcap");
    assert_eq!(record_sweep(&p), EPISODES);
    p
}

/// Rewrite `src` to `dst` with trial `k` changed by `edit` (a forged file).
fn forge(src: &Path, dst: &Path, k: u64, edit: impl Fn(&mut OpenTrial)) {
    let bytes = std::fs::read(src).unwrap();
    let index = cgrail::record::read_index(src, &bytes).unwrap();
    let file = std::io::BufWriter::new(std::fs::File::create(dst).unwrap());
    let mut w = cgrail::record::RecordingWriter::new(file, dst, &index.header).unwrap();
    for i in 0..index.chunks.len() {
        for mut t in index.chunk_open_trials(&bytes, i).unwrap() {
            if t.trial == k {
                edit(&mut t);
            }
            w.write_open_trial(&t).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn a_recording_is_a_pure_function_of_the_agent_and_reads_back() {
    let d = TempDir::new("outside-bytes");
    let p = fixture(&d);
    let q = d.path("again.mcap");
    record_sweep(&q);
    assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
    let rec = cgrail::record::read(&p).unwrap();
    assert!(rec.is_complete(), "{:?}", rec.damage);
    assert_eq!(rec.header.format_version, OPEN_FORMAT_VERSION);
    assert_eq!(rec.header.system_name(), "sweep");
    assert_eq!(rec.header.spec.trials, EPISODES);
    assert_eq!(rec.records.len() as u64, EPISODES);
    // The views: declared goals by sphere, discovered where first declared.
    let r5 = rec.record(5).unwrap();
    assert_eq!(r5.goal, Some(1));
    assert_eq!(rec.record(1).unwrap().discovered_goals, vec![(0, 0)]);
    assert_eq!(rec.record(9).unwrap().discovered_goals, vec![(2, 2)]);
    assert!(rec.record(13).unwrap().discovered_goals.is_empty());
    // Fixed contexts are the agent's.
    assert_eq!(rec.record(24).unwrap().context, 24 * 37 % 512);
    // The metadata says what it is.
    let bytes = std::fs::read(&p).unwrap();
    let index = cgrail::record::read_index(&p, &bytes).unwrap();
    let t = &index.chunk_open_trials(&bytes, 0).unwrap()[3];
    assert_eq!(t.draw, None);
    assert_eq!(index.chunk_open_trials(&bytes, 0).unwrap()[4].draw, Some(3));
}

#[test]
fn replay_verifies_every_trial_and_catches_a_changed_command_or_outcome() {
    let d = TempDir::new("outside-replay");
    let p = fixture(&d);
    let (code, stdout, stderr) = out(cgrail().arg("replay").arg(&p));
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("verified"), "{stdout}");
    let (code, json, _) = out(cgrail().args(["replay", "--format", "json"]).arg(&p));
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["status"], "verified");
    assert_eq!(v["checked"], EPISODES);

    // A changed command: the world it makes differs from the record.
    let c = d.path("command.mcap");
    forge(&p, &c, 40, |t| t.commands[2][0][1] += 1e-9);
    let (code, json, _) = out(cgrail().args(["replay", "--format", "json"]).arg(&c));
    assert_eq!(code, 1, "{json}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["status"], "diverged");
    assert_eq!(v["divergence"]["trial"], 40);

    // A changed outcome (and a reward to match): the world says otherwise.
    let o = d.path("outcome.mcap");
    forge(&p, &o, 77, |t| {
        use cgrail::experiment::Outcome;
        let outcome = match t.end.map(|e| e.outcome) {
            Some(Outcome::Timeout) => Outcome::Sphere(0),
            _ => Outcome::Timeout,
        };
        t.end = Some(cgrail::open::record::OpenEnd { outcome, arm: 0 })
    });
    let (code, json, _) = out(cgrail().args(["replay", "--format", "json"]).arg(&o));
    assert_eq!(code, 1, "{json}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["divergence"]["trial"], 77);
    assert_eq!(v["divergence"]["field"]["path"], "end.outcome");

    // A changed digest.
    let g = d.path("digest.mcap");
    forge(&p, &g, 100, |t| t.digest ^= 1);
    let (code, json, _) = out(cgrail().args(["replay", "--format", "json"]).arg(&g));
    assert_eq!(code, 1, "{json}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["divergence"]["trial"], 100);
}

#[test]
fn an_abandoned_episode_is_a_trial_and_replays() {
    let d = TempDir::new("outside-abandoned");
    let p = d.path("a.mcap");
    let mut r = Recorder::create(&p, "quitter", &Config::default(), 3, false).unwrap();
    r.reset(Reset {
        context: None,
        goal: Some(2),
    })
    .unwrap();
    for _ in 0..5 {
        r.step(&[[0.3, 0.0, 0.0, 0.1], [0.0; 4]]).unwrap();
    }
    r.set_fields(b"gave up").unwrap();
    r.reset(Reset::default()).unwrap();
    loop {
        if r.step(&[[0.5, 0.2, 0.0, 0.4], [0.1; 4]])
            .unwrap()
            .end
            .is_some()
        {
            break;
        }
    }
    assert_eq!(r.finish().unwrap(), 2);
    let bytes = std::fs::read(&p).unwrap();
    let index = cgrail::record::read_index(&p, &bytes).unwrap();
    let ts = index.chunk_open_trials(&bytes, 0).unwrap();
    assert_eq!(ts[0].end, None);
    assert_eq!(ts[0].steps, 5);
    assert_eq!(ts[0].fields, b"gave up");
    assert!(ts[1].end.is_some());
    assert!(ts[1].fields.is_empty());
    let (code, stdout, stderr) = out(cgrail().arg("replay").arg(&p));
    assert_eq!(code, 0, "{stdout}{stderr}");
    // Creating it again without overwriting is refused.
    let e = Recorder::create(&p, "quitter", &Config::default(), 3, false)
        .err()
        .unwrap();
    assert!(e.to_string().contains("exists"), "{e}");
    // Names of cgrail's own systems are refused.
    let e = Recorder::create(&d.path("b.mcap"), "c-grail", &Config::default(), 3, false)
        .err()
        .unwrap();
    assert!(e.to_string().contains("cgrail's own"), "{e}");
}

#[test]
fn the_format_is_what_the_schema_says() {
    let d = TempDir::new("outside-schema");
    let p = fixture(&d);
    let bytes = std::fs::read(&p).unwrap();
    let s = cgrail::record::scan::scan(&bytes);
    let meta = &s
        .metadata
        .iter()
        .find(|(_, m)| m.name == schema::METADATA_NAME)
        .unwrap()
        .1
        .metadata;
    assert_eq!(meta["format_version"], "5");
    assert_eq!(meta["agent"], "outside");
    assert_eq!(meta["system"], "sweep");
    assert_eq!(meta["trials"], "0");
    let summary = s.summary.as_ref().unwrap();
    let (h, data) = &summary.schemas[0];
    assert_eq!(h.name, schema::OPEN_TRIAL_SCHEMA_NAME);
    let v: serde_json::Value = serde_json::from_slice(data).unwrap();
    assert_eq!(v["root"], "OpenTrial");
    assert!(v["layout"]["OpenTrial"]["STRUCT"].is_array());
}
