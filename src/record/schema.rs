//! The versioned record schema: what a cgrail recording holds and how each
//! part is encoded. [`crate::record`] describes the file as a whole.
//!
//! # Design
//!
//! The `/trial` messages are [`TrialRecord`]s in postcard (serde's compact,
//! canonical binary encoding). The channel's schema record carries a JSON
//! description of that layout, traced from the Rust type with
//! `serde-reflection`, so the schema changes whenever the record type does.
//! A reader accepts a file only when its format version is one it knows and
//! its layout description equals the reader's own: a file written by a
//! build whose record type differs is refused with a clear message instead
//! of being decoded into garbage.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::agent::System;
use crate::experiment::{Outcome, RunSpec, TrialRecord};

/// The record format version this build writes. Bump it whenever the
/// layout of anything in the file changes ([`TrialRecord`], metadata keys,
/// checkpoint framing, the postcard state in a checkpoint, the MCAP records
/// written). It reads every version from [`OLDEST_READABLE`] on: a reader
/// that learns a new version keeps reading the older ones
/// (`fixtures/v3/` and `tests/archive.rs` hold it to that).
///
/// - 4 (cgrail 0.2.0 on): every chunk is followed by its MCAP message
///   index records, so MCAP's indexed readers (Foxglove's among them) read
///   the file; nothing else changed.
/// - 3 (cgrail 0.1.0): checkpoints hold `agent.scd_expert_level` in the
///   agent's config.
/// - 2: the first published layout.
pub const FORMAT_VERSION: u32 = 4;

/// The format version of an outside agent's recording ([`crate::record::outside`]):
/// format 4's file with `cgrail.OpenTrial` records on `/trial` and the
/// metadata key `agent = outside` (the `system` key then holds the agent's
/// own name). cgrail's own systems are still written in format
/// [`FORMAT_VERSION`], which holds everything they record, so their
/// recordings are byte for byte what cgrail 0.2.0 wrote.
///
/// - 5 (cgrail 0.2.0 on, after #29): the first layout of `OpenTrial`.
pub const OPEN_FORMAT_VERSION: u32 = 5;

/// The newest format version this build reads.
pub const NEWEST_READABLE: u32 = OPEN_FORMAT_VERSION;

/// The schema name of the `/trial` channel of an outside agent's recording.
pub const OPEN_TRIAL_SCHEMA_NAME: &str = "cgrail.OpenTrial";

/// The metadata key (and its value) that marks an outside agent's recording.
pub const AGENT_KEY: (&str, &str) = ("agent", "outside");

/// The oldest format version this build reads. Files of older versions
/// are refused with the version that wrote them.
pub const OLDEST_READABLE: u32 = 3;

/// Does a file of `format_version` carry message index records after its
/// chunks?
pub fn has_message_indexes(format_version: u32) -> bool {
    format_version >= 4
}

/// The MCAP header profile of every cgrail recording.
pub const PROFILE: &str = "cgrail";

/// The header profile of the viewing copies `cgrail export` writes.
pub const EXPORT_PROFILE: &str = "cgrail-export";

/// The name of the metadata record that replay and diff compare.
pub const METADATA_NAME: &str = "cgrail";

/// The name of the metadata record holding provenance (shown, never compared).
pub const PROVENANCE_NAME: &str = "cgrail.provenance";

/// The attachment holding the config as TOML.
pub const CONFIG_ATTACHMENT: &str = "config.toml";

/// The prefix of periodic checkpoint attachment names; the suffix is the
/// trial count (8 digits).
pub const CHECKPOINT_PREFIX: &str = "checkpoint-";

/// The prefix of the checkpoint an interrupted run writes where it stopped.
pub const STOP_CHECKPOINT_PREFIX: &str = "stop-checkpoint-";

/// The media type of checkpoint attachments.
pub const CHECKPOINT_MEDIA_TYPE: &str = "application/x-cgrail-checkpoint+postcard+zstd";

/// The topic of the per-trial decision records.
pub const TRIAL_TOPIC: &str = "/trial";

