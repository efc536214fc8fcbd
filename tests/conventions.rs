//! Counts are bounded, outputs are checked before any
//! work and never overwritten without `--force`, one convention for the
//! command line (`--format`, versioned JSON, exit codes, goals by sphere,
//! errors that say what and where), progress on a terminal.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::util::{
    SCRIPT, SMALL_PROBE, TempDir, cgrail, code, refused, run_in, s, stderr, stdout, succeed,
};

/// Run in the temporary folder, so that nothing lands in the checkout.
fn run(args: &[&str]) -> Output {
    run_in(&std::env::temp_dir(), args)
}

/// A short recording with its checkpoint at 100 trials.
fn record(dir: &TempDir, name: &str, seed: u64, trials: u64) -> PathBuf {
    let p = dir.path(name);
    crate::util::record(&p, seed, trials, &["--checkpoint-every", "100"]);
    p
}

// ---- item 7: output files -------------------------------------------------

#[test]
fn existing_outputs_are_replaced_only_with_force() {
    let dir = TempDir::new("conv-force");
    let rec = record(&dir, "run.mcap", 0, 200);
    let r = s(&rec);
    let sweep_dir = dir.path("runs");
    let cases: Vec<(&str, Vec<String>)> = vec![
        ("eval.txt", vec!["eval", r, "--episodes", "1", "-o"]),
        ("heat.svg", vec!["eval", r, "--episodes", "1", "--plot"]),
        ("fig.svg", vec!["summarize", r, "--plot"]),
        ("detail.svg", vec!["summarize", r, "--detail-plot"]),
        ("scene.svg", vec!["scene", "-o"]),
        (
            "sweep.sh",
            vec![
                "sweep",
                "--seeds",
                "0..2",
                "--trials",
                "10",
                "-o",
                s(&sweep_dir),
                "--sbatch",
            ],
        ),
    ]
    .into_iter()
    .map(|(f, a)| (f, a.into_iter().map(String::from).collect()))
    .collect();
    for (file, args) in cases {
        let out = dir.path(file);
        std::fs::write(&out, "keep").unwrap();
        let o = cgrail().args(&args).arg(&out).output().unwrap();
        let e = refused(&o);
        assert!(
            e.contains("exists") && e.contains("--force"),
            "{args:?}: {e}"
        );
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "keep",
            "{args:?} overwrote"
        );
        succeed(cgrail().args(&args).arg(&out).arg("--force"));
        assert_ne!(
            std::fs::read_to_string(&out).unwrap(),
            "keep",
            "{args:?} --force"
        );
    }
}

#[test]
fn a_missing_output_folder_is_named_once_before_any_work() {
    let dir = TempDir::new("conv-folder");
    let rec = record(&dir, "run.mcap", 0, 200);
    let r = s(&rec);
    let missing = dir.path("no/such");
    let m = s(&missing);
    let cases: Vec<Vec<String>> = vec![
        vec!["eval", r, "--episodes", "1", "-o", &format!("{m}/eval.txt")],
        vec![
            "eval",
            r,
            "--episodes",
            "1",
            "--plot",
            &format!("{m}/heat.svg"),
        ],
        vec!["summarize", r, "--plot", &format!("{m}/fig.svg")],
        vec!["summarize", r, "--detail-plot", &format!("{m}/d.svg")],
        vec!["scene", "-o", &format!("{m}/scene.svg")],
        vec!["export", r, "-o", &format!("{m}/x.foxglove.mcap")],
        vec!["export", r, "--format", "csv", "-o", &format!("{m}/x.csv")],
        vec![
            "sweep",
            "--seeds",
            "0",
            "--trials",
            "10",
            "-o",
            s(&dir.path("runs")),
            "--sbatch",
            &format!("{m}/s.sh"),
        ],
    ]
    .into_iter()
    .map(|a| a.into_iter().map(String::from).collect())
    .collect();
    for args in cases {
        let o = cgrail().args(&args).output().unwrap();
        let e = refused(&o);
        assert!(
            e.contains("does not exist") && e.contains(m),
            "{args:?}: {e}"
        );
        assert!(!e.contains("os error"), "{args:?}: {e}");
        assert_eq!(e.matches("does not exist").count(), 1, "said once: {e}");
        // Nothing was printed: the refusal came before the work.
        assert!(o.stdout.is_empty(), "{args:?} worked first: {}", stdout(&o));
    }
    assert!(!missing.exists());
}

