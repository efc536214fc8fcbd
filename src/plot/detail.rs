//! Fig. 5/7/9: one goal of one run in detail (performance per local
//! context, the events at the goal, ΔC).

use std::fmt::Write as _;

use super::axis::*;
use super::figure::*;
use super::palette::*;
use super::svg::*;
use crate::experiment::TrialRecord;
use crate::metrics::{LOCAL_SETTINGS, Performance, SPHERES, WINDOW};

/// Colours and markers of the 8 local contexts of Fig. 9, by context
/// (bit 0: the sphere's left obstacle, bit 1: middle, bit 2: right).
pub(super) const CONTEXT_STYLES: [(&str, Marker); LOCAL_SETTINGS] = [
    (BLACK, Marker::Circle),
    (ORANGE, Marker::Square),
    (SKY_BLUE, Marker::Triangle),
    (GREEN, Marker::Diamond),
    (YELLOW, Marker::TriangleDown),
    (BLUE, Marker::HollowCircle),
    (VERMILLION, Marker::HollowSquare),
    (PURPLE, Marker::HollowDiamond),
];

/// The figure's width and height.
const W: f64 = 1140.0;
const H: f64 = 800.0;
/// The charts' left and right edges.
const LEFT: f64 = 82.0;
const RIGHT: f64 = 810.0;
/// The legend column's left edge.
const LEG: f64 = 836.0;
/// The performance chart.
const TOP1: f64 = 84.0;
const BOTTOM1: f64 = 424.0;
/// The event strip: three rows.
const STRIP_TOP: f64 = 474.0;
const ROW_H: f64 = 22.0;
const STRIP_BOTTOM: f64 = STRIP_TOP + 3.0 * ROW_H;
/// The ΔC chart.
const TOP2: f64 = 578.0;
const BOTTOM2: f64 = 738.0;
/// A trial that added a relevant feature for the goal, across both charts.
const FEATURE_LINE: Stroke<'static> = Stroke {
    colour: VERMILLION,
    width: 1.2,
    dash: Some("5 3"),
};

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
    let goal = GoalTrace::of(records, sphere, every);
    let max_t = records.last().map_or(1, |r| r.trial + 1);
    let first_t = records.first().map_or(1, |r| r.trial + 1);
    let x = trial_axis(first_t, max_t, opts.log_trials, LEFT, RIGHT);
    let rows = goal.event_rows();

    let mut svg = Svg::new(W, H);
    draw_title(&mut svg, sphere, run, every);
    let drawn = draw_performance(&mut svg, &x, &goal);
    draw_legend(&mut svg, sphere, &drawn, &rows);
    draw_strip(&mut svg, &x, &rows);
    draw_delta_c(&mut svg, &x, sphere, &goal);
    Ok(svg.finish())
}

/// What the figure draws of one goal, gathered from the records.
struct GoalTrace {
    /// Performance per local context: `(trial, value)` every `every` trials.
    lines: Vec<Vec<(u64, f64)>>,
    /// ΔC of each attempt at the goal.
    im: Vec<(u64, f64)>,
    /// Trials that added a relevant feature for the goal.
    rcf_marks: Vec<u64>,
    /// Transfers where the teacher drove.
    partial: Vec<u64>,
    /// Transfers where parameters were copied.
    copied: Vec<u64>,
}

impl GoalTrace {
    fn of(records: &[TrialRecord], sphere: usize, every: u64) -> GoalTrace {
        let mut perf = Performance::new();
        let mut goal_of_sphere: Option<u8> = None;
        let mut g = GoalTrace {
            lines: vec![Vec::new(); LOCAL_SETTINGS],
            im: Vec::new(),
            rcf_marks: Vec::new(),
            partial: Vec::new(),
            copied: Vec::new(),
        };
        for (i, rec) in records.iter().enumerate() {
            perf.observe(rec);
            for &(goal, s) in &rec.discovered_goals {
                if s as usize == sphere {
                    goal_of_sphere = Some(goal);
                }
            }
            let t = rec.trial + 1;
            if let Some(goal) = goal_of_sphere {
                g.observe(rec, goal, t);
            }
            if t.is_multiple_of(every) || i + 1 == records.len() {
                for (c, v) in perf.per_context(sphere).into_iter().enumerate() {
                    if let Some(v) = v {
                        g.lines[c].push((t, v));
                    }
                }
            }
        }
        g
    }

    /// The events of trial `t` (`rec`) at `goal`.
    fn observe(&mut self, rec: &TrialRecord, goal: u8, t: u64) {
        if rec.goal == Some(goal) {
            self.im.push((t, rec.delta_c));
            if let Some(tr) = &rec.transfer {
                if tr.copied {
                    self.copied.push(t)
                } else {
                    self.partial.push(t)
                }
            }
        }
        if rec
            .rcf_added
            .iter()
            .any(|&(rg, bits)| rg == goal && bits != 0)
        {
            self.rcf_marks.push(t);
        }
    }

    /// The strip's rows, top to bottom.
    fn event_rows(&self) -> [EventRow<'_>; 3] {
        [
            EventRow {
                label: "new relevant feature",
                kind: "feature",
                trials: &self.rcf_marks,
                marker: Marker::TriangleDown,
                colour: VERMILLION,
            },
            EventRow {
                label: "transfer: teacher drove",
                kind: "transfer",
                trials: &self.partial,
                marker: Marker::Circle,
                colour: GREEN,
            },
            EventRow {
                label: "transfer: parameters copied",
                kind: "copy",
                trials: &self.copied,
                marker: Marker::Diamond,
                colour: PURPLE,
            },
        ]
    }
}