/// The schema name of the `/trial` channel.
pub const TRIAL_SCHEMA_NAME: &str = "cgrail.TrialRecord";

/// The schema encoding of the `/trial` channel: a JSON layout description.
pub const TRIAL_SCHEMA_ENCODING: &str = "cgrail-postcard-layout+json";

/// The message encoding of the `/trial` channel.
pub const TRIAL_MESSAGE_ENCODING: &str = "postcard";

/// A chunk is closed (and the file flushed) after this many trials...
pub const FLUSH_TRIALS: u64 = 1024;

/// ...or as soon as the trials since the last flush took this many
/// simulated steps, whichever comes first.
///
/// # Design
///
/// Where chunks end changes the file's bytes, so the flush budget is counted
/// in trials and simulated steps (both part of the recorded run), never in
/// wall time. Wall time per trial grows with its steps, so a step budget
/// bounds the trials a killed `record` loses to about a second of work
/// (measured: ~2 µs per step and ~1.5 ms per trial for C-GRAIL in a release
/// build; a chunk then holds a few hundred trials, ~30 kB compressed).
pub const FLUSH_STEPS: u64 = 262_144;

/// The MCAP header's `library` field: fixed per cgrail version, never
/// machine-dependent.
pub fn library() -> String {
    library_of(env!("CARGO_PKG_VERSION"))
}

/// The `library` field of a file written by cgrail `version`.
pub fn library_of(version: &str) -> String {
    format!("cgrail {version}")
}

/// The contents of the `/trial` schema record this build writes: format
/// version, encoding and the serde layout of [`TrialRecord`] (JSON with
/// sorted keys).
pub fn trial_schema() -> Vec<u8> {
    trial_schema_of(FORMAT_VERSION)
}

/// The `/trial` schema record of an outside agent's recording of
/// `format_version`: the serde layout of [`super::open_trial::OpenTrial`].
pub fn open_trial_schema_of(format_version: u32) -> Vec<u8> {
    describe(
        format_version,
        "OpenTrial",
        "layout traced by serde-reflection; structs list fields in wire order; an outside \
         agent's episode: its commands re-simulate the world (docs/agents.md)",
        open_trial_layout(),
    )
}

/// A schema record: the format version, postcard with one `root` per
/// message, a note, and the root's serde `layout` (JSON with sorted keys).
fn describe(
    format_version: u32,
    root: &'static str,
    note: &'static str,
    layout: serde_reflection::Registry,
) -> Vec<u8> {
    #[derive(Serialize)]
    struct Description {
        format_version: u32,
        encoding: String,
        root: &'static str,
        note: &'static str,
        layout: serde_reflection::Registry,
    }
    let d = Description {
        format_version,
        encoding: format!(
            "postcard 1 (https://postcard.jamesmunns.com/wire-format): one {root} per message"
        ),
        root,
        note,
        layout,
    };
    serde_json::to_vec_pretty(&d).expect("the schema description serialises")
}

/// The serde layout of [`super::open_trial::OpenTrial`].
pub fn open_trial_layout() -> serde_reflection::Registry {
    use super::open_trial::OpenTrial;
    use serde_reflection::{Tracer, TracerConfig};
    let mut tracer = Tracer::new(TracerConfig::default());
    let traced = tracer
        .trace_simple_type::<OpenTrial>()
        .and_then(|_| tracer.trace_simple_type::<Outcome>())
        .and_then(|_| tracer.trace_simple_type::<super::open_trial::CommandLog>());
    if let Err(e) = traced {
        panic!("record schema: cannot trace OpenTrial: {e}");
    }
    match tracer.registry() {
        Ok(r) => r,
        Err(e) => panic!("record schema: {e}: trace every enum inside OpenTrial"),
    }
}

/// The `/trial` schema record of `header`'s file: an outside agent's or
/// cgrail's own.
pub fn schema_of(header: &RecordingHeader) -> (&'static str, Vec<u8>) {
    if header.agent.is_some() {
        (
            OPEN_TRIAL_SCHEMA_NAME,
            open_trial_schema_of(header.format_version),
        )
    } else {
        (TRIAL_SCHEMA_NAME, trial_schema_of(header.format_version))
    }
}

