//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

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