/// One kind of event: a row of the strip, labelled in the legend column.
struct EventRow<'a> {
    label: &'static str,
    /// Its `data-kind` in the SVG.
    kind: &'static str,
    trials: &'a [u64],
    marker: Marker,
    colour: &'static str,
}

/// The centre of strip row `r`.
fn row_centre(r: usize) -> f64 {
    STRIP_TOP + (r as f64 + 0.5) * ROW_H
}

/// The title (the goal and the run) and the caption.
fn draw_title(svg: &mut Svg, sphere: usize, run: &str, every: u64) {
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
}

/// The performance chart: the feature lines, then a line per local
/// context, then their markers. Returns the contexts drawn, in order.
fn draw_performance(svg: &mut Svg, x: &Axis, goal: &GoalTrace) -> Vec<usize> {
    let y = unit_axis(BOTTOM1, TOP1);
    let y_ticks = linear_ticks(0.0, 1.0, 5, false);
    draw_axes(svg, x, &y, &y_ticks, None, "performance");
    svg.clip_begin(LEFT, TOP1, RIGHT - LEFT, BOTTOM1 - TOP1);
    for &t in &goal.rcf_marks {
        let px = x.px(t as f64);
        svg.line((px, TOP1), (px, BOTTOM1), FEATURE_LINE);
    }
    let mut drawn: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    for (c, pts) in goal.lines.iter().enumerate() {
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
    drawn.into_iter().map(|(c, _)| c).collect()
}

/// The legend column: the contexts drawn, the feature line, then the
/// strip's rows beside them and the ΔC line beside its chart.
fn draw_legend(svg: &mut Svg, sphere: usize, drawn: &[usize], rows: &[EventRow]) {
    let _ = writeln!(
        svg.s,
        r#"<g class="legend" data-x="{}" data-y="{}" data-width="{}" data-height="{}">"#,
        n(LEG),
        n(TOP1),
        n(W - LEG - 8.0),
        n(BOTTOM2 - TOP1)
    );
    svg.title(LEG, TOP1 + 12.0, 14.0, "start", "own obstacles present");
    for (i, &c) in drawn.iter().enumerate() {
        let (colour, m) = CONTEXT_STYLES[c];
        let ly = TOP1 + 36.0 + i as f64 * 23.0;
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
    let ly = TOP1 + 36.0 + drawn.len() as f64 * 23.0 + 6.0;
    svg.line((LEG, ly), (LEG + 30.0, ly), FEATURE_LINE);
    svg.text(LEG + 38.0, ly + 5.0, 14.0, "start", "new relevant feature");
    for (r, row) in rows.iter().enumerate() {
        let cy = row_centre(r);
        svg.marker(row.marker, (LEG + 15.0, cy), 5.0, row.colour);
        let count = row.trials.len();
        svg.text(
            LEG + 38.0,
            cy + 5.0,
            14.0,
            "start",
            &format!("{} ({count})", row.label),
        );
    }
    svg.line(
        (LEG, TOP2 + 12.0),
        (LEG + 30.0, TOP2 + 12.0),
        Stroke {
            colour: GOAL_COLOURS[sphere],
            width: 1.5,
            dash: None,
        },
    );
    svg.text(
        LEG + 38.0,
        TOP2 + 17.0,
        14.0,
        "start",
        "ΔC of an attempt at the goal",
    );
    svg.group_end();
}

/// The event strip: a framed box of three rows, a marker per event.
fn draw_strip(svg: &mut Svg, x: &Axis, rows: &[EventRow]) {
    svg.text(LEFT, STRIP_TOP - 8.0, 14.0, "start", "events at this goal");
    let _ = writeln!(
        svg.s,
        r##"<rect class="event-strip" x="{}" y="{}" width="{}" height="{}" fill="#FAFAFA" stroke="{FRAME}" stroke-width="1"/>"##,
        n(LEFT),
        n(STRIP_TOP),
        n(RIGHT - LEFT),
        n(STRIP_BOTTOM - STRIP_TOP)
    );
    for r in 1..rows.len() {
        let yy = STRIP_TOP + r as f64 * ROW_H;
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
    for (r, row) in rows.iter().enumerate() {
        let cy = row_centre(r);
        let _ = writeln!(svg.s, r#"<g class="events" data-kind="{}">"#, row.kind);
        for &t in row.trials {
            svg.marker(row.marker, (x.px(t as f64), cy), 5.0, row.colour);
        }
        svg.group_end();
    }
}

/// The intrinsic-motivation chart: ΔC of each attempt at the goal, on an
/// axis fitted to it, with the feature lines.
fn draw_delta_c(svg: &mut Svg, x: &Axis, sphere: usize, goal: &GoalTrace) {
    svg.text(
        LEFT,
        TOP2 - 10.0,
        14.0,
        "start",
        "intrinsic motivation ΔC (competence improvement) of each attempt at this goal",
    );
    let (lo, hi) = goal
        .im
        .iter()
        .fold((0.0f64, 0.0f64), |(lo, hi), &(_, v)| (lo.min(v), hi.max(v)));
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let yim = Axis {
        lo: lo - pad,
        hi: hi + pad,
        log: false,
        p0: BOTTOM2,
        p1: TOP2,
    };
    let im_ticks = linear_ticks(lo - pad, hi + pad, 4, false);
    draw_axes(svg, x, &yim, &im_ticks, Some(trial_title(x)), "ΔC");
    svg.clip_begin(LEFT, TOP2, RIGHT - LEFT, BOTTOM2 - TOP2);
    for &t in &goal.rcf_marks {
        let px = x.px(t as f64);
        svg.line((px, TOP2), (px, BOTTOM2), FEATURE_LINE);
    }
    let pts: Vec<(f64, f64)> = goal
        .im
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
}