/// The `/trial` schema record of a file of `format_version` (the layout of
/// [`TrialRecord`] is the same in every version this build reads).
pub fn trial_schema_of(format_version: u32) -> Vec<u8> {
    describe(
        format_version,
        "TrialRecord",
        "layout traced by serde-reflection; structs list fields in wire order",
        trial_layout(),
    )
}

/// The serde layout of [`TrialRecord`].
///
/// Every enum reachable from [`TrialRecord`] must be traced here as well;
/// the unit test `schema_traces` fails with the enum's name otherwise.
pub fn trial_layout() -> serde_reflection::Registry {
    use serde_reflection::{Tracer, TracerConfig};
    let mut tracer = Tracer::new(TracerConfig::default());
    let traced = tracer
        .trace_simple_type::<TrialRecord>()
        .and_then(|_| tracer.trace_simple_type::<Outcome>());
    if let Err(e) = traced {
        panic!("record schema: cannot trace TrialRecord: {e}");
    }
    match tracer.registry() {
        Ok(r) => r,
        Err(e) => panic!(
            "record schema: {e}: trace every enum inside TrialRecord in src/record/schema.rs"
        ),
    }
}

/// When periodic checkpoints are taken.
///
/// # Design
///
/// A checkpoint is written every `every` trials until the next one would
/// take the checkpoints' total compressed size over `budget_bytes`; from
/// then on none is written. Checkpoint sizes are a function of the run, so
/// the schedule is too. C-GRAIL states are a few hundred kB and all fit;
/// C-Transfer's reach 50+ MB within 5,000 trials, so its recordings keep
/// none by default and `replay --from` re-executes from trial 0 (about a
/// minute for 50,000 trials) instead of the file growing by gigabytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CheckpointPolicy {
    /// Trials between two periodic checkpoints (0: none).
    pub every: u64,
    /// Most compressed bytes all periodic checkpoints together may take.
    pub budget_bytes: u64,
}

impl Default for CheckpointPolicy {
    fn default() -> Self {
        CheckpointPolicy {
            every: 5_000,
            budget_bytes: 32_000_000,
        }
    }
}

impl CheckpointPolicy {
    /// Is a periodic checkpoint due after `trials` trials of a `total`-trial run?
    /// (Never at the end of the run.)
    pub fn due(&self, trials: u64, total: u64) -> bool {
        self.every > 0 && trials > 0 && trials.is_multiple_of(self.every) && trials < total
    }
}

/// What a recording says about itself: everything replay and diff compare
/// (the run's spec, format and checkpoint spacing) and provenance they don't.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingHeader {
    /// Format version of the file.
    pub format_version: u32,
    /// The cgrail version that wrote it.
    pub cgrail_version: String,
    /// System, seed, number of trials requested, config.
    pub spec: RunSpec,
    /// When periodic checkpoints are taken.
    pub checkpoints: CheckpointPolicy,
    /// Where it was made (target architecture and OS); shown, never compared.
    pub provenance: BTreeMap<String, String>,
    /// The config text the recording stores, when the header was read
    /// from one (`None` for a new recording). [`RecordingHeader::metadata`]
    /// and the `config.toml` attachment write it back unchanged while it
    /// still reads to `spec.config`, so `repair` and `record --resume`
    /// rebuild a recording whose config was written in an older form of
    /// the dump (e.g. with the shared plate layout beside the per-sphere
    /// one, before `Config` said each thing one way) byte for byte.
    pub recorded_config: Option<String>,
    /// An outside agent's own name (`spec.system` is then
    /// [`System::Outside`]); `None` for cgrail's own systems.
    pub agent: Option<String>,
}

impl RecordingHeader {
    /// The system's name as every output shows it: cgrail's own
    /// (`c-grail`) or the outside agent's.
    pub fn system_name(&self) -> &str {
        match &self.agent {
            Some(a) => a,
            None => self.spec.system.name(),
        }
    }

    /// Is it an outside agent's recording?
    pub fn is_open(&self) -> bool {
        self.agent.is_some()
    }

