//! The summary for people (text) and machines (CSV, JSON).

use super::model::{Aggregate, CSV_HEADER, Interval, RunSummary, Spread, Summary};
use crate::metrics::SPHERE_NAMES;
use crate::record::reader::ranges_text;

fn opt(x: Option<u64>) -> String {
    x.map_or_else(|| "never".into(), |t| t.to_string())
}

/// The summary as text for people.
pub fn to_text(s: &Summary) -> String {
    let mut o = String::new();
    for r in &s.runs {
        o += &run_text(s, r);
    }
    o += &groups_text(s);
    for a in &s.aggregates {
        o += &aggregate_text(a);
    }
    o
}

/// One run of the summary: what it is, its goals and (when no aggregate
/// shows it) its curve.
fn run_text(s: &Summary, r: &RunSummary) -> String {
    let mut o = String::new();
    o += &format!(
        "{}: {}, seed {}, {} of {} trials (cgrail {})\n",
        r.file.display(),
        r.system,
        r.seed,
        r.trials,
        r.requested,
        r.cgrail_version
    );
    if !r.lost.is_empty() {
        o += &format!(
            "  intact trials {}; lost {} (the figures below use the intact trials only)\n",
            ranges_text(&r.intact),
            ranges_text(&r.lost)
        );
    }
    if let Some(w) = &r.warning {
        o += &format!("  warning: {w}\n");
    }
    if let Some(ev) = &r.eval {
        o += "  eval (success over all 512 contexts, L/C/R):";
        for p in ev {
            o += &format!(
                " {}: {:.2}/{:.2}/{:.2};",
                p.trials, p.perf[0], p.perf[1], p.perf[2]
            );
        }
        o += "\n";
    }
    if r.outside {
        o += &format!(
            "  steps {}; an outside agent: a goal counts from the first episode that declares it\n",
            r.learning_steps
        );
    } else {
        o += &format!(
            "  learning steps {}; contexts created {}; experts created {}; transfers {} ({} copied)\n",
            r.learning_steps,
            r.contexts_created,
            r.experts_created,
            r.transfers,
            r.transfers_copied
        );
    }
    o += if r.outside {
        "  goal    declared  "
    } else {
        "  goal    discovered"
    };
    o += "  attempts  successes  final perf  to 0.5   to 0.9   contexts  experts  relevant features\n";
    for g in &r.goals {
        let feats = if g.relevant_features.is_empty() {
            "-".to_string()
        } else {
            g.relevant_features
                .iter()
                .map(|f| f.to_string())
                .collect::<Vec<_>>()
                .join(",")
        };
        o += &format!(
            "  {:<7} {:<11} {:<9} {:<10} {:<11.3} {:<8} {:<8} {:<9} {:<8} {}\n",
            g.name,
            g.discovered_at
                .map_or("never".into(), |t| format!("trial {t}")),
            g.attempts,
            g.successes,
            g.final_performance,
            opt(g.trials_to_0_5),
            opt(g.trials_to_0_9),
            g.contexts,
            g.experts,
            feats
        );
    }
    if !s.aggregates.iter().any(|a| a.group == r.group) {
        o += &format!(
            "  performance per goal (success over the last {} attempts per context, mean over contexts):\n",
            s.window
        );
        o += "  trials    left    centre  right\n";
        for p in &r.curve {
            o += &format!(
                "  {:<9} {:<7.3} {:<7.3} {:.3}\n",
                p.trials, p.perf[0], p.perf[1], p.perf[2]
            );
        }
    }
    o
}

/// One aggregate of runs: reach per goal and the mean curve.
fn aggregate_text(a: &Aggregate) -> String {
    let mut o = String::new();
    o += &format!(
        "{}: mean over {} runs (± sample sd; [95% bootstrap CI of the mean]; [min, max] for trials to reach):\n",
        a.label, a.runs
    );
    if let Some(cut) = &a.cut {
        o += &format!("  note: {cut}\n");
    }
    for r in &a.reach {
        let t = match &r.trials {
            Some(t) => format!("{:.0} ± {:.0} [{:.0}, {:.0}]", t.mean, t.sd, t.min, t.max),
            None => "-".into(),
        };
        o += &format!(
            "  {:<7} to {}: reached in {} of {} runs, trials {}\n",
            SPHERE_NAMES[r.sphere], r.threshold, r.reached, a.runs, t
        );
    }
    o += "  trials    left                        centre                      right\n";
    for p in &a.curve {
        o += &format!("  {:<9}", p.trials);
        for (x, ci) in p.perf.iter().zip(&p.ci) {
            o += &format!(
                " {:<27}",
                format!(
                    "{:.3} ± {:.3} [{:.3}, {:.3}]",
                    x.mean, x.sd, ci.low, ci.high
                )
            );
        }
        o = o.trim_end().to_string();
        o += "\n";
    }
    o
}

