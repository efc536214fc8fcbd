//! Every reader's answer is right or refused.
//!
//! - `eval` on a damaged file: exit 2 as `replay`; `--partial` evaluates
//!   only states the intact trials check, and says so.
//! - A checkpoint altered with its CRC recomputed: `replay` compares every
//!   checkpoint with the re-executed state and names it; `doctor` exits 2
//!   on a checkpoint that does not restore.
//! - Hostile files (generated here, never committed): chunks that claim to
//!   decompress to 1 GiB, and 10 MB of nested records each claiming the
//!   rest of the file. Every reader finishes them in under 2 s of CPU time
//!   and 200 MB, measured with `/usr/bin/time -v`.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use cgrail::agent::System;
use cgrail::experiment::RunSpec;
use cgrail::record::scan::{self, Part};
use cgrail::record::writer::{compress_checkpoint, write_recording};
use cgrail::record::{self, Checkpoint, CheckpointPolicy, RecordPlan};

use crate::util::{TempDir, cgrail};

/// Trials of the recording used here, and the checkpoint spacing: chunks
/// 0..50, 50..100, 100..150, 150..200 and checkpoints at 50, 100, 150.
const TRIALS: u64 = 200;
const EVERY: u64 = 50;
const SEED: u64 = 7;

struct Fixture {
    _dir: TempDir,
    path: PathBuf,
    bytes: Vec<u8>,
    rec: record::Recording,
}

fn fixture() -> &'static Fixture {
    static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let dir = TempDir::new("readers-fixture");
        let plan = RecordPlan {
            spec: RunSpec {
                system: System::CGrail,
                seed: SEED,
                trials: TRIALS,
                config: Default::default(),
            },
            output: dir.path("run.mcap"),
            force: true,
            checkpoints: CheckpointPolicy {
                every: EVERY,
                budget_bytes: 1 << 40,
            },
        };
        record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        let bytes = std::fs::read(&plan.output).unwrap();
        let rec = record::read(&plan.output).unwrap();
        assert!(rec.is_complete());
        let cps: Vec<u64> = rec.checkpoints.iter().map(|c| c.trials).collect();
        assert_eq!(cps, vec![50, 100, 150]);
        Fixture {
            path: plan.output.clone(),
            _dir: dir,
            bytes,
            rec,
        }
    })
}

