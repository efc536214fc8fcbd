//! The eval heatmap: per goal, success in every context, with a colour bar.

use std::fmt::Write as _;

use super::axis::*;
use super::figure::*;
use super::palette::*;
use super::svg::*;
use crate::metrics::LOCAL_SETTINGS;
use crate::metrics::SPHERES;
use crate::percept::N_CONTEXTS;

/// The viridis colour map at `v` in 0..1 (11 stops, linear in between).
pub(super) fn viridis(v: f64) -> String {
    const STOPS: [(u8, u8, u8); 11] = [
        (0x44, 0x01, 0x54),
        (0x48, 0x24, 0x75),
        (0x41, 0x44, 0x87),
        (0x35, 0x5f, 0x8d),
        (0x2a, 0x78, 0x8e),
        (0x21, 0x91, 0x8c),
        (0x22, 0xa8, 0x84),
        (0x44, 0xbf, 0x70),
        (0x7a, 0xd1, 0x51),
        (0xbd, 0xdf, 0x26),
        (0xfd, 0xe7, 0x25),
    ];
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let f = v * 10.0;
    let i = (f as usize).min(9);
    let t = f - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    format!(
        "#{:02X}{:02X}{:02X}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// Settings of the six obstacles that are not the goal's own: the columns.
const OTHER_SETTINGS: usize = N_CONTEXTS / LOCAL_SETTINGS;
/// A cell's width and height.
const CW: f64 = 11.0;
const CH: f64 = 17.0;
/// Left of the grids: the rows' labels.
const LEFT: f64 = 112.0;
const GRID_W: f64 = OTHER_SETTINGS as f64 * CW;
const GRID_H: f64 = LOCAL_SETTINGS as f64 * CH;
/// A goal's panel: its title, grid and column labels.
const PANEL_H: f64 = 40.0 + GRID_H + 30.0;
/// The title and caption above the panels.
const HEADER: f64 = 70.0;
/// The colour bar's left edge.
const BAR_X: f64 = LEFT + GRID_W + 40.0;

/// The eval heatmap of `eval` (one state of `report`): per goal, in the
/// order left, centre, right, its success in each of the 8 settings of
/// its target's own three obstacles (rows, bit k = obstacle k present) by
/// each of the 64 settings of the other six (columns, in index order of
/// the remaining bits), in the viridis colour map (dark = fails, light =
/// succeeds), with a colour bar.
pub fn eval_heatmap_svg(
    report: &crate::eval::EvalReport,
    eval: &crate::eval::Evaluation,
) -> crate::Result<String> {
    let mut goals: Vec<&crate::eval::GoalEval> = eval.goals.iter().collect();
    goals.sort_by_key(|g| (g.sphere.unwrap_or(u8::MAX), g.goal));
    let panels = goals.len().max(1);
    let w = BAR_X + 110.0;
    let h = HEADER + panels as f64 * PANEL_H + 30.0;
    let mut svg = Svg::new(w, h);
    draw_header(&mut svg, w, report, eval);
    if goals.is_empty() {
        svg.text(
            w / 2.0,
            HEADER + 40.0,
            14.0,
            "middle",
            "no goal discovered yet",
        );
    }
    for (k, g) in goals.iter().enumerate() {
        let top = HEADER + k as f64 * PANEL_H + 34.0;
        draw_goal(&mut svg, g, top, k + 1 == goals.len());
    }
    let bar_h = (panels as f64 * PANEL_H - 70.0).clamp(GRID_H, 300.0);
    draw_colour_bar(&mut svg, HEADER + 34.0, bar_h);
    Ok(svg.finish())
}

/// The title (trials, system, seed) and the caption (episodes, noise).
fn draw_header(
    svg: &mut Svg,
    w: f64,
    report: &crate::eval::EvalReport,
    eval: &crate::eval::Evaluation,
) {
    let noise = match report.options.noise {
        crate::eval::EvalNoise::Agent => "the experts' own noise",
        crate::eval::EvalNoise::None => "no noise",
    };
    svg.title(
        w / 2.0,
        26.0,
        18.0,
        "middle",
        &format!(
            "Eval success per context after {} trials · {}, seed {}",
            thousands(eval.trials),
            report.system,
            report.seed
        ),
    );
    svg.text(
        w / 2.0,
        48.0,
        13.0,
        "middle",
        &format!(
            "success over {} episodes per goal and context, {noise}, no learning; \
             rows: the goal's own obstacles, columns: the other six",
            report.options.episodes
        ),
    );
}

/// The cell of context `x` in sphere `s`'s grid: (row, column), the
/// setting of its own three obstacles and that of the other six (the
/// remaining bits in index order).
fn cell(x: u16, s: usize) -> (f64, f64) {
    let own = crate::probe::local_setting(x, s) as f64;
    let rest = (x & 0x1ff) & !(0b111 << (3 * s));
    let other = ((rest & ((1 << (3 * s)) - 1)) | (rest >> (3 * s + 3) << (3 * s))) as f64;
    (own, other)
}

/// One goal's panel, its grid's top at `top`: its title, the cells, the
/// rows' and columns' labels (the columns' title under the `last` panel).
fn draw_goal(svg: &mut Svg, g: &crate::eval::GoalEval, top: f64, last: bool) {
    let known = g.sphere.map(|s| s as usize).filter(|&s| s < SPHERES);
    let s = known.unwrap_or(0);
    let name = match known {
        Some(s) => GOAL_NAMES[s].to_string(),
        None => format!("{} (sphere unknown; rows as for the left sphere)", g.name),
    };
    if let Some(s) = known {
        svg.marker(
            GOAL_MARKERS[s],
            (LEFT + 6.0, top - 14.0),
            5.5,
            GOAL_COLOURS[s],
        );
    }
    svg.title(
        LEFT + 18.0,
        top - 9.0,
        15.0,
        "start",
        &format!("{name}: success {:.2} over all 512 contexts", g.success_all),
    );
    let _ = writeln!(
        svg.s,
        r#"<g class="heatmap" data-goal="{}">"#,
        known.map_or(String::from("unknown"), |s| s.to_string())
    );
    for (x, &v) in g.by_context.iter().enumerate().take(N_CONTEXTS) {
        let (own, other) = cell(x as u16, s);
        svg.rect(LEFT + other * CW, top + own * CH, CW, CH, &viridis(v), "");
    }
    svg.group_end();
    let _ = writeln!(
        svg.s,
        r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
        n(LEFT),
        n(top),
        n(GRID_W),
        n(GRID_H)
    );
    draw_grid_labels(svg, top);
    if last {
        svg.text(
            LEFT + GRID_W / 2.0,
            top + GRID_H + 36.0,
            14.0,
            "middle",
            "setting of the other six obstacles (their presence bits as a number)",
        );
    }
}

/// The rows' labels (own obstacles L M R) and the columns' ticks of a grid.
fn draw_grid_labels(svg: &mut Svg, top: f64) {
    svg.text(LEFT - 10.0, top - 4.0, 12.0, "end", "L M R");
    for r in 0..LOCAL_SETTINGS as u32 {
        svg.text(
            LEFT - 10.0,
            top + (r as f64 + 0.5) * CH + 4.5,
            13.0,
            "end",
            &format!("{} {} {}", r & 1, (r >> 1) & 1, (r >> 2) & 1),
        );
    }
    svg.vtext(LEFT - 72.0, top + GRID_H / 2.0, 13.0, "own obstacles");
    let tick = Stroke {
        colour: FRAME,
        width: 1.0,
        dash: None,
    };
    let last = OTHER_SETTINGS as u32 - 1;
    for c in (0..=last).step_by(8).chain(std::iter::once(last)) {
        let px = LEFT + (c as f64 + 0.5) * CW;
        svg.line((px, top + GRID_H), (px, top + GRID_H + 4.0), tick);
        svg.text(px, top + GRID_H + 17.0, 13.0, "middle", &c.to_string());
    }
}

/// The colour bar, `bar_h` high from `bar_top`, with its ticks.
fn draw_colour_bar(svg: &mut Svg, bar_top: f64, bar_h: f64) {
    let steps = 50;
    let _ = writeln!(
        svg.s,
        r#"<g class="colour-bar" data-x="{}" data-y="{}" data-height="{}">"#,
        n(BAR_X),
        n(bar_top),
        n(bar_h)
    );
    for i in 0..steps {
        let v0 = i as f64 / steps as f64;
        let y0 = bar_top + bar_h * (1.0 - (i + 1) as f64 / steps as f64);
        svg.rect(
            BAR_X,
            y0,
            18.0,
            bar_h / steps as f64 + 0.2,
            &viridis(v0 + 0.5 / steps as f64),
            "",
        );
    }
    let _ = writeln!(
        svg.s,
        r#"<rect x="{}" y="{}" width="18" height="{}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
        n(BAR_X),
        n(bar_top),
        n(bar_h)
    );
    let tick = Stroke {
        colour: FRAME,
        width: 1.0,
        dash: None,
    };
    for (v, label) in linear_ticks(0.0, 1.0, 5, false) {
        let py = bar_top + bar_h * (1.0 - v);
        svg.line((BAR_X + 18.0, py), (BAR_X + 23.0, py), tick);
        svg.text(BAR_X + 27.0, py + 4.5, 13.0, "start", &label);
    }
    svg.vtext(BAR_X + 70.0, bar_top + bar_h / 2.0, 14.0, "success");
    svg.group_end();
}
