//! What the binary says about itself: `--version` names the commit it was
//! built from, and the shell completions and the manual page come from the
//! same clap definitions as the parser (every subcommand is in them).

use crate::util::{cgrail, stdout, succeed};

/// The subcommands `cgrail --help` lists.
fn subcommands() -> Vec<String> {
    let top = stdout(&succeed(cgrail().arg("--help")));
    top.split("Commands:")
        .nth(1)
        .unwrap()
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}

#[test]
fn version_names_the_commit_it_was_built_from() {
    let v = stdout(&succeed(cgrail().arg("--version")));
    let rest = v
        .strip_prefix(&format!("cgrail {} (", env!("CARGO_PKG_VERSION")))
        .unwrap_or_else(|| panic!("{v:?}"));
    let inner = rest.strip_suffix(")\n").unwrap_or_else(|| panic!("{v:?}"));
    // This checkout's HEAD, when git is here to ask (as in CI's clone).
    let head = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| stdout(&o).trim().to_string());
    match head {
        Some(head) => {
            let hash = inner
                .strip_prefix("commit ")
                .unwrap_or_else(|| panic!("{v:?}"));
            let hash = hash.strip_suffix("-dirty").unwrap_or(hash);
            assert!(hash.len() >= 7, "{v:?}");
            assert!(hash.chars().all(|c| c.is_ascii_hexdigit()), "{v:?}");
            assert!(head.starts_with(hash), "{v:?} is not HEAD {head}");
        }
        None => assert_eq!(inner, "built outside git"),
    }
    // `-V` says the same.
    assert_eq!(stdout(&succeed(cgrail().arg("-V"))), v);
}

#[test]
fn completions_for_every_shell_know_every_subcommand() {
    let subs = subcommands();
    assert!(subs.iter().any(|s| s == "paper") && subs.iter().any(|s| s == "claims"));
    for shell in ["bash", "zsh", "fish", "powershell"] {
        let script = stdout(&succeed(cgrail().args(["completions", shell])));
        assert!(script.len() > 1000, "{shell}: {script}");
        for sub in &subs {
            assert!(
                script.contains(sub.as_str()),
                "{shell} completion lacks {sub}"
            );
        }
        // Options of a subcommand too.
        assert!(script.contains("skip-existing"), "{shell}");
    }
    let o = cgrail().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_manual_page_is_roff_listing_every_subcommand() {
    let man = stdout(&succeed(cgrail().arg("man")));
    assert!(
        man.contains("\n.TH cgrail 1") || man.starts_with(".TH cgrail 1"),
        "{man}"
    );
    assert!(
        man.contains(".SH NAME") && man.contains(".SH SUBCOMMANDS"),
        "{man}"
    );
    assert!(man.contains(env!("CARGO_PKG_VERSION")), "{man}");
    for sub in subcommands() {
        let name = format!("cgrail\\-{}", sub.replace('-', "\\-"));
        assert!(man.contains(&name), "man lacks {sub}");
        // Each subcommand has its own page.
        let page = stdout(&succeed(cgrail().args(["man", &sub])));
        assert!(
            page.contains(&format!(".TH cgrail-{sub} 1 ")),
            "{sub}: {page}"
        );
        let version = format!(".SH VERSION\nv{}", env!("CARGO_PKG_VERSION"));
        assert!(page.contains(&version), "{sub}: {page}");
        assert!(
            page.contains(".SH OPTIONS") && page.contains("Exit codes:"),
            "{sub}: {page}"
        );
    }
    let page = stdout(&succeed(cgrail().args(["man", "paper"])));
    assert!(
        page.contains("\\-\\-seeds") && page.contains("\\-\\-force"),
        "{page}"
    );
    let o = cgrail().args(["man", "nosuch"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no subcommand 'nosuch'"));
}

/// Versions a user can name: the crate and the Python package carry one
/// version, and the CHANGELOG has a release of it, with its date.
#[test]
fn the_crate_the_python_package_and_the_changelog_name_one_version() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let version = env!("CARGO_PKG_VERSION");
    let python = std::fs::read_to_string(root.join("python/Cargo.toml")).unwrap();
    assert!(
        python.contains(&format!("\nversion = \"{version}\"\n")),
        "python/Cargo.toml must carry version {version}, as Cargo.toml does"
    );
    let changelog = std::fs::read_to_string(root.join("CHANGELOG.md")).unwrap();
    let heading = format!("\n## {version} — ");
    let at = changelog
        .find(&heading)
        .unwrap_or_else(|| panic!("CHANGELOG.md has no release heading `## {version} — DATE`"));
    let date = &changelog[at + heading.len()..][..10];
    assert!(
        date.len() == 10 && date.as_bytes()[4] == b'-' && date.as_bytes()[7] == b'-',
        "the release heading of {version} has no YYYY-MM-DD date: {date}"
    );
}
