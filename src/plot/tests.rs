//! Tests of the plots: what a figure must show, checked in the SVG text.

use super::axis::*;
use super::figure::*;
use super::heatmap::viridis;
use super::palette::*;
use super::svg::*;
use super::*;
use crate::experiment::{Transfer, TrialRecord};
use crate::metrics::{CurvePoint, curve};

/// A synthetic run: goal 0 is the left sphere and gets better over time.
fn synthetic(seed: u64) -> Vec<TrialRecord> {
    let mut s = crate::rng::Stream::new(seed, crate::rng::StreamId::Statistics);
    (0..2000u64)
        .map(|t| {
            let p = t as f64 / 2000.0;
            let context = (s.next_u64() & 0x1ff) as u16;
            TrialRecord {
                trial: t,
                context,
                goal: (t > 0).then_some((t % 3) as u8),
                success: s.uniform() < p,
                delta_c: 0.1 * (1.0 - p),
                discovered_goals: if t == 0 {
                    vec![(0, 0), (1, 1), (2, 2)]
                } else {
                    vec![]
                },
                rcf_added: if t == 300 { vec![(0, 1)] } else { vec![] },
                transfer: (t % 400 == 3).then_some(Transfer {
                    teacher: 1,
                    teacher_context: 0,
                    copied: t % 800 == 3,
                }),
                ..Default::default()
            }
        })
        .collect()
}

fn panels(seeds: usize) -> Vec<Panel> {
    let curves: Vec<Vec<CurvePoint>> = (0..seeds as u64)
        .map(|s| curve(&synthetic(s), 100))
        .collect();
    ["c-grail", "bandit"]
        .iter()
        .map(|l| Panel {
            label: l.to_string(),
            seeds: (0..seeds as u64).collect(),
            curves: curves.clone(),
            evals: Vec::new(),
        })
        .collect()
}

/// The numbers of attribute `name` in every element of `svg` that
/// contains `marker` (e.g. `class="plot-area"`).
fn attr_of(svg: &str, marker: &str, name: &str) -> Vec<f64> {
    svg.lines()
        .filter(|l| l.contains(marker))
        .map(|l| {
            let key = format!(" {name}=\"");
            let at = l.find(&key).unwrap_or_else(|| panic!("{name} in {l}")) + key.len();
            l[at..].split('"').next().unwrap().parse().unwrap()
        })
        .collect()
}

/// Every `#RRGGBB` colour of `svg`, upper case.
fn colours(svg: &str) -> Vec<String> {
    let mut out: Vec<String> = svg
        .match_indices('#')
        .filter_map(|(i, _)| svg.get(i..i + 7))
        .filter(|c| c[1..].bytes().all(|b| b.is_ascii_hexdigit()))
        .map(|c| c.to_ascii_uppercase())
        .collect();
    out.sort();
    out.dedup();
    out
}

