//! The library's one error type.
//!
//! Every fallible library call returns [`Result`]. Messages name the problem
//! and, where there is one, what to do next; the binary prints them as
//! `cgrail: {error}` and exits with code 2.
//!
//! A caller can match the kind: a file to write that exists
//! ([`Error::Exists`]), a file that is not a recording
//! ([`Error::NotRecording`]), one another cgrail version wrote
//! ([`Error::OtherVersion`]), one with no intact trial ([`Error::NoTrials`]),
//! one whose damage stops the request ([`Error::Damaged`]), a parameter out of
//! range ([`Error::Parameter`]).
//!
//! The kinds carry their numbers as fields, as the `mcap` crate's errors do
//! (mcap 0.26, `McapError`: `#[error("Chunk CRC failed (expected
//! {saved:08X}, got {calculated:08X})")] BadChunkCrc { saved: u32,
//! calculated: u32 }`): [`Error::OtherVersion`] holds the file's format
//! version and the range this build reads, and words its advice from them.
//!
//! A message never names an option of the call that failed: the library
//! does not know whether it was a flag, a keyword or a field. It names the
//! parameter as the library does (`episodes`) or says what to ask for
//! ("replace it on purpose", "the intact trials alone"), and the callers
//! word it as theirs: the `cgrail` binary as `--episodes 0`, `--force`,
//! `--partial`; the Python package as `episodes=0`, `force=True`,
//! `partial=True`. A message may name a whole cgrail command to run next
//! (`cgrail doctor FILE`), which reads the same to every caller.

use std::path::PathBuf;

/// Everything that can go wrong in cgrail.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is outside its allowed range.
    #[error(
        "config: parameter '{field}' with value {value} is not in the required range {expected}"
    )]
    Config {
        /// Dotted path of the field, e.g. `world.max_delta_deg`.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// The allowed range or set, formatted.
        expected: String,
    },
    /// A configuration file could not be parsed.
    #[error("{path}: cannot read config: {message}")]
    ConfigFile {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// A file could not be read or written. Its message holds the
    /// operating system's error, so that error is not also its
    /// `source()`: a report that prints an error and its sources prints it
    /// once.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error (in the message, not a source).
        cause: std::io::Error,
    },
    /// A file to be written exists, and the call did not ask to replace
    /// it. `cut` says it is the temporary file of a recording that was cut
    /// off, which resuming it continues. The caller words how to ask for
    /// the replacement (the CLI: `--force`; Python: `force=True`).
    #[error("{path} exists{}: replace it on purpose (`force`), or choose another path", if *.cut { " (a cut recording, which resuming it continues)" } else { "" })]
    Exists {
        /// The file.
        path: PathBuf,
        /// It is a cut recording's temporary file.
        cut: bool,
    },
    /// A file that is not a cgrail recording: not MCAP, another MCAP
    /// profile, a viewing copy written by `cgrail export`, empty, or
    /// without cgrail's metadata or `/trial` channel.
    #[error("{path}: {what}")]
    NotRecording {
        /// The file.
        path: PathBuf,
        /// What it is instead, and what to do.
        what: String,
    },
    /// A recording that another version of cgrail wrote and this one does
    /// not read: a newer or older format version, or (same version) a
    /// trial record of another layout.
    #[error("{path}: {}", other_version(*.format, .written_by, *.oldest, *.newest))]
    OtherVersion {
        /// The file.
        path: PathBuf,
        /// Its format version.
        format: u32,
        /// The cgrail version that wrote it, as its metadata says.
        written_by: String,
        /// The oldest format version this cgrail reads.
        oldest: u32,
        /// The newest format version this cgrail reads.
        newest: u32,
    },
    /// A recording that holds no intact trial to work on.
    #[error("{path}: no intact trial to work on ({why}); `cgrail doctor {}` shows why", .path.display())]
    NoTrials {
        /// The file.
        path: PathBuf,
        /// Why (cut, damaged, or recorded with no trial).
        why: String,
    },
    /// A cut or damaged recording that the request cannot use as a whole.
    /// `partial` says the request goes on with the intact trials alone when
    /// asked to (the CLI's `--partial`, `partial` in the library's plans
    /// and in Python); the caller words how to ask.
    #[error("{path}: {message}{}", if *.partial { "; asked for its intact trials alone (`partial`), it goes on with them" } else { "" })]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is damaged, and what it stops.
        message: String,
        /// The request can go on with the intact trials alone.
        partial: bool,
    },
    /// A file that does not do what it should otherwise: it cannot be
    /// written, or re-executing it does not give what it holds.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A parameter of a request outside what it can be, named as the
    /// library names it (`episodes`, `every`, `from`): the caller words it
    /// as its own option (the CLI `--episodes 0`, Python `episodes=0`).
    #[error("{name} = {value}: {problem}")]
    Parameter {
        /// The parameter's name in the library (a field of the request).
        name: &'static str,
        /// Its value, formatted.
        value: String,
        /// What is wrong with it, and what to give instead.
        problem: String,
    },
    /// A request that cannot be carried out as given.
    #[error("{0}")]
    Invalid(String),
}

