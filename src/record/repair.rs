//! `cgrail repair`: rebuild a cut or damaged recording, byte for byte, by
//! re-execution.
//!
//! A recording is a pure function of (cgrail version, config, system,
//! seed, trials, checkpoint policy), so whatever damage destroyed can be
//! computed again. [`repair`] reads every intact part of the file
//! ([`super::reader`]), then writes the recording the original run wrote:
//!
//! - intact trials and checkpoints are copied;
//! - every lost trial (a damaged chunk, a cut tail) is re-executed from the
//!   latest checkpoint at or before it (an intact one, one rebuilt earlier
//!   in this repair, or trial 0), and so is every lost checkpoint;
//! - every intact trial passed on the way is compared with its
//!   re-execution (all fields, with the chained state digest), and so is
//!   the first intact trial after each gap (its digest covers the gap);
//!   every intact checkpoint passed on the way is compared byte for byte;
//! - the rebuilt file must then agree with the damaged one: every intact
//!   chunk and attachment at the same offset with the same bytes, the same
//!   summary when the summary is intact, and the data-section CRC the file
//!   stores. That CRC is what vouches for the header and metadata records,
//!   which MCAP gives no CRC of their own; when it differs by one byte and
//!   no single flipped bit of the metadata explains the difference, the
//!   stored CRC itself is the damaged part.
//!
//! Nothing is written unless all of that holds. It refuses a file whose
//! header or config cannot be read, one made by another cgrail version
//! (whose dynamics and writer may differ), and one whose provenance record
//! is lost (`cgrail record --resume` rebuilds the run with this machine's).
//! A cut file whose data-section CRC is lost with its end is rebuilt with
//! its header and metadata as read: every intact trial re-executed
//! identically under them.

use std::io::Cursor;
use std::path::PathBuf;

use super::reader::{self, Checkpoint, PartName, Recording, TrialRange};
use super::recorder::Budget;
use super::scan::{self, DataCrc, Part, Status};
use super::schema;
use super::writer::{RecordingWriter, compress_checkpoint};
use crate::error::{Error, Result};
use crate::experiment::{Experiment, TrialRecord};

/// What `cgrail repair` should do.
#[derive(Debug, Clone)]
pub struct RepairPlan {
    /// The damaged or cut recording.
    pub input: PathBuf,
    /// Where the rebuilt recording goes.
    pub output: PathBuf,
    /// Replace an existing output file.
    pub force: bool,
}

/// What a repair did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RepairReport {
    /// The file written (`None` when there was nothing to repair).
    pub output: Option<PathBuf>,
    /// What was damaged in the input.
    pub damage: Vec<reader::Damage>,
    /// Trials in the rebuilt file.
    pub trials: u64,
    /// Its size in bytes.
    pub bytes: u64,
    /// Trial ranges that were lost and are re-executed.
    pub rebuilt: Vec<TrialRange>,
    /// Checkpoints (trial counts) that were lost and are recomputed.
    pub rebuilt_checkpoints: Vec<u64>,
    /// Trials re-executed in all.
    pub reexecuted: u64,
    /// Intact trials compared with their re-execution.
    pub checked: u64,
    /// How the header and metadata were checked.
    pub header_check: String,
}

/// Repair `plan.input` into `plan.output`; `progress(done, total)` is
/// called as trials are written.
pub fn repair(plan: &RepairPlan, progress: &mut dyn FnMut(u64, u64)) -> Result<RepairReport> {
    let input = &plan.input;
    if plan.output == *input {
        return Err(Error::Invalid(format!(
            "{}: the repaired copy must go to another file than the damaged one",
            input.display()
        )));
    }
    if !plan.force && plan.output.exists() {
        return Err(Error::Exists {
            path: plan.output.clone(),
            cut: false,
        });
    }
    let bytes = std::fs::read(input).map_err(|e| Error::io(input, e))?;
    let (rebuilt, mut report) = repair_bytes(input, &bytes, progress)?;
    let Some(rebuilt) = rebuilt else {
        return Ok(report);
    };
    let tmp = super::recorder::temp_path(&plan.output);
    if let Some(dir) = plan.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    std::fs::write(&tmp, &rebuilt).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, &plan.output).map_err(|e| Error::io(&plan.output, e))?;
    report.output = Some(plan.output.clone());
    Ok(report)
}

