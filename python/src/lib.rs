//! `cgrail._cgrail`: the native module under the `cgrail` Python package.
//!
//! Thin wrappers over the cgrail library: [`read`] (a recording's trials as
//! an Arrow [`table::Table`]), [`run`] (`cgrail record` in one call),
//! [`summarize`], [`replay`], [`diff`] and [`eval`] (those commands'
//! `--format json` documents), [`env::Worlds`] (the world stepped as the
//! `cgrail/Reach-v0` environment), and the command line itself
//! ([`cli_main`], the `cgrail` command of `pip install`: the CLI's own
//! source, `src/cli/`, compiled into this module). The Python package
//! (`python/cgrail/`) adds defaults, argument checks, warnings and progress
//! bars.
//!
//! # Errors
//!
//! Every library error becomes a Python exception whose message is the
//! CLI's: a missing or unreadable file an `OSError` subclass
//! (`FileNotFoundError`, ...), a file that is not a readable recording
//! `cgrail.RecordingError`, a cut or damaged one `cgrail.DamagedRecording`
//! (a `RecordingError`), a bad config `cgrail.ConfigError`, anything else
//! asked that cannot be done `ValueError`. No panic crosses into Python
//! (pyo3 turns one into `pyo3_runtime.PanicException`, which would be a
//! bug).
//!
//! # Design: the GIL and Ctrl-C
//!
//! The work runs with the GIL released (`Python::detach`). A record run
//! takes the GIL back only for a moment, at most every
//! [`POLL`] between trials, to call the progress callback and
//! `check_signals`: a pending Ctrl-C (KeyboardInterrupt) sets the library's
//! stop flag, the run finishes its trial and closes a valid, resumable file
//! (as `cgrail record` does on Ctrl-C), and then the KeyboardInterrupt is
//! raised.

mod env;
mod image;
mod open;
mod open_worlds;
mod table;

