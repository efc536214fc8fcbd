//! `cgrail paper` and `cgrail claims` on a tiny protocol (2 seeds x 300
//! trials): every file written, a second call keeps the recordings (and
//! re-records only a missing one, to the same bytes), the claims table
//! agrees with the library and with the metric computed here, the figures
//! are those of `summarize`, and bad inputs exit 2 with a message; on a
//! small C-GRAIL sweep (4 seeds x 4,000 trials, short enough that some
//! seeds hold 0.9 and some do not), each seed's hold of 0.9 and the tail
//! over seeds are those read from the recordings' curves here.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::SystemTime;

use cgrail::agent::System;

use crate::util::{TempDir, cgrail, s, stderr, stdout, succeed};

const PRODUCTS: [&str; 6] = [
    "claims.txt",
    "claims.json",
    "fig3.svg",
    "fig3.png",
    "fig9.svg",
    "fig9.png",
];

/// Exit 2 with a message naming `what`, no panic.
fn refused(o: &Output, what: &[&str]) {
    let e = crate::util::refused(o);
    for w in what {
        assert!(e.contains(w), "no {w:?} in {e}");
    }
}

fn recordings(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for sys in System::ALL {
        for seed in 0..2 {
            v.push(dir.join(format!("{}-seed{seed}.mcap", sys.name())));
        }
    }
    v
}

fn mtimes(files: &[PathBuf]) -> Vec<SystemTime> {
    files
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().modified().unwrap())
        .collect()
}

/// Width and height from a PNG's IHDR.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// The `width="…"` and `height="…"` of an SVG's root element, in whole
/// pixels (the plots write them as decimals, e.g. `1028.0`).
fn svg_size(svg: &str) -> (u32, u32) {
    let root = &svg[svg.find("<svg").unwrap()..];
    let attr = |name: &str| -> u32 {
        let at = root.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        let v: f64 = root[at..].split('"').next().unwrap().parse().unwrap();
        assert_eq!(
            v,
            v.round(),
            "{name}=\"{v}\" is not a whole number of pixels"
        );
        v as u32
    };
    (attr("width"), attr("height"))
}

#[test]
fn paper_writes_every_file_resumes_and_its_claims_agree() {
    let t = TempDir::new("paper");
    let out = t.path("paper");
    let args = ["paper", "-o", s(&out), "--seeds", "0..2", "--trials", "300"];
    let first = succeed(cgrail().args(args));
    let recs = recordings(&out);
    for f in recs.iter().chain(
        PRODUCTS
            .iter()
            .map(|p| out.join(p))
            .collect::<Vec<_>>()
            .iter(),
    ) {
        let n = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
        assert!(n > 0, "{} missing or empty", f.display());
    }
    for fig in ["fig3", "fig9"] {
        let svg = std::fs::read_to_string(out.join(format!("{fig}.svg"))).unwrap();
        let png = std::fs::read(out.join(format!("{fig}.png"))).unwrap();
        let (w, h) = svg_size(&svg);
        assert_eq!(png_size(&png), (2 * w, 2 * h), "{fig}");
    }
    let e = stderr(&first);
    assert!(
        e.contains("0 recording(s) complete and kept, 8 to record"),
        "{e}"
    );
    let text = std::fs::read_to_string(out.join("claims.txt")).unwrap();
    assert_eq!(stdout(&first), text);

    // A recording is the one `cgrail record` makes.
    let single = t.path("single.mcap");
    succeed(cgrail().args([
        "record",
        "--system",
        "c-grail",
        "--seed",
        "1",
        "--trials",
        "300",
        "-o",
        s(&single),
    ]));
    assert!(
        std::fs::read(&single).unwrap() == std::fs::read(out.join("c-grail-seed1.mcap")).unwrap()
    );

    // Again without --force: refused before any work, nothing touched.
    let before = mtimes(&recs);
    refused(
        &cgrail().args(args).output().unwrap(),
        &["claims.txt exists", "--force"],
    );
    assert_eq!(mtimes(&recs), before);

    // Again with --force: every recording kept, none recorded again.
    let again = succeed(cgrail().args(args).arg("--force"));
    let e = stderr(&again);
    assert!(
        e.contains("8 recording(s) complete and kept, 0 to record"),
        "{e}"
    );
    assert!(!e.contains("recorded 300 trials"), "{e}");
    assert_eq!(mtimes(&recs), before);
    assert_eq!(
        std::fs::read_to_string(out.join("claims.txt")).unwrap(),
        text
    );

    // One recording lost: only it is recorded again, to the same bytes.
    let lost = out.join("smart-c-bandit-seed1.mcap");
    let bytes = std::fs::read(&lost).unwrap();
    std::fs::remove_file(&lost).unwrap();
    let resumed = succeed(cgrail().args(args).arg("--force"));
    let e = stderr(&resumed);
    assert!(
        e.contains("7 recording(s) complete and kept, 1 to record"),
        "{e}"
    );
    assert!(
        e.contains("smart-c-bandit-seed1.mcap recorded 300 trials"),
        "{e}"
    );
    assert!(std::fs::read(&lost).unwrap() == bytes);
    let after = mtimes(&recs);
    for (i, f) in recs.iter().enumerate() {
        if *f != lost {
            assert_eq!(after[i], before[i], "{} was touched", f.display());
        }
    }

    claims_and_figures_are_those_of_the_recordings(&t, &out, &text);
}

