//! The claims' arithmetic on hand-made curves.

use super::*;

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
