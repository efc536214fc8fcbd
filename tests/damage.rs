//! Before the damage-aware readers, a flipped bit inside a checkpoint
//! ended the readable prefix although the later chunks were intact, and
//! `cgrail replay` exited 0 ("verified", with a warning) on 59 of 60
//! damaged files.
//!
//! Here one bit is flipped at sampled offsets of every region of a small
//! recording (header, metadata, each chunk, each attachment, data end,
//! summary, footer, both magics), and the file is cut at every record
//! boundary and in the middle of every record. For each damaged file:
//! nothing panics; the reader keeps every trial and checkpoint that lies
//! outside the damaged record (and no trial it returns differs from the
//! original); replay never says `verified`; doctor names the damaged part;
//! repair gives back the original bytes whenever the header and config are
//! intact (and otherwise refuses rather than write anything else).

use std::ops::Range;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use cgrail::agent::System;
use cgrail::experiment::{RunSpec, TrialRecord};
use cgrail::record::scan::{self, Part, Region};
use cgrail::record::{self, CheckpointPolicy, RecordPlan};
use cgrail::replay::{self, ReplayPlan, Status};

use crate::util::{TempDir, cgrail};

/// Run the binary with `args`, assert its exit code (naming `what` and its
/// stderr on failure), and return its output.
fn expect(code: i32, what: &str, args: &[&dyn AsRef<std::ffi::OsStr>]) -> std::process::Output {
    let o = cgrail().args(args).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(code),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Trials of the recording damaged here.
const TRIALS: u64 = 200;
/// Trials between checkpoints: 4 chunks and 3 checkpoints.
const EVERY: u64 = 50;

struct Fixture {
    bytes: Vec<u8>,
    records: Vec<TrialRecord>,
    checkpoints: Vec<u64>,
    regions: Vec<Region>,
    /// Trial range of each chunk region, by region offset.
    chunk_trials: Vec<(Range<u64>, Range<u64>)>,
}

/// The fixture's run (C-GRAIL, seed 12, `TRIALS` trials, a checkpoint every
/// `EVERY`), recorded to `output`.
fn fixture_plan(output: std::path::PathBuf) -> RecordPlan {
    RecordPlan {
        spec: RunSpec {
            system: System::CGrail,
            seed: 12,
            trials: TRIALS,
            config: Default::default(),
        },
        output,
        force: true,
        checkpoints: CheckpointPolicy {
            every: EVERY,
            budget_bytes: 1 << 40,
        },
    }
}

fn fixture() -> &'static Fixture {
    static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let dir = TempDir::new("damage-fixture");
        let plan = fixture_plan(dir.path("a.mcap"));
        record::record(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
        let bytes = std::fs::read(&plan.output).unwrap();
        let r = record::read_bytes(Path::new("a.mcap"), &bytes).unwrap();
        assert!(r.is_complete());
        let s = scan::scan(&bytes);
        assert!(s.is_intact());
        let chunk_trials = s
            .chunks
            .iter()
            .map(|c| {
                let reg = &s.regions[c.region];
                (
                    reg.range(),
                    c.header.message_start_time..c.header.message_end_time + 1,
                )
            })
            .collect::<Vec<_>>();
        assert_eq!(chunk_trials.len(), 4, "{:?}", s.regions);
        Fixture {
            checkpoints: r.checkpoints.iter().map(|c| c.trials).collect(),
            records: r.records,
            regions: s.regions,
            chunk_trials,
            bytes,
        }
    })
}

impl Fixture {
    fn region_of(&self, offset: u64) -> &Region {
        self.regions
            .iter()
            .find(|r| r.range().contains(&offset))
            .unwrap()
    }

    /// The trials a reader may lose when byte `offset` is damaged: those of
    /// the chunk holding it.
    fn may_lose(&self, offset: u64) -> Range<u64> {
        self.chunk_trials
            .iter()
            .find(|(bytes, _)| bytes.contains(&offset))
            .map_or(0..0, |(_, t)| t.clone())
    }

    /// Is `offset` in the header or the metadata (which have no CRC)?
    fn in_metadata(&self, offset: u64) -> bool {
        matches!(self.region_of(offset).part, Part::Metadata(_))
    }

    /// Before the config attachment: the only place whose damage may make
    /// the file unreadable.
    fn in_head(&self, offset: u64) -> bool {
        matches!(
            self.region_of(offset).part,
            Part::Magic | Part::Header | Part::Metadata(_)
        )
    }
}

/// A few offsets of every region: its framing, its interior, its end.
fn sampled_offsets(f: &Fixture) -> Vec<u64> {
    let mut v = Vec::new();
    for r in &f.regions {
        let (a, n) = (r.offset, r.len);
        if n <= 32 {
            v.extend(a..a + n);
            continue;
        }
        v.extend(a..a + 12); // opcode, length, the first fields
        v.extend((1..8).map(|k| a + 12 + (n - 14) * k / 8)); // interior
        v.extend([a + n - 2, a + n - 1]);
    }
    v.sort_unstable();
    v.dedup();
    v
}