/// [`repair`] in memory: the rebuilt bytes of the recording `bytes` (read
/// from `path`, which names it in messages), or `None` when nothing is
/// damaged; the report's `output` is left `None`.
pub fn repair_bytes(
    path: &std::path::Path,
    bytes: &[u8],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Option<Vec<u8>>, RepairReport)> {
    let refuse = |why: String| Error::Damaged {
        path: path.to_path_buf(),
        message: format!("cannot repair it: {why}"),
        partial: false,
    };
    if bytes.is_empty() {
        return Err(Error::NotRecording {
            path: path.to_path_buf(),
            what: "cannot repair it: the file is empty: record it again".into(),
        });
    }
    let s = scan::scan(bytes);
    let rec = reader::read_scanned(path, &s).map_err(as_refusal)?;
    let mut report = RepairReport {
        output: None,
        damage: rec.damage.clone(),
        trials: rec.end(),
        bytes: bytes.len() as u64,
        rebuilt: rec.lost.clone(),
        rebuilt_checkpoints: vec![],
        reexecuted: 0,
        checked: 0,
        header_check: String::new(),
    };
    if rec.damage.is_empty() && rec.lost.is_empty() {
        report.header_check = "every CRC matches: nothing to repair".into();
        return Ok((None, report));
    }
    let ours = env!("CARGO_PKG_VERSION");
    if rec.header.cgrail_version != ours {
        return Err(refuse(format!(
            "it was made by cgrail {}, this is cgrail {ours}: another version's dynamics and \
             writer may differ, so this one cannot rebuild its bytes; repair it with cgrail {}",
            rec.header.cgrail_version, rec.header.cgrail_version
        )));
    }
    if !s
        .metadata
        .iter()
        .any(|(_, m)| m.name == super::schema::PROVENANCE_NAME)
    {
        return Err(refuse(
            "its provenance metadata record is lost, so its original bytes cannot be rebuilt; \
             `cgrail record --resume FILE -o OUT` rebuilds the run with this machine's provenance"
                .into(),
        ));
    }
    // The bytes as the scan read them (a located flipped bit undone).
    let mut fixed = bytes.to_vec();
    if let Some(f) = s.corrected {
        fixed[f.offset as usize] ^= 1 << f.bit;
    }
    let (candidate, stats) = if rec.header.is_open() {
        rebuild_outside(&rec, &fixed, progress).map_err(|e| match e {
            Error::Invalid(m) => refuse(m),
            other => other,
        })?
    } else {
        rebuild(&rec, progress)?
    };
    report.header_check = if rec.header.is_open() && rec.is_cut() {
        verify_cut_outside(&fixed, &s, &candidate, rec.end()).map_err(refuse)?
    } else {
        // A summary that does not describe the data section is rebuilt.
        let summary = !rec.damage.iter().any(|d| d.part == PartName::Summary);
        match s.header.as_ref().filter(|h| h.profile != schema::PROFILE) {
            Some(h) => verify_header(&fixed, &s, &candidate, &h.profile).map_err(refuse)?,
            None => verify(&fixed, &s, &candidate, summary).map_err(refuse)?,
        }
    };
    report.rebuilt_checkpoints = stats.checkpoints;
    report.reexecuted = stats.reexecuted;
    report.checked = stats.checked;
    report.trials = rec.expected;
    report.bytes = candidate.len() as u64;
    Ok((Some(candidate), report))
}

