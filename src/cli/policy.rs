//! The command line's conventions in one place (README, "Command-line
//! conventions"): how outputs are checked before any work starts, and the
//! bounds of every count an argument gives.

use std::io::Write;
use std::path::Path;

/// The output name that means standard output, as every Unix tool reads it
/// (`-o -`, `--plot -`, `--sbatch -`).
pub const STDOUT: &str = "-";

/// Whether an output path is [`STDOUT`].
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT
}

/// Refuse `-` for an output that must be a file or folder (`what` says
/// why), naming the flag and what to give instead.
pub fn file_only(path: &Path, flag: &str, what: &str) -> anyhow::Result<()> {
    if is_stdout(path) {
        anyhow::bail!("{flag} -: {what}, not standard output: name a file or folder for it");
    }
    Ok(())
}

/// Write an output: to standard output for [`STDOUT`], else to the file.
/// A reader that stops reading (`| head`) is not an error.
pub fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    if is_stdout(path) {
        let mut out = std::io::stdout().lock();
        return match out.write_all(bytes).and_then(|()| out.flush()) {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                Err(anyhow::anyhow!("cannot write to standard output: {e}"))
            }
            _ => Ok(()),
        };
    }
    std::fs::write(path, bytes).map_err(|e| cgrail::Error::io(path, e))?;
    Ok(())
}

/// How an output is named in a message: the path, or "standard output".
pub fn name(path: &Path) -> String {
    if is_stdout(path) {
        "standard output".into()
    } else {
        path.display().to_string()
    }
}

/// What to do when an output file's folder does not exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Folder {
    /// Create it (the commands that write recordings: `record`, `repair`).
    Create,
    /// Refuse before any work, naming the missing folder.
    MustExist,
}

/// Check an output file before any work starts: a folder is not a file
/// name, an existing file is replaced only with `--force`, and a missing
/// folder is created or refused as `folder` says. [`STDOUT`] passes (the
/// commands that cannot write there refuse it first with [`file_only`]).
pub fn output(path: &Path, force: bool, folder: Folder) -> anyhow::Result<()> {
    if is_stdout(path) {
        return Ok(());
    }
    let p = path.display();
    if path.is_dir() {
        anyhow::bail!("{p} is a folder, not a file name: name the output file, e.g. {p}/NAME");
    }
    if path.exists() && !force {
        // Worded as every library refusal of an existing file (`in_our_words`).
        return Err(cgrail::Error::Exists {
            path: path.to_path_buf(),
            cut: false,
        }
        .into());
    }
    if folder == Folder::MustExist
        && let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        let d = dir.display();
        if dir.exists() {
            anyhow::bail!("{p}: {d} is not a folder: choose another place for the output");
        }
        anyhow::bail!(
            "{p}: the folder {d} does not exist: create it first (mkdir -p {d}) or choose another place"
        );
    }
    Ok(())
}

/// Check an SVG output: its name must end in `.svg` (cgrail draws SVG only),
/// then [`output`] with [`Folder::MustExist`]; [`STDOUT`] passes.
pub fn svg_output(path: &Path, flag: &str, force: bool) -> anyhow::Result<()> {
    if is_stdout(path) {
        return Ok(());
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !ext.eq_ignore_ascii_case("svg") {
        anyhow::bail!(
            "{flag} {}: cgrail draws SVG only; name the file *.svg \
             (for a PNG, convert it: rsvg-convert -o fig.png fig.svg)",
            path.display()
        );
    }
    output(path, force, Folder::MustExist)
}

/// `--format` of the commands that print a report for a person or one JSON
/// object (`--json` is a hidden alias of `--format json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReportFormat {
    /// For a person.
    Text,
    /// One JSON object with a versioned `format` tag (README, "Output formats").
    Json,
}

/// `value` (a JSON object) with `"format": tag` as its first field.
pub fn tagged(tag: &str, value: serde_json::Value) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    out.insert("format".into(), tag.into());
    if let serde_json::Value::Object(fields) = value {
        out.extend(fields.into_iter().filter(|(k, _)| k != "format"));
    }
    serde_json::Value::Object(out)
}

/// The cores this process may use (at least 1).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `--threads N`: 0 (one per core) up to the cores this process may use;
/// more threads than cores cannot make anything faster.
pub fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s.trim().parse().map_err(|_| {
        format!(
            "'{s}' is not a thread count: give 0 (one per core) to {}",
            cores()
        )
    })?;
    let max = cores();
    if n > max {
        return Err(format!(
            "this machine gives cgrail {max} core(s): give at most {max} threads (0: one per core)"
        ));
    }
    Ok(n)
}

/// The most trials of one recording: 200 times the paper's 50,000-trial
/// protocol. Every reader holds a recording's trials in memory.
pub const MAX_TRIALS: u64 = 10_000_000;

/// A trial count: 1 to [`MAX_TRIALS`].
pub fn parse_trials(s: &str) -> Result<u64, String> {
    let n = parse_u64(s, "a number of trials")?;
    if !(1..=MAX_TRIALS).contains(&n) {
        return Err(format!("give 1 to {MAX_TRIALS} trials"));
    }
    Ok(n)
}

/// A positive count (curve spacing and the like).
pub fn parse_positive(s: &str) -> Result<u64, String> {
    let n = parse_u64(s, "a positive whole number")?;
    if n == 0 {
        return Err("give a positive whole number (1 or more)".into());
    }
    Ok(n)
}

/// A seed: a whole number from 0 to 2^64 - 1.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    parse_u64(s, "a seed")
}

fn parse_u64(s: &str, what: &str) -> Result<u64, String> {
    let t = s.trim();
    if t.starts_with('-') {
        return Err(format!(
            "'{s}' is negative: {what} is non-negative (0 to {})",
            u64::MAX
        ));
    }
    t.parse().map_err(|_| {
        format!(
            "'{s}' is not {what}: give a whole number from 0 to {}",
            u64::MAX
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_bounded_and_negatives_named() {
        assert_eq!(parse_threads("0"), Ok(0));
        assert!(parse_threads(&(cores() + 1).to_string()).is_err());
        assert!(parse_trials("0").is_err());
        assert_eq!(parse_trials("5"), Ok(5));
        assert!(parse_trials(&(MAX_TRIALS + 1).to_string()).is_err());
        assert!(parse_seed("-1").unwrap_err().contains("non-negative"));
        assert!(parse_positive("0").is_err());
    }
}
