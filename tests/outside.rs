//! An outside agent's recording (format 5): written through the Rust API
//! (`cgrail::record::outside`), then every command on it, as a user runs them.

use std::path::{Path, PathBuf};

use cgrail::config::Config;
use cgrail::open::{Commands, Policy, Reset, Step};
use cgrail::record::outside::{OpenTrial, Recorder, record};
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
    forge(&p, &c, 40, |t| {
        let mut v = t.commands.to_vec();
        v[2][0][1] += 1e-9;
        t.commands = cgrail::record::outside::CommandLog::F64(v);
    });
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
        t.end = Some(cgrail::record::outside::OpenEnd { outcome, arm: 0 })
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
    // Exports say it was given up on, and leave what the agent does not have null.
    let (code, jsonl, _) = out(cgrail()
        .args(["export", "--format", "jsonl", "-o", "-"])
        .arg(&p));
    assert_eq!(code, 0);
    let rows: Vec<serde_json::Value> = jsonl
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows[0]["outcome"], "abandoned");
    assert!(rows[0]["prior"].is_null() && rows[1]["contexts_total"].is_null());
    assert_ne!(rows[1]["outcome"], "abandoned");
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

#[test]
fn damaged_and_cut_recordings_keep_what_is_intact() {
    let d = TempDir::new("outside-damage");
    let p = d.path("long.mcap");
    const LONG: u64 = 1000;
    record_sweep_n(&p, LONG);
    let bytes = std::fs::read(&p).unwrap();
    let index = cgrail::record::read_index(&p, &bytes).unwrap();
    assert!(index.chunks.len() >= 2, "{:?}", index.chunks);

    // A damaged summary: every trial verified; repair gives the original bytes.
    let mut b = bytes.clone();
    let at = b.len() - 100;
    b[at] ^= 4;
    let s = d.path("summary.mcap");
    std::fs::write(&s, &b).unwrap();
    let (code, _, _) = out(cgrail().arg("doctor").arg(&s));
    assert_eq!(code, 2);
    let (code, _, stderr) = out(cgrail().arg("replay").arg(&s));
    assert_eq!(code, 2, "{stderr}");
    let fixed = d.path("summary-fixed.mcap");
    let (code, _, stderr) = out(cgrail().arg("repair").arg(&s).arg("-o").arg(&fixed));
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read(&fixed).unwrap(), bytes);

    // A damaged chunk: its trials are lost with their commands; every
    // other trial is verified on its own (after the gap too), and repair
    // refuses, saying why.
    let u = &index.chunks[0];
    let mut b = bytes.clone();
    b[(u.bytes.start + u.bytes.end) as usize / 2] ^= 0x10;
    let m = d.path("chunk.mcap");
    std::fs::write(&m, &b).unwrap();
    let (code, json, _) = out(cgrail()
        .args(["replay", "--partial", "--format", "json"])
        .arg(&m));
    assert_eq!(code, 0, "{json}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["status"], "partial");
    assert_eq!(v["checked"], LONG - u.count);
    assert_eq!(v["missing"][0]["to"], u.trials.end);
    let (code, _, stderr) = out(cgrail()
        .arg("repair")
        .arg(&m)
        .arg("-o")
        .arg(d.path("x.mcap")));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("lost with their commands"), "{stderr}");
    assert!(!d.path("x.mcap").exists());

    // A cut file (a killed recorder): the intact chunks verify; repair
    // closes it after its last intact trial.
    let cut = d.path("cut.mcap");
    std::fs::write(&cut, &bytes[..(index.chunks[1].bytes.end as usize + 10)]).unwrap();
    let (code, json, _) = out(cgrail()
        .args(["replay", "--partial", "--format", "json"])
        .arg(&cut));
    assert_eq!(code, 0, "{json}");
    let closed = d.path("closed.mcap");
    let (code, _, stderr) = out(cgrail().arg("repair").arg(&cut).arg("-o").arg(&closed));
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("cut"), "{stderr}");
    let (code, stdout, _) = out(cgrail().arg("replay").arg(&closed));
    assert_eq!(code, 0, "{stdout}");
    let rec = cgrail::record::read(&closed).unwrap();
    assert_eq!(rec.header.spec.trials, index.chunks[1].trials.end);
    assert!(rec.is_complete());
}