/// What [`rebuild`] did.
#[derive(Debug, Default)]
struct Stats {
    checkpoints: Vec<u64>,
    reexecuted: u64,
    checked: u64,
}

/// The bytes of the recording `rec` was cut or damaged from.
fn rebuild(rec: &Recording, progress: &mut dyn FnMut(u64, u64)) -> Result<(Vec<u8>, Stats)> {
    let header = &rec.header;
    let total = header.spec.trials;
    let end = rec.expected;
    let mut w = RecordingWriter::new(Cursor::new(Vec::new()), &rec.path, header)?;
    let mut budget = Budget::new(header.checkpoints);
    let mut eng = Engine {
        rec,
        exp: None,
        computed: Vec::new(),
        after_gap: false,
        stats: Stats::default(),
    };
    let mut last_checkpoint = None;
    for t in 0..end {
        let r = match rec.record(t) {
            Some(r) => {
                eng.pass(t)?;
                r.clone()
            }
            None => eng.lost_trial(t)?,
        };
        w.write_trial(&r)?;
        let done = t + 1;
        if header.checkpoints.due(done, total) && !budget.exhausted {
            let cp = match rec
                .checkpoints
                .iter()
                .find(|c| c.trials == done && c.periodic)
            {
                Some(c) => {
                    eng.compare_checkpoint(c)?;
                    c.clone()
                }
                None => eng.checkpoint(done, true)?,
            };
            if budget.admit(&cp) {
                w.write_checkpoint(&cp)?;
                last_checkpoint = Some(done);
            }
        }
        progress(done, end);
    }
    // An interrupted run wrote a checkpoint where it stopped.
    if end < total && last_checkpoint != Some(end) {
        let cp = match rec
            .checkpoints
            .iter()
            .find(|c| c.trials == end && !c.periodic)
        {
            Some(c) => c.clone(),
            None => eng.checkpoint(end, false)?,
        };
        w.write_checkpoint(&cp)?;
    }
    let bytes = w.finish()?.into_inner();
    Ok((bytes, eng.stats))
}

/// The bytes of the outside agent's recording `rec` (read from `bytes`)
/// was cut or damaged from: every intact trial re-simulated from its
/// commands, checked, and written again. Its lost trials cannot be rebuilt
/// (cgrail does not have the agent, and their commands are lost with them):
/// then it refuses. A cut file is rebuilt closed after its last intact trial.
fn rebuild_outside(
    rec: &Recording,
    bytes: &[u8],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Vec<u8>, Stats)> {
    if !rec.lost.is_empty() {
        return Err(Error::Invalid(format!(
            "trials {} of this outside agent's recording are lost with their commands, and \
             cgrail does not have the agent to run them again; `cgrail replay --partial` \
             verifies the {} intact trials",
            reader::ranges_text(&rec.lost),
            rec.trials()
        )));
    }
    let index = super::read_index(&rec.path, bytes)?;
    let config = &rec.header.spec.config;
    let mut env = crate::open::OpenEnded::new(config, rec.header.spec.seed)?;
    let mut w = RecordingWriter::new(Cursor::new(Vec::new()), &rec.path, &rec.header)?;
    let mut stats = Stats::default();
    for i in 0..index.chunks.len() {
        for t in index.chunk_open_trials(bytes, i)? {
            let again = super::outside::resimulate(&mut env, &t, None)?;
            if let Some(d) = crate::compare::first_difference(&t, &again) {
                return Err(Error::Invalid(format!(
                    "trial {} does not re-simulate to its record ({}: recorded {}, re-simulated \
                     {}): `cgrail replay` shows where they part",
                    t.trial, d.path, d.a, d.b
                )));
            }
            w.write_open_trial(&t)?;
            stats.checked += 1;
            stats.reexecuted += 1;
            progress(stats.checked, rec.expected);
        }
    }
    Ok((w.finish()?.into_inner(), stats))
}

