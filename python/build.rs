//! `CGRAIL_BUILD_COMMIT` for the command line this module carries
//! (`src/cli/meta.rs`, `cgrail --version`): the root build script's
//! `describe`, run on the repository the package sits in.

use std::path::PathBuf;

#[allow(dead_code, reason = "its `main` is the root package's build script")]
#[path = "../build.rs"]
mod root;

fn main() {
    let dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let top = dir.join("..");
    for p in [
        "build.rs",
        "../build.rs",
        "../Cargo.toml",
        "../Cargo.lock",
        "../src",
        "src",
    ] {
        println!("cargo:rerun-if-changed={p}");
    }
    let commit = root::describe(&top).unwrap_or_else(|| "built outside git".to_string());
    println!("cargo:rustc-env=CGRAIL_BUILD_COMMIT={commit}");
}
