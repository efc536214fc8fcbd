//! `cgrail doctor`: what in a recording is intact, what is damaged, and
//! what can be done about it.
//!
//! Every region of the file ([`crate::record::scan`]) with its check (the
//! CRC of every chunk and attachment, the data-section CRC, the summary
//! CRC), whether the header and config are intact, the intact and lost
//! trial ranges, and which checkpoints are usable (intact, decompress,
//! restore the trial count they name, and hold the state digest that the
//! record of their last trial holds). A checkpoint that is not usable,
//! although its CRC matches, is damage: the report is not intact (exit 2).
//! Whether a usable checkpoint's state is the one the run reached only
//! re-execution can tell: `cgrail replay` compares every checkpoint it
//! passes with the re-executed state. The file is only read.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::record::reader::{Damage, PartName, Recording, TrialRange, ranges_text};
use crate::record::scan::{self, DataCrc, Part, Status};
use crate::record::schema::{self, RecordingHeader};

/// Version tag of the JSON format.
pub const FORMAT: &str = "cgrail-doctor/1";

/// One region of the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionReport {
    /// First byte.
    pub offset: u64,
    /// Length in bytes.
    pub len: u64,
    /// What it is, e.g. `chunk (trials 0..100)`, `attachment 'config.toml'`.
    pub part: String,
    /// `crc-ok`, `no-crc` (header, metadata, magic: checked by the
    /// data-section CRC), `inconsistent` (content intact, a header field
    /// wrong) or `damaged`.
    pub check: &'static str,
    /// What is wrong, when something is.
    pub message: Option<String>,
}

/// Whether the header (MCAP header and metadata records) and the config
/// are intact.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartCheck {
    /// Readable at all.
    pub readable: bool,
    /// Readable, and no damage was found in it.
    pub intact: bool,
    /// A CRC vouches for it: the data-section CRC for the header and
    /// metadata (it cannot while other parts of the data section are
    /// damaged), the attachment's own CRC for the config.
    pub crc_checked: bool,
    /// Details.
    pub message: String,
}

/// The result of [`doctor`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DoctorReport {
    /// [`FORMAT`].
    pub format: &'static str,
    /// The file.
    pub path: PathBuf,
    /// Its size.
    pub bytes: u64,
    /// True when nothing is damaged and nothing is lost (an interrupted but
    /// closed recording is intact).
    pub intact: bool,
    /// Every region, in file order.
    pub regions: Vec<RegionReport>,
    /// `match`, or what is wrong with the data-section CRC.
    pub data_crc: String,
    /// `match`, or why the summary and footer are not usable.
    pub summary_crc: String,
    /// A single flipped bit located with the data-section CRC (undone when reading).
    pub corrected: Option<String>,
    /// The MCAP header and the `cgrail` and provenance metadata records.
    pub header: PartCheck,
    /// The config (metadata and `config.toml` attachment).
    pub config: PartCheck,
    /// Trials the run asks for (null when the header is unreadable).
    pub requested: Option<u64>,
    /// Trials the file should hold.
    pub expected: Option<u64>,
    /// Intact trial ranges (end exclusive).
    pub intact_trials: Vec<TrialRange>,
    /// Lost trial ranges.
    pub lost_trials: Vec<TrialRange>,
    /// Checkpoints (trial counts) that are intact and restore.
    pub usable_checkpoints: Vec<u64>,
    /// Intact checkpoints that do not restore, with why.
    pub unusable_checkpoints: Vec<String>,
    /// Every damaged part, with the trials lost with it.
    pub damage: Vec<Damage>,
    /// Why the recording cannot be read, when it cannot.
    pub error: Option<String>,
    /// What to do next.
    pub advice: String,
}

/// Examine the recording at `path`.
pub fn doctor(path: &Path) -> Result<DoctorReport> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(doctor_bytes(path, &bytes))
}