/// Re-execution on demand, checked against the intact records.
struct Engine<'a> {
    rec: &'a Recording,
    /// The experiment, positioned at its `next_trial_index`.
    exp: Option<Experiment>,
    /// Checkpoints recomputed by this repair (restore points too).
    computed: Vec<Checkpoint>,
    /// The last trial written was re-executed: check the next intact one.
    after_gap: bool,
    stats: Stats,
}

impl Engine<'_> {
    /// The experiment positioned at trial `t` (`t` trials done).
    fn at(&mut self, t: u64) -> Result<&mut Experiment> {
        let here = self
            .exp
            .as_ref()
            .map(|e| e.next_trial_index())
            .filter(|&n| n <= t);
        let best = self
            .rec
            .checkpoints
            .iter()
            .chain(&self.computed)
            .filter(|c| c.trials <= t)
            .max_by_key(|c| c.trials)
            .cloned();
        let restore = match (here, &best) {
            (Some(n), Some(c)) => c.trials > n,
            (Some(_), None) => false,
            (None, _) => true,
        };
        if restore {
            let spec = &self.rec.header.spec;
            let exp = match &best {
                Some(c) if c.trials > 0 => {
                    let e = Experiment::restore(spec, &self.rec.checkpoint_state(c)?)?;
                    if e.next_trial_index() != c.trials {
                        return Err(self.refusal(format!(
                            "its checkpoint after {} trials restores trial {}",
                            c.trials,
                            e.next_trial_index()
                        )));
                    }
                    e
                }
                _ => Experiment::new(spec)?,
            };
            self.exp = Some(exp);
        }
        while self.exp.as_ref().is_some_and(|e| e.next_trial_index() < t) {
            self.step()?;
        }
        Ok(self.exp.as_mut().expect("positioned above"))
    }

    /// Re-execute the next trial, comparing it when the recording holds it.
    fn step(&mut self) -> Result<TrialRecord> {
        let e = self.exp.as_mut().expect("step needs an experiment");
        let r = e.step_trial();
        self.stats.reexecuted += 1;
        if let Some(old) = self.rec.record(r.trial) {
            if let Some(d) = crate::compare::first_field_difference(old, &r) {
                return Err(self.refusal(format!(
                    "re-executing trial {} gives field `{}` = {} where the intact recording \
                     holds {}: this build does not reproduce it (its dynamics differ, or the \
                     header or config is damaged in a way no CRC shows)",
                    r.trial, d.path, d.b, d.a
                )));
            }
            self.stats.checked += 1;
        }
        Ok(r)
    }

    /// Trial `t` is lost: re-execute it.
    fn lost_trial(&mut self, t: u64) -> Result<TrialRecord> {
        self.at(t)?;
        self.after_gap = true;
        self.step()
    }

    /// Trial `t` is intact and about to be copied: right after a gap, check
    /// it against its re-execution (its digest covers the gap).
    fn pass(&mut self, t: u64) -> Result<()> {
        if self.after_gap && self.exp.as_ref().is_some_and(|e| e.next_trial_index() == t) {
            self.step()?;
        }
        self.after_gap = false;
        Ok(())
    }

    /// Recompute the checkpoint after `t` trials.
    fn checkpoint(&mut self, t: u64, periodic: bool) -> Result<Checkpoint> {
        let e = self.at(t)?;
        let compressed =
            compress_checkpoint(&e.checkpoint()).map_err(|err| Error::io(&self.rec.path, err))?;
        let cp = Checkpoint {
            trials: t,
            compressed,
            periodic,
        };
        self.stats.checkpoints.push(t);
        self.computed.push(cp.clone());
        Ok(cp)
    }

    /// An intact checkpoint the re-execution is standing at must be equal.
    fn compare_checkpoint(&mut self, c: &Checkpoint) -> Result<()> {
        let Some(e) = self
            .exp
            .as_ref()
            .filter(|e| e.next_trial_index() == c.trials)
        else {
            return Ok(());
        };
        let again =
            compress_checkpoint(&e.checkpoint()).map_err(|err| Error::io(&self.rec.path, err))?;
        if again != c.compressed {
            return Err(self.refusal(format!(
                "re-executing to checkpoint {} gives another state than the intact one",
                c.name()
            )));
        }
        Ok(())
    }

    fn refusal(&self, why: String) -> Error {
        Error::Damaged {
            path: self.rec.path.clone(),
            message: format!("cannot repair it: {why}; nothing was written"),
            partial: false,
        }
    }
}