/// The command line, compiled from its own source (`src/cli/`): the
/// `cgrail` command that `pip install` puts on PATH runs [`cli::main`] in
/// this module ([`cli`] below), the same program as `cargo install`'s.
#[path = "../../src/cli/mod.rs"]
mod cli;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use cgrail::agent::System;
use cgrail::experiment::RunSpec;
use cgrail::record::schema::CheckpointPolicy;
use cgrail::record::{self, RecordPlan};
use pyo3::create_exception;
use pyo3::exceptions::{
    PyException, PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyOSError,
    PyPermissionError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;

create_exception!(
    cgrail,
    Error,
    PyException,
    "Base class of cgrail's own errors."
);
create_exception!(
    cgrail,
    RecordingError,
    Error,
    "A file that is not a readable cgrail recording."
);
create_exception!(
    cgrail,
    DamagedRecording,
    RecordingError,
    "A cut or damaged recording (read it with partial=True to use its intact trials)."
);
create_exception!(
    cgrail,
    ConfigError,
    Error,
    "A config that cannot be used: a value out of range, a file that does not parse."
);

/// How often a record run looks at Ctrl-C and reports progress.
pub const POLL: Duration = Duration::from_millis(100);

/// A library error as the Python exception its kind calls for, in
/// Python's words: a parameter as its keyword (`episodes=0`), a
/// replacement as `force=True`, the intact trials alone as `partial=True`.
fn py_err(e: cgrail::Error) -> PyErr {
    use std::io::ErrorKind;
    let msg = e.to_string();
    match &e {
        cgrail::Error::Exists { path, cut: false } => PyFileExistsError::new_err(format!(
            "{} exists: pass force=True to replace it, or choose another name",
            path.display()
        )),
        cgrail::Error::Exists { path, cut: true } => PyFileExistsError::new_err(format!(
            "{p} exists (a cut recording?): continue it with `cgrail record --resume {p}`, \
             or pass force=True to start over",
            p = path.display()
        )),
        cgrail::Error::Parameter {
            name,
            value,
            problem,
        } => PyValueError::new_err(format!("{}={value}: {problem}", keyword(name))),
        cgrail::Error::Damaged {
            path,
            message,
            partial,
        } => DamagedRecording::new_err(format!(
            "{}: {message}{}",
            path.display(),
            if *partial {
                ": pass partial=True to go on with the intact trials alone"
            } else {
                ""
            }
        )),
        cgrail::Error::NotRecording { .. }
        | cgrail::Error::OtherVersion { .. }
        | cgrail::Error::NoTrials { .. } => RecordingError::new_err(msg),
        cgrail::Error::Io { cause, .. } => match cause.kind() {
            ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            ErrorKind::AlreadyExists => PyFileExistsError::new_err(msg),
            ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            ErrorKind::IsADirectory => PyIsADirectoryError::new_err(msg),
            _ => PyOSError::new_err(msg),
        },
        cgrail::Error::Format { .. } => RecordingError::new_err(msg),
        cgrail::Error::Config { .. } | cgrail::Error::ConfigFile { .. } => {
            ConfigError::new_err(msg)
        }
        cgrail::Error::Invalid(_) => PyValueError::new_err(msg),
    }
}

/// The Python keyword of the library's parameter `name` (a field of its
/// request): `replay`'s range is `start`/`stop`, the rest keep their names.
fn keyword(name: &str) -> &str {
    match name {
        "from" => "start",
        "to" => "stop",
        n => n,
    }
}

fn arrow_err(e: arrow_schema::ArrowError) -> PyErr {
    PyRuntimeError::new_err(format!("cannot build the Arrow table: {e}"))
}

/// What [`read`] found wrong, before it becomes an exception.
enum ReadError {
    Cgrail(cgrail::Error),
    Damaged(String),
}

/// Read the recording at `path` as a [`table::Table`] of its intact trials.
///
/// The whole file is checked now, by the library's reader rules
/// ([`record::read_index`]); the table keeps the file's bytes and streams
/// its rows when a consumer reads it. A cut or damaged file raises
/// `DamagedRecording` with the CLI's warning, unless `partial`; a recording
/// that holds no intact trial is refused either way. An interrupted
/// (closed but shorter) recording is read, and its `warning` says so.
#[pyfunction]
#[pyo3(signature = (path, partial=false))]
fn read(py: Python<'_>, path: PathBuf, partial: bool) -> PyResult<table::Table> {
    let out = py.detach(|| -> Result<table::Table, ReadError> {
        let bytes =
            std::fs::read(&path).map_err(|e| ReadError::Cgrail(cgrail::Error::io(&path, e)))?;
        let index = record::read_index(&path, &bytes).map_err(ReadError::Cgrail)?;
        let damaged = index.is_damaged();
        if damaged && !partial {
            // The CLI's warning says what it goes on with ("using its N
            // intact trials"); here nothing is used: the read is refused.
            let w = index.warning().unwrap_or_default();
            let w = record::damage::as_refusal(&w);
            return Err(ReadError::Damaged(format!(
                "{w}; cgrail.read(..., partial=True) reads its intact trials"
            )));
        }
        // The library's refusal of a file without trials, with its message.
        let index = index.require_trials().map_err(|e| match e {
            e @ cgrail::Error::NoTrials { .. } if damaged => ReadError::Damaged(e.to_string()),
            e => ReadError::Cgrail(e),
        })?;
        Ok(table::Table::new(
            table::Source::new(bytes, index),
            path.display().to_string(),
        ))
    });
    out.map_err(|e| match e {
        ReadError::Cgrail(e) => py_err(e),
        ReadError::Damaged(m) => DamagedRecording::new_err(m),
    })
}

/// A config from a TOML file or from a JSON text of the same tables
/// (what the Python package makes of a dict). The dict is read as itself,
/// not as TOML: an error names its key, not a line of a file it never was.
fn config(file: Option<PathBuf>, json: Option<String>) -> Result<cgrail::Config, cgrail::Error> {
    match (file, json) {
        (Some(p), _) => cgrail::Config::from_toml_file(&p),
        (None, Some(text)) => {
            let bad = |m: String| cgrail::Error::ConfigFile {
                path: PathBuf::from("config={...}"),
                message: format!(
                    "{m}; give a dict of the tables `cgrail config` prints, e.g. \
                     {{\"agent\": {{\"goal_tau\": 0.02}}, \"world\": {{\"max_steps\": 400}}}}"
                ),
            };
            let v: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
            let cfg: cgrail::Config = serde_json::from_value(v).map_err(|e| bad(e.to_string()))?;
            cfg.validate()?;
            Ok(cfg)
        }
        (None, None) => Ok(cgrail::Config::default()),
    }
}

/// The output checks of `cgrail record`, worded for Python.
fn check_output(out: &Path, force: bool) -> PyResult<()> {
    let p = out.display();
    if out.is_dir() {
        return Err(PyIsADirectoryError::new_err(format!(
            "{p} is a folder, not a file name: name the output file, e.g. {p}/NAME.mcap"
        )));
    }
    record::recorder::check_output(out, force).map_err(py_err)
}

/// Run an experiment and record it, as `cgrail record` does (the same
/// bytes). Returns `(path, trials written, trials asked for, interrupted)`.
///
/// `progress(done, total)` is called at most every [`POLL`], with the GIL.
#[pyfunction]
#[pyo3(signature = (system, seed, trials, out=None, config_file=None, config_json=None,
                    force=false, checkpoint_every=None, checkpoint_budget_mb=None, progress=None))]
