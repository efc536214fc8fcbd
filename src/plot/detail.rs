//! Fig. 5/7/9: one goal of one run in detail (performance per local
//! context, the events at the goal, ΔC).

use std::fmt::Write as _;

use super::axis::*;
use super::svg::*;
use super::*;
use crate::experiment::TrialRecord;
use crate::metrics::Performance;

/// Colours and markers of the 8 local contexts of Fig. 9, by context
/// (bit 0: the sphere's left obstacle, bit 1: middle, bit 2: right).
pub(super) const CONTEXT_STYLES: [(&str, Marker); 8] = [
    (BLACK, Marker::Circle),
    (ORANGE, Marker::Square),
    (SKY_BLUE, Marker::Triangle),
    (GREEN, Marker::Diamond),
    (YELLOW, Marker::TriangleDown),
    (BLUE, Marker::HollowCircle),
    (VERMILLION, Marker::HollowSquare),
    (PURPLE, Marker::HollowDiamond),
];

/// Fig. 5/7/9 for the goal of target `sphere` in one run (`run` names it,
/// e.g. "c-grail, seed 0"): performance in each of the target's 8 local
/// contexts (the three obstacles next to it), one line each with its own
/// colour and marker; a strip of event markers: trials where a relevant
/// feature was added for this goal (vermillion triangle, also a dashed
/// line across both charts), transfers where the teacher drove (green
/// circle) and where parameters were copied (purple diamond); and the
/// intrinsic-motivation signal ΔC of the trials at this goal.
pub fn goal_detail_svg(
    records: &[TrialRecord],
    sphere: usize,
    every: u64,
    run: &str,
    opts: &PlotOptions,
) -> crate::Result<String> {
    if sphere >= SPHERES {
        return Err(crate::Error::Invalid(format!(
            "plot: sphere {sphere} does not exist; give 0 (left), 1 (centre) or 2 (right)"
        )));
    }
    let every = every.max(1);
    let mut perf = Performance::new();
    let mut goal_of_sphere: Option<u8> = None;
    let mut lines: Vec<Vec<(u64, f64)>> = vec![Vec::new(); 8];
    let mut im: Vec<(u64, f64)> = Vec::new();
    let mut rcf_marks: Vec<u64> = Vec::new();
    let mut partial: Vec<u64> = Vec::new();
    let mut copied: Vec<u64> = Vec::new();
    for (i, rec) in records.iter().enumerate() {
        perf.observe(rec);
        for &(g, s) in &rec.discovered_goals {
            if s as usize == sphere {
                goal_of_sphere = Some(g);
            }
        }
        let t = rec.trial + 1;
        if let Some(g) = goal_of_sphere {
            if rec.goal == Some(g) {
                im.push((t, rec.delta_c));
                if let Some(tr) = &rec.transfer {
                    if tr.copied {
                        copied.push(t)
                    } else {
                        partial.push(t)
                    }
                }
            }
            if rec.rcf_added.iter().any(|&(rg, bits)| rg == g && bits != 0) {
                rcf_marks.push(t);
            }
        }
        if t.is_multiple_of(every) || i + 1 == records.len() {
            for (c, v) in perf.per_context(sphere).into_iter().enumerate() {
                if let Some(v) = v {
                    lines[c].push((t, v));
                }
            }
        }
    }
    let max_t = records.last().map_or(1, |r| r.trial + 1);
    let first_t = records.first().map_or(1, |r| r.trial + 1);

    const W: f64 = 1140.0;
    const LEFT: f64 = 82.0;
    const RIGHT: f64 = 810.0;
    const LEG: f64 = 836.0; // legend column
    let (top1, bottom1) = (84.0, 424.0);
    let (strip_top, row_h) = (474.0, 22.0);
    let strip_bottom = strip_top + 3.0 * row_h;
    let (top2, bottom2) = (578.0, 738.0);
    let h = 800.0;
    let x = trial_axis(first_t, max_t, opts.log_trials, LEFT, RIGHT);

    let mut svg = Svg::new(W, h);
    let mut title = format!("{}: performance per local context", GOAL_NAMES[sphere]);
    if !run.is_empty() {
        title.push_str(&format!(" · {run}"));
    }
    svg.title(W / 2.0, 26.0, fit(18.0, &title, W - 20.0), "middle", &title);
    svg.text(
        W / 2.0,
        48.0,
        13.0,
        "middle",
        &format!(
            "success over the last {WINDOW} attempts at the goal in each setting of its sphere's \
             three obstacles (L left, M middle, R right; 1 = present); a point every {} trials",
            thousands(every)
        ),
    );

    // Performance per local context.
    let y = unit_axis(bottom1, top1);
    let y_ticks = linear_ticks(0.0, 1.0, 5, false);
    draw_axes(&mut svg, &x, &y, &y_ticks, None, "performance");
    let feature_line = Stroke {
        colour: VERMILLION,
        width: 1.2,
        dash: Some("5 3"),
    };
    svg.clip_begin(LEFT, top1, RIGHT - LEFT, bottom1 - top1);
    for &t in &rcf_marks {
        let px = x.px(t as f64);
        svg.line((px, top1), (px, bottom1), feature_line);
    }
    let mut drawn: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    for (c, pts) in lines.iter().enumerate() {
        if pts.is_empty() {
            continue;
        }
        let px: Vec<(f64, f64)> = pts
            .iter()
            .map(|&(t, v)| (x.px(t as f64), y.px(v)))
            .collect();
        svg.polyline(
            &px,
            Stroke {
                colour: CONTEXT_STYLES[c].0,
                width: 1.8,
                dash: None,
            },
        );
        drawn.push((c, px));
    }
    for (c, px) in &drawn {
        let (colour, m) = CONTEXT_STYLES[*c];
        for p in markers_along(px, 6.0 + 11.0 * *c as f64, 90.0) {
            svg.marker(m, p, 4.5, colour);
        }
    }
    svg.group_end();

    // The legend column: contexts, then the strip's rows beside them.
    let _ = writeln!(
        svg.s,
        r#"<g class="legend" data-x="{}" data-y="{}" data-width="{}" data-height="{}">"#,
        n(LEG),
        n(top1),
        n(W - LEG - 8.0),
        n(bottom2 - top1)
    );
    svg.title(LEG, top1 + 12.0, 14.0, "start", "own obstacles present");
    for (i, (c, _)) in drawn.iter().enumerate() {
        let (colour, m) = CONTEXT_STYLES[*c];
        let ly = top1 + 36.0 + i as f64 * 23.0;
        svg.line(
            (LEG, ly),
            (LEG + 30.0, ly),
            Stroke {
                colour,
                width: 2.0,
                dash: None,
            },
        );
        svg.marker(m, (LEG + 15.0, ly), 4.5, colour);
        svg.text(
            LEG + 38.0,
            ly + 5.0,
            14.0,
            "start",
            &format!(
                "obstacles L,M,R = {},{},{}",
                c & 1,
                (c >> 1) & 1,
                (c >> 2) & 1
            ),
        );
    }
    let ly = top1 + 36.0 + drawn.len() as f64 * 23.0 + 6.0;
    svg.line((LEG, ly), (LEG + 30.0, ly), feature_line);
    svg.text(LEG + 38.0, ly + 5.0, 14.0, "start", "new relevant feature");

    // Event strip: one row per kind of event, labelled in the legend column.
    let rows: [(&str, &[u64], Marker, &str); 3] = [
        (
            "new relevant feature",
            &rcf_marks,
            Marker::TriangleDown,
            VERMILLION,
        ),
        ("transfer: teacher drove", &partial, Marker::Circle, GREEN),
        (
            "transfer: parameters copied",
            &copied,
            Marker::Diamond,
            PURPLE,
        ),
    ];
    for (r, (label, _, m, colour)) in rows.iter().enumerate() {
        let cy = strip_top + (r as f64 + 0.5) * row_h;
        svg.marker(*m, (LEG + 15.0, cy), 5.0, colour);
        let count = rows[r].1.len();
        svg.text(
            LEG + 38.0,
            cy + 5.0,
            14.0,
            "start",
            &format!("{label} ({count})"),
        );
    }
    svg.line(
        (LEG, top2 + 12.0),
        (LEG + 30.0, top2 + 12.0),
        Stroke {
            colour: GOAL_COLOURS[sphere],
            width: 1.5,
            dash: None,
        },
    );
    svg.text(
        LEG + 38.0,
        top2 + 17.0,
        14.0,
        "start",
        "ΔC of an attempt at the goal",
    );
    svg.group_end();

    svg.text(LEFT, strip_top - 8.0, 14.0, "start", "events at this goal");
    let _ = writeln!(
        svg.s,
        r##"<rect class="event-strip" x="{}" y="{}" width="{}" height="{}" fill="#FAFAFA" stroke="{FRAME}" stroke-width="1"/>"##,
        n(LEFT),
        n(strip_top),
        n(RIGHT - LEFT),
        n(strip_bottom - strip_top)
    );
    for r in 1..3 {
        let yy = strip_top + r as f64 * row_h;
        svg.line(
            (LEFT, yy),
            (RIGHT, yy),
            Stroke {
                colour: GRID,
                width: 1.0,
                dash: None,
            },
        );
    }
    for (r, (_, ts, m, colour)) in rows.iter().enumerate() {
        let cy = strip_top + (r as f64 + 0.5) * row_h;
        let kind = ["feature", "transfer", "copy"][r];
        let _ = writeln!(svg.s, r#"<g class="events" data-kind="{kind}">"#);
        for &t in ts.iter() {
            svg.marker(*m, (x.px(t as f64), cy), 5.0, colour);
        }
        svg.group_end();
    }

    // Intrinsic motivation.
    svg.text(
        LEFT,
        top2 - 10.0,
        14.0,
        "start",
        "intrinsic motivation ΔC (competence improvement) of each attempt at this goal",
    );
    let (lo, hi) = im
        .iter()
        .fold((0.0f64, 0.0f64), |(lo, hi), &(_, v)| (lo.min(v), hi.max(v)));
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let yim = Axis {
        lo: lo - pad,
        hi: hi + pad,
        log: false,
        p0: bottom2,
        p1: top2,
    };
    let im_ticks = linear_ticks(lo - pad, hi + pad, 4, false);
    draw_axes(&mut svg, &x, &yim, &im_ticks, Some(trial_title(&x)), "ΔC");
    svg.clip_begin(LEFT, top2, RIGHT - LEFT, bottom2 - top2);
    for &t in &rcf_marks {
        let px = x.px(t as f64);
        svg.line((px, top2), (px, bottom2), feature_line);
    }
    let pts: Vec<(f64, f64)> = im
        .iter()
        .map(|&(t, v)| (x.px(t as f64), yim.px(v)))
        .collect();
    svg.polyline(
        &pts,
        Stroke {
            colour: GOAL_COLOURS[sphere],
            width: 1.0,
            dash: None,
        },
    );
    svg.group_end();
    Ok(svg.finish())
}