/// The reader's refusal of a file, worded as repair's: of the same kind,
/// "cannot repair it: ..." (another version's file says what to do).
fn as_refusal(e: Error) -> Error {
    let refused = |m: String| format!("cannot repair it: {m}");
    match e {
        Error::NotRecording { path, what } => Error::NotRecording {
            path,
            what: refused(what),
        },
        Error::Damaged { path, message, .. } => Error::Damaged {
            path,
            message: refused(message),
            partial: false,
        },
        other => other,
    }
}

/// Check the rebuilt `candidate` against the damaged file (`fixed`: its
/// bytes with a located flipped bit undone; `s`: its scan). Returns how the
/// header and metadata were checked.
/// [`verify`] of a cut outside agent's recording rebuilt closed after its
/// last intact trial `end - 1`: every intact part before the cut is in the
/// rebuilt file with the same bytes at the same offset. What the agent did
/// after the cut is not in the file, and cgrail cannot run it again.
fn verify_cut_outside(
    fixed: &[u8],
    s: &scan::Scan,
    candidate: &[u8],
    end: u64,
) -> Result<String, String> {
    let c = scan::scan(candidate);
    let de = c.data_end.filter(|_| c.is_intact()).ok_or_else(|| {
        "the rebuilt file does not check (a bug in cgrail: please report it)".to_string()
    })?;
    for r in s.regions.iter().filter(|r| r.status == Status::Intact) {
        let range = r.offset as usize..(r.offset + r.len) as usize;
        if r.offset + r.len <= de && candidate.get(range.clone()) != fixed.get(range) {
            return Err(format!(
                "the rebuilt file differs from the intact {} at byte {}",
                r.part, r.offset
            ));
        }
    }
    Ok(format!(
        "the file was cut at byte {}: rebuilt closed after its last intact trial, {}; \
         whatever the agent did after it is not in the file, and cgrail cannot run the agent \
         again (the header and metadata are used as read)",
        s.len,
        end.saturating_sub(1)
    ))
}

/// [`verify`] of a file whose header names another profile than cgrail's
/// (`profile`), with the data-section CRC it stores computed over that
/// header (else its other bytes would be unknown): every byte of the data
/// section after the header must be the rebuilt file's (its records hold
/// no absolute offset), and the header and summary are rebuilt.
fn verify_header(
    fixed: &[u8],
    s: &scan::Scan,
    candidate: &[u8],
    profile: &str,
) -> Result<String, String> {
    let c = scan::scan(candidate);
    let after_header = |s: &scan::Scan| {
        let header = s.regions.iter().find(|r| r.part == Part::Header)?;
        Some(header.offset as usize + header.len as usize..s.data_end? as usize)
    };
    let (Some(a), Some(b)) = (after_header(s), after_header(&c)) else {
        return Err("its header or data end record is not where a recording has them".into());
    };
    let stored = fixed
        .get(a.end + scan::RECORD_PREFIX_LEN..a.end + scan::DATA_END_LEN)
        .map(|b| u32::from_le_bytes(b.try_into().expect("four bytes")));
    if !c.is_intact()
        || s.data_crc != DataCrc::Match
        || stored != Some(crc32fast::hash(&fixed[..a.end]))
        || fixed.get(a.clone()) != candidate.get(b)
    {
        return Err(format!(
            "its header names the profile '{profile}', not '{}', and the rest of its data \
             section is not the rebuilt file's (or no CRC vouches for it)",
            schema::PROFILE
        ));
    }
    Ok(format!(
        "its header named the profile '{profile}', not '{}' (the data-section CRC it stores \
         was computed over that header): every other byte of the data section is the \
         rebuilt file's; the header and the summary are rebuilt",
        schema::PROFILE
    ))
}