#[test]
fn record_into_a_folder_is_refused_before_recording() {
    let dir = TempDir::new("conv-record-dir");
    let target = dir.path("somedir");
    std::fs::create_dir(&target).unwrap();
    let started = std::time::Instant::now();
    let o = run(&["record", "--force", "--trials", "2000", "-o", s(&target)]);
    let e = refused(&o);
    assert!(e.contains("is a folder"), "{e}");
    assert!(started.elapsed().as_secs_f64() < 5.0, "it recorded first");
    assert!(!dir.path("somedir.tmp").exists(), "left somedir.tmp");
}

#[test]
fn plots_are_svg_and_other_names_are_refused() {
    let dir = TempDir::new("conv-png");
    let rec = record(&dir, "run.mcap", 0, 200);
    for args in [
        vec!["summarize", s(&rec), "--plot"],
        vec!["summarize", s(&rec), "--detail-plot"],
        vec!["eval", s(&rec), "--episodes", "1", "--plot"],
    ] {
        let png = dir.path("fig.png");
        let e = refused(&cgrail().args(&args).arg(&png).output().unwrap());
        assert!(e.contains("SVG") && e.contains(".svg"), "{args:?}: {e}");
        assert!(!png.exists(), "{args:?} wrote {}", png.display());
    }
}

// ---- item 6: arguments that take the machine down --------------------------