/// Run the binary; return (exit code, stdout, stderr).
fn run(args: &[&dyn AsRef<std::ffi::OsStr>]) -> (Option<i32>, String, String) {
    let o = cgrail().args(args).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[track_caller]
fn assert_code(got: &(Option<i32>, String, String), code: i32, what: &str) {
    assert_eq!(
        got.0,
        Some(code),
        "{what}: exit {:?}\nstdout: {}\nstderr: {}",
        got.0,
        got.1,
        got.2
    );
    assert!(!got.2.contains("panicked"), "{what}: {}", got.2);
}

/// The byte range of the `i`-th chunk of the fixture.
fn chunk(f: &Fixture, i: usize) -> std::ops::Range<usize> {
    let s = scan::scan(&f.bytes);
    let r = s.regions[s.chunks[i].region].range();
    r.start as usize..r.end as usize
}

// ---------------------------------------------------------------- item 3

#[test]
fn eval_refuses_a_damaged_file_and_partial_evaluates_only_states_the_file_checks() {
    let f = fixture();
    let dir = TempDir::new("readers-eval");
    // Cut in the middle of the third chunk: trials 100.. are lost.
    let cut = dir.path("cut.mcap");
    let third = chunk(f, 2);
    std::fs::write(&cut, &f.bytes[..(third.start + third.end) / 2]).unwrap();
    assert_eq!(record::read(&cut).unwrap().end(), 100);
    let e = run(&[&"eval", &cut, &"--episodes", &"1"]);
    assert_code(&e, 2, "eval of a cut file");
    eprintln!("eval of a cut file: {}", e.2);
    assert!(
        e.2.contains("--partial") && e.2.contains("100..200"),
        "{}",
        e.2
    );
    let e = run(&[&"eval", &cut, &"--episodes", &"1", &"--at", &"200"]);
    assert_code(&e, 2, "eval --at past the cut");
    // --partial: at the end of the intact trials, and it says so.
    let e = run(&[&"eval", &cut, &"--episodes", &"1", &"--partial"]);
    assert_code(&e, 0, "eval --partial");
    eprintln!("eval --partial: {}{}", e.2, e.1);
    assert!(e.1.contains("after 100 trials"), "{}", e.1);
    assert!(
        e.1.contains("partial") && e.1.contains("100..200"),
        "{}",
        e.1
    );
    let e = run(&[
        &"eval",
        &cut,
        &"--episodes",
        &"1",
        &"--partial",
        &"--at",
        &"150",
    ]);
    assert_code(&e, 2, "eval --partial --at past the cut");
    assert!(e.2.contains("--at 150"), "{}", e.2);
    // JSON says it too.
    let e = run(&[
        &"eval",
        &cut,
        &"--episodes",
        &"1",
        &"--partial",
        &"--format",
        &"json",
    ]);
    assert_code(&e, 0, "eval --partial --format json");
    let v: serde_json::Value = serde_json::from_str(&e.1).unwrap();
    assert!(v["partial"].as_str().unwrap().contains("100..200"), "{v}");

    // A damaged second chunk: trials 50..100 lost, 100..200 intact.
    let bad = dir.path("bad.mcap");
    let mut b = f.bytes.clone();
    let second = chunk(f, 1);
    b[(second.start + second.end) / 2] ^= 0x10;
    std::fs::write(&bad, &b).unwrap();
    let e = run(&[&"eval", &bad, &"--episodes", &"1"]);
    assert_code(&e, 2, "eval of a damaged file");
    assert!(e.2.contains("50..100"), "{}", e.2);
    for at in ["75", "100"] {
        let e = run(&[
            &"eval",
            &bad,
            &"--episodes",
            &"1",
            &"--partial",
            &"--at",
            &at,
        ]);
        assert_code(
            &e,
            2,
            &format!("eval --partial --at {at} (trial {at} - 1 lost)"),
        );
        eprintln!("eval --partial --at {at}: {}", e.2);
        assert!(e.2.contains(&format!("--at {at}")), "{}", e.2);
    }
    let e = run(&[
        &"eval",
        &bad,
        &"--episodes",
        &"1",
        &"--partial",
        &"--at",
        &"150",
    ]);
    assert_code(&e, 0, "eval --partial --at 150");
    assert!(e.1.contains("after 150 trials"), "{}", e.1);
    // --checkpoints --partial skips the checkpoint the lost trial 99 would check.
    let e = run(&[
        &"eval",
        &bad,
        &"--episodes",
        &"1",
        &"--partial",
        &"--checkpoints",
        &"--format",
        &"json",
    ]);
    assert_code(&e, 0, "eval --partial --checkpoints");
    let v: serde_json::Value = serde_json::from_str(&e.1).unwrap();
    let at: Vec<u64> = v["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["trials"].as_u64().unwrap())
        .collect();
    assert_eq!(at, vec![50, 150, 200]);
    // The undamaged file: as before, no partial note.
    let e = run(&[&"eval", &f.path, &"--episodes", &"1", &"--format", &"json"]);
    assert_code(&e, 0, "eval of the intact file");
    let v: serde_json::Value = serde_json::from_str(&e.1).unwrap();
    assert!(v["partial"].is_null(), "{v}");
}

// ---------------------------------------------------------------- item 5

/// The fixture rewritten, CRCs and all, with checkpoint `at`'s compressed
/// state replaced by `compressed`.
fn with_checkpoint(f: &Fixture, path: &Path, at: u64, compressed: Vec<u8>) {
    let cps: Vec<Checkpoint> = f
        .rec
        .checkpoints
        .iter()
        .map(|c| {
            let mut c = c.clone();
            if c.trials == at {
                c.compressed = compressed.clone();
            }
            c
        })
        .collect();
    write_recording(path, &f.rec.header, &f.rec.records, &cps).unwrap();
    // Every CRC checks: nothing but re-execution can tell.
    let bytes = std::fs::read(path).unwrap();
    assert!(scan::scan(&bytes).is_intact());
}

/// Checkpoint 100's state with one bit of the contexts stream's position
/// changed: it restores, and from it trial 100 draws another context.
fn forged_state(f: &Fixture) -> Vec<u8> {
    let cp = &f.rec.checkpoints[1];
    assert_eq!(cp.trials, 100);
    let mut state = cp.state(&f.path).unwrap();
    let digest = f.rec.record(99).unwrap().state_digest;
    // State = (system, seed, next trial, digest, streams, agent), postcard.
    let prefix = postcard::to_stdvec(&(System::CGrail, SEED, 100u64, digest)).unwrap();
    assert!(state.starts_with(&prefix));
    state[prefix.len()] ^= 0x02;
    let spec = &f.rec.header.spec;
    let exp = cgrail::experiment::Experiment::restore(spec, &state).unwrap();
    assert_eq!(exp.next_trial_index(), 100);
    state
}

#[test]
fn replay_compares_every_checkpoint_with_the_reexecuted_state_and_names_a_forged_one() {
    let f = fixture();
    let dir = TempDir::new("readers-forged");
    let forged = dir.path("forged.mcap");
    with_checkpoint(
        f,
        &forged,
        100,
        compress_checkpoint(&forged_state(f)).unwrap(),
    );
    // A whole replay re-executes through trial 100: the state differs.
    let r = run(&[&"replay", &forged]);
    assert_code(&r, 2, "replay of a forged checkpoint");
    eprintln!("replay of a forged checkpoint: {}{}", r.2, r.1);
    assert!(
        r.2.contains("checkpoint-00000100") && r.2.contains("damaged"),
        "{}",
        r.2
    );
    assert!(!r.1.contains("verified"), "{}", r.1);
    let r = run(&[&"replay", &forged, &"--json"]);
    let v: serde_json::Value = serde_json::from_str(&r.1).unwrap();
    assert_eq!(v["status"], "incomplete", "{v}");
    assert_eq!(v["divergence"], serde_json::Value::Null, "{v}");
    assert!(
        v["damage"].to_string().contains("checkpoint-00000100"),
        "{v}"
    );
    // --partial accepts it (every trial matched) and still names it.
    let r = run(&[&"replay", &forged, &"--partial"]);
    assert_code(&r, 0, "replay --partial of a forged checkpoint");
    assert!(r.2.contains("checkpoint-00000100"), "{}", r.2);
    // --from restores it, diverges, and finds out why instead of blaming the code.
    let r = run(&[&"replay", &forged, &"--from", &"120"]);
    assert_code(&r, 2, "replay --from after a forged checkpoint");
    eprintln!("replay --from 120: {}{}", r.2, r.1);
    assert!(
        r.2.contains("checkpoint-00000100") && !r.1.contains("diverged"),
        "{}\n{}",
        r.1,
        r.2
    );
    // eval --at at or after it: the same.
    let e = run(&[&"eval", &forged, &"--episodes", &"1", &"--at", &"120"]);
    assert_code(&e, 2, "eval --at after a forged checkpoint");
    eprintln!("eval --at 120: {}", e.2);
    assert!(e.2.contains("checkpoint-00000100"), "{}", e.2);
    // The original still verifies.
    assert_code(&run(&[&"replay", &f.path]), 0, "replay of the original");
}

#[test]
fn doctor_exits_2_and_replay_names_a_checkpoint_that_does_not_restore() {
    let f = fixture();
    let dir = TempDir::new("readers-unusable");
    let bad = dir.path("bad.mcap");
    with_checkpoint(f, &bad, 100, compress_checkpoint(b"not a state").unwrap());
    let d = run(&[&"doctor", &bad]);
    assert_code(&d, 2, "doctor with an unusable checkpoint");
    eprintln!("doctor: {}", d.1);
    assert!(d.1.contains("checkpoint-00000100"), "{}", d.1);
    assert!(!d.1.contains("nothing to do"), "{}", d.1);
    let d = run(&[&"doctor", &bad, &"--json"]);
    let v: serde_json::Value = serde_json::from_str(&d.1).unwrap();
    assert_eq!(v["intact"], false, "{v}");
    assert_eq!(v["usable_checkpoints"], serde_json::json!([50, 150]));
    // replay (from 0) reaches trial 100 and finds the checkpoint unusable.
    let r = run(&[&"replay", &bad]);
    assert_code(&r, 2, "replay with an unusable checkpoint");
    assert!(r.2.contains("checkpoint-00000100"), "{}", r.2);
    // --from 120 starts at the checkpoint before it instead.
    let r = run(&[&"replay", &bad, &"--from", &"120", &"--partial", &"--json"]);
    assert_code(&r, 0, "replay --from 120 --partial");
    let v: serde_json::Value = serde_json::from_str(&r.1).unwrap();
    assert_eq!(v["started_at"], 50, "{v}");
    assert_code(&run(&[&"doctor", &f.path]), 0, "doctor of the original");
}

// ---------------------------------------------------------------- item 4

/// The fixture up to (not including) its first chunk: magic, header,
/// metadata, the config attachment.
fn head(f: &Fixture) -> Vec<u8> {
    let s = scan::scan(&f.bytes);
    let first = s
        .regions
        .iter()
        .find(|r| r.part == Part::Chunk)
        .unwrap()
        .offset as usize;
    f.bytes[..first].to_vec()
}

fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_str(b: &mut Vec<u8>, s: &str) {
    put_u32(b, s.len() as u32);
    b.extend_from_slice(s.as_bytes());
}

/// 1 GiB of zeros, zstd-compressed (streaming: no 1 GiB buffer), and its CRC.
fn gib_of_zeros() -> &'static (Vec<u8>, u32) {
    static Z: std::sync::OnceLock<(Vec<u8>, u32)> = std::sync::OnceLock::new();
    Z.get_or_init(|| {
        let mut enc = zstd::stream::write::Encoder::new(Vec::new(), 1).unwrap();
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..1024 {
            std::io::Write::write_all(&mut enc, &zeros).unwrap();
        }
        // The CRC of 1 GiB of zeros by doubling (crc32fast's combine).
        let mut crc = crc32fast::Hasher::new();
        crc.update(&zeros);
        for _ in 0..10 {
            let c = crc.clone();
            crc.combine(&c);
        }
        (enc.finish().unwrap(), crc.finalize())
    })
}

/// Kind a: chunks whose zstd data decompresses to 1 GiB of zeros, with
/// the CRC of that, after a real head; no data end, summary or footer.
fn bomb_file(f: &Fixture, target: usize) -> Vec<u8> {
    const GIB: u64 = 1 << 30;
    let (data, crc) = gib_of_zeros();
    let mut b = head(f);
    let mut t = 0;
    while b.len() < target {
        let mut body = Vec::new();
        put_u64(&mut body, t);
        put_u64(&mut body, t + 99);
        put_u64(&mut body, GIB);
        put_u32(&mut body, *crc);
        put_str(&mut body, "zstd");
        put_u64(&mut body, data.len() as u64);
        body.extend_from_slice(data);
        b.push(0x06);
        put_u64(&mut b, body.len() as u64);
        b.extend_from_slice(&body);
        t += 100;
    }
    b
}

/// Kind a at the caps: chunks of zeros stating as many uncompressed bytes
/// as their compressed size allows (a zstd frame of 9.6 MB of zeros,
/// padded with a skippable frame to 8,200 bytes), with the CRC of that.
fn capped_file(f: &Fixture, target: usize) -> Vec<u8> {
    let n = 9_600_000usize;
    let zeros = vec![0u8; n];
    let mut data = zstd::bulk::compress(&zeros, 1).unwrap();
    let len = 8200usize;
    assert!(cgrail::record::caps::max_uncompressed(len as u64) >= n as u64);
    let pad = len - data.len() - 8;
    data.extend_from_slice(&0x184D_2A50u32.to_le_bytes());
    data.extend_from_slice(&(pad as u32).to_le_bytes());
    data.resize(len, 0);
    assert_eq!(zstd::stream::decode_all(&data[..]).unwrap().len(), n);
    let crc = crc32fast::hash(&zeros);
    let mut b = head(f);
    let mut t = 0;
    while b.len() < target {
        let mut body = Vec::new();
        put_u64(&mut body, t);
        put_u64(&mut body, t + 99);
        put_u64(&mut body, n as u64);
        put_u32(&mut body, crc);
        put_str(&mut body, "zstd");
        put_u64(&mut body, data.len() as u64);
        body.extend_from_slice(&data);
        b.push(0x06);
        put_u64(&mut b, body.len() as u64);
        b.extend_from_slice(&body);
        t += 100;
    }
    b
}

/// Kind b: after a real head, records nested to the end of the file, each
/// claiming all the bytes after it (attachments named as checkpoints, zstd
/// chunks and uncompressed chunks in turn), none of them intact. The file
/// is the head, every record's fixed part, then every record's last 4 bytes
/// (an attachment's CRC, a chunk's last data bytes), innermost first.
fn nested_file(f: &Fixture, target: usize) -> Vec<u8> {
    let mut b = head(f);
    let mut fixed: Vec<(usize, usize, bool)> = Vec::new(); // (start, len, attachment)
    let mut k = 0u64;
    while b.len() + 4 * fixed.len() < target {
        let start = b.len();
        let attachment = k.is_multiple_of(3);
        if attachment {
            b.push(0x09);
            put_u64(&mut b, 0); // record length, filled in below
            put_u64(&mut b, k);
            put_u64(&mut b, 0);
            put_str(&mut b, &format!("checkpoint-{k:08}"));
            put_str(&mut b, "application/x-cgrail-checkpoint+postcard+zstd");
            put_u64(&mut b, 0); // data length
        } else {
            b.push(0x06);
            put_u64(&mut b, 0);
            put_u64(&mut b, k);
            put_u64(&mut b, k);
            put_u64(&mut b, 0); // uncompressed size
            put_u32(&mut b, 0xdead_beef);
            put_str(&mut b, if k % 3 == 1 { "zstd" } else { "" });
            put_u64(&mut b, 0); // compressed size
        }
        fixed.push((start, b.len() - start, attachment));
        k += 1;
    }
    let total = b.len() + 4 * fixed.len();
    for (i, &(start, len, attachment)) in fixed.iter().enumerate() {
        // Record i ends before the last 4 bytes of the i records around it.
        let end = total - 4 * i;
        let record_len = (end - start - 9) as u64;
        let data_len = (end - start - len - if attachment { 4 } else { 0 }) as u64;
        b[start + 1..start + 9].copy_from_slice(&record_len.to_le_bytes());
        b[start + len - 8..start + len].copy_from_slice(&data_len.to_le_bytes());
        if !attachment {
            // The uncompressed size claims as much as the data.
            b[start + 25..start + 33].copy_from_slice(&data_len.to_le_bytes());
        }
    }
    b.resize(total, 0x5a);
    b
}

/// CPU seconds (user + system), peak resident memory (kB), exit code,
/// stderr and stdout of `cgrail args`.
fn measure(args: &[&dyn AsRef<std::ffi::OsStr>]) -> (f64, u64, Option<i32>, String, String) {
    let mut c = std::process::Command::new("/usr/bin/time");
    c.env_clear();
    c.env("PATH", std::env::var_os("PATH").unwrap_or_default());
    // Stopped after 30 s (the test then fails on the time it took).
    c.args(["-v", "timeout", "-k", "5", "30"])
        .arg(env!("CARGO_BIN_EXE_cgrail"))
        .args(args);
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let field = |name: &str| -> f64 {
        err.lines()
            .find_map(|l| l.trim().strip_prefix(name))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("no '{name}' in {err}"))
    };
    let cpu = field("User time (seconds):") + field("System time (seconds):");
    let rss = field("Maximum resident set size (kbytes):") as u64;
    let code = err
        .lines()
        .find_map(|l| l.trim().strip_prefix("Exit status:"))
        .and_then(|v| v.trim().parse().ok());
    assert!(
        code != Some(124) && code != Some(137) && !err.contains("terminated by signal"),
        "stopped after 30 s: {err}"
    );
    (
        cpu,
        rss,
        code,
        err,
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

#[test]
fn hostile_files_are_refused_by_every_reader_in_bounded_time_and_memory() {
    let f = fixture();
    let dir = TempDir::new("readers-hostile");
    let bomb = dir.path("bomb.mcap");
    let b = bomb_file(f, 1_700_000);
    assert!(b.len() < 1_800_000);
    std::fs::write(&bomb, &b).unwrap();
    let capped = dir.path("capped.mcap");
    std::fs::write(&capped, capped_file(f, 1_700_000)).unwrap();
    let nested = dir.path("nested.mcap");
    let n = nested_file(f, 10_000_000);
    assert!(n.len() >= 10_000_000 && n.len() < 10_100_000);
    std::fs::write(&nested, &n).unwrap();
    let out = dir.path("out.mcap");
    let mut report = String::new();
    for file in [&bomb, &capped, &nested] {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let cases: Vec<(&str, Vec<&dyn AsRef<std::ffi::OsStr>>)> = vec![
            ("doctor", vec![&"doctor", file]),
            ("replay", vec![&"replay", file]),
            ("summarize", vec![&"summarize", file]),
            ("export", vec![&"export", file, &"-o", &out, &"--force"]),
            ("eval", vec![&"eval", file, &"--episodes", &"1"]),
            ("diff", vec![&"diff", file, &f.path]),
            ("repair", vec![&"repair", file, &"-o", &out, &"--force"]),
            (
                "record --resume",
                vec![&"record", &"--resume", file, &"-o", &out, &"--force"],
            ),
        ];
        for (what, args) in cases {
            let _ = std::fs::remove_file(&out);
            let (cpu, rss, code, err, stdout) = measure(&args);
            report += &format!(
                "{name} {what}: {cpu:.2} s CPU, {} MB, exit {code:?}\n",
                rss / 1000
            );
            assert!(!err.contains("panicked"), "{name} {what}: {err}");
            assert!(cpu < 2.0, "{name} {what}: {cpu} s CPU\n{err}");
            assert!(rss < 200_000, "{name} {what}: {rss} kB\n{err}");
            if file == &nested {
                // Refused as a whole, by every reader.
                assert_eq!(code, Some(2), "{name} {what}: {err}");
                let out = if what == "doctor" { &stdout } else { &err };
                assert!(out.contains("refused"), "{name} {what}: {out}");
            } else if matches!(what, "doctor" | "replay" | "eval") {
                // Every chunk damaged, named as such: no trial is intact.
                assert_eq!(code, Some(2), "{name} {what}: {err}");
            } else if matches!(what, "summarize" | "export" | "diff") {
                // Nothing is intact, so there is nothing to compute: an
                // empty summary, export or diff would read as a result.
                assert_eq!(code, Some(2), "{name} {what}: {err}");
                assert!(err.contains("no intact trial"), "{name} {what}: {err}");
            } else {
                // Repair and resume rebuild the run from its intact head
                // (a real cgrail header and config) or refuse.
                assert!(matches!(code, Some(0) | Some(2)), "{name} {what}: {err}");
            }
        }
        if file == &bomb {
            let (_, stdout, _) = run(&[&"doctor", file]);
            assert!(
                stdout.contains("claims 1073741824 uncompressed bytes"),
                "{stdout}"
            );
        }
    }
    eprintln!("{report}");
}

#[test]
fn a_checkpoint_that_decompresses_to_1_gib_is_damaged_and_takes_no_such_memory() {
    let f = fixture();
    let dir = TempDir::new("readers-cpbomb");
    let bad = dir.path("cpbomb.mcap");
    with_checkpoint(f, &bad, 150, gib_of_zeros().0.clone());
    let mut report = String::new();
    let cases: Vec<(&str, Vec<&dyn AsRef<std::ffi::OsStr>>)> = vec![
        ("doctor", vec![&"doctor", &bad]),
        ("replay", vec![&"replay", &bad]),
        (
            "replay --from 160",
            vec![&"replay", &bad, &"--from", &"160"],
        ),
        ("eval", vec![&"eval", &bad, &"--episodes", &"1"]),
    ];
    for (what, args) in cases {
        let (cpu, rss, code, err, out) = measure(&args);
        report += &format!("{what}: {cpu:.2} s CPU, {} MB, exit {code:?}\n", rss / 1000);
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(rss < 200_000, "{what}: {rss} kB\n{err}");
        assert_eq!(code, Some(2), "{what}: {err}");
        assert!(
            format!("{out}{err}").contains("checkpoint-00000150"),
            "{what}: {out}{err}"
        );
    }
    let (_, out, _) = run(&[&"doctor", &bad]);
    assert!(out.contains("holds more than"), "{out}");
    eprintln!("{report}");
}

#[test]
fn every_checkpoint_state_fits_the_cap_derived_from_the_record_before_it() {
    let dir = TempDir::new("readers-state-cap");
    for system in [System::CGrail, System::CTransfer] {
        let plan = RecordPlan {
            spec: RunSpec {
                system,
                seed: 3,
                trials: 300,
                config: Default::default(),
            },
            output: dir.path("run.mcap"),
            force: true,
            checkpoints: CheckpointPolicy {
                every: 100,
                budget_bytes: 1 << 40,
            },
        };
        record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        let rec = record::read(&plan.output).unwrap();
        assert_eq!(rec.checkpoints.len(), 2);
        for c in &rec.checkpoints {
            let r = rec.record(c.trials - 1).unwrap();
            let cap = cgrail::record::caps::max_state_bytes(
                r.goal_contexts.len() as u64 + r.discovered_goals.len() as u64,
                u64::from(r.contexts_total),
                u64::from(r.experts_total),
                u64::from(rec.header.spec.config.agent.im_window),
            );
            let state = rec.checkpoint_state(c).unwrap();
            assert_eq!(state, c.state(&plan.output).unwrap());
            assert!(
                state.len() as u64 <= cap,
                "{system}: {} > {cap}",
                state.len()
            );
            eprintln!(
                "{system} checkpoint {}: state {} bytes, cap {cap}",
                c.trials,
                state.len()
            );
        }
    }
}
