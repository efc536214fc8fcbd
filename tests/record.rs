//! The recording format through the library: readers on cut and damaged
//! files, resume, the writer's determinism.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use cgrail::agent::System;
use cgrail::experiment::{RunSpec, TrialRecord};
use cgrail::record::{self, CheckpointPolicy, RecordPlan, ResumePlan};

use crate::util::TempDir;

pub const TRIALS: u64 = 400;
pub const EVERY: u64 = 100;

pub fn spec(seed: u64) -> RunSpec {
    RunSpec {
        system: System::CGrail,
        seed,
        trials: TRIALS,
        config: Default::default(),
    }
}

pub fn policy() -> CheckpointPolicy {
    CheckpointPolicy {
        every: EVERY,
        budget_bytes: 1 << 40,
    }
}

fn record_to(path: &Path, spec: &RunSpec) -> Vec<u8> {
    record_with(path, spec, policy())
}

fn record_with(path: &Path, spec: &RunSpec, checkpoints: CheckpointPolicy) -> Vec<u8> {
    let plan = RecordPlan {
        spec: spec.clone(),
        output: path.to_path_buf(),
        force: true,
        checkpoints,
    };
    let report = record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
    assert_eq!(report.trials, spec.trials);
    assert!(!report.interrupted);
    std::fs::read(path).unwrap()
}

/// The records an uncut run of `spec` produces, without any file.
fn direct_records(spec: &RunSpec) -> Vec<TrialRecord> {
    let mut v: Vec<TrialRecord> = Vec::new();
    cgrail::experiment::run(spec, &mut v).unwrap();
    v
}

#[test]
fn a_recording_reads_back_as_the_run_it_recorded() {
    let dir = TempDir::new("record-roundtrip");
    let s = spec(3);
    record_to(&dir.path("a.mcap"), &s);
    let r = record::read(&dir.path("a.mcap")).unwrap();
    assert_eq!(r.header.spec, s);
    assert_eq!(r.header.checkpoints, policy());
    assert!(r.is_complete(), "{:?}", r.warning());
    assert_eq!(r.records, direct_records(&s));
    let cps: Vec<u64> = r.checkpoints.iter().map(|c| c.trials).collect();
    assert_eq!(cps, vec![100, 200, 300]);
}

#[test]
fn checkpoints_restore_to_the_recorded_trials() {
    let dir = TempDir::new("record-checkpoints");
    let s = spec(4);
    record_to(&dir.path("a.mcap"), &s);
    let r = record::read(&dir.path("a.mcap")).unwrap();
    let c = r.checkpoint_at_or_before(250).unwrap();
    assert_eq!(c.trials, 200);
    let mut exp = cgrail::experiment::Experiment::restore(&s, &c.state(&r.path).unwrap()).unwrap();
    assert_eq!(exp.next_trial_index(), 200);
    for t in 200..260 {
        assert_eq!(exp.step_trial(), r.records[t]);
    }
}

/// Every prefix of a recording must read as a prefix of its trials (or be
/// refused with an error), never panic, and say that it was cut.
#[test]
fn a_cut_file_yields_its_intact_prefix_at_every_offset() {
    let dir = TempDir::new("record-cuts");
    let bytes = record_to(&dir.path("a.mcap"), &spec(5));
    let full = record::read_bytes(Path::new("a.mcap"), &bytes)
        .unwrap()
        .records;
    let mut last_intact = 0;
    let mut seen_ok = 0;
    let step = (bytes.len() / 400).max(1);
    let offsets = (0..bytes.len())
        .step_by(step)
        .chain(bytes.len() - 64..bytes.len());
    for cut in offsets {
        match record::read_bytes(Path::new("cut.mcap"), &bytes[..cut]) {
            Ok(r) => {
                seen_ok += 1;
                let n = r.records.len();
                assert_eq!(r.records[..], full[..n], "cut at {cut}");
                assert!(
                    n >= last_intact,
                    "a longer prefix lost trials (cut at {cut})"
                );
                last_intact = n;
                if n < full.len() {
                    let w = r.warning().expect("a cut file warns");
                    assert!(w.contains("truncated"), "{w}");
                    assert!(!r.damage.is_empty(), "cut at {cut} not noticed");
                }
            }
            Err(e) => {
                // Only a cut before the metadata may be refused.
                assert!(cut < 2048, "cut at {cut}: {e}");
                assert!(e.to_string().contains("cgrail recording"), "{e}");
            }
        }
    }
    assert!(seen_ok > 300);
    assert!(
        last_intact > full.len() * 9 / 10,
        "prefixes end at {last_intact}"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]
    /// A flipped byte is either refused, or costs at most the trials of
    /// the record it hit: no decoded trial may differ from the original,
    /// and the file is reported damaged.
    #[test]
    fn a_flipped_byte_never_yields_a_wrong_trial(pos in 0.0f64..1.0, xor in 1u8..=255) {
        let (bytes, full) = flip_fixture();
        let mut b = bytes.clone();
        let i = ((pos * b.len() as f64) as usize).min(b.len() - 1);
        b[i] ^= xor;
        if let Ok(r) = record::read_bytes(Path::new("flipped.mcap"), &b) {
            for rec in &r.records {
                proptest::prop_assert_eq!(rec, &full[rec.trial as usize], "flip at {}", i);
            }
            proptest::prop_assert!(r.is_damaged(), "flip at {} not noticed", i);
        }
    }
}