#[allow(
    clippy::too_many_arguments,
    reason = "one parameter per argument of its Python signature (`#[pyo3(signature)]` above)"
)]
fn run(
    py: Python<'_>,
    system: &str,
    seed: u64,
    trials: u64,
    out: Option<PathBuf>,
    config_file: Option<PathBuf>,
    config_json: Option<String>,
    force: bool,
    checkpoint_every: Option<u64>,
    checkpoint_budget_mb: Option<u64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(PathBuf, u64, u64, bool)> {
    let system: System = system.parse().map_err(py_err)?;
    if trials == 0 {
        return Err(PyValueError::new_err(
            "trials=0: give a positive number of trials, e.g. 50000",
        ));
    }
    let config = config(config_file, config_json).map_err(py_err)?;
    let spec = RunSpec {
        system,
        seed,
        trials,
        config,
    };
    let output = out.unwrap_or_else(|| record::recorder::default_output(&spec));
    check_output(&output, force)?;
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| py_err(cgrail::Error::io(dir, e)))?;
    }
    let defaults = CheckpointPolicy::default();
    let plan = RecordPlan {
        output,
        spec,
        force,
        checkpoints: CheckpointPolicy {
            every: checkpoint_every.unwrap_or(defaults.every),
            budget_bytes: checkpoint_budget_mb
                .map_or(defaults.budget_bytes, |mb| mb.saturating_mul(1_000_000)),
        },
    };
    let stop = AtomicBool::new(false);
    let mut pending: Option<PyErr> = None;
    let mut last = Instant::now();
    let report = py.detach(|| {
        record::record(&plan, &stop, &mut |done, total| {
            if last.elapsed() < POLL && done < total {
                return;
            }
            last = Instant::now();
            Python::attach(|py| {
                let r = py.check_signals().and_then(|()| match &progress {
                    Some(f) => f.call1(py, (done, total)).map(drop),
                    None => Ok(()),
                });
                if let Err(e) = r
                    && pending.is_none()
                {
                    pending = Some(e);
                    stop.store(true, Ordering::SeqCst);
                }
            });
        })
    });
    let report = report.map_err(py_err)?;
    if let Some(e) = pending {
        return Err(e);
    }
    Ok((
        report.output,
        report.trials,
        report.requested,
        report.interrupted,
    ))
}

/// `cgrail summarize --format json` of `paths` (files, in order): the JSON
/// text and the warnings the CLI prints.
#[pyfunction]
#[pyo3(signature = (paths, every=None))]
fn summarize(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    every: Option<u64>,
) -> PyResult<(String, Vec<String>)> {
    if every == Some(0) {
        return Err(PyValueError::new_err(
            "every=0: give a positive number of trials between curve points, e.g. 1000",
        ));
    }
    py.detach(|| {
        let recs = paths
            .iter()
            .map(|p| record::read_with_trials(p))
            .collect::<Result<Vec<_>, _>>()?;
        let mut notes: Vec<String> = recs.iter().filter_map(|r| r.warning()).collect();
        let s = cgrail::summary::summarize(&recs, every)?;
        for a in &s.aggregates {
            if let Some(cut) = &a.cut {
                notes.push(format!("{}: {cut}", a.label));
            }
        }
        Ok((cgrail::summary::to_json(&s), notes))
    })
    .map_err(py_err)
}