#[test]
fn summarize_diff_export_and_eval_say_what_they_can_do() {
    let d = TempDir::new("outside-commands");
    let p = fixture(&d);
    let cg = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/c-grail-seed0.mcap");
    // One table beside a C-GRAIL run.
    let (code, json, stderr) = out(cgrail()
        .args(["summarize", "--format", "json"])
        .arg(&p)
        .arg(&cg));
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs[0]["system"], "sweep");
    assert_eq!(runs[0]["outside"], true);
    assert_eq!(runs[1]["system"], "c-grail");
    assert!(runs[1].get("outside").is_none());
    assert_eq!(v["groups"].as_array().unwrap().len(), 2);
    let (code, text, _) = out(cgrail().arg("summarize").arg(&p));
    assert_eq!(code, 0);
    assert!(
        text.contains("declared") && text.contains("an outside agent"),
        "{text}"
    );
    // diff: the first trial that differs.
    let c = d.path("other.mcap");
    forge(&p, &c, 60, |t| t.digest ^= 2);
    let (code, text, _) = out(cgrail().arg("diff").arg(&p).arg(&c));
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("60"), "{text}");
    // export: CSV rows and Foxglove trajectories re-simulated from the commands.
    let (code, csv, _) = out(cgrail()
        .args(["export", "--format", "csv", "-o", "-"])
        .arg(&p));
    assert_eq!(code, 0);
    assert_eq!(csv.lines().count() as u64, EPISODES + 1);
    let fox = d.path("fox.mcap");
    let (code, _, stderr) = out(cgrail()
        .arg("export")
        .arg(&p)
        .arg("-o")
        .arg(&fox)
        .args(["--trajectories", "1,5"]));
    assert_eq!(code, 0, "{stderr}");
    let bytes = std::fs::read(&fox).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let topics: Vec<&str> = summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    assert!(topics.contains(&"/scene"), "{topics:?}");
    let first = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .find(|m| m.channel.topic == "/trial")
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&first.data).unwrap();
    assert!(
        v.get("prior").is_none() && v.get("contexts_total").is_none(),
        "{v}"
    );
    assert_eq!(v["context"], 64);
    // eval: refused, naming what evaluates a policy.
    let (code, _, stderr) = out(cgrail().arg("eval").arg(&p));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("cgrail.evaluate"), "{stderr}");
}

/// Record `n` episodes of [`Sweep`] to `path`.
pub fn record_sweep_n(path: &Path, n: u64) -> u64 {
    record(path, "sweep", &Config::default(), 0, &mut Sweep::new(), n).unwrap()
}

/// `fixtures/outside/sweep-seed0.mcap`: [`Sweep`]'s 120 episodes, as this
/// build records them (`.ci/regen-golden` writes it with the debug build:
/// `CGRAIL_REGEN_FIXTURES=1`). The test build (in CI the release build)
/// records the same bytes and replays it; a change of the world's dynamics
/// or of format 5 shows here first.
#[test]
fn the_outside_fixture_is_what_this_build_records() {
    let fixture =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/outside/sweep-seed0.mcap");
    if std::env::var_os("CGRAIL_REGEN_FIXTURES").is_some() {
        std::fs::create_dir_all(fixture.parent().unwrap()).unwrap();
        record_sweep(&fixture);
    }
    let d = TempDir::new("outside-fixture");
    let p = d.path("now.mcap");
    record_sweep(&p);
    assert!(
        std::fs::read(&p).unwrap() == std::fs::read(&fixture).unwrap(),
        "{} is not what this build records: if the world or format 5 changed on purpose, run \
         .ci/regen-golden and add a CHANGELOG line",
        fixture.display()
    );
    let (code, stdout, stderr) = out(cgrail().arg("replay").arg(&fixture));
    assert_eq!(code, 0, "{stdout}{stderr}");
    if let Some(bin) = std::env::var_os("CGRAIL_RELEASE_BIN") {
        let (code, stdout, stderr) =
            out(std::process::Command::new(bin).arg("replay").arg(&fixture));
        assert_eq!(code, 0, "{stdout}{stderr}");
    }
}

#[test]
fn what_needs_the_agent_is_refused_or_skipped_saying_why() {
    let fixture =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/outside/sweep-seed0.mcap");
    let d = TempDir::new("outside-refused");
    let (code, _, stderr) = out(cgrail()
        .args(["record", "--resume"])
        .arg(&fixture)
        .arg("-o")
        .arg(d.path("r.mcap")));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("does not have the agent"), "{stderr}");
    let cg = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/c-grail-seed0.mcap");
    let plot = d.path("both.svg");
    let (code, stdout, stderr) = out(cgrail()
        .args(["summarize", "--eval", "--eval-episodes", "1", "--plot"])
        .arg(&plot)
        .arg(&fixture)
        .arg(&cg));
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stderr.contains("no eval curve"), "{stderr}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("sweep"));
}