/// [`doctor`] of a recording's bytes (`path` names it): the scan's regions
/// and CRCs, then what the reader makes of the file (header, config,
/// trials, checkpoints, damage) and what to do.
pub fn doctor_bytes(path: &Path, bytes: &[u8]) -> DoctorReport {
    let s = scan::scan(bytes);
    let mut report = DoctorReport::of_scan(path, bytes.len() as u64, &s);
    let read = if bytes.is_empty() {
        Err(Error::NotRecording {
            path: path.to_path_buf(),
            what: "the file is empty".into(),
        })
    } else {
        crate::record::read_scanned(path, &s)
    };
    match read {
        Ok(rec) => report.of_recording(&s, &rec),
        Err(e) => report.unreadable(e),
    }
    report
}

impl DoctorReport {
    /// What the scan says: every region, the CRCs, a corrected bit; the
    /// rest unknown until [`DoctorReport::of_recording`].
    fn of_scan(path: &Path, bytes: u64, s: &scan::Scan) -> Self {
        let unknown = || PartCheck {
            readable: false,
            intact: false,
            crc_checked: false,
            message: String::new(),
        };
        DoctorReport {
            format: FORMAT,
            path: path.to_path_buf(),
            bytes,
            intact: false,
            regions: s.regions.iter().map(|r| region_report(s, r)).collect(),
            data_crc: data_crc_text(&s.data_crc),
            summary_crc: match (&s.summary, &s.summary_problem) {
                (Some(_), _) => "match".to_string(),
                (None, Some(p)) => p.clone(),
                (None, None) => "unavailable: the file ends before its summary".into(),
            },
            corrected: s.corrected.map(|f| {
                format!(
                    "bit {} of byte {} ({}) was flipped; the data-section CRC locates it, and \
                     readers undo it",
                    f.bit,
                    f.offset,
                    PartName::at(s, f.offset)
                )
            }),
            header: unknown(),
            config: unknown(),
            requested: None,
            expected: None,
            intact_trials: vec![],
            lost_trials: vec![],
            usable_checkpoints: vec![],
            unusable_checkpoints: vec![],
            damage: vec![],
            error: None,
            advice: String::new(),
        }
    }

    /// A file the reader refuses (`e`): nothing but its regions is known.
    fn unreadable(&mut self, e: Error) {
        let msg = e.detail();
        self.header.message = format!("unreadable: {msg}");
        self.config.message = "unknown: the header is unreadable".into();
        self.error = Some(msg);
        self.advice = format!(
            "{} cannot be read or repaired without its header and config: record the run \
             again (the regions above show what survived)",
            self.path.display()
        );
    }

    /// What the reader makes of a readable file.
    fn of_recording(&mut self, s: &scan::Scan, rec: &Recording) {
        self.header = self.header_check(s, rec);
        self.config = config_check(s, &self.header);
        self.requested = Some(rec.header.spec.trials);
        self.expected = Some(rec.expected);
        self.intact_trials = rec.intact();
        self.lost_trials = rec.lost.clone();
        let unusable = self.check_checkpoints(rec);
        self.damage = rec.damage.clone();
        self.damage.extend(unusable.iter().cloned());
        self.damage.sort_by_key(|d| (d.offset, d.len));
        self.intact = rec.damage.is_empty() && rec.lost.is_empty() && unusable.is_empty();
        self.advice = self.advice(rec, &unusable);
    }

    /// Whether the header (MCAP header and metadata records) is intact and
    /// a CRC vouches for it.
    fn header_check(&self, s: &scan::Scan, rec: &Recording) -> PartCheck {
        let damage: Vec<&Damage> = rec.damage.iter().filter(|d| d.is_header_damage()).collect();
        let what = what_run(&rec.header);
        let message = if !damage.is_empty() {
            let parts: Vec<String> = damage
                .iter()
                .map(|d| format!("{}: {}", d.part, d.message))
                .collect();
            format!("readable ({what}) but damaged: {}", parts.join("; "))
        } else if s.data_crc == DataCrc::Match {
            format!("intact ({what}; checked by the data-section CRC)")
        } else if let Some(c) = &self.corrected {
            format!("intact after correction ({what}): {c}")
        } else if matches!(s.data_crc, DataCrc::Mismatch { .. }) {
            format!(
                "readable ({what}); the data-section CRC cannot vouch for it while other parts \
                 of the data section are damaged (`cgrail repair` checks it against the rebuilt \
                 file)"
            )
        } else {
            format!(
                "readable ({what}), not checked by any CRC ({})",
                self.data_crc
            )
        };
        PartCheck {
            readable: true,
            intact: damage.is_empty(),
            crc_checked: damage.is_empty()
                && (s.data_crc == DataCrc::Match || s.corrected.is_some()),
            message,
        }
    }