/// The summary as CSV (see the module docs for the columns).
pub fn to_csv(s: &Summary) -> String {
    let mut o = format!("{}\n", CSV_HEADER);
    for r in &s.runs {
        let file = csv_field(&r.file.display().to_string());
        let group = csv_field(&s.groups[r.group].label);
        for p in &r.curve {
            o += &format!(
                "{file},{},{},{},{},{},{},{group}\n",
                r.system, r.seed, p.trials, p.perf[0], p.perf[1], p.perf[2]
            );
        }
    }
    for a in &s.aggregates {
        let group = csv_field(&a.label);
        type Pick = fn(&Spread, &Interval) -> f64;
        let picks: [(&str, Pick); 6] = [
            ("mean", |x, _| x.mean),
            ("sd", |x, _| x.sd),
            ("min", |x, _| x.min),
            ("max", |x, _| x.max),
            ("ci_low", |_, c| c.low),
            ("ci_high", |_, c| c.high),
        ];
        for (name, f) in picks {
            for p in &a.curve {
                o += &format!(
                    "{name},{},,{},{},{},{},{group}\n",
                    a.system,
                    p.trials,
                    f(&p.perf[0], &p.ci[0]),
                    f(&p.perf[1], &p.ci[1]),
                    f(&p.perf[2], &p.ci[2])
                );
            }
        }
    }
    o
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The summary as JSON (see [`Summary`]).
pub fn to_json(s: &Summary) -> String {
    serde_json::to_string_pretty(s).expect("a summary serialises")
}

/// With more than one group: each group (label, runs, seeds) and, side by
/// side, what differs and where each group ends (final performance, trials
/// to 0.9: the mean over its runs).
fn groups_text(s: &Summary) -> String {
    if s.groups.len() < 2 {
        return String::new();
    }
    let mut o = format!(
        "{} groups of runs (the same system and settings: world, agent, trials), side by side:\n",
        s.groups.len()
    );
    o += "  group  runs  seeds        final perf L/C/R     to 0.9 L/C/R (runs that reached it)  label\n";
    for (g, grp) in s.groups.iter().enumerate() {
        let runs: Vec<_> = s.runs.iter().filter(|r| r.group == g).collect();
        let n = runs.len() as f64;
        let fin: Vec<String> = (0..SPHERE_NAMES.len())
            .map(|k| {
                let m = runs
                    .iter()
                    .map(|r| r.goals[k].final_performance)
                    .sum::<f64>()
                    / n;
                format!("{m:.3}")
            })
            .collect();
        let to: Vec<String> = (0..SPHERE_NAMES.len())
            .map(|k| {
                let v: Vec<u64> = runs
                    .iter()
                    .filter_map(|r| r.goals[k].trials_to_0_9)
                    .collect();
                if v.is_empty() {
                    "never".to_string()
                } else {
                    let m = v.iter().sum::<u64>() as f64 / v.len() as f64;
                    format!("{m:.0} ({}/{})", v.len(), runs.len())
                }
            })
            .collect();
        let seeds: Vec<String> = grp.seeds.iter().map(u64::to_string).collect();
        o += &format!(
            "  {:<6} {:<5} {:<12} {:<20} {:<36} {}\n",
            g + 1,
            runs.len(),
            seeds.join(","),
            fin.join("/"),
            to.join(" / "),
            grp.label
        );
    }
    o += "  settings that differ (group 1, group 2, ...):\n";
    for (i, d) in s.groups[0].differs.iter().enumerate() {
        let vals: Vec<&str> = s
            .groups
            .iter()
            .map(|g| g.differs[i].value.as_str())
            .collect();
        o += &format!("    {}: {}\n", d.key, vals.join(" | "));
    }
    if s.groups[0].differs.is_empty() {
        o += "    none but the system\n";
    }
    o
}