/// The index of `bytes` says what the whole reading says (or fails with
/// its error), and its chunks stream exactly the reading's records, in
/// order; returns the reading.
fn check_index(bytes: &[u8], what: &str) -> cgrail::Result<record::Recording> {
    let path = Path::new("damaged.mcap");
    let read = record::read_bytes(path, bytes);
    let index = record::read_index(path, bytes);
    let (r, ix) = match (read, index) {
        (Ok(r), Ok(ix)) => (r, ix),
        (Err(a), Err(b)) => {
            assert_eq!(a.to_string(), b.to_string(), "{what}");
            return Err(a);
        }
        (a, b) => panic!("{what}: read {:?}, index {:?}", a.err(), b.err()),
    };
    assert_eq!(ix.header, r.header, "{what}");
    assert_eq!(ix.trials, r.trials(), "{what}");
    assert_eq!(ix.expected, r.expected, "{what}");
    assert_eq!(ix.lost, r.lost, "{what}");
    assert_eq!(ix.intact, r.intact(), "{what}");
    assert_eq!(ix.damage, r.damage, "{what}");
    assert_eq!(ix.warning(), r.warning(), "{what}");
    assert_eq!(ix.chunks.iter().map(|c| c.count).sum::<u64>(), ix.trials);
    let mut streamed: Vec<TrialRecord> = Vec::new();
    for chunk in ix.trials_in(bytes) {
        let chunk = chunk.unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(!chunk.is_empty(), "{what}");
        streamed.extend(chunk);
    }
    assert!(streamed == r.records, "{what}: streamed trials differ");
    Ok(r)
}

/// What every reader must do with damaged bytes; returns the recording if
/// it was readable.
fn check_read(
    f: &Fixture,
    bytes: &[u8],
    what: &str,
    may_lose: Range<u64>,
) -> Option<record::Recording> {
    let r = check_index(bytes, what).ok()?;
    // No trial differs from the original, and none outside the damage is lost.
    for rec in &r.records {
        assert_eq!(
            *rec, f.records[rec.trial as usize],
            "{what}: trial {}",
            rec.trial
        );
    }
    let held: Vec<u64> = r.records.iter().map(|x| x.trial).collect();
    let want: Vec<u64> = (0..TRIALS).filter(|t| !may_lose.contains(t)).collect();
    let missing: Vec<&u64> = want
        .iter()
        .filter(|t| held.binary_search(t).is_err())
        .collect();
    assert!(
        missing.is_empty(),
        "{what}: lost intact trials {missing:?}; damage {:?}",
        r.damage
    );
    // The lost ranges are exactly what is not held.
    let lost: u64 = r.lost.iter().map(|l| l.to - l.from).sum();
    assert_eq!(lost + r.trials(), r.expected, "{what}");
    // Checkpoints read are the original ones.
    for c in &r.checkpoints {
        assert!(
            f.checkpoints.contains(&c.trials),
            "{what}: checkpoint {}",
            c.trials
        );
    }
    Some(r)
}

