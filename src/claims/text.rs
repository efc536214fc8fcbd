//! The claims table as text: one markdown line per system beside the
//! paper's numbers, the claims, and when each seed holds 0.9.

use super::run::PERF_AT;
use super::table::{Table, fmt_reach, triple};

/// The table as text: one markdown line per system beside the paper's
/// numbers, then one line per claim.
pub fn to_text(t: &Table) -> String {
    let mut o = String::from(
        "| system | perf @10k (L/C/R) | final perf (L/C/R) | trials to 0.9 (L/C/R) | goal-contexts (mean, max) | mean drop after new rcf | transfers (copies) | paper |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for r in &t.systems {
        let r9 = &r.trials_to_0_9;
        o += &format!(
            "| {} | {} | {} | {}/{}/{} | {:.1}, {} | {:.3} ({} events) | {} ({}) | {} |\n",
            r.system,
            triple(&r.perf_at_10k),
            triple(&r.final_perf),
            fmt_reach(r9[0]),
            fmt_reach(r9[1]),
            fmt_reach(r9[2]),
            r.goal_contexts_mean,
            r.goal_contexts_max,
            r.drop_mean,
            r.drop_events,
            r.transfers,
            r.copies,
            r.paper
        );
    }
    o.push('\n');
    for c in &t.claims {
        o += &format!(
            "{}. {}: {} ({})\n",
            c.claim,
            c.statement,
            verdict(c.holds),
            c.detail
        );
    }
    o.push('\n');
    o += &holds_text(t);
    o
}

fn verdict(ok: bool) -> &'static str {
    if ok { "HOLDS" } else { "DOES NOT HOLD" }
}

/// A seed's hold trial, `>N` when it does not hold within the N trials.
fn fmt_hold(x: Option<u64>, trials: u64) -> String {
    x.map(|t| t.to_string())
        .unwrap_or_else(|| format!(">{trials}"))
}

/// The tail section of [`to_text`]: one line per system, then every seed.
fn holds_text(t: &Table) -> String {
    let late_after = t
        .systems
        .first()
        .map_or(PERF_AT.min(t.trials), |r| r.holds_0_9.late_after);
    let mut o = format!(
        "When each seed's slowest goal holds 0.9 (the trial from which every goal is >= 0.9 at every \
         later point of the seed's curve, every {} trials, to trial {}; >{} = not within the run); \
         over the seeds, nearest rank:\n\n\
         | system | seeds | median | 90th pct | max | seeds later than {late_after} (slowest goal, its final perf) |\n\
         |---|---|---|---|---|---|\n",
        t.every, t.trials, t.trials
    );
    for r in &t.systems {
        let h = &r.holds_0_9;
        let late: Vec<String> = h
            .per_seed
            .iter()
            .filter(|s| h.late.contains(&s.seed))
            .map(|s| {
                let k = crate::metrics::SPHERE_NAMES
                    .iter()
                    .position(|n| *n == s.slowest_goal)
                    .unwrap_or(0);
                format!(
                    "{} at {} ({} {:.2})",
                    s.seed,
                    fmt_hold(s.holds_from, t.trials),
                    s.slowest_goal,
                    s.final_perf[k]
                )
            })
            .collect();
        o += &format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            r.system,
            h.per_seed.len(),
            fmt_hold(h.median, t.trials),
            fmt_hold(h.p90, t.trials),
            fmt_hold(h.max, t.trials),
            if late.is_empty() {
                "none".to_string()
            } else {
                format!("{}: {}", late.len(), late.join(", "))
            }
        );
    }
    o += "\nPer seed (seed: trial, slowest goal):\n";
    for r in &t.systems {
        let cells: Vec<String> = r
            .holds_0_9
            .per_seed
            .iter()
            .map(|s| {
                format!(
                    "{}: {} {}",
                    s.seed,
                    fmt_hold(s.holds_from, t.trials),
                    s.slowest_goal
                )
            })
            .collect();
        for (i, line) in cells.chunks(8).enumerate() {
            let head = if i == 0 {
                format!("{}:", r.system)
            } else {
                String::new()
            };
            o += &format!("  {head:<16}{}\n", line.join(", "));
        }
    }
    o
}
