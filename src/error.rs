//! The library's one error type.
//!
//! Every fallible library call returns [`Result`]. Messages name the problem
//! and, where there is one, what to do next; the binary prints them as
//! `cgrail: {error}` and exits with code 2.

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
    /// A file is not what it should be (not a recording, damaged, too new).
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A request that cannot be carried out as given.
    #[error("{0}")]
    Invalid(String),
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
}