#[test]
fn one_flipped_bit_anywhere_loses_nothing_intact_is_never_verified_and_repairs_exactly() {
    let f = fixture();
    let offsets = sampled_offsets(f);
    assert!(offsets.len() > 250, "{} offsets", offsets.len());
    let (mut unreadable, mut corrected, mut repaired, mut refused) = (0, 0, 0, 0);
    let mut replays = 0;
    let t0 = std::time::Instant::now();
    for (i, &off) in offsets.iter().enumerate() {
        let bit = (i % 8) as u8;
        let mut b = f.bytes.clone();
        b[off as usize] ^= 1 << bit;
        let region = f.region_of(off);
        let what = format!("bit {bit} of byte {off} ({})", region.part);
        let Some(r) = check_read(f, &b, &what, f.may_lose(off)) else {
            assert!(f.in_head(off), "{what}: unreadable");
            unreadable += 1;
            continue;
        };
        // Every single flip is noticed.
        assert!(r.is_damaged(), "{what}: not noticed");
        // A checkpoint whose attachment is not hit survives.
        let checkpoints: Vec<u64> = r.checkpoints.iter().map(|c| c.trials).collect();
        let hit = match &region.part {
            Part::Attachment(name) => name
                .strip_prefix("checkpoint-")
                .map(|n| n.parse::<u64>().unwrap()),
            _ => None,
        };
        for c in &f.checkpoints {
            assert!(
                Some(*c) == hit || checkpoints.contains(c),
                "{what}: checkpoint {c} lost"
            );
        }
        // Replay never says verified. (A whole replay re-executes 200
        // trials: every tenth flip gets one, every other flip a replay of
        // the last 50 trials, which must not say verified either; the rest
        // rely on `is_damaged` above, which alone keeps replay from it.)
        if i % 10 == 0 || i % 2 == 1 {
            let plan = ReplayPlan {
                path: "damaged.mcap".into(),
                from: (i % 10 != 0).then_some(TRIALS - EVERY),
                ..Default::default()
            };
            let rep = replay::replay_recording(&r, &plan, &mut |_, _| {}).unwrap();
            assert_ne!(rep.status, Status::Verified, "{what}");
            assert_ne!(rep.status.exit_code(), 0, "{what}");
            assert_ne!(
                rep.status,
                Status::Diverged,
                "{what}: a flip made replay diverge"
            );
            replays += 1;
        }
        // Doctor names the damaged part: a damage entry holds the offset.
        let d = cgrail::record::doctor::doctor_bytes(Path::new("damaged.mcap"), &b);
        assert!(!d.intact, "{what}: doctor says intact");
        let named = d.damage.iter().find(|x| {
            x.part != record::PartName::DataSection
                && (x.offset..x.offset + x.len.max(1)).contains(&off)
        });
        assert!(named.is_some(), "{what}: doctor names {:?}", d.damage);
        if d.damage.iter().any(|x| x.corrected) {
            corrected += 1;
        }
        // Repair gives the original bytes (or, when the metadata is hit, refuses).
        match record::repair_bytes(Path::new("damaged.mcap"), &b, &mut |_, _| {}) {
            Ok((Some(out), _)) => {
                assert!(out == f.bytes, "{what}: repair wrote other bytes");
                repaired += 1;
            }
            Ok((None, _)) => panic!("{what}: repair found nothing to repair"),
            Err(e) => {
                assert!(f.in_metadata(off), "{what}: repair refused: {e}");
                assert!(e.to_string().contains("cannot repair"), "{e}");
                refused += 1;
            }
        }
    }
    eprintln!(
        "{} flips in {:.1} s: {unreadable} unreadable, {corrected} corrected while reading, \
         {repaired} repaired to the original bytes, {refused} refused; {replays} replays",
        offsets.len(),
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn a_cut_at_every_record_boundary_and_mid_record_keeps_every_whole_record() {
    let f = fixture();
    let mut cuts: Vec<u64> = Vec::new();
    for r in &f.regions {
        cuts.extend([r.offset, r.offset + 1, r.offset + 9, r.offset + r.len / 2]);
    }
    cuts.retain(|&c| c > 0 && c < f.bytes.len() as u64);
    cuts.sort_unstable();
    cuts.dedup();
    let boundaries: Vec<u64> = f.regions.iter().map(|r| r.offset).collect();
    let mut repaired = 0;
    for &cut in &cuts {
        let b = &f.bytes[..cut as usize];
        let what = format!("cut at byte {cut} ({})", f.region_of(cut).part);
        // Only whole chunks before the cut count as intact.
        let whole: u64 = f
            .chunk_trials
            .iter()
            .filter(|(bytes, _)| bytes.end <= cut)
            .map(|(_, t)| t.end - t.start)
            .sum();
        let Some(r) = check_read(f, b, &what, whole..TRIALS) else {
            assert!(f.in_head(cut) || cut <= 8, "{what}: unreadable");
            continue;
        };
        assert_eq!(r.trials(), whole, "{what}");
        assert_eq!(r.records[..], f.records[..whole as usize], "{what}");
        assert!(r.is_damaged(), "{what}: not noticed");
        let w = r.warning().unwrap();
        assert!(
            w.contains("truncated") || w.contains("damaged"),
            "{what}: {w}"
        );
        let rep = replay::replay_recording(
            &r,
            &ReplayPlan {
                path: "cut.mcap".into(),
                ..Default::default()
            },
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(rep.status, Status::Incomplete, "{what}");
        let d = cgrail::record::doctor::doctor_bytes(Path::new("cut.mcap"), b);
        assert!(!d.intact, "{what}");
        // Repair completes it into the original bytes.
        // (A cut inside the metadata loses the provenance record: repair refuses.)
        if boundaries.contains(&cut) || cut == f.regions[f.regions.len() / 2].offset + 9 {
            match record::repair_bytes(Path::new("cut.mcap"), b, &mut |_, _| {}) {
                Ok((out, report)) => {
                    assert!(out.unwrap() == f.bytes, "{what}: {report:?}");
                    repaired += 1;
                }
                Err(e) => assert!(f.in_head(cut - 1), "{what}: {e}"),
            }
        }
    }
    assert!(cuts.len() > 60, "{} cuts", cuts.len());
    assert!(repaired >= 12, "{repaired} repairs");
}

#[test]
fn the_binary_exits_2_on_a_damaged_file_and_repairs_it() {
    let f = fixture();
    let dir = TempDir::new("damage-cli");
    let bad = dir.path("bad.mcap");
    let fixed = dir.path("fixed.mcap");
    // One flip in the middle of each chunk and each attachment.
    for r in f
        .regions
        .iter()
        .filter(|r| matches!(r.part, Part::Chunk | Part::Attachment(_)))
    {
        let mut b = f.bytes.clone();
        b[(r.offset + r.len / 2) as usize] ^= 0x20;
        std::fs::write(&bad, &b).unwrap();
        let o = cgrail().arg("replay").arg(&bad).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", r.part);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("verified") && err.contains("missing"), "{err}");
        expect(0, "replay", &[&"replay", &bad, &"--partial"]);
        let o = cgrail().arg("doctor").arg(&bad).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains(&format!("{}..{}", r.offset, r.offset + r.len)),
            "{out}"
        );
        expect(0, "repair", &[&"repair", &bad, &"-o", &fixed, &"--force"]);
        assert!(std::fs::read(&fixed).unwrap() == f.bytes, "{}", r.part);
    }
    let o = cgrail().arg("replay").arg(&fixed).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let o = cgrail()
        .arg("doctor")
        .arg(&fixed)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["intact"], true);
    assert_eq!(v["usable_checkpoints"], serde_json::json!(f.checkpoints));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(192))]
    /// Fuzzing the reader: arbitrary edits (flipped, overwritten, deleted,
    /// inserted bytes, a cut) never panic, and whatever is read is the
    /// original: every trial and checkpoint equals the one recorded.
    #[test]
    fn the_reader_survives_arbitrary_byte_edits(
        edits in proptest::collection::vec((0.0f64..1.0, 0u8..4, proptest::num::u8::ANY, 1usize..64), 1..4),
        cut in proptest::option::of(0.0f64..1.0),
    ) {
        let f = fixture();
        let mut b = f.bytes.clone();
        for &(pos, kind, byte, n) in &edits {
            let i = ((pos * b.len() as f64) as usize).min(b.len().saturating_sub(1));
            match kind {
                0 => b[i] ^= byte | 1,
                1 => { let end = (i + n).min(b.len()); b[i..end].fill(byte); }
                2 => { let end = (i + n).min(b.len()); b.drain(i..end); }
                _ => { b.splice(i..i, std::iter::repeat_n(byte, n)); }
            }
            if b.is_empty() { break; }
        }
        if let Some(c) = cut {
            b.truncate((c * b.len() as f64) as usize);
        }
        if let Ok(r) = check_index(&b, "fuzzed") {
            let mut last = None;
            for rec in &r.records {
                proptest::prop_assert_eq!(rec, &f.records[rec.trial as usize]);
                proptest::prop_assert!(last.is_none_or(|l| l < rec.trial));
                last = Some(rec.trial);
            }
            let original = record::read_bytes(Path::new("a.mcap"), &f.bytes).unwrap();
            for c in &r.checkpoints {
                let o = original.checkpoints.iter().find(|o| o.trials == c.trials);
                proptest::prop_assert_eq!(Some(c), o);
            }
            let lost: u64 = r.lost.iter().map(|l| l.to - l.from).sum();
            proptest::prop_assert_eq!(lost + r.trials(), r.expected);
        }
        let _ = cgrail::record::doctor::doctor_bytes(Path::new("fuzzed.mcap"), &b);
    }
}