fn flip_fixture() -> &'static (Vec<u8>, Vec<TrialRecord>) {
    static F: std::sync::OnceLock<(Vec<u8>, Vec<TrialRecord>)> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let dir = TempDir::new("record-flips");
        let mut s = spec(6);
        s.trials = 200;
        let bytes = record_to(&dir.path("a.mcap"), &s);
        let full = record::read_bytes(Path::new("a.mcap"), &bytes)
            .unwrap()
            .records;
        (bytes, full)
    })
}

#[test]
fn bad_input_is_a_one_line_error() {
    let dir = TempDir::new("record-bad-input");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.mcap", vec![], "empty"),
        (
            "random.mcap",
            (0..5000u32).map(|i| (i * 7919 % 251) as u8).collect(),
            "not an MCAP file",
        ),
        ("magic.mcap", mcap::MAGIC.to_vec(), "cgrail recording"),
    ];
    for (name, bytes, needle) in cases {
        let p = dir.path(name);
        std::fs::write(&p, bytes).unwrap();
        let err = record::read(&p).unwrap_err();
        assert!(
            matches!(&err, cgrail::Error::NotRecording { path, .. } if *path == p),
            "{name}: {err:?}"
        );
        let e = err.to_string();
        assert!(e.contains(needle), "{name}: {e}");
        assert!(!e.contains('\n'), "{name}: {e}");
    }
    // Another program's MCAP file.
    let p = dir.path("other.mcap");
    {
        let f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .compression_threads(0)
            .create(f)
            .unwrap();
        w.finish().unwrap();
    }
    let err = record::read(&p).unwrap_err();
    assert!(matches!(err, cgrail::Error::NotRecording { .. }), "{err:?}");
    let e = err.to_string();
    assert!(
        e.contains("profile 'ros2'") && e.contains("not a cgrail recording"),
        "{e}"
    );
    // A newer format version.
    let p = dir.path("newer.mcap");
    let mut h = record::RecordingHeader::new(&spec(0), policy());
    h.format_version = record::schema::NEWEST_READABLE + 1;
    record::write_recording(&p, &h, &[], &[]).unwrap();
    let err = record::read(&p).unwrap_err();
    let newer = record::schema::NEWEST_READABLE + 1;
    assert!(
        matches!(&err, cgrail::Error::OtherVersion { format, .. } if *format == newer),
        "{err:?}"
    );
    assert!(err.to_string().contains("upgrade cgrail"), "{err}");
}

#[test]
fn resume_of_a_cut_file_equals_the_uncut_file() {
    let dir = TempDir::new("record-resume");
    let s = spec(7);
    let uncut = record_to(&dir.path("uncut.mcap"), &s);
    // Cut before the first checkpoint, between checkpoints, and near the end.
    for frac in [0.1, 0.45, 0.97] {
        let cut = (uncut.len() as f64 * frac) as usize;
        let input = dir.path("run.mcap.tmp");
        std::fs::write(&input, &uncut[..cut]).unwrap();
        let plan = ResumePlan {
            input: input.clone(),
            output: None,
            trials: None,
            force: false,
        };
        let report = record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        assert_eq!(report.output, dir.path("run.mcap"));
        let resumed = std::fs::read(dir.path("run.mcap")).unwrap();
        assert!(
            resumed == uncut,
            "resume of a cut at {frac} differs from the uncut file"
        );
        assert!(!input.exists(), "the .tmp input is removed after a resume");
        std::fs::remove_file(dir.path("run.mcap")).unwrap();
    }
}

#[test]
fn an_interrupted_run_is_valid_and_resumes_to_the_uncut_file() {
    let dir = TempDir::new("record-interrupt");
    let s = spec(8);
    let uncut = record_to(&dir.path("uncut.mcap"), &s);
    let stop = AtomicBool::new(false);
    let plan = RecordPlan {
        spec: s.clone(),
        output: dir.path("int.mcap"),
        force: false,
        checkpoints: policy(),
    };
    let report = record::record(&plan, &stop, &mut |done, _| {
        if done == 250 {
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    })
    .unwrap();
    assert!(report.interrupted);
    assert_eq!(report.trials, 250);
    let r = record::read(&dir.path("int.mcap")).unwrap();
    assert!(r.damage.is_empty());
    assert!(
        r.warning().unwrap().contains("250 of 400"),
        "{:?}",
        r.warning()
    );
    assert_eq!(r.checkpoints.last().unwrap().trials, 250);
    let plan = ResumePlan {
        input: dir.path("int.mcap"),
        output: None,
        trials: None,
        force: false,
    };
    let report = record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
    assert_eq!(report.resumed_from, Some(250));
    assert!(std::fs::read(dir.path("int.mcap")).unwrap() == uncut);
}

#[test]
fn resume_refuses_a_complete_file_and_extends_with_more_trials() {
    let dir = TempDir::new("record-extend");
    let mut s = spec(9);
    s.trials = 150;
    record_to(&dir.path("short.mcap"), &s);
    let mut plan = ResumePlan {
        input: dir.path("short.mcap"),
        output: Some(dir.path("long.mcap")),
        trials: None,
        force: false,
    };
    let e = record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("nothing to resume"), "{e}");
    plan.trials = Some(TRIALS);
    record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
    let uncut = record_to(&dir.path("uncut.mcap"), &spec(9));
    assert!(std::fs::read(dir.path("long.mcap")).unwrap() == uncut);
}

