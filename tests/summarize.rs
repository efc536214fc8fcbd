//! `summarize` pools only seeds of the same run.
//!
//! Runs are grouped by system and every setting (world, agent, trials);
//! groups that differ are shown side by side, labelled by what differs;
//! the same run given twice is refused; cutting a group to the trials every
//! run holds is said.

use std::path::Path;
use std::process::Output;

use crate::util::{TempDir, cgrail};

const TRIALS: u64 = 60;

fn record(out: &Path, seed: u64, extra: &[&str]) {
    crate::util::record(out, seed, TRIALS, extra);
}

fn summarize(files: &[&Path], extra: &[&str]) -> Output {
    cgrail()
        .arg("summarize")
        .args(files)
        .args(extra)
        .output()
        .unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    crate::util::json(o)
}

fn text(o: &Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

#[test]
fn summarize_groups_runs_by_system_and_settings_and_refuses_a_run_given_twice() {
    let t = TempDir::new("summarize-groups");
    let (base, seed1, tweak) = (
        t.path("base.mcap"),
        t.path("seed1.mcap"),
        t.path("tweak.mcap"),
    );
    record(&base, 0, &[]);
    record(&seed1, 1, &[]);
    // The same seed with one config field changed.
    let max = cgrail::Config::default().world.max_steps;
    let mut cfg = cgrail::Config::default();
    cfg.world.max_steps = max - 100;
    let cfg_file = t.path("tweak.toml");
    std::fs::write(&cfg_file, cfg.to_toml()).unwrap();
    record(&tweak, 0, &["--config", cfg_file.to_str().unwrap()]);

    // base + tweak: two groups of one run each, labelled by what differs;
    // nothing is averaged.
    let o = summarize(&[&base, &tweak], &[]);
    let s = text(&o);
    assert!(!s.contains("mean over 2 runs"), "{s}");
    assert!(s.contains(&format!("world.max_steps = {max}")), "{s}");
    assert!(
        s.contains(&format!("world.max_steps = {}", max - 100)),
        "{s}"
    );
    let v = json(&summarize(&[&base, &tweak], &["--format", "json"]));
    assert_eq!(v["format"], "cgrail-summary/2");
    let groups = v["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 2, "{v}");
    assert_eq!(v["aggregates"], serde_json::json!([]));
    for (g, want) in groups.iter().zip([max, max - 100]) {
        assert_eq!(g["system"], "c-grail");
        assert_eq!(g["runs"].as_array().unwrap().len(), 1);
        assert_eq!(
            g["differs"],
            serde_json::json!([{"key": "world.max_steps", "value": want.to_string()}])
        );
        assert!(
            g["label"].as_str().unwrap().contains("world.max_steps"),
            "{g}"
        );
    }
    assert_ne!(groups[0]["fingerprint"], groups[1]["fingerprint"]);
    assert_eq!(v["runs"][0]["group"], 0);
    assert_eq!(v["runs"][1]["group"], 1);

    // base + seed1 + tweak: the two seeds of the default settings are
    // averaged; the tweak stands beside them; the plot labels both.
    let svg = t.path("fig.svg");
    let o = summarize(
        &[&base, &tweak, &seed1],
        &["--format", "json", "--plot", svg.to_str().unwrap()],
    );
    let v = json(&o);
    let aggs = v["aggregates"].as_array().unwrap();
    assert_eq!(aggs.len(), 1, "{v}");
    assert_eq!(aggs[0]["runs"], 2);
    assert_eq!(aggs[0]["group"], 0);
    assert!(aggs[0]["cut"].is_null(), "{}", aggs[0]["cut"]);
    assert_eq!(v["groups"][0]["seeds"], serde_json::json!([0, 1]));
    assert_eq!(v["runs"][2]["group"], 0);
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(
        plot.contains(&format!("world.max_steps = {max} (2 seeds)")),
        "{plot}"
    );
    assert!(
        plot.contains(&format!("world.max_steps = {} (1 seed)", max - 100)),
        "{plot}"
    );
    let s = text(&summarize(&[&base, &tweak, &seed1], &[]));
    assert!(
        s.contains(&format!(
            "c-grail, world.max_steps = {max}: mean over 2 runs"
        )),
        "{s}"
    );

    // The same run twice: the same file, or a copy of it.
    for twice in [base.clone(), t.path("copy.mcap")] {
        std::fs::copy(&base, t.path("copy.mcap")).unwrap();
        let o = summarize(&[&base, &seed1, &twice], &[]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stdout)
        );
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("base.mcap") && e.contains("twice"), "{e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn summarize_says_when_a_group_is_cut_to_the_trials_every_run_holds() {
    let t = TempDir::new("summarize-cut");
    let (a, b) = (t.path("a.mcap"), t.path("b.mcap"));
    // Checkpoints close a chunk, so a cut keeps the trials before it.
    record(&a, 0, &["--checkpoint-every", "10"]);
    record(&b, 1, &["--checkpoint-every", "10"]);
    let bytes = std::fs::read(&b).unwrap();
    let cut = t.path("b-cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let held = cgrail::record::read(&cut).unwrap().end();
    assert!(held > 0 && held < 60, "{held}");

    let o = summarize(&[&a, &cut], &["--format", "json", "--every", "1"]);
    let v = json(&o);
    let agg = &v["aggregates"][0];
    assert_eq!(agg["runs"], 2);
    assert_eq!(agg["up_to"], held);
    let note = agg["cut"].as_str().unwrap();
    assert!(
        note.contains(&held.to_string()) && note.contains("b-cut.mcap"),
        "{note}"
    );
    assert_eq!(
        agg["curve"].as_array().unwrap().last().unwrap()["trials"],
        held
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains(note), "{e}");
    let s = text(&summarize(&[&a, &cut], &[]));
    assert!(s.contains(note), "{s}");

    // Different trial counts are different settings, not a cut.
    let short = t.path("short.mcap");
    let o = cgrail()
        .args(["record", "--trials", "30", "--seed", "2", "-o"])
        .arg(&short)
        .output()
        .unwrap();
    assert!(o.status.success());
    let v = json(&summarize(&[&a, &short], &["--format", "json"]));
    assert_eq!(v["groups"].as_array().unwrap().len(), 2);
    assert_eq!(
        v["groups"][1]["differs"],
        serde_json::json!([{"key": "trials", "value": "30"}])
    );
}

/// `--log-trials` draws the trial axis of both plots on a log scale, with
/// ticks at the powers of ten; the summary itself does not change, the
/// same input gives the same SVG bytes, and without a plot the flag is
/// refused (exit 2) before any recording is read.
#[test]
fn log_trials_sets_the_plots_trial_axis_and_needs_a_plot() {
    let t = TempDir::new("summarize-log-trials");
    let run = t.path("run.mcap");
    record(&run, 0, &[]);
    let (fig3, fig9) = (t.path("fig3.svg"), t.path("fig9.svg"));
    let (f3, f9) = (fig3.to_str().unwrap(), fig9.to_str().unwrap());
    let plain = text(&summarize(&[&run], &["--format", "json"]));
    let plots = ["--log-trials", "--plot", f3, "--detail-plot", f9, "--force"];
    let logged = text(&summarize(
        &[&run],
        &[&["--format", "json"][..], &plots].concat(),
    ));
    assert_eq!(plain, logged, "the summary does not depend on the plots");
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    let (svg3, svg9) = (read(&fig3), read(&fig9));
    for svg in [&svg3, &svg9] {
        assert!(svg.contains(">trial (log scale)</text>"), "{svg}");
        assert!(svg.contains(">1</text>") && svg.contains(">10</text>"));
    }
    assert!(svg9.contains("performance per local context · c-grail, seed 0"));
    text(&summarize(&[&run], &plots));
    assert_eq!(read(&fig3), svg3, "the same input gives the same bytes");
    assert_eq!(read(&fig9), svg9);

    let o = summarize(&[&t.path("missing.mcap")], &["--log-trials"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--log-trials") && e.contains("--plot"), "{e}");
    assert!(
        !e.contains("panicked") && !e.contains("missing.mcap"),
        "{e}"
    );
}