/// A recorder's file is written by a thread of its own (`Recorder::create`)
/// or on the agent's (`Recorder::on`): the same bytes either way, also when
/// several files are closed at once (`begin_finish`, then `finish`); the
/// thread keeps at most `WRITE_QUEUE_TRIALS` trials waiting.
#[test]
fn the_writer_thread_writes_the_bytes_the_agents_thread_writes() {
    use cgrail::open::OpenEnded;
    use cgrail::record::outside::{WRITE_QUEUE_TRIALS, header};
    let d = TempDir::new("outside-writer-thread");
    let cfg = Config::default();
    let episodes = 3 * WRITE_QUEUE_TRIALS as u64;
    let drive = |r: &mut Recorder<_>| {
        for k in 0..episodes {
            r.reset(Reset {
                context: None,
                goal: Some((k % 3) as u8),
            })
            .unwrap();
            for s in 0..(20 + k) {
                let a = s as f64 / 50.0 - 0.5;
                if r.step(&[[a, 0.1, -a, 0.3], [0.2, a, 0.0, -0.1]])
                    .unwrap()
                    .end
                    .is_some()
                {
                    break;
                }
            }
        }
    };
    // On the agent's thread.
    let here_path = d.path("here.mcap");
    let mut here = Recorder::on(
        std::io::BufWriter::new(std::fs::File::create(&here_path).unwrap()),
        &here_path,
        header("writer", &cfg, 4).unwrap(),
        OpenEnded::new(&cfg, 4).unwrap(),
    )
    .unwrap();
    drive(&mut here);
    assert_eq!(here.finish().unwrap(), episodes);
    // Two files on writer threads, closed side by side.
    let paths = [d.path("a.mcap"), d.path("b.mcap")];
    let mut rs: Vec<Recorder> = paths
        .iter()
        .map(|p| Recorder::create(p, "writer", &cfg, 4, false).unwrap())
        .collect();
    for r in &mut rs {
        drive(r);
        assert_eq!(
            r.trials_written(),
            episodes - 1,
            "the episode under way is not yet written"
        );
    }
    for r in &mut rs {
        r.begin_finish().unwrap();
    }
    for r in &mut rs {
        assert_eq!(r.finish().unwrap(), episodes);
        assert!(!r.is_open());
    }
    drop(rs);
    let a = std::fs::read(&paths[0]).unwrap();
    assert_eq!(a, std::fs::read(&paths[1]).unwrap());
    drop(here);
    assert_eq!(
        a,
        std::fs::read(&here_path).unwrap(),
        "a writer thread changed the bytes"
    );
    let (code, stdout, stderr) = out(cgrail().arg("replay").arg(&paths[0]));
    assert_eq!(code, 0, "{stdout}{stderr}");
}

/// Writes into memory, and fails once it holds `room` bytes (a full disk).
struct Full {
    bytes: std::io::Cursor<Vec<u8>>,
    room: usize,
}

impl std::io::Write for Full {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        if self.bytes.get_ref().len() + b.len() > self.room {
            return Err(std::io::Error::new(
                std::io::ErrorKind::StorageFull,
                "No space left on device",
            ));
        }
        self.bytes.write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Full {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.bytes.seek(to)
    }
}

/// A write that fails on the writer thread (the disk full after the first
/// chunk) comes back as the error of a later `reset` or of `finish`,
/// naming the file; nothing hangs or panics.
#[test]
fn a_failed_write_on_the_writer_thread_is_the_callers_error() {
    use cgrail::open::OpenEnded;
    use cgrail::record::outside::header;
    let cfg = Config::default();
    let w = Full {
        bytes: std::io::Cursor::new(Vec::new()),
        room: 16 << 10,
    };
    let p = Path::new("full.mcap");
    let mut r = Recorder::on_thread(
        w,
        p,
        header("writer", &cfg, 1).unwrap(),
        OpenEnded::new(&cfg, 1).unwrap(),
    )
    .unwrap();
    let mut failed = None;
    // 400 steps of float64 commands a trial: the first chunk closes at
    // 1 MiB, after about 40 trials, and its write fails.
    for k in 0..400u64 {
        if let Err(e) = r.reset(Reset::default()) {
            failed = Some((k, e));
            break;
        }
        for s in 0..400u32 {
            let a = f64::from(s) / 1000.0 + 0.1234567;
            if r.step(&[[a, -0.3, 0.2, 0.9], [0.1; 4]])
                .unwrap()
                .end
                .is_some()
            {
                break;
            }
        }
    }
    let (k, e) = failed.expect("a reset reports the failed write");
    assert!(
        k > 10,
        "it failed when the first chunk was written, not before: {k}"
    );
    let text = e.to_string();
    assert!(
        text.contains("full.mcap") && text.contains("No space left"),
        "{text}"
    );
    assert!(!r.is_open());
    assert!(
        r.finish().is_err() || !r.is_open(),
        "a second finish neither hangs nor panics"
    );
    drop(r);
}