    /// The header of a new recording of `spec` by this build.
    pub fn new(spec: &RunSpec, checkpoints: CheckpointPolicy) -> Self {
        let mut provenance = BTreeMap::new();
        provenance.insert(
            "target".to_string(),
            format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS),
        );
        RecordingHeader {
            format_version: FORMAT_VERSION,
            cgrail_version: env!("CARGO_PKG_VERSION").to_string(),
            spec: spec.clone(),
            checkpoints,
            provenance,
            recorded_config: None,
            agent: None,
        }
    }

    /// The config as this recording writes it: [`Self::recorded_config`]
    /// when it reads to `spec.config`, else `spec.config`'s dump.
    pub fn config_text(&self) -> String {
        match &self.recorded_config {
            Some(t)
                if crate::config::Config::from_recorded_toml(
                    t,
                    std::path::Path::new("<recorded config>"),
                )
                .is_ok_and(|c| c == self.spec.config) =>
            {
                t.clone()
            }
            _ => self.spec.config.to_toml(),
        }
    }

    /// The `cgrail` metadata record's key/value pairs.
    pub fn metadata(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("format_version".into(), self.format_version.to_string());
        m.insert("cgrail_version".into(), self.cgrail_version.clone());
        m.insert("system".into(), self.system_name().to_string());
        if self.agent.is_some() {
            m.insert(AGENT_KEY.0.into(), AGENT_KEY.1.into());
        }
        m.insert("seed".into(), self.spec.seed.to_string());
        // An outside agent's recording does not know its length when it
        // starts: `trials` is 0 there, and a reader counts what it holds.
        let trials = if self.agent.is_some() {
            0
        } else {
            self.spec.trials
        };
        m.insert("trials".into(), trials.to_string());
        m.insert(
            "checkpoint_every".into(),
            self.checkpoints.every.to_string(),
        );
        m.insert(
            "checkpoint_budget".into(),
            self.checkpoints.budget_bytes.to_string(),
        );
        m.insert("config".into(), self.config_text());
        m
    }

    /// Parse a `cgrail` metadata record (and, if present, provenance).
    /// Errors are plain: the reader adds the file name.
    pub fn from_metadata(
        m: &BTreeMap<String, String>,
        provenance: Option<&BTreeMap<String, String>>,
    ) -> Result<Self, HeaderProblem> {
        let get = |k: &str| {
            m.get(k)
                .ok_or_else(|| format!("the cgrail metadata record has no '{k}'"))
        };
        let format_version: u32 = get("format_version")?
            .parse()
            .map_err(|_| "the cgrail metadata has a malformed format_version".to_string())?;
        if !(OLDEST_READABLE..=NEWEST_READABLE).contains(&format_version) {
            return Err(HeaderProblem::OtherVersion {
                format: format_version,
                written_by: m
                    .get("cgrail_version")
                    .map_or("unknown", |s| s.as_str())
                    .to_string(),
            });
        }
        let num = |k: &str| -> Result<u64, String> {
            get(k)?
                .parse()
                .map_err(|_| format!("the cgrail metadata has a malformed '{k}'"))
        };
        let outside = match m.get(AGENT_KEY.0) {
            None => false,
            Some(v) if v == AGENT_KEY.1 => true,
            Some(v) => {
                return Err(format!(
                    "the cgrail metadata says agent = '{v}'; this cgrail knows only '{}'",
                    AGENT_KEY.1
                )
                .into());
            }
        };
        if outside != (format_version >= OPEN_FORMAT_VERSION) {
            return Err(HeaderProblem::Malformed(if outside {
                format!("an outside agent's recording in format version {format_version}: damaged")
            } else {
                format!(
                    "format version {format_version} holds outside agents' recordings, but this \
                     one has no agent = outside: damaged"
                )
            }));
        }
        let (system, agent) = if outside {
            let name = get("system")?;
            super::open_trial::check_agent_name(name).map_err(|e| e.to_string())?;
            (System::Outside, Some(name.clone()))
        } else {
            let system: System = get("system")?
                .parse()
                .map_err(|e: crate::Error| e.to_string())?;
            (system, None)
        };
        // A recording keeps the config it ran with, also one written before
        // the one-way rule (`Config::from_recorded_toml`).
        let config = crate::config::Config::from_recorded_toml(
            get("config")?,
            std::path::Path::new("<recorded config>"),
        )
        .map_err(|e| format!("its config: {e}"))?;
        Ok(RecordingHeader {
            format_version,
            cgrail_version: get("cgrail_version")?.clone(),
            spec: RunSpec {
                system,
                seed: num("seed")?,
                trials: num("trials")?,
                config,
            },
            checkpoints: CheckpointPolicy {
                every: num("checkpoint_every")?,
                budget_bytes: num("checkpoint_budget")?,
            },
            provenance: provenance.cloned().unwrap_or_default(),
            recorded_config: Some(get("config")?.clone()),
            agent,
        })
    }
}

