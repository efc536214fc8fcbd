//! Helpers shared by the integration tests: the binary and its output
//! (`cgrail`, `run`, `code`, `stdout`, `stderr`, `json`, `refused`), short
//! recordings (`record`), temporary folders, and the one way a test skips
//! when a tool it needs is missing ([`Tool`]).

#![allow(
    dead_code,
    reason = "each test module uses some of the helpers, none uses all"
)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `cgrail` binary built for these tests, with a clean environment.
pub fn cgrail() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cgrail"));
    c.env_clear();
    c.env("PATH", std::env::var_os("PATH").unwrap_or_default());
    c
}

/// `cgrail probe` options small enough for a test (seconds, not precision).
pub const SMALL_PROBE: [&str; 8] = [
    "--explore",
    "200",
    "--grid",
    "3",
    "--rollouts",
    "2",
    "--early",
    "8",
];

/// Run `cmd` and insist that it succeeds (its stderr is the message if not).
pub fn succeed(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `cgrail ARGS`, run in the test process's folder.
pub fn run(args: &[&str]) -> Output {
    cgrail().args(args).output().unwrap()
}

/// `cgrail ARGS`, run in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    cgrail().current_dir(dir).args(args).output().unwrap()
}

/// The exit code (-1 when a signal ended the process).
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as JSON (the text is the message if it is not).
pub fn json(o: &Output) -> serde_json::Value {
    serde_json::from_str(&stdout(o)).unwrap_or_else(|e| panic!("{e}: {}", stdout(o)))
}

/// Exit 2 with a message, no panic; returns stderr.
pub fn refused(o: &Output) -> String {
    let e = stderr(o);
    assert_eq!(code(o), 2, "expected a refusal (exit 2): {e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `cgrail record --seed SEED --trials TRIALS -o PATH EXTRA...`, which must succeed.
pub fn record(path: &Path, seed: u64, trials: u64, extra: &[&str]) -> Output {
    succeed(
        cgrail()
            .args(["record", "--seed", &seed.to_string()])
            .args(["--trials", &trials.to_string(), "-o", s(path)])
            .args(extra),
    )
}

/// `(name, bytes)` of the files of `dir` whose names end with `ext`
/// (`""`: every file), sorted by name.
pub fn files(dir: &Path, ext: &str) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(ext))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

/// A fresh temporary directory for one test, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("cgrail-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    pub fn path(&self, f: &str) -> PathBuf {
        self.0.join(f)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A program some tests need that a machine may lack. Without it such a
/// test is skipped with a message ([`Tool::skip`]), unless the tool is
/// required, where it fails: when its variable (`CGRAIL_REQUIRE_...`) is
/// `1`, as `.ci/run` sets it where it installs the tool, and, for a tool
/// every CI machine has, whenever `CI=true`.
pub struct Tool {
    /// What is missing, for the messages.
    pub name: &'static str,
    /// The variable that makes it required.
    pub require: &'static str,
    /// Required whenever `CI=true`, too.
    pub in_ci: bool,
    /// How to get it.
    pub install: &'static str,
}

/// The official Python MCAP reader (tests/cli.rs); `.ci/run` requires it
/// where pip can install it.
pub const PYTHON_MCAP: Tool = Tool {
    name: "python3 with the mcap package",
    require: "CGRAIL_REQUIRE_PYTHON_MCAP",
    in_ci: false,
    install: "`python3 -m pip install mcap`",
};

/// Foxglove's TypeScript MCAP reader (tests/foxglove.rs).
pub const TS_READER: Tool = Tool {
    name: "the TypeScript MCAP reader (node and tests/mcap-ts/node_modules)",
    require: "CGRAIL_REQUIRE_TS_READER",
    in_ci: false,
    install: "`npm ci --prefix tests/mcap-ts`",
};

/// A one-node Slurm cluster (tests/slurm.rs).
pub const SLURM: Tool = Tool {
    name: "a Slurm cluster",
    require: "CGRAIL_REQUIRE_SLURM",
    in_ci: true,
    install: "run `.ci/slurm-up` as root to start a one-node cluster",
};

/// `script` (util-linux), the pseudo-terminal of the progress tests
/// (tests/conventions.rs).
pub const SCRIPT: Tool = Tool {
    name: "`script` (util-linux)",
    require: "CGRAIL_REQUIRE_SCRIPT",
    in_ci: true,
    install: "install util-linux (bsdutils on Debian)",
};

impl Tool {
    /// Must the tests that need it run here?
    pub fn required(&self) -> bool {
        let set = |var: &str, value: &str| std::env::var(var).is_ok_and(|v| v == value);
        set(self.require, "1") || (self.in_ci && set("CI", "true"))
    }

    /// The tool is missing (`why`): fail when it is required, or else say
    /// that the test is skipped; the caller then returns.
    #[track_caller]
    pub fn skip(&self, why: &str) {
        let required = if self.in_ci {
            format!("CI=true or {}=1", self.require)
        } else {
            format!("{}=1", self.require)
        };
        assert!(
            !self.required(),
            "{} is required here ({required}) but missing: {why}; {}",
            self.name,
            self.install
        );
        eprintln!(
            "skipped: {} is missing ({why}); {}",
            self.name, self.install
        );
    }
}
