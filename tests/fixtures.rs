//! `fixtures/`: recordings made by this version of cgrail with the debug
//! build (see `fixtures/README.md` for the command). Every one must replay
//! exactly with the test build here — in CI `cargo test --release`, so the
//! release build replays what the debug build wrote, which catches any
//! optimisation-dependent arithmetic — and, when `CGRAIL_RELEASE_BIN`
//! points at another binary, with that too; and be summarised without a
//! warning.
//! A recording of an older format version is refused with a message that
//! says which version wrote it and what to do.

use std::path::PathBuf;

use crate::util::{TempDir, cgrail, succeed};

fn fixtures() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    v.sort();
    assert_eq!(v.len(), 4, "one fixture per system in {}", dir.display());
    v
}

#[test]
fn fixtures_replay_exactly_with_the_test_build() {
    for f in fixtures() {
        let out = cgrail().arg("replay").arg(&f).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{} no longer replays: the learning dynamics changed. If on purpose, run .ci/regen-golden and add a CHANGELOG line.\n{}{}",
            f.display(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn fixtures_replay_exactly_with_the_release_build() {
    let Some(bin) = std::env::var_os("CGRAIL_RELEASE_BIN") else {
        // `cargo test --release` (CI's command) tests the release build
        // itself: the test above replays the debug build's fixtures with it.
        assert!(
            std::env::var_os("CI").is_none() || !cfg!(debug_assertions),
            "CI must check the release build: run `cargo test --release` (see .ci/run) or set CGRAIL_RELEASE_BIN"
        );
        eprintln!(
            "skipped: set CGRAIL_RELEASE_BIN=target/release/cgrail to check the release build"
        );
        return;
    };
    let test_bin = PathBuf::from(env!("CARGO_BIN_EXE_cgrail"));
    if std::fs::canonicalize(&bin).ok() == std::fs::canonicalize(&test_bin).ok() {
        eprintln!(
            "CGRAIL_RELEASE_BIN is the test build (`cargo test --release`): the test above replayed the fixtures with it"
        );
        return;
    }
    for f in fixtures() {
        let out = std::process::Command::new(&bin)
            .arg("replay")
            .arg(&f)
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "the release build does not reproduce {}:\n{}{}",
            f.display(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn fixtures_summarize_without_warnings() {
    let out = succeed(
        cgrail()
            .arg("summarize")
            .args(fixtures())
            .args(["--format", "json"]),
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    let systems: Vec<&str> = runs.iter().map(|r| r["system"].as_str().unwrap()).collect();
    assert_eq!(
        systems,
        ["bandit", "c-grail", "c-transfer", "smart-c-bandit"]
    );
    for r in runs {
        assert!(r["warning"].is_null(), "{r}");
        assert_eq!(r["trials"], r["requested"]);
        assert!(r["learning_steps"].as_u64().unwrap() > 0);
    }
}

#[test]
fn a_recording_of_an_older_format_version_is_refused_clearly() {
    let t = TempDir::new("fixtures-old");
    let f = &fixtures()[0];
    let rec = cgrail::record::read(f).unwrap();
    let mut header = rec.header.clone();
    header.format_version = 0;
    let old = t.path("old.mcap");
    cgrail::record::write_recording(&old, &header, &rec.records, &rec.checkpoints).unwrap();
    for cmd in ["replay", "summarize"] {
        let out = cgrail().arg(cmd).arg(&old).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("old format version 0"), "{cmd}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