/// Why a `cgrail` metadata record gives no [`RecordingHeader`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum HeaderProblem {
    /// A format version outside [`OLDEST_READABLE`]..=[`NEWEST_READABLE`]
    /// (the reader makes it [`crate::Error::OtherVersion`]).
    OtherVersion {
        /// The file's format version.
        format: u32,
        /// The cgrail version that wrote it (`unknown` if not said).
        written_by: String,
    },
    /// A field missing or malformed.
    Malformed(String),
}

impl From<String> for HeaderProblem {
    fn from(m: String) -> Self {
        HeaderProblem::Malformed(m)
    }
}

/// Encode one record for the `/trial` channel.
pub fn encode_trial(record: &TrialRecord) -> Vec<u8> {
    postcard::to_stdvec(record).expect("a TrialRecord always serialises")
}

/// Decode one `/trial` message.
pub fn decode_trial(data: &[u8]) -> Result<TrialRecord, postcard::Error> {
    postcard::from_bytes(data)
}

/// Encode one outside agent's trial for the `/trial` channel.
pub fn encode_open_trial(record: &super::open_trial::OpenTrial) -> Vec<u8> {
    postcard::to_stdvec(record).expect("an OpenTrial always serialises")
}

/// Decode one `/trial` message of an outside agent's recording.
pub fn decode_open_trial(data: &[u8]) -> Result<super::open_trial::OpenTrial, postcard::Error> {
    postcard::from_bytes(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_traces() {
        let s = trial_schema();
        let v: serde_json::Value = serde_json::from_slice(&s).unwrap();
        assert_eq!(v["format_version"], FORMAT_VERSION);
        assert!(v["layout"]["TrialRecord"]["STRUCT"].is_array());
        assert!(v["layout"]["Outcome"]["ENUM"].is_object());
    }

    #[test]
    fn schema_is_stable_across_calls() {
        assert_eq!(trial_schema(), trial_schema());
    }

    #[test]
    fn header_metadata_round_trips() {
        let spec = RunSpec {
            system: System::Bandit,
            seed: 7,
            trials: 123,
            config: Default::default(),
        };
        let h = RecordingHeader::new(
            &spec,
            CheckpointPolicy {
                every: 50,
                budget_bytes: 1000,
            },
        );
        let mut back = RecordingHeader::from_metadata(&h.metadata(), Some(&h.provenance)).unwrap();
        assert_eq!(back.recorded_config, Some(spec.config.to_toml()));
        back.recorded_config = None;
        assert_eq!(back, h);
    }

    #[test]
    fn newer_format_is_refused_with_a_hint() {
        let spec = RunSpec {
            system: System::CGrail,
            seed: 0,
            trials: 1,
            config: Default::default(),
        };
        let mut m = RecordingHeader::new(&spec, CheckpointPolicy::default()).metadata();
        m.insert("format_version".into(), (NEWEST_READABLE + 1).to_string());
        let e = RecordingHeader::from_metadata(&m, None).unwrap_err();
        assert!(
            matches!(e, HeaderProblem::OtherVersion { format, .. } if format == NEWEST_READABLE + 1),
            "{e:?}"
        );
    }
}