    /// Restore every intact checkpoint: the usable ones are listed, the
    /// others returned as damage.
    fn check_checkpoints(&mut self, rec: &Recording) -> Vec<Damage> {
        let mut unusable = Vec::new();
        for c in &rec.checkpoints {
            match crate::record::restore::restore_checkpoint(rec, c) {
                Ok(_) => self.usable_checkpoints.push(c.trials),
                Err(why) => {
                    self.unusable_checkpoints
                        .push(format!("{}: {why}", c.name()));
                    unusable.push(rec.checkpoint_damage(c, why));
                }
            }
        }
        unusable
    }

    /// What to do next, given the checkpoints that do not restore.
    fn advice(&self, rec: &Recording, unusable: &[Damage]) -> String {
        let p = self.path.display();
        let h = &rec.header;
        if self.intact {
            if rec.expected < h.spec.trials {
                return format!(
                    "intact, but unfinished ({} of {} trials): `cgrail record --resume {p}` \
                     completes it",
                    rec.expected, h.spec.trials
                );
            }
            return "intact: nothing to do".into();
        }
        if rec.damage.is_empty() && rec.lost.is_empty() {
            // Only checkpoints that do not restore although their CRC matches.
            let names: Vec<String> = unusable.iter().map(|d| d.part.to_string()).collect();
            return format!(
                "damaged: {} cannot be restored (see above); every trial is intact, so \
                 `cgrail replay` still checks them all, and `cgrail replay --from` and \
                 `cgrail eval --at` start from an earlier checkpoint instead; record the run \
                 again to replace it",
                names.join(", ")
            );
        }
        if h.cgrail_version != env!("CARGO_PKG_VERSION") {
            return format!(
                "damaged; it was made by cgrail {}: repair it with that version \
                 (`cgrail repair {p} -o FIXED.mcap`)",
                h.cgrail_version
            );
        }
        format!(
            "damaged: `cgrail repair {p} -o FIXED.mcap` rebuilds it byte for byte by \
             re-execution (lost: {}); meanwhile readers use the intact trials",
            ranges_text(&rec.lost)
        )
    }
}

/// Region `r` of scan `s`, named ([`PartName::of`]) and checked.
fn region_report(s: &scan::Scan, r: &scan::Region) -> RegionReport {
    let (check, message) = match &r.status {
        Status::Intact if matches!(r.part, Part::MessageIndex { .. }) => ("index-ok", None),
        Status::Intact => ("crc-ok", None),
        Status::Unchecked => ("no-crc", None),
        Status::Inconsistent(m) => ("inconsistent", Some(m.clone())),
        Status::Damaged(m) => ("damaged", Some(m.clone())),
    };
    RegionReport {
        offset: r.offset,
        len: r.len,
        part: PartName::of(s, r).to_string(),
        check,
        message,
    }
}

fn data_crc_text(c: &DataCrc) -> String {
    match c {
        DataCrc::Match => "match".to_string(),
        DataCrc::Mismatch { stored, computed } => {
            format!("mismatch: stored {stored:08x}, computed {computed:08x}")
        }
        DataCrc::Unavailable(why) => format!("unavailable: {why}"),
    }
}

/// The run a header describes, e.g. `cgrail 0.2.0, c-grail seed 0, 1500
/// trials, format 4`.
fn what_run(h: &RecordingHeader) -> String {
    format!(
        "cgrail {}, {}{} seed {}, {} trials, format {}",
        h.cgrail_version,
        h.system_name(),
        if h.is_open() {
            " (an outside agent)"
        } else {
            ""
        },
        h.spec.seed,
        h.spec.trials,
        h.format_version
    )
}