#[test]
fn the_index_streams_exactly_the_trials_read_of_intact_cut_damaged_and_interrupted_files() {
    let f = fixture();
    // Intact.
    let r = check_index(&f.bytes, "intact").unwrap();
    assert!(r.is_complete() && r.records == f.records);
    let ix = record::read_index(Path::new("a.mcap"), &f.bytes).unwrap();
    assert_eq!(ix.chunks.len(), 4);
    assert!(ix.warning().is_none() && !ix.is_damaged());
    // Other bytes than the indexed file's are an error, not other trials.
    let other = record::read_index(Path::new("a.mcap"), &f.bytes).unwrap();
    assert!(
        other
            .chunk_trials(&f.bytes[..f.bytes.len() / 2], 3)
            .is_err()
    );
    assert!(other.chunk_trials(&f.bytes, 4).is_err());
    // Cut in the third chunk: two chunks' trials.
    let (third, _) = &f.chunk_trials[2];
    let cut = &f.bytes[..(third.start + third.end) as usize / 2];
    let r = check_index(cut, "cut").unwrap();
    let ix = record::read_index(Path::new("damaged.mcap"), cut).unwrap();
    assert!(ix.is_cut() && ix.chunks.len() == 2, "{:?}", ix.chunks);
    assert_eq!(r.records[..], f.records[..r.records.len()]);
    // A damaged second chunk: the trials before and after it.
    let (second, lost) = &f.chunk_trials[1];
    let mut damaged = f.bytes.clone();
    damaged[(second.start + second.end) as usize / 2] ^= 0x10;
    let r = check_index(&damaged, "damaged chunk").unwrap();
    assert_eq!(r.lost, [(*lost).clone().into()]);
    let ix = record::read_index(Path::new("damaged.mcap"), &damaged).unwrap();
    assert!(ix.is_damaged() && ix.chunks.len() == 3);
    assert!(ix.warning().unwrap().contains("damaged"));
    // A single flipped bit in a chunk's framing, undone by the scan: the
    // index reads that chunk with the bit undone.
    let mut framing = f.bytes.clone();
    framing[second.start as usize + 3] ^= 0x04;
    let r = check_index(&framing, "framing").unwrap();
    assert!(r.records == f.records, "{:?}", r.damage);
    assert!(r.damage.iter().any(|d| d.corrected), "{:?}", r.damage);
    // Interrupted (Ctrl-C): closed, undamaged, shorter.
    let dir = TempDir::new("index-interrupt");
    let plan = fixture_plan(dir.path("int.mcap"));
    let stop = AtomicBool::new(false);
    let report = record::record(&plan, &stop, &mut |done, _| {
        if done == 130 {
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    })
    .unwrap();
    assert!(report.interrupted && report.trials == 130);
    let bytes = std::fs::read(&plan.output).unwrap();
    let r = check_index(&bytes, "interrupted").unwrap();
    assert!(r.damage.is_empty() && r.records[..] == f.records[..130]);
    let ix = record::read_index(&plan.output, &bytes).unwrap();
    assert!(ix.warning().unwrap().contains("130 of 200"));
    // Refusals are the reader's: no trial at all, and not a recording.
    let head = &f.bytes[..f.chunk_trials[0].0.start as usize + 20];
    assert!(check_index(head, "head only").unwrap().records.is_empty());
    let e = record::read_index(Path::new("damaged.mcap"), head)
        .unwrap()
        .require_trials()
        .unwrap_err();
    assert!(matches!(e, cgrail::Error::NoTrials { .. }), "{e:?}");
    assert!(e.to_string().contains("no intact trial"), "{e}");
    assert!(check_index(b"", "empty").is_err());
    assert!(check_index(b"trial,context\n0,1\n", "csv").is_err());
}

/// The byte range of the first region that `pick` accepts.
fn region(f: &Fixture, pick: impl Fn(&Part) -> bool) -> Range<usize> {
    let r = f.regions.iter().find(|r| pick(&r.part)).unwrap();
    r.offset as usize..(r.offset + r.len) as usize
}

#[test]
fn repair_refuses_what_it_cannot_rebuild_exactly_and_writes_nothing() {
    let f = fixture();
    let dir = TempDir::new("damage-refuse");
    let bad = dir.path("bad.mcap");
    let out = dir.path("out.mcap");
    let refused = |bytes: &[u8], needle: &str| {
        std::fs::write(&bad, bytes).unwrap();
        let o = expect(2, "repair", &[&"repair", &bad, &"-o", &out]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{needle}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out.exists());
    };
    // The cgrail metadata overwritten: the run is unknown.
    let mut b = f.bytes.clone();
    b[region(f, |p| *p == Part::Metadata("cgrail".into()))].fill(0);
    refused(&b, "before its metadata");
    // Two flipped bits in the metadata (the seed and the provenance): it
    // still parses, but the data-section CRC says it is not the original.
    let mut b = f.bytes.clone();
    let meta = region(f, |p| *p == Part::Metadata("cgrail".into()));
    let seed = meta.start + find(&b[meta.clone()], b"seed\x02\x00\x00\x0012") + 9;
    b[seed] ^= 1; // "12" -> "13"
    let prov = region(f, |p| *p == Part::Metadata("cgrail.provenance".into()));
    b[prov.end - 1] ^= 4;
    refused(&b, "header or metadata records");
    // Replay does not call that a divergence of the code.
    let o = expect(2, "replay", &[&"replay", &bad]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("may be the damage"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // Another cgrail version's recording (here: one that says so), cut.
    let r = record::read_bytes(Path::new("a.mcap"), &f.bytes).unwrap();
    let mut header = r.header.clone();
    header.cgrail_version = "0.0.1".into();
    let other = dir.path("other.mcap");
    record::write_recording(&other, &header, &r.records, &r.checkpoints).unwrap();
    let b = std::fs::read(&other).unwrap();
    refused(&b[..b.len() / 2], "made by cgrail 0.0.1");
    // Nothing to repair: exit 0, nothing written.
    std::fs::write(&bad, &f.bytes).unwrap();
    let o = expect(0, "repair", &[&"repair", &bad, &"-o", &out]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to repair"));
    assert!(!out.exists());
}

fn find(hay: &[u8], needle: &[u8]) -> usize {
    hay.windows(needle.len())
        .position(|w| w == needle)
        .unwrap_or_else(|| panic!("{:?} not found", String::from_utf8_lossy(needle)))
}

#[test]
fn summarize_diff_and_export_use_every_intact_trial_and_name_the_gap() {
    let f = fixture();
    let dir = TempDir::new("damage-readers");
    let good = dir.path("good.mcap");
    let bad = dir.path("bad.mcap");
    std::fs::write(&good, &f.bytes).unwrap();
    // Damage the second chunk (trials 50..100) and the first checkpoint.
    let (chunk, lost) = f.chunk_trials[1].clone();
    let mut b = f.bytes.clone();
    b[(chunk.start + chunk.end) as usize / 2] ^= 1;
    let cp = region(f, |p| *p == Part::Attachment("checkpoint-00000050".into()));
    b[cp.start + 100] ^= 0x80;
    std::fs::write(&bad, &b).unwrap();
    assert_eq!(lost, 50..100);

    let o = cgrail()
        .args(["summarize", "--format", "json", "--every", "10"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("lost: 50..100"));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let run = &v["runs"][0];
    assert_eq!(run["trials"], TRIALS - 50);
    assert_eq!(run["lost"], serde_json::json!([{"from": 50, "to": 100}]));
    assert_eq!(
        run["intact"],
        serde_json::json!([{"from": 0, "to": 50}, {"from": 100, "to": 200}])
    );
    // The curve has points after the gap, none inside it, and they are the
    // metric over the intact trials only.
    let points: Vec<u64> = run["curve"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["trials"].as_u64().unwrap())
        .collect();
    assert!(points.contains(&200) && points.contains(&50));
    assert!(!points.iter().any(|&t| t > 50 && t < 101), "{points:?}");
    let intact: Vec<TrialRecord> = f
        .records
        .iter()
        .filter(|r| !lost.contains(&r.trial))
        .cloned()
        .collect();
    let want = cgrail::metrics::curve(&intact, 10);
    assert_eq!(
        run["curve"][points.len() - 1]["perf"][0].as_f64(),
        Some(want.last().unwrap().perf[0])
    );
    let steps: u64 = intact.iter().map(|r| u64::from(r.steps)).sum();
    assert_eq!(run["learning_steps"], steps);

    // diff against the undamaged file: no divergence over the common trials.
    let o = cgrail()
        .arg("diff")
        .arg(&good)
        .arg(&bad)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["first_divergence"].is_null());
    assert_eq!(v["common"], TRIALS - 50);
    assert_eq!(v["lost"][1], serde_json::json!([{"from": 50, "to": 100}]));

    // export: one row per intact trial.
    let csv = dir.path("bad.csv");
    expect(
        0,
        "export",
        &[&"export", &bad, &"--format", &"csv", &"-o", &csv],
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let trials: Vec<u64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(trials, intact.iter().map(|r| r.trial).collect::<Vec<_>>());

    // doctor: both parts, the lost trials, the usable checkpoints.
    let o = cgrail()
        .arg("doctor")
        .arg(&bad)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["lost_trials"],
        serde_json::json!([{"from": 50, "to": 100}])
    );
    assert_eq!(v["usable_checkpoints"], serde_json::json!([100, 150]));
    assert_eq!(v["header"]["readable"], true);
    assert_eq!(v["config"]["intact"], true);
    let parts: Vec<&str> = v["damage"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["part"].as_str().unwrap())
        .collect();
    assert_eq!(
        parts,
        ["attachment 'checkpoint-00000050'", "chunk (trials 50..100)"]
    );
    // Repair restores the checkpoint from trial 0 and the chunk from it.
    let fixed = dir.path("fixed.mcap");
    expect(0, "repair", &[&"repair", &bad, &"-o", &fixed]);
    assert!(std::fs::read(&fixed).unwrap() == f.bytes);
    // An unreadable file: doctor exits 2 and says why.
    std::fs::write(&bad, b"not a recording at all").unwrap();
    let o = cgrail().arg("doctor").arg(&bad).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stdout).contains("UNREADABLE"));
}

/// `record --resume` of a damaged file restores only from its clean prefix
/// (here: before a damaged checkpoint) and gives the uncut file.
#[test]
fn resume_of_a_damaged_file_starts_before_the_first_damage_and_equals_the_uncut_file() {
    let f = fixture();
    let dir = TempDir::new("damage-resume");
    let bad = dir.path("bad.mcap");
    let mut b = f.bytes.clone();
    let cp = region(f, |p| *p == Part::Attachment("checkpoint-00000100".into()));
    b[cp.start + cp.len() / 2] ^= 2;
    let (chunk, _) = f.chunk_trials[3].clone();
    b[(chunk.start + 200) as usize] ^= 2;
    std::fs::write(&bad, &b).unwrap();
    let plan = record::ResumePlan {
        input: bad,
        output: Some(dir.path("resumed.mcap")),
        trials: None,
        force: false,
    };
    let report = record::resume(&plan, &AtomicBool::new(false), &mut |_, _| {}).unwrap();
    assert_eq!(report.resumed_from, Some(50));
    assert!(std::fs::read(dir.path("resumed.mcap")).unwrap() == f.bytes);
}

/// A message index (format 4 on) has no CRC of its own: it is checked
/// against the intact chunk before it. Two damaged ones (too many for the
/// flipped-bit locator) are each named, by the trials of their chunk; no
/// trial is lost; replay verifies every trial but does not call the file
/// whole; repair rebuilds the original bytes.
#[test]
fn damaged_message_indexes_are_named_lose_no_trial_and_repair_exactly() {
    let f = fixture();
    let indexes: Vec<&Region> = f
        .regions
        .iter()
        .filter(|r| matches!(r.part, Part::MessageIndex { .. }))
        .collect();
    assert_eq!(indexes.len(), f.chunk_trials.len(), "one per chunk");
    let mut b = f.bytes.clone();
    // An entry's offset in the first, a log time in the second.
    b[(indexes[0].offset + 9 + 6 + 16 * 3 + 8) as usize] ^= 0x02;
    b[(indexes[1].offset + 9 + 6 + 16 * 2) as usize] ^= 0x10;
    let dir = TempDir::new("damage-message-index");
    let bad = dir.path("bad.mcap");
    std::fs::write(&bad, &b).unwrap();

    let r = record::read_bytes(Path::new("bad.mcap"), &b).unwrap();
    assert_eq!(r.records, f.records, "every trial is read");
    let parts: Vec<String> = r.damage.iter().map(|d| d.part.to_string()).collect();
    let t = |i: usize| &f.chunk_trials[i].1;
    assert_eq!(
        parts,
        [
            format!("message index (trials {}..{})", t(0).start, t(0).end),
            format!("message index (trials {}..{})", t(1).start, t(1).end)
        ]
    );
    assert!(r.damage.iter().all(|d| d.lost.is_empty()));

    let o = expect(2, "replay", &[&"replay", &bad]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("trials 0..{TRIALS} verified, none missing")),
        "{err}"
    );
    expect(0, "replay --partial", &[&"replay", &bad, &"--partial"]);
    let o = expect(2, "doctor", &[&"doctor", &bad, &"--format", &"json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let damaged: Vec<&str> = v["regions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| g["check"] == "damaged")
        .map(|g| g["part"].as_str().unwrap())
        .collect();
    assert_eq!(damaged, parts);
    let ok = v["regions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| g["check"] == "index-ok")
        .count();
    assert_eq!(ok, indexes.len() - 2, "the other message indexes check");
    assert_eq!(v["lost_trials"], serde_json::json!([]));

    let fixed = dir.path("fixed.mcap");
    expect(0, "repair", &[&"repair", &bad, &"-o", &fixed]);
    assert!(
        std::fs::read(&fixed).unwrap() == f.bytes,
        "repair rebuilds the bytes"
    );
}

/// Issue #31: `doctor` named a chunk by its header's `message_start_time`
/// in its regions table (a field no CRC covers) and by the summary's chunk
/// index in its damage list, so with bits 0 and 1 of that field flipped the
/// same chunk had two names (`chunk (trials 483..1057)` and `chunk (trials
/// 480..1057)` for 1,500 trials). Three functions named a region; one does
/// now, from what a CRC vouches for.
#[test]
fn issue_31_a_chunk_with_a_damaged_start_time_has_one_name_from_its_checked_content() {
    let dir = TempDir::new("damage-issue-31");
    let path = dir.path("a.mcap");
    crate::util::record(&path, 0, 1500, &[]);
    let mut b = std::fs::read(&path).unwrap();
    let s = scan::scan(&b);
    let second = &s.chunks[1];
    let holds = second.holds.clone().unwrap();
    let at = s.regions[second.region].offset as usize;
    // After the opcode and the 8-byte length: `message_start_time`.
    assert_eq!(second.header.message_start_time.to_le_bytes()[0], b[at + 9]);
    b[at + 9] ^= 0b11;
    let name = format!("chunk (trials {}..{})", holds.start, holds.end);

    let d = cgrail::record::doctor::doctor_bytes(Path::new("bad.mcap"), &b);
    let regions: Vec<&str> = d
        .regions
        .iter()
        .filter(|r| r.offset == at as u64)
        .map(|r| r.part.as_str())
        .collect();
    assert_eq!(regions, [name.as_str()], "the regions table");
    let damage: Vec<String> = d.damage.iter().map(|x| x.part.to_string()).collect();
    assert_eq!(damage, [name.as_str()], "the damage list");
    let text = cgrail::record::doctor::to_text(&d);
    assert_eq!(text.matches(&name).count(), 2, "{text}");
    let flipped = holds.start ^ 0b11;
    assert!(
        !text.contains(&format!("chunk (trials {flipped}..")),
        "{text}"
    );
    let r = record::read_bytes(Path::new("bad.mcap"), &b).unwrap();
    assert_eq!(r.trials(), 1500, "every trial is read");
}

/// The summary section of `b`: (its start, the footer's offset).
fn summary_of(b: &[u8]) -> (usize, usize) {
    let footer = b.len() - 8 - 29;
    let start = u64::from_le_bytes(b[footer + 9..footer + 17].try_into().unwrap());
    (start as usize, footer)
}

/// `b` with its summary records replaced by what `edit` makes of each
/// (opcode, record bytes), the footer and its summary CRC made to match.
fn edit_summary(b: &[u8], edit: impl Fn(u8, &[u8]) -> Vec<u8>) -> Vec<u8> {
    let (start, footer) = summary_of(b);
    let offsets = u64::from_le_bytes(b[footer + 17..footer + 25].try_into().unwrap()) as usize;
    let (mut records, mut p, mut offsets_at) = (Vec::new(), start, None);
    while p < footer {
        let len = u64::from_le_bytes(b[p + 1..p + 9].try_into().unwrap()) as usize;
        if p == offsets {
            offsets_at = Some(start + records.len());
        }
        records.extend(edit(b[p], &b[p..p + 9 + len]));
        p += 9 + len;
    }
    let mut out = [&b[..start], &records[..], &b[footer..]].concat();
    let footer = out.len() - 8 - 29;
    let offsets = offsets_at.map_or(0, |o| o as u64);
    out[footer + 17..footer + 25].copy_from_slice(&offsets.to_le_bytes());
    let crc = crc32fast::hash(&out[start..footer + 25]);
    out[footer + 25..footer + 29].copy_from_slice(&crc.to_le_bytes());
    out
}

/// Issue #31: the summary was not checked against the data section. A file
/// whose statistics said 2^64-1 messages, or whose attachment indexes were
/// removed (the summary CRC made to match), or whose header named another
/// profile (an empty one, every CRC made to match) was called intact by
/// `doctor` and verified by `replay`. Now each is damage, and `repair`
/// gives back the original bytes.
#[test]
fn issue_31_a_summary_or_header_that_does_not_describe_the_data_is_damage() {
    let f = fixture();
    let huge = edit_summary(&f.bytes, |op, r| {
        let mut r = r.to_vec();
        if op == mcap::records::op::STATISTICS {
            r[9..17].copy_from_slice(&u64::MAX.to_le_bytes());
        }
        r
    });
    let unindexed = edit_summary(&f.bytes, |op, r| {
        if op == mcap::records::op::ATTACHMENT_INDEX {
            vec![]
        } else {
            r.to_vec()
        }
    });
    // An empty profile: the header 6 bytes shorter, every later record
    // moved, the footer, the data-section CRC and the summary CRC made to
    // match (the summary's indexes still point where the records were).
    assert_eq!(&f.bytes[21..27], b"cgrail");
    let header_len = u64::from_le_bytes(f.bytes[9..17].try_into().unwrap());
    let mut profile = [
        &f.bytes[..9],
        &(header_len - 6).to_le_bytes(),
        &0u32.to_le_bytes(),
        &f.bytes[27..],
    ]
    .concat();
    let footer = profile.len() - 8 - 29;
    for at in [footer + 9, footer + 17] {
        let v = u64::from_le_bytes(profile[at..at + 8].try_into().unwrap());
        profile[at..at + 8].copy_from_slice(&v.saturating_sub(6).to_le_bytes());
    }
    let (start, _) = summary_of(&profile);
    let crc = crc32fast::hash(&profile[..start - 13]);
    profile[start - 4..start].copy_from_slice(&crc.to_le_bytes());
    let crc = crc32fast::hash(&profile[start..footer + 25]);
    profile[footer + 25..footer + 29].copy_from_slice(&crc.to_le_bytes());

    for (what, b, parts, says) in [
        (
            "statistics",
            &huge,
            &["summary"][..],
            "18446744073709551615 messages",
        ),
        (
            "attachment indexes",
            &unindexed,
            &["summary"],
            "no attachment index",
        ),
        (
            "profile",
            &profile,
            &["header", "summary"],
            "its profile is ''",
        ),
    ] {
        let d = cgrail::record::doctor::doctor_bytes(Path::new("bad.mcap"), b);
        assert!(!d.intact, "{what}: doctor says intact");
        let named: Vec<String> = d.damage.iter().map(|x| x.part.to_string()).collect();
        assert_eq!(named, parts, "{what}");
        assert!(d.damage[0].message.contains(says), "{what}: {:?}", d.damage);
        let r = record::read_bytes(Path::new("bad.mcap"), b).unwrap();
        assert_eq!(r.records, f.records, "{what}: every trial is read");
        let plan = ReplayPlan {
            path: "bad.mcap".into(),
            ..Default::default()
        };
        let rep = replay::replay_recording(&r, &plan, &mut |_, _| {}).unwrap();
        assert_ne!(rep.status, Status::Verified, "{what}");
        let (out, _) = record::repair_bytes(Path::new("bad.mcap"), b, &mut |_, _| {}).unwrap();
        assert!(out.unwrap() == f.bytes, "{what}: repair wrote other bytes");
    }
}