/// The text of [`Error::OtherVersion`].
fn other_version(format: u32, written_by: &str, oldest: u32, newest: u32) -> String {
    let this = env!("CARGO_PKG_VERSION");
    if format > newest {
        format!(
            "recorded in format version {format}, but this cgrail ({this}) reads up to \
             version {newest}: upgrade cgrail to read it"
        )
    } else if format < oldest {
        format!(
            "recorded in old format version {format} (this cgrail reads versions {oldest} to \
             {newest}): read it with the cgrail version that wrote it ({written_by}), or \
             record it again"
        )
    } else {
        format!(
            "its trial records have a different layout than this cgrail ({this}) reads: it was \
             written by cgrail {written_by} with another record type; read it with that build, \
             or record it again"
        )
    }
}

/// Shorthand for `std::result::Result<T, cgrail::Error>`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A [`Error::Config`] for `field` with `value` outside `expected`.
    pub fn config(
        field: &str,
        value: impl std::fmt::Display,
        expected: impl std::fmt::Display,
    ) -> Self {
        Error::Config {
            field: field.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// A [`Error::Parameter`]: `name` (as the library names it) with
    /// `value`, and what is wrong with it.
    pub fn parameter(
        name: &'static str,
        value: impl std::fmt::Display,
        problem: impl Into<String>,
    ) -> Self {
        Error::Parameter {
            name,
            value: value.to_string(),
            problem: problem.into(),
        }
    }

    /// The file the error is about, when it is about one.
    pub fn path(&self) -> Option<&std::path::Path> {
        match self {
            Error::ConfigFile { path, .. }
            | Error::Io { path, .. }
            | Error::Exists { path, .. }
            | Error::NotRecording { path, .. }
            | Error::OtherVersion { path, .. }
            | Error::NoTrials { path, .. }
            | Error::Damaged { path, .. }
            | Error::Format { path, .. } => Some(path),
            Error::Config { .. } | Error::Parameter { .. } | Error::Invalid(_) => None,
        }
    }

    /// The message without the file's name in front (for a report that
    /// names the file already).
    pub fn detail(&self) -> String {
        let text = self.to_string();
        match self.path() {
            Some(p) => {
                let head = format!("{}: ", p.display());
                text.strip_prefix(&head)
                    .map_or(text.clone(), str::to_string)
            }
            None => text,
        }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause: source,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_io_error_says_its_cause_once_and_has_no_source() {
        let e = Error::io(
            "x.mcap",
            std::io::Error::new(std::io::ErrorKind::NotFound, "No such file"),
        );
        assert_eq!(e.to_string(), "x.mcap: No such file");
        assert!(std::error::Error::source(&e).is_none());
    }

    #[test]
    fn the_kinds_a_caller_matches_say_what_to_ask_for_and_name_no_flag() {
        let exists = Error::Exists {
            path: "out.mcap".into(),
            cut: false,
        };
        assert_eq!(
            exists.to_string(),
            "out.mcap exists: replace it on purpose (`force`), or choose another path"
        );
        let cut = Error::Exists {
            path: "out.mcap.tmp".into(),
            cut: true,
        };
        assert!(cut.to_string().contains("a cut recording"), "{cut}");
        let p = Error::parameter("episodes", 0, "out of range: give 1..=100000");
        assert_eq!(p.to_string(), "episodes = 0: out of range: give 1..=100000");
        assert!(p.path().is_none());
        let d = Error::Damaged {
            path: "cut.mcap".into(),
            message: "trials 480..1000 are lost".into(),
            partial: true,
        };
        assert!(d.to_string().ends_with("it goes on with them"), "{d}");
        assert_eq!(
            d.detail(),
            "trials 480..1000 are lost; asked for its intact trials alone (`partial`), it goes on with them"
        );
        for e in [&exists, &cut, &p, &d] {
            assert!(!e.to_string().contains("--"), "{e}");
        }
    }

    #[test]
    fn another_versions_file_says_which_cgrail_reads_it() {
        let of = |format| Error::OtherVersion {
            path: "old.mcap".into(),
            format,
            written_by: "0.0.9".into(),
            oldest: 3,
            newest: 5,
        };
        assert!(of(6).to_string().contains("upgrade cgrail"), "{}", of(6));
        let old = of(2).to_string();
        assert!(
            old.contains("versions 3 to 5") && old.contains("(0.0.9)"),
            "{old}"
        );
        let layout = of(4).to_string();
        assert!(
            layout.contains("different layout") && layout.contains("cgrail 0.0.9"),
            "{layout}"
        );
        assert_eq!(of(6).path(), Some(std::path::Path::new("old.mcap")));
        assert!(!of(6).detail().starts_with("old.mcap"));
    }
}