/// The output `out` (in `t`) of the paper run above, whose claims table is
/// `text`: `cgrail claims` prints the same table, the library computes it
/// from the records, and the figures are those of `summarize`.
fn claims_and_figures_are_those_of_the_recordings(t: &TempDir, out: &Path, text: &str) {
    // `cgrail claims` prints the same table; the library computes it.
    let claims = succeed(cgrail().args(["claims", s(out)]));
    assert_eq!(stdout(&claims), text);
    let plan = cgrail::claims::ClaimsPlan {
        dir: out.to_path_buf(),
        trials: None,
        every: cgrail::claims::DEFAULT_EVERY,
        threads: 1,
    };
    let table = cgrail::claims::from_recordings(&plan).unwrap();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    assert_eq!(j["format"], "cgrail-claims/1");
    let mut lib = serde_json::to_value(&table).unwrap();
    lib["recordings"] = s(out).into();
    for (k, v) in lib.as_object().unwrap() {
        assert_eq!(&j[k], v, "claims.json {k}");
    }
    for flag in [&["--format", "json"][..], &["--json"][..]] {
        let o = succeed(cgrail().args(["claims", s(out)]).args(flag));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v, j, "{flag:?}");
    }
    let help = stdout(&succeed(cgrail().args(["claims", "--help"])));
    assert!(
        help.contains("--format") && !help.contains("--json"),
        "{help}"
    );

    // The numbers are the Section IV-B metric of the records, computed here.
    assert_eq!(table.systems.len(), 4);
    assert_eq!(table.claims.len(), 5);
    for row in &table.systems {
        let mut fin = [0.0; 3];
        let mut most = 0;
        let mut steps = 0u64;
        for seed in 0..2 {
            let rec =
                cgrail::record::read(&out.join(format!("{}-seed{seed}.mcap", row.system.name())))
                    .unwrap();
            let last = cgrail::metrics::curve(&rec.records, 300).pop().unwrap();
            for (f, p) in fin.iter_mut().zip(last.perf) {
                *f += p / 2.0;
            }
            most = most.max(rec.records.last().unwrap().contexts_total);
            steps += rec.records.iter().map(|r| r.steps as u64).sum::<u64>();
        }
        for (got, want) in row.final_perf.iter().zip(fin) {
            assert!(
                (got - want).abs() < 1e-12,
                "{:?}: {got} vs {want}",
                row.system
            );
        }
        assert_eq!(row.goal_contexts_max, most, "{:?}", row.system);
        assert_eq!(row.steps, steps, "{:?}", row.system);
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("| {} |", row.system.name())))
            .unwrap();
        let shown = format!("{:.2}/{:.2}/{:.2}", fin[0], fin[1], fin[2]);
        assert_eq!(line.split(" | ").nth(2), Some(shown.as_str()), "{line}");
    }

    // The figures are those of `summarize` at the documented spacing.
    let fig3 = t.path("fig3.svg");
    succeed(cgrail().args(["summarize", s(out), "--every", "3", "--plot", s(&fig3)]));
    assert!(std::fs::read(&fig3).unwrap() == std::fs::read(out.join("fig3.svg")).unwrap());
    let fig9 = t.path("fig9.svg");
    let c0 = out.join("c-grail-seed0.mcap");
    succeed(cgrail().args([
        "summarize",
        s(&c0),
        "--every",
        "1",
        "--detail-plot",
        s(&fig9),
        "--goal",
        "left",
    ]));
    assert!(std::fs::read(&fig9).unwrap() == std::fs::read(out.join("fig9.svg")).unwrap());
}