#[test]
fn learning_curves_have_one_panel_per_system_and_a_legend() {
    let mut panels = panels(3);
    let svg = learning_curves_svg(&panels, &PlotOptions::default()).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("c-grail (3 seeds)") && svg.contains("bandit (3 seeds)"));
    // Once in the legend, which is drawn once for the whole figure.
    assert_eq!(svg.matches("goal 2 (centre sphere)").count(), 1);
    assert_eq!(svg.matches(r#"class="legend""#).count(), 1);
    assert_eq!(svg.matches(r#"class="plot-area""#).count(), 2);
    // One mean line per goal per panel.
    let lines = svg.matches("<polyline").count();
    assert_eq!(lines, 6);
    assert!(!svg.contains("dashed: eval"));
    // Eval curves for the first panel only: three more lines and one legend entry.
    panels[0].evals = panels[0].curves.clone();
    let with_eval = learning_curves_svg(&panels, &PlotOptions::default()).unwrap();
    assert_eq!(with_eval.matches("dashed: eval").count(), 1);
    assert_eq!(with_eval.matches("<polyline").count(), lines + 3);
    assert_eq!(
        with_eval.matches(r#"stroke-dasharray="6 4""#).count(),
        3 + 1
    );
}

#[test]
fn the_legend_is_outside_every_plot_area() {
    let svg = learning_curves_svg(&panels(3), &PlotOptions::default()).unwrap();
    let legend_top = attr_of(&svg, r#"class="legend""#, "data-y")[0];
    let legend_bottom = legend_top + attr_of(&svg, r#"class="legend""#, "data-height")[0];
    let tops = attr_of(&svg, r#"class="plot-area""#, "y");
    assert_eq!(tops.len(), 2);
    // Above the panels: no curve runs under it.
    assert!(
        tops.iter().all(|&t| t > legend_bottom),
        "{legend_bottom} vs {tops:?}"
    );

    // Fig. 9: in a column to the right of the plot areas.
    let svg = goal_detail_svg(
        &synthetic(1),
        0,
        50,
        "c-grail, seed 1",
        &PlotOptions::default(),
    )
    .unwrap();
    let legend_left = attr_of(&svg, r#"class="legend""#, "data-x")[0];
    let xs = attr_of(&svg, r#"class="plot-area""#, "x");
    let ws = attr_of(&svg, r#"class="plot-area""#, "width");
    assert_eq!(xs.len(), 2);
    for (x, w) in xs.iter().zip(&ws) {
        assert!(
            x + w < legend_left,
            "plot area {x}+{w} reaches the legend at {legend_left}"
        );
    }
}

#[test]
fn the_band_label_names_the_seed_count_and_one_seed_draws_no_band() {
    let svg = learning_curves_svg(&panels(3), &PlotOptions::default()).unwrap();
    assert!(svg.contains("band: min..max over 3 seeds"), "{svg}");
    assert!(svg.contains("line: mean over 3 seeds"));
    // Three bands per panel (markers are polygons too, with a stroke).
    assert_eq!(svg.matches(r#"fill-opacity="0.16""#).count(), 6);
    let one = learning_curves_svg(&panels(1), &PlotOptions::default()).unwrap();
    assert!(!one.contains("min..max"));
    assert_eq!(one.matches(r#"fill-opacity="0.16""#).count(), 0);
    // Panels of different sizes: each title says its own.
    let mut mixed = panels(3);
    mixed[1].curves.pop();
    mixed[1].seeds.pop();
    let svg = learning_curves_svg(&mixed, &PlotOptions::default()).unwrap();
    assert!(svg.contains("c-grail (3 seeds) · seeds 0–2"), "{svg}");
    assert!(svg.contains("bandit (2 seeds) · seeds 0, 1"));
    assert!(svg.contains("band: min..max over the panel's seeds"));
}

#[test]
fn every_figure_uses_okabe_ito_and_goal_colours_are_the_same_everywhere() {
    let old = [
        "#D62728", "#2CA02C", "#1F77B4", "#DC0000", "#78C878", "#FF0000", "#00FF00",
    ];
    let curves = learning_curves_svg(&panels(3), &PlotOptions::default()).unwrap();
    let detail = goal_detail_svg(&synthetic(1), 2, 50, "", &PlotOptions::default()).unwrap();
    let neutral = [
        "#FFFFFF", "#222222", "#555555", "#7F7F7F", GRID, MINOR_GRID, "#FAFAFA",
    ];
    for svg in [&curves, &detail] {
        for c in colours(svg) {
            assert!(
                OKABE_ITO.contains(&c.as_str()) || neutral.contains(&c.as_str()),
                "{c} is neither Okabe-Ito nor a grey"
            );
            assert!(!old.contains(&c.as_str()), "{c}");
        }
    }
    // The goals are blue, orange and bluish green: no red/green pair.
    assert_eq!(GOAL_COLOURS, ["#0072B2", "#E69F00", "#009E73"]);
    for (s, c) in GOAL_COLOURS.iter().enumerate() {
        assert!(
            curves.contains(&format!(r#"stroke="{c}" stroke-width="2.2""#)),
            "{s}"
        );
    }
    // Fig. 9 of the right goal draws its ΔC in the right goal's colour.
    assert!(detail.contains(&format!(r#"stroke="{}" stroke-width="1""#, GOAL_COLOURS[2])));
    assert!(!GOAL_COLOURS.contains(&VERMILLION));
}

#[test]
fn performance_axis_says_what_performance_is_and_the_title_names_seeds_and_trials() {
    let svg = learning_curves_svg(&panels(3), &PlotOptions::default()).unwrap();
    assert!(svg.contains(
        "performance: success over the last 30 attempts per context, mean over contexts"
    ));
    assert!(svg.contains("Performance per goal: c-grail, bandit · seeds 0–2 · 2,000 trials"));
    assert!(svg.contains(">trial</text>"));
    assert!(!svg.contains(">trials</text>"));
    // Round ticks: 0 .. 2,000 every 500 and 0 .. 1 every 0.2.
    for t in [
        ">0</text>",
        ">500</text>",
        ">1,000</text>",
        ">2,000</text>",
        ">0.2</text>",
        ">1.0</text>",
    ] {
        assert!(svg.contains(t), "{t}");
    }
    // Readable: no text under 12 px.
    for size in attr_of(&svg, "<text", "font-size") {
        assert!(size >= 12.0, "{size}");
    }
}

#[test]
fn ticks_are_round_numbers() {
    let t = |lo, hi, max| -> Vec<String> {
        linear_ticks(lo, hi, max, true)
            .into_iter()
            .map(|(_, l)| l)
            .collect()
    };
    assert_eq!(
        t(0.0, 50000.0, 5),
        ["0", "10,000", "20,000", "30,000", "40,000", "50,000"]
    );
    let ten = t(0.0, 50000.0, 10);
    assert_eq!(ten.len(), 11);
    assert_eq!(ten[..3], ["0", "5,000", "10,000"]);
    assert_eq!(t(0.0, 7.0, 5), ["0", "2", "4", "6"]);
    let f: Vec<String> = linear_ticks(-0.013, 0.41, 4, false)
        .into_iter()
        .map(|(_, l)| l)
        .collect();
    assert_eq!(f, ["0.0", "0.2", "0.4"]);
    let f: Vec<String> = linear_ticks(-0.013, 0.41, 5, false)
        .into_iter()
        .map(|(_, l)| l)
        .collect();
    assert_eq!(f, ["0.0", "0.1", "0.2", "0.3", "0.4"]);
    assert_eq!(thousands(1234567), "1,234,567");
    assert_eq!(seed_list(&[3, 0, 1, 2, 7, 9, 8]), "0–3, 7–9");
    assert_eq!(seed_list(&[0, 1, 5]), "0, 1, 5");
}

#[test]
fn log_trial_axis_has_ticks_at_powers_of_ten() {
    let (major, minor) = log_ticks(1.0, 50000.0);
    let labels: Vec<&str> = major.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(labels, ["1", "10", "100", "1,000", "10,000"]);
    assert!(minor.contains(&20000.0) && minor.contains(&2.0) && !minor.contains(&60000.0));
    let opts = PlotOptions { log_trials: true };
    let svg = goal_detail_svg(&synthetic(1), 0, 50, "c-grail, seed 1", &opts).unwrap();
    assert!(svg.contains(">trial (log scale)</text>"));
    for t in [">1</text>", ">10</text>", ">100</text>", ">1,000</text>"] {
        assert!(svg.contains(t), "{t}");
    }
    assert!(!svg.contains(">500</text>"), "a linear tick on a log axis");
    // Fig. 3 starts its log axis at the power of ten below its first point (100).
    let svg = learning_curves_svg(&panels(2), &opts).unwrap();
    assert!(svg.contains(">100</text>") && svg.contains(">1,000</text>"));
    assert!(!svg.contains(">10</text>") && !svg.contains(">2,000</text>"));
    // A short range gets 2 and 5 x 10^k labels too.
    let (major, _) = log_ticks(100.0, 900.0);
    let labels: Vec<&str> = major.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(labels, ["100", "200", "500"]);
}

#[test]
fn goal_detail_marks_features_and_transfers() {
    let svg = goal_detail_svg(
        &synthetic(1),
        0,
        50,
        "c-grail, seed 1",
        &PlotOptions::default(),
    )
    .unwrap();
    assert!(svg.contains("goal 1 (left sphere): performance per local context · c-grail, seed 1"));
    assert!(svg.contains("obstacles L,M,R = 0,0,0"));
    assert!(svg.contains("intrinsic motivation"));
    // Feature at trial 301; transfers at 3 + 1,200 k (every third trial
    // is goal 0's, so those of 3 mod 400 that are 0 mod 3): 4, 1204
    // partial... counted by the record, named with counts in the legend.
    let recs = synthetic(1);
    let at_goal0 = |r: &TrialRecord| r.goal == Some(0);
    let partial = recs
        .iter()
        .filter(|r| at_goal0(r) && r.transfer.as_ref().is_some_and(|t| !t.copied))
        .count();
    let copied = recs
        .iter()
        .filter(|r| at_goal0(r) && r.transfer.as_ref().is_some_and(|t| t.copied))
        .count();
    assert!(svg.contains("new relevant feature (1)"));
    assert!(svg.contains(&format!("transfer: teacher drove ({partial})")));
    assert!(svg.contains(&format!("transfer: parameters copied ({copied})")));
    // Distinct markers: a downward triangle for the feature, circles
    // for teacher-driven transfers, diamonds for copies, in the strip.
    let group = |kind: &str| -> String {
        let open = format!(r#"<g class="events" data-kind="{kind}">"#);
        let at = svg.find(&open).unwrap_or_else(|| panic!("{kind}")) + open.len();
        svg[at..].split("</g>").next().unwrap().to_string()
    };
    let (f, p, c) = (group("feature"), group("transfer"), group("copy"));
    assert_eq!(f.matches("<polygon").count(), 1);
    assert_eq!(p.matches("<circle").count(), partial);
    assert_eq!(c.matches("<polygon").count(), copied);
    assert!(partial > 0 && copied > 0);
    let first = |g: &str| g.lines().find(|l| l.starts_with('<')).unwrap().to_string();
    assert!(first(&p).starts_with("<circle"));
    // The feature's triangle has three corners and points down (its
    // tip below its base), the copy's diamond has four.
    let corners = |l: String| -> Vec<(f64, f64)> {
        let pts = l
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .to_string();
        pts.split(' ')
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect()
    };
    let tri = corners(first(&f));
    assert_eq!(tri.len(), 3);
    assert!(tri[0].1 > tri[1].1 && tri[0].1 > tri[2].1, "{tri:?}");
    assert_eq!(corners(first(&c)).len(), 4);
    assert!(f.contains(VERMILLION) && p.contains(GREEN) && c.contains(PURPLE));
    // One vertical dashed line per feature in each chart, one in the legend.
    assert_eq!(svg.matches(r#"stroke-dasharray="5 3""#).count(), 3);
}

#[test]
fn the_same_input_gives_the_same_bytes() {
    let opts = PlotOptions { log_trials: true };
    assert_eq!(
        learning_curves_svg(&panels(3), &opts).unwrap(),
        learning_curves_svg(&panels(3), &opts).unwrap()
    );
    assert_eq!(
        goal_detail_svg(&synthetic(2), 1, 50, "x", &opts).unwrap(),
        goal_detail_svg(&synthetic(2), 1, 50, "x", &opts).unwrap()
    );
    assert!(goal_detail_svg(&synthetic(2), 3, 50, "x", &opts).is_err());
}

/// An evaluation whose goals were discovered right, left, centre, with
/// success 1 in contexts with the goal's middle obstacle absent.
fn evaluation() -> (crate::eval::EvalReport, crate::eval::Evaluation) {
    let goal = |goal: usize, sphere: u8| crate::eval::GoalEval {
        goal,
        sphere: Some(sphere),
        name: crate::metrics::SPHERE_NAMES[sphere as usize].to_string(),
        rcf: 0,
        success_all: 0.5,
        success_own: vec![],
        by_context: (0..512u16)
            .map(|c| {
                if (c >> (3 * sphere as u16 + 1)) & 1 == 0 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect(),
        failures: Default::default(),
        mean_steps_to_success: None,
        unseen_contexts: 0,
    };
    let eval = crate::eval::Evaluation {
        trials: 3000,
        goals: vec![goal(0, 2), goal(1, 0), goal(2, 1)],
    };
    let report = crate::eval::EvalReport {
        format: "cgrail-eval/1",
        file: "run.mcap".into(),
        system: "c-grail".into(),
        seed: 7,
        options: crate::eval::EvalOptions::default(),
        partial: None,
        evaluations: vec![eval.clone()],
    };
    (report, eval)
}

#[test]
fn heatmap_has_a_colour_bar_and_goals_left_centre_right() {
    let (report, eval) = evaluation();
    let svg = eval_heatmap_svg(&report, &eval).unwrap();
    assert!(
        svg.contains("after 3,000 trials · c-grail, seed 7"),
        "{svg}"
    );
    let at = |name: &str| svg.find(name).unwrap_or_else(|| panic!("{name}"));
    assert!(at("goal 1 (left sphere)") < at("goal 2 (centre sphere)"));
    assert!(at("goal 2 (centre sphere)") < at("goal 3 (right sphere)"));
    let order: Vec<f64> = attr_of(&svg, r#"class="heatmap""#, "data-goal");
    assert_eq!(order, [0.0, 1.0, 2.0]);
    // 512 cells per goal, in viridis: fails dark, succeeds light.
    assert_eq!(svg.matches(r##"fill="#FDE725""##).count(), 3 * 256);
    assert_eq!(svg.matches(r##"fill="#440154""##).count(), 3 * 256);
    // The colour bar: a scale from 0 to 1 with ticks and its label,
    // to the right of every heatmap.
    assert_eq!(svg.matches(r#"class="colour-bar""#).count(), 1);
    let bar = &svg[at(r#"class="colour-bar""#)..];
    for t in [
        ">0.0</text>",
        ">0.2</text>",
        ">0.8</text>",
        ">1.0</text>",
        ">success</text>",
    ] {
        assert!(bar.contains(t), "{t}");
    }
    let bar_x = attr_of(&svg, r#"class="colour-bar""#, "data-x")[0];
    let cells_right = svg
        .lines()
        .filter(|l| l.starts_with("<rect") && l.contains(r#"height="17.0""#))
        .map(|l| {
            let x: f64 = l
                .split("x=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            x + 11.0
        })
        .fold(0.0, f64::max);
    assert!(cells_right < bar_x, "{cells_right} {bar_x}");
    // Rows named by the own obstacles' presence, 000 first.
    let rows = &svg[at("L M R")..];
    assert!(rows.find(">0 0 0<").unwrap() < rows.find(">1 1 1<").unwrap());
    // Nothing to draw is said, not drawn blank.
    let empty = crate::eval::Evaluation {
        trials: 0,
        goals: vec![],
    };
    assert!(
        eval_heatmap_svg(&report, &empty)
            .unwrap()
            .contains("no goal discovered yet")
    );
}

#[test]
fn viridis_runs_dark_to_light() {
    assert_eq!(viridis(0.0), "#440154");
    assert_eq!(viridis(1.0), "#FDE725");
    assert_eq!(viridis(0.5), "#21918C");
    assert_eq!(viridis(f64::NAN), "#440154");
}

#[test]
fn spread_is_mean_min_max_over_seeds() {
    let a = vec![CurvePoint {
        trials: 10,
        perf: [0.2, 0.0, 0.0],
    }];
    let b = vec![CurvePoint {
        trials: 10,
        perf: [0.6, 0.0, 0.0],
    }];
    let s = spread(&[a, b], 0);
    assert_eq!(s.len(), 1);
    let (t, m, lo, hi) = s[0];
    assert_eq!((t, lo, hi), (10, 0.2, 0.6));
    assert!((m - 0.4).abs() < 1e-12);
}
