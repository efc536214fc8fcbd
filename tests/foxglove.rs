//! The MCAP reader Foxglove is built on (`@mcap/core`'s indexed reader,
//! with `@mcap/support`'s decompressors and `@mcap/nodejs`'s file reader;
//! `tests/mcap-ts/read.mjs`) reads every kind of file cgrail writes: a
//! recording with checkpoints, a Foxglove export with trajectories, a
//! repaired file, a resumed one. Every message through `readMessages` with
//! CRC validation, in log-time order, as many per topic as cgrail's own
//! reader finds. `.ci/run` installs the packages (`npm ci` in
//! `tests/mcap-ts`) and sets `CGRAIL_REQUIRE_TS_READER=1`, so the test is
//! required in CI; elsewhere it is skipped with a message when Node or the
//! packages are missing. A recording of format 3, written without message
//! indexes, is refused by that reader: the reason format 4 writes them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::util::{TempDir, cgrail, succeed};

fn reader_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/mcap-ts")
}

/// Is the TypeScript reader installed? Panics in CI, where it must be.
fn available() -> bool {
    let node = Command::new("node").arg("--version").output();
    let installed = reader_dir().join("node_modules/@mcap/core").is_dir();
    let ok = node.is_ok_and(|o| o.status.success()) && installed;
    if !ok {
        assert!(
            std::env::var_os("CGRAIL_REQUIRE_TS_READER").is_none(),
            "CGRAIL_REQUIRE_TS_READER is set but node or tests/mcap-ts/node_modules is missing \
             (run `npm ci --prefix tests/mcap-ts`)"
        );
        eprintln!(
            "skipped: the TypeScript MCAP reader is not installed (needs node and \
             `npm ci --prefix tests/mcap-ts`)"
        );
    }
    ok
}

/// What `read.mjs` says of `file`, or its error.
fn ts_read(file: &Path) -> Result<Value, String> {
    let out = Command::new("node")
        .arg(reader_dir().join("read.mjs"))
        .arg(file)
        .output()
        .unwrap();
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    Ok(serde_json::from_slice(&out.stdout).unwrap())
}

/// Messages per topic as the Rust MCAP reader streams them.
fn topics_of(file: &Path) -> BTreeMap<String, u64> {
    let bytes = std::fs::read(file).unwrap();
    let mut topics = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        *topics.entry(m.unwrap().channel.topic.clone()).or_default() += 1;
    }
    topics
}

fn assert_reads(file: &Path, topics: &BTreeMap<String, u64>) -> Value {
    let v = ts_read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let got: BTreeMap<String, u64> = v["topics"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, n)| (k.clone(), n.as_u64().unwrap()))
        .collect();
    assert_eq!(&got, topics, "{}: messages per topic", file.display());
    assert_eq!(v["ordered"], true, "{}: log-time order", file.display());
    v
}

#[test]
fn foxglove_s_reader_reads_every_file_cgrail_writes() {
    if !available() {
        return;
    }
    let t = TempDir::new("foxglove-ts");
    let rec = t.path("run.mcap");
    succeed(
        cgrail()
            .args(["record", "--trials", "3000", "--seed", "5"])
            .args(["--checkpoint-every", "1000", "-o"])
            .arg(&rec),
    );
    let read = cgrail::record::read(&rec).unwrap();
    let v = assert_reads(
        &rec,
        &BTreeMap::from([("/trial".into(), read.records.len() as u64)]),
    );
    assert_eq!(read.records.len(), 3000);
    assert_eq!(v["profile"], "cgrail");
    assert_eq!(
        v["attachments"],
        serde_json::json!(["config.toml", "checkpoint-00001000", "checkpoint-00002000"])
    );
    assert_eq!(
        v["metadata"],
        serde_json::json!(["cgrail", "cgrail.provenance"])
    );

    // The Foxglove copy, with two trials drawn in 3D.
    let copy = t.path("run.foxglove.mcap");
    succeed(
        cgrail()
            .arg("export")
            .arg(&rec)
            .args(["--trajectories-every", "1500", "-o"])
            .arg(&copy),
    );
    let topics = topics_of(&copy);
    assert_eq!(topics["/trial"], 3000);
    assert!(topics.len() >= 4, "{topics:?}");
    let v = assert_reads(&copy, &topics);
    assert_eq!(v["profile"], "cgrail-export");

    // A repaired file: a chunk damaged, then rebuilt by re-execution.
    let bytes = std::fs::read(&rec).unwrap();
    let s = cgrail::record::scan::scan(&bytes);
    let chunk = s
        .regions
        .iter()
        .find(|r| r.part == cgrail::record::scan::Part::Chunk && r.offset > 10_000)
        .unwrap();
    let mut bad = bytes.clone();
    bad[(chunk.offset + chunk.len / 2) as usize] ^= 0x10;
    let damaged = t.path("damaged.mcap");
    std::fs::write(&damaged, &bad).unwrap();
    let fixed = t.path("fixed.mcap");
    succeed(cgrail().arg("repair").arg(&damaged).arg("-o").arg(&fixed));
    assert!(
        std::fs::read(&fixed).unwrap() == bytes,
        "repair rebuilds the bytes"
    );
    assert_reads(&fixed, &BTreeMap::from([("/trial".into(), 3000)]));

    // A resumed file: cut inside the third chunk, resumed from a checkpoint.
    let cut = t.path("cut.mcap");
    std::fs::write(&cut, &bytes[..(chunk.offset + chunk.len / 2) as usize]).unwrap();
    let resumed = t.path("resumed.mcap");
    succeed(
        cgrail()
            .args(["record", "--resume"])
            .arg(&cut)
            .arg("-o")
            .arg(&resumed),
    );
    assert!(
        std::fs::read(&resumed).unwrap() == bytes,
        "resume gives the uncut bytes"
    );
    assert_reads(&resumed, &BTreeMap::from([("/trial".into(), 3000)]));

    // An outside agent's recording (format 5) and its Foxglove copy with
    // trajectories re-simulated from its commands.
    let outside =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/outside/sweep-seed0.mcap");
    assert_reads(&outside, &BTreeMap::from([("/trial".into(), 120)]));
    let copy = t.path("outside.foxglove.mcap");
    succeed(
        cgrail()
            .arg("export")
            .arg(&outside)
            .arg("-o")
            .arg(&copy)
            .args(["--trajectories", "0,1,119"]),
    );
    assert_reads(&copy, &topics_of(&copy));
}

#[test]
fn foxglove_s_reader_refuses_a_recording_without_message_indexes() {
    // Format 3 (fixtures/v3) has none: the reason format 4 writes them.
    if !available() {
        return;
    }
    let old = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/v3/c-grail-seed0.mcap");
    let err = ts_read(&old).unwrap_err();
    assert!(err.contains("without message indexes"), "{err}");
}