/// Whether the config is intact: the metadata's copy against the
/// `config.toml` attachment's (whose CRC checks); with `header`, the
/// check of the metadata that holds the one copy.
fn config_check(s: &scan::Scan, header: &PartCheck) -> PartCheck {
    let attachment = s
        .attachments
        .iter()
        .find(|a| a.header.name == schema::CONFIG_ATTACHMENT);
    let meta_config = s
        .metadata
        .iter()
        .find(|(_, m)| m.name == schema::METADATA_NAME)
        .and_then(|(_, m)| m.metadata.get("config"));
    let (intact, crc_checked, message) = match (attachment, meta_config) {
        (Some(a), Some(m)) if a.data == m.as_bytes() => (
            true,
            true,
            "intact: the metadata's config equals the config.toml attachment, whose CRC matches",
        ),
        (Some(_), _) => (
            true,
            true,
            "the config.toml attachment is intact (CRC) and used; the metadata's copy differs \
             or is lost",
        ),
        (None, Some(_)) => (
            header.intact,
            header.crc_checked,
            "the config.toml attachment is damaged; the metadata's copy is used",
        ),
        (None, None) => (false, false, "both copies damaged"),
    };
    PartCheck {
        readable: true,
        intact,
        crc_checked,
        message: message.into(),
    }
}

/// The report as text for people.
pub fn to_text(r: &DoctorReport) -> String {
    let mut o = format!(
        "{}: {} ({} bytes)\n",
        r.path.display(),
        if r.error.is_some() {
            "UNREADABLE"
        } else if r.intact {
            "intact"
        } else {
            "DAMAGED"
        },
        r.bytes
    );
    o += "  bytes                 part                                   check\n";
    for g in &r.regions {
        let range = format!("{}..{}", g.offset, g.offset + g.len);
        let check = match g.check {
            "crc-ok" => "CRC ok".to_string(),
            "index-ok" => "ok (what its chunk implies)".to_string(),
            "no-crc" => "ok (no CRC of its own)".to_string(),
            "inconsistent" => format!(
                "CRC ok, INCONSISTENT: {}",
                g.message.as_deref().unwrap_or("")
            ),
            _ => format!("DAMAGED: {}", g.message.as_deref().unwrap_or("")),
        };
        o += &format!("  {range:<21} {:<38} {check}\n", g.part);
    }
    o += &format!("data-section CRC: {}\n", r.data_crc);
    o += &format!("summary CRC: {}\n", r.summary_crc);
    if let Some(c) = &r.corrected {
        o += &format!("corrected: {c}\n");
    }
    o += &format!("header: {}\n", r.header.message);
    o += &format!("config: {}\n", r.config.message);
    if let (Some(req), Some(exp)) = (r.requested, r.expected) {
        o += &format!(
            "trials: {exp} expected of {req} requested; intact {}; lost {}\n",
            ranges_text(&r.intact_trials),
            ranges_text(&r.lost_trials)
        );
        let cps: Vec<String> = r.usable_checkpoints.iter().map(|c| c.to_string()).collect();
        o += &format!(
            "usable checkpoints: {}\n",
            if cps.is_empty() {
                "none".into()
            } else {
                cps.join(", ")
            }
        );
        for u in &r.unusable_checkpoints {
            o += &format!("unusable checkpoint: {u}\n");
        }
    }
    if !r.damage.is_empty() {
        o += "damage:\n";
        for d in &r.damage {
            let lost = if d.lost.is_empty() {
                String::new()
            } else {
                format!("; lost trials {}", ranges_text(&d.lost))
            };
            let fixed = if d.corrected { " (corrected)" } else { "" };
            o += &format!(
                "  - {}{fixed} at byte {} ({} bytes): {}{lost}\n",
                d.part, d.offset, d.len, d.message
            );
        }
    }
    if let Some(e) = &r.error {
        o += &format!("error: {e}\n");
    }
    o += &format!("next: {}\n", r.advice);
    o
}

/// The report as one JSON object.
pub fn to_json(r: &DoctorReport) -> String {
    serde_json::to_string_pretty(r).expect("a report serialises")
}