/// With `summary`, the rebuilt summary must equal the file's (else the
/// file's is damage the reader found, and the rebuilt one replaces it).
fn verify(fixed: &[u8], s: &scan::Scan, candidate: &[u8], summary: bool) -> Result<String, String> {
    let c = scan::scan(candidate);
    if !c.is_intact() {
        return Err("the rebuilt file does not check (a bug in cgrail: please report it)".into());
    }
    // The summary and footer are written from the data section: checked
    // through it (the data-section CRC below) when they are damage.
    let derived = |r: &&scan::Region| !summary && matches!(r.part, Part::Summary | Part::Footer);
    for r in s
        .regions
        .iter()
        .filter(|r| r.status == Status::Intact && !derived(r))
    {
        let range = r.offset as usize..(r.offset + r.len) as usize;
        if candidate.get(range.clone()) != fixed.get(range) {
            return Err(format!(
                "the rebuilt file differs from the intact {} at byte {} (its header or \
                 metadata is damaged in a way no CRC shows, or another build wrote it)",
                r.part, r.offset
            ));
        }
    }
    let Some(de) = c.data_end else {
        return Err("the rebuilt file has no data end (a bug in cgrail)".into());
    };
    let de = de as usize;
    let computed = crc32fast::hash(&candidate[..de]);
    let stored = fixed
        .get(de + scan::RECORD_PREFIX_LEN..de + scan::DATA_END_LEN)
        .map(|b| u32::from_le_bytes(b.try_into().expect("four bytes")));
    let check = match stored {
        Some(stored) if stored == computed => {
            "the data-section CRC the file stores matches the rebuilt file".to_string()
        }
        Some(stored) => {
            let d = stored ^ computed;
            let one_byte = (0..4).any(|i| d & !(0xffu32 << (8 * i)) == 0);
            let metadata: Vec<std::ops::Range<u64>> = c
                .regions
                .iter()
                .filter(|r| matches!(r.part, Part::Metadata(_)))
                .map(|r| r.range())
                .collect();
            if one_byte && scan::locate_flip(candidate, de, d, &metadata).is_none() {
                format!(
                    "the data-section CRC the file stores ({stored:08x}) is one byte off the \
                     rebuilt file's ({computed:08x}): the stored CRC is the damaged part"
                )
            } else {
                return Err(format!(
                    "the data-section CRC it stores ({stored:08x}) does not match the rebuilt \
                     file ({computed:08x}): its header or metadata records (which have no CRC \
                     of their own) are damaged, so the original values are unknown"
                ));
            }
        }
        None => "the file is cut before its data-section CRC: the header and metadata are \
                 used as read (every intact trial re-executed identically under them)"
            .to_string(),
    };
    if !summary {
        return Ok(format!(
            "{check}; the summary is rebuilt from the data section"
        ));
    }
    if let (Some(a), Some(b)) = (&s.summary, &c.summary)
        && a.start == b.start
    {
        // Up to the end magic, which the writer regenerates.
        let (x, y) = (a.start as usize, c.len as usize - 8);
        if fixed.get(x..y) != candidate.get(x..y) {
            return Err("the rebuilt summary differs from the intact one".into());
        }
    } else if s.summary.is_some() {
        return Err("the rebuilt summary starts elsewhere than the intact one".into());
    }
    if s.data_crc == DataCrc::Match && s.summary.is_some() && fixed.len() != candidate.len() {
        return Err(format!(
            "the rebuilt file has {} bytes, the intact one {}",
            candidate.len(),
            fixed.len()
        ));
    }
    Ok(check)
}