#[test]
fn counts_are_bounded_before_anything_is_allocated() {
    let dir = TempDir::new("conv-counts");
    let rec = record(&dir, "run.mcap", 0, 100);
    let r = s(&rec);
    let runs = dir.path("runs");
    let never = dir.path("never.mcap");
    let cases: Vec<Vec<&str>> = vec![
        vec!["record", "--trials", "0", "-o", s(&never)],
        vec!["eval", r, "--threads", "100000"],
        vec!["probe", "--threads", "100000"],
        vec![
            "sweep",
            "--seeds",
            "0",
            "--trials",
            "10",
            "-o",
            s(&runs),
            "--threads",
            "100000",
        ],
        vec!["sweep", "--seeds", "0", "--trials", "0", "-o", s(&runs)],
        vec!["summarize", r, "--every", "0"],
        vec![
            "sweep",
            "--seeds",
            "0..1000000",
            "-o",
            s(&runs),
            "--sbatch",
            "-",
        ],
    ];
    for args in cases {
        let started = std::time::Instant::now();
        let o = run(&args);
        let e = refused(&o);
        assert!(started.elapsed().as_secs_f64() < 5.0, "{args:?} took long");
        assert!(e.contains("give") || e.contains("at most"), "{args:?}: {e}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    assert!(!never.exists());
    // The machine's cores are accepted.
    succeed(cgrail().args(["eval", r, "--episodes", "1", "--threads", "1"]));
}

#[test]
fn an_sbatch_array_past_slurms_default_limit_is_said() {
    let dir = TempDir::new("conv-array");
    let runs = dir.path("runs");
    let o = succeed(cgrail().args([
        "sweep",
        "--seeds",
        "0..1000",
        "-o",
        s(&runs),
        "--sbatch",
        "-",
    ]));
    assert!(stdout(&o).contains("--array=0-3999"));
    let e = stderr(&o);
    assert!(e.contains("MaxArraySize") && e.contains("--tasks"), "{e}");
    let o = succeed(cgrail().args([
        "sweep",
        "--seeds",
        "0..1000",
        "-o",
        s(&runs),
        "--sbatch",
        "-",
        "--tasks",
        "1000",
    ]));
    assert!(!stderr(&o).contains("MaxArraySize"), "{}", stderr(&o));
}

// ---- item 8: one convention ------------------------------------------------

#[test]
fn every_json_report_is_asked_for_with_format_and_carries_a_versioned_tag() {
    let dir = TempDir::new("conv-json");
    let a = record(&dir, "a.mcap", 0, 150);
    let b = record(&dir, "b.mcap", 1, 150);
    let fixed = dir.path("fixed.mcap");
    let cases: Vec<(&str, Vec<&str>, i32)> = vec![
        ("cgrail-replay/1", vec!["replay", s(&a)], 0),
        ("cgrail-doctor/1", vec!["doctor", s(&a)], 0),
        ("cgrail-diff/1", vec!["diff", s(&a), s(&b)], 1),
        ("cgrail-repair/1", vec!["repair", s(&a), "-o", s(&fixed)], 0),
        ("cgrail-summary/2", vec!["summarize", s(&a)], 0),
        ("cgrail-eval/1", vec!["eval", s(&a), "--episodes", "1"], 0),
    ];
    for (tag, args, exit) in cases {
        for flag in [&["--format", "json"][..], &["--json"][..]] {
            let o = cgrail().args(&args).args(flag).output().unwrap();
            assert_eq!(code(&o), exit, "{args:?} {flag:?}: {}", stderr(&o));
            let j: serde_json::Value = serde_json::from_slice(&o.stdout)
                .unwrap_or_else(|e| panic!("{args:?} {flag:?}: {e}: {}", stdout(&o)));
            assert_eq!(j["format"], tag, "{args:?} {flag:?}");
            let _ = std::fs::remove_file(&fixed);
        }
        // `--json` is a hidden alias: the help shows `--format` only.
        let help = stdout(&succeed(cgrail().args([args[0], "--help"])));
        assert!(help.contains("--format"), "{}", args[0]);
        assert!(!help.contains("--json"), "{} --help shows --json", args[0]);
    }
}

#[test]
fn every_subcommand_help_ends_with_its_exit_codes() {
    let top = stdout(&succeed(cgrail().arg("--help")));
    let subs: Vec<&str> = top
        .split("Commands:")
        .nth(1)
        .unwrap()
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|&c| c != "help")
        .collect();
    assert!(subs.len() >= 12, "{subs:?}");
    for sub in std::iter::once("").chain(subs) {
        for flag in ["--help", "-h"] {
            let help = stdout(&succeed(
                cgrail().args([sub, flag].iter().filter(|a| !a.is_empty())),
            ));
            let at = help
                .rfind("\nExit codes")
                .unwrap_or_else(|| panic!("{sub} {flag} has no Exit codes section:\n{help}"));
            let tail = help[at + 1..].split_once('\n').map_or("", |(_, t)| t);
            assert!(
                tail.lines().all(|l| l.is_empty() || l.starts_with("  ")),
                "{sub} {flag}: something follows Exit codes:\n{tail}"
            );
            assert!(
                tail.contains("  0") && tail.contains("  2"),
                "{sub}: {tail}"
            );
        }
    }
}

#[test]
fn eval_lists_goals_left_centre_right_whatever_the_discovery_order() {
    let dir = TempDir::new("conv-order");
    let world = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens/w0-close.toml");
    let mut out_of_order = 0;
    for seed in 0..10u64 {
        let f = dir.path(&format!("s{seed}.mcap"));
        succeed(
            cgrail()
                .args([
                    "record",
                    "--trials",
                    "400",
                    "--seed",
                    &seed.to_string(),
                    "--config",
                ])
                .arg(&world)
                .arg("-o")
                .arg(&f),
        );
        let rec = cgrail::record::read(&f).unwrap();
        let found: Vec<u8> = cgrail::eval::goal_spheres(&rec.records)
            .into_iter()
            .flatten()
            .collect();
        let mut sorted = found.clone();
        sorted.sort_unstable();
        if found == sorted {
            continue;
        }
        out_of_order += 1;
        let o = succeed(
            cgrail()
                .arg("eval")
                .arg(&f)
                .args(["--episodes", "1", "--format", "json"]),
        );
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let spheres: Vec<u64> = j["evaluations"][0]["goals"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g["sphere"].as_u64().unwrap())
            .collect();
        assert_eq!(
            spheres,
            sorted.iter().map(|&x| x as u64).collect::<Vec<_>>()
        );
        let text = stdout(&succeed(
            cgrail().arg("eval").arg(&f).args(["--episodes", "1"]),
        ));
        let names = ["left", "centre", "right"];
        let at: Vec<usize> = sorted
            .iter()
            .map(|&x| {
                text.find(&format!("  {} (goal", names[x as usize]))
                    .unwrap()
            })
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{found:?}:\n{text}");
        break;
    }
    assert!(
        out_of_order > 0,
        "no seed discovered its goals out of sphere order"
    );
}

#[test]
fn errors_say_what_is_wrong_where_and_what_to_do() {
    let dir = TempDir::new("conv-errors");
    // TOML errors keep the parser's multi-line layout with its caret.
    let bad = dir.path("bad.toml");
    std::fs::write(&bad, "[world]\nmax_steps = = 3\n").unwrap();
    let e = refused(&run(&[
        "record",
        "--config",
        s(&bad),
        "-o",
        s(&dir.path("x.mcap")),
    ]));
    assert!(e.contains(s(&bad)), "{e}");
    assert!(
        e.lines()
            .any(|l| l.trim_start().starts_with('|') && l.contains('^')),
        "{e}"
    );
    // A value out of range names the file it came from.
    let range = dir.path("range.toml");
    std::fs::write(&range, "[world]\nmax_steps = 0\n").unwrap();
    let never = dir.path("never.mcap");
    let never_svg = dir.path("never.svg");
    for sub in [
        &["record", "-o", s(&never)][..],
        &["probe"][..],
        &["scene", "-o", s(&never_svg)][..],
    ] {
        let e = refused(
            &cgrail()
                .args(sub)
                .args(["--config", s(&range)])
                .output()
                .unwrap(),
        );
        assert!(
            e.contains(s(&range)) && e.contains("max_steps"),
            "{sub:?}: {e}"
        );
    }
    // `record FILE` hints at -o.
    let e = refused(&run(&["record", "foo.mcap"]));
    assert!(e.contains("-o foo.mcap"), "{e}");
    // Seeds are non-negative.
    for args in [
        &["record", "--seed", "-1"][..],
        &["sweep", "--seeds", "-1..3"][..],
    ] {
        let e = refused(&run(args));
        assert!(e.contains("non-negative"), "{args:?}: {e}");
    }
    assert!(!never.exists() && !never_svg.exists());
    assert!(!std::env::temp_dir().join("foo.mcap").exists());
}

// ---- item 9: progress --------------------------------------------------------

/// Run the binary under a pseudo-terminal (`script`), returning what the
/// terminal showed; `None` when `script` is not installed ([`SCRIPT`]).
fn on_terminal(args: &[&str]) -> Option<String> {
    let quote = |a: &str| format!("'{}'", a.replace('\'', "'\\''"));
    let cmd = std::iter::once(env!("CARGO_BIN_EXE_cgrail"))
        .chain(args.iter().copied())
        .map(quote)
        .collect::<Vec<_>>()
        .join(" ");
    let o = std::process::Command::new("script")
        .args(["-qefc", &format!("stty cols 120; {cmd}"), "/dev/null"])
        .env("TERM", "xterm")
        .output()
        .ok()?;
    assert!(
        o.status.success(),
        "{cmd}: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    Some(String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn long_commands_show_progress_on_a_terminal_only() {
    let dir = TempDir::new("conv-progress");
    // A world where episodes end fast, and no checkpoints: seconds of work.
    let world = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/lab/screens/w0-close.toml");
    let rec = dir.path("run.mcap");
    succeed(
        cgrail()
            .args([
                "record",
                "--trials",
                "200",
                "--checkpoint-every",
                "0",
                "--config",
            ])
            .arg(&world)
            .arg("-o")
            .arg(&rec),
    );
    let r = s(&rec);
    let mut probe = vec!["probe"];
    probe.extend(SMALL_PROBE);
    let fox = dir.path("x.foxglove.mcap");
    let cases: Vec<Vec<&str>> = vec![
        vec!["eval", r, "--episodes", "1"],
        vec!["summarize", r, "--eval", "--eval-episodes", "1"],
        probe,
        vec![
            "export",
            r,
            "--trajectories",
            "0,100,199",
            "-o",
            s(&fox),
            "--force",
        ],
    ];
    for args in cases {
        let Some(screen) = on_terminal(&args) else {
            SCRIPT.skip("progress on a terminal not checked");
            return;
        };
        assert!(
            screen.contains("ETA"),
            "{args:?} showed no progress:\n{screen}"
        );
        let o = succeed(cgrail().args(&args));
        assert!(
            !stderr(&o).contains("ETA"),
            "{args:?} drew a bar off a terminal"
        );
    }
    // The sweep's bar: whole trials per second and an ETA.
    let runs = dir.path("runs");
    let screen = on_terminal(&[
        "sweep",
        "--systems",
        "bandit",
        "--seeds",
        "0..2",
        "--trials",
        "1000",
        "--threads",
        "1",
        "-o",
        s(&runs),
    ])
    .unwrap();
    assert!(
        screen.contains("trials/s") && screen.contains("ETA"),
        "{screen}"
    );
    let long_rate = screen.split("/s").any(|before| {
        before
            .rsplit(' ')
            .next()
            .is_some_and(|n| n.contains('.') && n.len() > 5)
    });
    assert!(!long_rate, "a rate with many decimals:\n{screen}");
}

#[test]
fn a_missing_input_file_is_named_with_its_reason_once() {
    let dir = TempDir::new("missing-input");
    let missing = dir.path("absent.mcap");
    let config = dir.path("absent.toml");
    for args in [
        vec!["replay", s(&missing)],
        vec!["summarize", s(&missing)],
        vec!["probe", "--config", s(&config)],
    ] {
        let e = refused(&run(&args));
        let named = if args[0] == "probe" {
            &config
        } else {
            &missing
        };
        assert!(e.contains(s(named)), "{args:?}: {e}");
        let reason = "No such file or directory";
        assert_eq!(e.matches(reason).count(), 1, "{args:?}: {e}");
    }
}

// ---- errors: the library names no option of the call that failed ----------

/// The options of the call that failed named outside a backticked command
/// in `line` (a `--flag`, or `-o` standing alone).
fn options_named(line: &str) -> Vec<String> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    for (i, _) in line.match_indices('-') {
        let before = if i == 0 { b' ' } else { b[i - 1] };
        if before == b'-' || before.is_ascii_alphanumeric() || before == b'_' {
            continue;
        }
        let rest = &line[i..];
        let name_len = |from: usize| {
            rest[from..]
                .bytes()
                .take_while(|c| c.is_ascii_lowercase() || *c == b'-')
                .count()
        };
        let flag = if rest.starts_with("--")
            && rest[2..].starts_with(|c: char| c.is_ascii_lowercase())
        {
            &rest[..2 + name_len(2)]
        } else if rest.starts_with("-o") && !rest[2..].starts_with(|c: char| c.is_alphanumeric()) {
            "-o"
        } else {
            continue;
        };
        let in_command = line[..i].matches('`').count() % 2 == 1;
        // A command line being built (`"--seeds".into()`), or a Slurm directive.
        let building = rest.starts_with(&format!("{flag}\"")) && before == b'"';
        if !in_command && !building && !line[..i].ends_with("#SBATCH ") {
            out.push(flag.to_string());
        }
    }
    out
}

/// The library words its messages for every caller (src/error.rs): a
/// parameter by its library name, a replacement or a partial answer as
/// something to ask for; the binary (src/cli) and the Python package word
/// them as their flags and keywords. A whole cgrail command in backticks
/// (`cgrail doctor FILE`, `cgrail record --resume FILE`) reads the same to
/// every caller and is allowed.
#[test]
fn library_messages_name_no_option_of_the_call_that_failed() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![src.clone()];
    let mut found = Vec::new();
    while let Some(p) = files.pop() {
        if p.is_dir() {
            if p.ends_with("cli") {
                continue;
            }
            for e in std::fs::read_dir(&p).unwrap() {
                files.push(e.unwrap().path());
            }
            continue;
        }
        if p.extension().is_none_or(|x| x != "rs") || p.ends_with("main.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (n, line) in code.lines().enumerate() {
            // Comments, and those of the shell script `sweep --sbatch` writes.
            if line.trim_start().starts_with("//") || line.starts_with("# ") {
                continue;
            }
            for flag in options_named(line) {
                found.push(format!(
                    "{}:{}: {flag}: {}",
                    p.display(),
                    n + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "library messages name options of the call (word them in src/cli and python/src):\n{}",
        found.join("\n")
    );
    // The check itself finds what it is for.
    assert_eq!(
        options_named(r#"  "pass --force to replace it, or -o OUT""#),
        ["--force", "-o"]
    );
    assert!(options_named(r#"  "`cgrail record --resume {p}` completes it""#).is_empty());
    assert!(options_named(r#"        "--systems".into(),"#).is_empty());
}

/// The library's parameters and requests in the command line's words
/// (src/cli/mod.rs `in_our_words`): the flag with the value given, what to
/// pass to replace a file or to go on with the intact trials.
#[test]
fn errors_name_the_command_lines_own_flags() {
    let dir = TempDir::new("conv-words");
    let rec = record(&dir, "run.mcap", 0, 40);
    let r = s(&rec);
    let cases: [(&[&str], &str); 6] = [
        (
            &["eval", r, "--episodes", "0"],
            "--episodes 0: out of range",
        ),
        (
            &["replay", r, "--from", "30", "--to", "20"],
            "--from 30: not before",
        ),
        (&["replay", r, "--to", "99"], "--to 99: "),
        (&["probe", "--grid", "1"], "--grid 1: out of range"),
        (&["probe", "--rollouts", "0"], "--rollouts 0: out of range"),
        (
            &["record", "--trials", "5", "-o", r],
            "pass --force to replace it",
        ),
    ];
    for (args, want) in cases {
        let e = refused(&run(args));
        assert!(e.contains(want), "{args:?}: {e}");
        assert!(!e.contains(" = "), "{args:?} in the library's words: {e}");
    }
    // A cut recording that eval needs whole: pass --partial.
    let bytes = std::fs::read(&rec).unwrap();
    let cut = dir.path("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let e = refused(&run(&["eval", s(&cut), "--episodes", "1"]));
    assert!(e.contains("pass --partial"), "{e}");
}
