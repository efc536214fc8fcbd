//! `-` as an output name means standard output, as every Unix tool (and
//! `cgrail sweep --sbatch -`) reads it: `export -o -` for CSV and JSON
//! lines, `eval -o -` and `eval --plot -`, `summarize --plot -` and
//! `--detail-plot -`. The outputs that must be files or folders (a
//! recording, a Foxglove copy, `paper`'s and `sweep`'s folders, `scene`'s
//! SVG) refuse `-` with exit code 2, naming the flag. Either way, no file
//! or folder named `-` is ever made.

use std::path::{Path, PathBuf};

use crate::util::{TempDir, cgrail, succeed};

fn fixture(system: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/{system}-seed0.mcap"))
}

/// `cgrail ARGS` run in `dir`.
fn run_in(dir: &TempDir, args: &[&str]) -> std::process::Output {
    crate::util::run_in(&dir.0, args)
}

fn no_dash(dir: &TempDir) {
    assert!(
        !dir.path("-").exists(),
        "a file or folder named `-` was made"
    );
}

#[test]
fn export_dash_writes_csv_and_json_lines_to_standard_output() {
    let dir = TempDir::new("stdout-export");
    let input = fixture("c-grail");
    let input = input.to_str().unwrap();
    for (format, ext) in [("csv", "csv"), ("jsonl", "jsonl")] {
        let file = dir.path(&format!("run.{ext}"));
        succeed(
            cgrail()
                .args(["export", input, "--format", format, "-o"])
                .arg(&file),
        );
        let out = run_in(&dir, &["export", input, "--format", format, "-o", "-"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.stdout, std::fs::read(&file).unwrap(), "{format}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("wrote 200 trials to standard output"), "{err}");
        no_dash(&dir);
    }
}

#[test]
fn outputs_that_must_be_files_or_folders_refuse_dash_with_exit_2() {
    let dir = TempDir::new("stdout-refused");
    let input = fixture("bandit");
    let input = input.to_str().unwrap();
    let cases: [&[&str]; 6] = [
        &["export", input, "--format", "foxglove", "-o", "-"],
        &["record", "--trials", "5", "-o", "-"],
        &["repair", input, "-o", "-"],
        &["paper", "--seeds", "0", "--trials", "100", "-o", "-"],
        &[
            "sweep",
            "--systems",
            "bandit",
            "--seeds",
            "0",
            "--trials",
            "5",
            "-o",
            "-",
        ],
        &["scene", "-o", "-"],
    ];
    for args in cases {
        let out = run_in(&dir, args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("-o -:") && err.contains("not standard output"),
            "{args:?}: {err}"
        );
        assert!(out.stdout.is_empty(), "{args:?}");
        no_dash(&dir);
    }
}

#[test]
fn summarize_plots_go_to_standard_output_in_place_of_the_summary() {
    let dir = TempDir::new("stdout-summarize");
    let input = fixture("c-grail");
    let input = input.to_str().unwrap();
    for flag in ["--plot", "--detail-plot"] {
        let file = dir.path("fig.svg");
        let _ = std::fs::remove_file(&file);
        succeed(cgrail().args(["summarize", input, flag]).arg(&file));
        let out = run_in(&dir, &["summarize", input, flag, "-"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.stdout, std::fs::read(&file).unwrap(), "{flag}");
        no_dash(&dir);
    }
    let both = run_in(
        &dir,
        &["summarize", input, "--plot", "-", "--detail-plot", "-"],
    );
    assert_eq!(both.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&both.stderr).contains("one document"));
}

#[test]
fn eval_report_and_heatmap_go_to_standard_output_with_dash() {
    let dir = TempDir::new("stdout-eval");
    let input = fixture("c-grail");
    let input = input.to_str().unwrap();
    let base = ["eval", input, "--episodes", "1", "--format", "csv"];
    let plain = run_in(&dir, &base);
    assert!(
        plain.status.success(),
        "{}",
        String::from_utf8_lossy(&plain.stderr)
    );
    let dash = run_in(&dir, &[&base[..], &["-o", "-"]].concat());
    assert!(dash.status.success());
    assert_eq!(dash.stdout, plain.stdout);
    no_dash(&dir);
    // The heatmap on standard output, the report in a file.
    let out = run_in(
        &dir,
        &[&base[..], &["-o", "eval.csv", "--plot", "-"]].concat(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("<svg"));
    assert_eq!(std::fs::read(dir.path("eval.csv")).unwrap(), plain.stdout);
    no_dash(&dir);
    // Both on standard output is refused.
    let both = run_in(&dir, &[&base[..], &["--plot", "-"]].concat());
    assert_eq!(both.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&both.stderr).contains("--plot -"));
}
