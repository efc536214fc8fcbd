//! `cgrail sweep`: recordings identical whatever the thread count or shard,
//! and identical to `cgrail record` of the same job.

use crate::util::{TempDir, cgrail, files, succeed};

fn sweep(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "sweep",
        "--systems",
        "bandit,c-grail",
        "--seeds",
        "0..2",
        "--trials",
        "25",
        "--checkpoint-every",
        "10",
        "-o",
    ];
    let d = dir.to_str().unwrap();
    args.push(d);
    args.extend_from_slice(extra);
    cgrail().args(&args).output().unwrap()
}

#[test]
fn sweep_with_one_and_two_threads_and_in_shards_gives_the_same_bytes() {
    let t = TempDir::new("sweep-threads");
    let one = t.path("one");
    let two = t.path("two");
    let sharded = t.path("sharded");
    assert!(sweep(&one, &["--threads", "1"]).status.success());
    let out = sweep(&two, &["--threads", "2"]);
    assert!(out.status.success());
    // The sweep's total of learning steps is the sum over its recordings.
    let text =
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("learning steps in"))
        .expect(&text);
    let said: u64 = line
        .split(" learning steps in")
        .next()
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .expect(line);
    let mut sum = 0u64;
    for e in std::fs::read_dir(&two).unwrap() {
        let rec = cgrail::record::read(&e.unwrap().path()).unwrap();
        sum += rec.records.iter().map(|r| u64::from(r.steps)).sum::<u64>();
    }
    assert_eq!(said, sum, "{line}");
    for s in ["0/3", "1/3", "2/3"] {
        let out = sweep(&sharded, &["--shard", s]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let a = files(&one, "");
    assert_eq!(
        a.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(),
        [
            "bandit-seed0.mcap",
            "bandit-seed1.mcap",
            "c-grail-seed0.mcap",
            "c-grail-seed1.mcap"
        ]
    );
    assert!(a == files(&two, ""), "1 thread and 2 threads differ");
    assert!(
        a == files(&sharded, ""),
        "shards differ from the whole sweep"
    );

    // The same job through `cgrail record` gives the same bytes.
    let single = t.path("single.mcap");
    succeed(
        cgrail()
            .args([
                "record", "--system", "c-grail", "--seed", "1", "--trials", "25",
            ])
            .args(["--checkpoint-every", "10", "-o", single.to_str().unwrap()]),
    );
    assert!(std::fs::read(&single).unwrap() == a[3].1);

    summarize_aggregates_the_sweep_per_system(&t, &one);
}

/// `summarize DIR` of the sweep in `one` aggregates it per system, with
/// reproducible bootstrap intervals, and draws one panel per system; a
/// recording's detail plot.
fn summarize_aggregates_the_sweep_per_system(t: &TempDir, one: &std::path::Path) {
    let svg = t.path("fig3.svg");
    let summarize = || {
        cgrail()
            .args([
                "summarize",
                one.to_str().unwrap(),
                "--format",
                "json",
                "--every",
                "5",
                "--force",
                "--plot",
            ])
            .arg(&svg)
            .output()
            .unwrap()
    };
    let out = summarize();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 4);
    let aggs = v["aggregates"].as_array().unwrap();
    assert_eq!(
        aggs.iter()
            .map(|a| a["system"].as_str().unwrap())
            .collect::<Vec<_>>(),
        ["bandit", "c-grail"]
    );
    for a in aggs {
        assert_eq!(a["runs"], 2);
        for p in a["curve"].as_array().unwrap() {
            for (m, ci) in p["perf"]
                .as_array()
                .unwrap()
                .iter()
                .zip(p["ci"].as_array().unwrap())
            {
                let (lo, hi, mean) = (
                    ci["low"].as_f64().unwrap(),
                    ci["high"].as_f64().unwrap(),
                    m["mean"].as_f64().unwrap(),
                );
                assert!(lo <= mean + 1e-12 && mean <= hi + 1e-12, "{p}");
            }
        }
    }
    assert!(
        summarize().stdout == out.stdout,
        "summaries of the same sweep differ"
    );
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("bandit (2 seeds)") && plot.contains("c-grail (2 seeds)"));

    let detail = t.path("fig9.svg");
    succeed(
        cgrail()
            .arg("summarize")
            .arg(one.join("c-grail-seed0.mcap"))
            .args(["--goal", "centre", "--detail-plot"])
            .arg(&detail),
    );
    let plot = std::fs::read_to_string(&detail).unwrap();
    assert!(
        plot.contains("goal 2 (centre sphere): performance per local context"),
        "{plot}"
    );
}

#[test]
fn sweep_refuses_to_overwrite_and_skips_existing_on_request() {
    let t = TempDir::new("sweep-existing");
    let dir = t.path("runs");
    assert!(sweep(&dir, &["--shard", "0/4"]).status.success());
    let out = sweep(&dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("already exist") && err.contains("--skip-existing"),
        "{err}"
    );
    let out = sweep(&dir, &["--skip-existing"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files(&dir, "").len(), 4);
}

#[test]
fn sweep_names_a_bad_shard_seed_range_or_system() {
    let t = TempDir::new("sweep-bad");
    let dir = t.path("runs");
    for (extra, needle) in [
        (vec!["--shard", "4/4"], "shard '4/4'"),
        (vec!["--seeds", "3..1"], "seeds '3..1'"),
        (vec!["--systems", "grail"], "unknown system 'grail'"),
    ] {
        let mut args = vec!["sweep", "--trials", "5", "-o", dir.to_str().unwrap()];
        args.extend(extra);
        let out = cgrail().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