/// `cgrail ARGS...` in this process: `argv` is `sys.argv` (the program
/// name first); returns the exit code. Standard input, output and error are
/// the process's; Ctrl-C is the CLI's (record and sweep close their files).
#[pyfunction]
#[pyo3(name = "cli")]
fn cli_main(py: Python<'_>, argv: Vec<std::ffi::OsString>) -> u8 {
    let code = py.detach(|| cli::main(argv));
    // `ExitCode` shows no number, but compares: find which it is.
    (0..=u8::MAX)
        .find(|&k| std::process::ExitCode::from(k) == code)
        .unwrap_or(2)
}

/// `cgrail replay --format json`: the `cgrail-replay/1` document and the
/// warning (or the one line saying what is incomplete) the CLI prints.
#[pyfunction]
#[pyo3(signature = (path, start=None, stop=None, partial=false))]
fn replay(
    py: Python<'_>,
    path: PathBuf,
    start: Option<u64>,
    stop: Option<u64>,
    partial: bool,
) -> PyResult<(String, Option<String>)> {
    use cgrail::replay::{ReplayPlan, Status};
    let plan = ReplayPlan {
        path,
        from: start,
        to: stop,
        partial,
    };
    let report = py
        .detach(|| cgrail::replay::replay(&plan, &mut |_, _| {}))
        .map_err(py_err)?;
    let note = match report.status {
        Status::Incomplete => Some(format!("incomplete: {}", report.summary_line())),
        _ => report.warning.clone(),
    };
    Ok((cli::replay::json(&report), note))
}

/// `cgrail diff --format json A B`: the document and the warnings.
#[pyfunction]
fn diff(py: Python<'_>, a: PathBuf, b: PathBuf) -> PyResult<(String, Vec<String>)> {
    py.detach(|| {
        let a = record::read_with_trials(&a)?;
        let b = record::read_with_trials(&b)?;
        let report = cgrail::diff::diff(&a, &b);
        Ok((cgrail::diff::to_json(&report), report.warnings.clone()))
    })
    .map_err(py_err)
}

/// `cgrail eval --format json`: the `cgrail-eval/1` document and the
/// warning of a partial evaluation.
#[pyfunction]
#[pyo3(signature = (path, at=None, checkpoints=false, episodes=None, noise="agent", partial=false, threads=0))]
#[allow(
    clippy::too_many_arguments,
    reason = "one parameter per argument of its Python signature (`#[pyo3(signature)]` above)"
)]
fn eval(
    py: Python<'_>,
    path: PathBuf,
    at: Option<u64>,
    checkpoints: bool,
    episodes: Option<u32>,
    noise: &str,
    partial: bool,
    threads: usize,
) -> PyResult<(String, Option<String>)> {
    use cgrail::eval::{EvalNoise, EvalOptions, EvalPlan};
    let noise = match noise {
        "agent" => EvalNoise::Agent,
        "none" => EvalNoise::None,
        _ => {
            return Err(PyValueError::new_err(format!(
                "noise={noise:?}: give \"agent\" (each expert's own noise) or \"none\""
            )));
        }
    };
    let defaults = EvalOptions::default();
    let plan = EvalPlan {
        path,
        at,
        checkpoints,
        options: EvalOptions {
            episodes: episodes.unwrap_or(defaults.episodes),
            noise,
        },
        partial,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))?;
    let report = py
        .detach(|| pool.install(|| cgrail::eval::run(&plan)))
        .map_err(py_err)?;
    let text = serde_json::to_string(&report)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot write the eval report: {e}")))?;
    Ok((text, report.partial.clone()))
}

/// The cgrail version this module was built from.
const VERSION: &str = env!("CARGO_PKG_VERSION");

#[pymodule]
fn _cgrail(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", VERSION)?;
    m.add("Error", py.get_type::<Error>())?;
    m.add("RecordingError", py.get_type::<RecordingError>())?;
    m.add("DamagedRecording", py.get_type::<DamagedRecording>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add_class::<table::Table>()?;
    m.add_class::<env::Worlds>()?;
    m.add_class::<open::OpenWorld>()?;
    m.add_class::<open_worlds::OpenWorlds>()?;
    m.add_function(wrap_pyfunction!(open::open_reference, m)?)?;
    m.add_function(wrap_pyfunction!(open::evaluate_policy, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(summarize, m)?)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(replay, m)?)?;
    m.add_function(wrap_pyfunction!(diff, m)?)?;
    m.add_function(wrap_pyfunction!(eval, m)?)?;
    Ok(())
}