/// A recording of `trials` trials named as a sweep names it.
fn record(dir: &Path, system: &str, seed: u64, trials: u64, extra: &[&str]) -> PathBuf {
    let p = dir.join(format!("{system}-seed{seed}.mcap"));
    crate::util::record(&p, seed, trials, &[&["--system", system], extra].concat());
    p
}

#[test]
fn claims_and_paper_refuse_bad_inputs_with_exit_2() {
    let t = TempDir::new("claims-bad");
    let claims = |dir: &Path| cgrail().args(["claims", s(dir)]).output().unwrap();
    refused(
        &claims(&t.path("nowhere")),
        &["nowhere does not exist", "cgrail sweep"],
    );
    let empty = t.path("empty");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::write(empty.join("notes.txt"), "not a recording").unwrap();
    refused(
        &claims(&empty),
        &["no recordings named", "cgrail sweep --systems all"],
    );
    refused(&claims(&empty.join("notes.txt")), &["is not a folder"]);

    // Mixed trial counts: named, with what to do; --trials judges a common prefix.
    let mixed = t.path("mixed");
    record(&mixed, "bandit", 0, 100, &[]);
    record(&mixed, "c-grail", 0, 60, &[]);
    refused(
        &claims(&mixed),
        &["holds 100 trials", "holds 60", "--trials"],
    );
    let o = succeed(cgrail().args(["claims", s(&mixed), "--trials", "60"]));
    assert!(stdout(&o).contains("2 runs x 60 trials"), "{}", stdout(&o));
    refused(
        &cgrail()
            .args(["claims", s(&mixed), "--trials", "80"])
            .output()
            .unwrap(),
        &["--trials 80:", "holds 60 trials, fewer: give at most 60"],
    );

    // Other seeds for one system.
    record(&mixed, "c-grail", 1, 60, &[]);
    let o = cgrail()
        .args(["claims", s(&mixed), "--trials", "60"])
        .output()
        .unwrap();
    refused(&o, &["has seeds 0..1", "0..2", "--skip-existing"]);

    // Different configs.
    let configs = t.path("configs");
    let toml = t.path("other.toml");
    std::fs::write(&toml, "[agent]\nactor_lr = 0.3\n").unwrap();
    record(&configs, "bandit", 0, 60, &[]);
    record(&configs, "c-grail", 0, 60, &["--config", s(&toml)]);
    refused(&claims(&configs), &["different configs", "own folder"]);

    // A recording under another run's name.
    let misnamed = t.path("misnamed");
    let p = record(&misnamed, "bandit", 0, 60, &[]);
    std::fs::rename(&p, misnamed.join("c-grail-seed3.mcap")).unwrap();
    refused(
        &claims(&misnamed),
        &["named for c-grail seed 3 but holds bandit seed 0"],
    );

    // A cut recording.
    let cut = t.path("cut");
    let p = record(&cut, "bandit", 0, 100, &[]);
    let b = std::fs::read(&p).unwrap();
    std::fs::write(&p, &b[..b.len() / 2]).unwrap();
    refused(
        &claims(&cut),
        &["bandit-seed0.mcap", "truncated", "cgrail repair"],
    );

    // paper: a trial count with no curve point, a file as DIR, another run's recording.
    let paper = |dir: &Path, extra: &[&str]| {
        cgrail()
            .args(["paper", "-o", s(dir), "--seeds", "0..1"])
            .args(extra)
            .output()
            .unwrap()
    };
    refused(
        &paper(&t.path("p"), &["--trials", "10"]),
        &["at least 50 trials"],
    );
    assert!(!t.path("p").exists());
    refused(
        &paper(&empty.join("notes.txt"), &[]),
        &["is a file, not a folder"],
    );
    let other = t.path("other");
    record(&other, "c-grail", 0, 60, &[]);
    let o = paper(&other, &["--trials", "100"]);
    refused(
        &o,
        &[
            "c-grail-seed0.mcap is a recording of another run",
            "another -o DIR",
        ],
    );
    assert_eq!(
        std::fs::read_dir(&other).unwrap().count(),
        1,
        "paper wrote files"
    );
}

