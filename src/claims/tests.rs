//! The claims' arithmetic on hand-made curves.

use super::*;
use crate::agent::System;
use crate::metrics::SPHERES;

fn run(system: System, seed: u64, curve: Vec<[f64; SPHERES]>) -> RunSummary {
    let mut s = Summariser::new(system, seed, curve.len() as u64 * 50, 50).finish(0.0);
    s.curve = curve;
    s
}

#[test]
fn reach_needs_the_curve_to_stay_above_for_the_span() {
    // A point every 500 trials: the span is two points.
    let c: Vec<[f64; SPHERES]> = [0.2, 0.95, 0.5, 0.95, 0.95, 0.95, 0.95]
        .iter()
        .map(|&x| [x; SPHERES])
        .collect();
    assert_eq!(reach(&c, 500, 0, 0.9), Some(2000));
    assert_eq!(reach(&c, 500, 0, 0.99), None);
}

#[test]
fn drops_are_measured_from_the_point_before_the_event() {
    let mut r = run(
        System::SmartCBandit,
        0,
        vec![[0.8; SPHERES], [0.3; SPHERES], [0.9; SPHERES]],
    );
    r.rcf_events = vec![(60, 1, 4), (70, u8::MAX, 1)];
    // Event at trial 60 (point 1): before = point 0 (0.8), lowest 0.3.
    let d = drops(&r, SPAN);
    assert_eq!(d.len(), 1);
    assert!((d[0] - 0.5).abs() < 1e-12, "{d:?}");
}

#[test]
fn only_the_claims_of_the_systems_present_are_judged() {
    let runs = vec![run(System::Bandit, 0, vec![[0.5; SPHERES]; 4])];
    let t = table(&runs, 200, 50).unwrap();
    assert_eq!(t.claims.len(), 1);
    assert_eq!(t.claims[0].claim, 3);
    assert!(t.claims[0].holds);
    assert!(to_text(&t).contains("3. Bandit final mean performance < 0.7: HOLDS (0.50)"));
    assert!(table(&[], 200, 50).is_err());
    assert_eq!(seeds_text(&[0, 1, 2]), "0..3");
    assert_eq!(seeds_text(&[0, 2]), "0,2");
}

/// A run whose three goals follow `l`, `c`, `r`, a point every 50 trials.
fn run3(seed: u64, l: &[f64], c: &[f64], r: &[f64]) -> RunSummary {
    let curve = (0..l.len()).map(|i| [l[i], c[i], r[i]]).collect();
    run(System::CGrail, seed, curve)
}

#[test]
fn a_seed_holds_from_the_first_point_after_its_last_dip_below_0_9() {
    // Points at trials 50, 100, ..., 300.
    let a = run3(
        7,
        &[0.95, 0.95, 0.95, 0.95, 0.95, 0.95],
        // The centre dips at 150 and holds from 200.
        &[0.0, 0.95, 0.5, 0.9, 0.91, 1.0],
        &[0.0, 0.0, 0.92, 0.95, 0.95, 0.95],
    );
    let h = seed_hold(&a);
    assert_eq!(h.holds_from, Some(200));
    assert_eq!(h.slowest_goal, "centre");
    // Exactly 0.9 holds; a goal at 0.9 from the first point holds from 50.
    let b = run3(3, &[0.9; 6], &[0.9; 6], &[0.9; 6]);
    assert_eq!(seed_hold(&b).holds_from, Some(50));
    assert_eq!(seed_hold(&b).slowest_goal, "left");
    // A goal below 0.9 at the last point: no hold; the slowest goal is the
    // lowest of the goals that never hold.
    let c = run3(
        5,
        &[1.0, 1.0, 1.0, 1.0, 1.0, 0.85],
        &[1.0; 6],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.30],
    );
    let h = seed_hold(&c);
    assert_eq!(h.holds_from, None);
    assert_eq!(h.slowest_goal, "right");
    assert_eq!(h.final_perf, [0.85, 1.0, 0.30]);
}

#[test]
fn the_tail_is_nearest_rank_with_seeds_that_never_hold_last() {
    // Ten seeds: seed s holds from trial 50 * (s + 1), for s < 8 ...
    let mut runs: Vec<RunSummary> = (0..8u64)
        .map(|s| {
            let mut c = vec![0.95; 10];
            c[..s as usize].fill(0.0);
            run3(s, &[1.0; 10], &c, &[1.0; 10])
        })
        .collect();
    // ... seed 8 holds from 450 on its right goal, seed 9 never (left 0.5).
    let mut r8 = vec![1.0; 10];
    r8[7] = 0.89;
    runs.push(run3(8, &[1.0; 10], &[1.0; 10], &r8));
    let mut l9 = vec![1.0; 10];
    l9[9] = 0.5;
    runs.push(run3(9, &l9, &[1.0; 10], &[1.0; 10]));
    let refs: Vec<&RunSummary> = runs.iter().rev().collect();
    // Late after 300: the seeds from 350 on, and the one that never holds.
    let h = holds(&refs, 300);
    let got: Vec<Option<u64>> = h.per_seed.iter().map(|s| s.holds_from).collect();
    let want: Vec<Option<u64>> = (1..=8)
        .map(|k| Some(50 * k))
        .chain([Some(450), None])
        .collect();
    assert_eq!(got, want, "ascending by seed");
    // Sorted: 50 100 150 200 250 300 350 400 450 never; rank 5, 9, 10.
    assert_eq!(h.median, Some(250));
    assert_eq!(h.p90, Some(450));
    assert_eq!(h.max, None);
    assert_eq!(h.late, vec![6, 7, 8, 9]);
    assert_eq!(h.per_seed[8].slowest_goal, "right");
    assert_eq!(h.per_seed[9].slowest_goal, "left");
    // Without the seed that never holds: nine seeds, ranks 5, 9 and 9.
    let h = holds(&refs[1..], 300);
    assert_eq!((h.median, h.p90, h.max), (Some(250), Some(450), Some(450)));
    assert_eq!(h.late, vec![6, 7, 8]);

    // In the table and its text.
    let t = table(&runs, 500, 50).unwrap();
    let row = &t.systems[0];
    assert_eq!(row.holds_0_9.late_after, 500);
    assert!(row.holds_0_9.late == vec![9], "{:?}", row.holds_0_9.late);
    let text = to_text(&t);
    assert!(
        text.contains("| c-grail | 10 | 250 | 450 | >500 | 1: 9 at >500 (left 0.50) |"),
        "{text}"
    );
    assert!(
        text.contains("  c-grail:        0: 50 left, 1: 100 centre,"),
        "{text}"
    );
    assert!(text.contains("8: 450 right, 9: >500 left\n"), "{text}");
}