#[test]
fn record_never_overwrites_without_force() {
    let dir = TempDir::new("record-force");
    std::fs::write(dir.path("a.mcap"), b"precious").unwrap();
    let plan = RecordPlan {
        spec: spec(0),
        output: dir.path("a.mcap"),
        force: false,
        checkpoints: policy(),
    };
    let e = record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap_err();
    assert!(
        matches!(&e, cgrail::Error::Exists { path, cut: false } if *path == dir.path("a.mcap")),
        "{e}"
    );
    assert!(
        !e.to_string().contains("--"),
        "the library names no flag: {e}"
    );
    assert_eq!(std::fs::read(dir.path("a.mcap")).unwrap(), b"precious");
    assert!(!dir.path("a.mcap.tmp").exists());
    // A cut recording's temporary file: the same refusal, saying so.
    std::fs::rename(dir.path("a.mcap"), dir.path("a.mcap.tmp")).unwrap();
    let e = record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap_err();
    assert!(matches!(&e, cgrail::Error::Exists { cut: true, .. }), "{e}");
    assert_eq!(std::fs::read(dir.path("a.mcap.tmp")).unwrap(), b"precious");
}

#[test]
fn checkpoints_stop_at_the_budget_and_resume_still_equals_uncut() {
    let dir = TempDir::new("record-budget");
    let s = spec(10);
    // Measure one checkpoint, then allow room for two.
    let all = record_to(&dir.path("all.mcap"), &s);
    let r = record::read_bytes(Path::new("all.mcap"), &all).unwrap();
    let sizes: Vec<u64> = r
        .checkpoints
        .iter()
        .map(|c| c.compressed.len() as u64)
        .collect();
    let budget = CheckpointPolicy {
        every: EVERY,
        budget_bytes: sizes[0] + sizes[1],
    };
    let uncut = record_with(&dir.path("uncut.mcap"), &s, budget);
    let r = record::read_bytes(Path::new("uncut.mcap"), &uncut).unwrap();
    let kept: Vec<u64> = r.checkpoints.iter().map(|c| c.trials).collect();
    assert_eq!(kept, vec![100, 200]);
    assert_eq!(
        r.records,
        record::read_bytes(Path::new("all.mcap"), &all)
            .unwrap()
            .records
    );
    // Cut past the last checkpoint the budget allowed: resume starts at 200
    // and must not add the checkpoint at 300.
    // (The last chunk holds the trials after 200 and is over 3 kB.)
    let cut = &uncut[..uncut.len() - 3000];
    std::fs::write(dir.path("cut.mcap"), cut).unwrap();
    let plan = ResumePlan {
        input: dir.path("cut.mcap"),
        output: Some(dir.path("resumed.mcap")),
        trials: None,
        force: false,
    };
    let report = record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
    assert_eq!(report.resumed_from, Some(200));
    assert!(std::fs::read(dir.path("resumed.mcap")).unwrap() == uncut);
}

#[test]
fn resume_refuses_a_cut_file_this_build_does_not_reproduce() {
    let dir = TempDir::new("record-resume-mismatch");
    record_to(&dir.path("a.mcap"), &spec(11));
    // An unfinished file (260 of 400 trials) whose trial 255, after its last
    // checkpoint (200), differs from what this build computes.
    let r = record::read(&dir.path("a.mcap")).unwrap();
    let mut records = r.records[..260].to_vec();
    records[255].steps += 1;
    let cps: Vec<_> = r
        .checkpoints
        .iter()
        .filter(|c| c.trials <= 200)
        .cloned()
        .collect();
    let cut = dir.path("cut.mcap");
    record::write_recording(&cut, &r.header, &records, &cps).unwrap();
    let plan = ResumePlan {
        input: cut,
        output: Some(dir.path("out.mcap")),
        trials: None,
        force: false,
    };
    let e = record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("differs from the cut recording at trial 255, field `steps`"),
        "{e}"
    );
    assert!(!dir.path("out.mcap").exists());
    assert!(!dir.path("out.mcap.tmp").exists());
}