/// When a seed holds 0.9, read from its metric curve here: the first
/// point after the last one with a goal below 0.9 (`None`: the last one has).
fn hold_of(curve: &[cgrail::metrics::CurvePoint]) -> Option<u64> {
    let mut from = None;
    for p in curve.iter().rev() {
        if p.perf.iter().any(|&x| x < 0.9) {
            break;
        }
        from = Some(p.trials);
    }
    from
}

#[test]
fn claims_give_each_seeds_hold_of_0_9_and_the_tail_over_seeds() {
    let t = TempDir::new("claims-holds");
    let dir = t.path("runs");
    let (seeds, trials, every) = (0..4u64, 4000u64, 10u64);
    succeed(cgrail().args([
        "sweep",
        "--systems",
        "c-grail",
        "--seeds",
        "0..4",
        "--trials",
        &trials.to_string(),
        "-o",
        s(&dir),
        "--threads",
        "1",
    ]));
    let every_s = every.to_string();
    let o = succeed(cgrail().args(["claims", s(&dir), "--format", "json", "--every", &every_s]));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["format"], "cgrail-claims/1");
    let h = &j["systems"][0]["holds_0_9"];
    assert_eq!(j["systems"][0]["system"], "c-grail");
    assert_eq!(h["late_after"], trials);

    // Every seed's hold is the one read from its recording's curve here.
    let mut want = Vec::new();
    for seed in seeds.clone() {
        let rec = cgrail::record::read(&dir.join(format!("c-grail-seed{seed}.mcap"))).unwrap();
        let c = cgrail::metrics::curve(&rec.records, every);
        let got = &h["per_seed"][seed as usize];
        assert_eq!(got["seed"], seed);
        let hold = hold_of(&c);
        assert_eq!(got["holds_from"].as_u64(), hold, "seed {seed}");
        let last = c.last().unwrap().perf;
        for k in 0..3 {
            assert_eq!(got["final_perf"][k].as_f64(), Some(last[k]), "seed {seed}");
        }
        // A seed that never holds names a goal below 0.9 at the end.
        if hold.is_none() {
            let k = ["left", "centre", "right"]
                .iter()
                .position(|n| got["slowest_goal"] == *n)
                .unwrap();
            assert!(last[k] < 0.9, "seed {seed}: {got}");
        }
        want.push(hold);
    }
    // The tail: the 2nd (median), 4th (90th percentile, ceil(3.6)) and 4th
    // (maximum) of the four sorted holds, a seed that never holds last.
    let mut sorted = want.clone();
    sorted.sort_by_key(|x| x.unwrap_or(u64::MAX));
    assert_eq!(h["median"].as_u64(), sorted[1]);
    assert_eq!(h["p90"].as_u64(), sorted[3]);
    assert_eq!(h["max"].as_u64(), sorted[3]);
    let late: Vec<u64> = seeds
        .clone()
        .filter(|&s| want[s as usize].is_none())
        .collect();
    assert_eq!(h["late"], serde_json::json!(late));
    // The run is short enough that some seeds hold and some do not.
    assert!(!late.is_empty() && late.len() < 4, "{want:?}");

    // The text gives the same numbers.
    let o = succeed(cgrail().args(["claims", s(&dir), "--every", &every_s]));
    let text = stdout(&o);
    let f = |x: Option<u64>| x.map_or(format!(">{trials}"), |t| t.to_string());
    let row = format!(
        "| c-grail | 4 | {} | {} | {} | {}: ",
        f(sorted[1]),
        f(sorted[3]),
        f(sorted[3]),
        late.len()
    );
    assert!(text.contains(&row), "no {row:?} in {text}");
    let cells: Vec<String> = seeds
        .zip(&want)
        .map(|(seed, hold)| {
            let g = h["per_seed"][seed as usize]["slowest_goal"]
                .as_str()
                .unwrap();
            format!("{seed}: {} {g}", f(*hold))
        })
        .collect();
    let line = format!("\n  c-grail:        {}\n", cells.join(", "));
    assert!(text.contains(&line), "no {line:?} in {text}");
}
