//! Fig. 3: the learning curves of groups of runs, one panel per group,
//! one legend above the panels.

use std::fmt::Write as _;

use super::axis::*;
use super::figure::*;
use super::palette::*;
use super::svg::*;
use crate::metrics::SPHERES;

pub(super) struct LegendRow {
    entries: Vec<(LegendSymbol, String)>,
}

#[derive(Clone, Copy)]
pub(super) enum LegendSymbol {
    /// A goal's mean line with its marker.
    Goal(usize),
    /// The mean line.
    Mean,
    /// The min..max band.
    Band,
    /// A dashed eval line.
    Dashed,
}

impl LegendRow {
    const SIZE: f64 = 14.0;
    const ROW: f64 = 22.0;

    pub(super) fn entry_width(text: &str) -> f64 {
        36.0 + text_width(text, Self::SIZE) + 26.0
    }

    /// Rows the entries take in `width` pixels.
    pub(super) fn rows(&self, width: f64) -> Vec<Vec<usize>> {
        let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
        let mut used = 0.0;
        for (i, (_, text)) in self.entries.iter().enumerate() {
            let w = Self::entry_width(text);
            if used + w > width && !rows.last().is_some_and(|r| r.is_empty()) {
                rows.push(Vec::new());
                used = 0.0;
            }
            used += w;
            if let Some(r) = rows.last_mut() {
                r.push(i);
            }
        }
        rows
    }

    pub(super) fn height(&self, width: f64) -> f64 {
        self.rows(width).len() as f64 * Self::ROW + 8.0
    }

    /// Draw it centred in `x..x + width`, its top at `y`.
    pub(super) fn draw(&self, svg: &mut Svg, x: f64, y: f64, width: f64) {
        let rows = self.rows(width);
        let h = self.height(width);
        let _ = writeln!(
            svg.s,
            r#"<g class="legend" data-x="{}" data-y="{}" data-width="{}" data-height="{}">"#,
            n(x),
            n(y),
            n(width),
            n(h)
        );
        for (r, row) in rows.iter().enumerate() {
            let total: f64 = row
                .iter()
                .map(|&i| Self::entry_width(&self.entries[i].1))
                .sum();
            let mut cx = x + (width - total).max(0.0) / 2.0;
            let cy = y + 4.0 + r as f64 * Self::ROW + Self::ROW / 2.0;
            for &i in row {
                let (sym, text) = &self.entries[i];
                draw_symbol(svg, *sym, cx, cy);
                svg.text(cx + 36.0, cy + 5.0, Self::SIZE, "start", text);
                cx += Self::entry_width(text);
            }
        }
        svg.group_end();
    }
}

pub(super) fn draw_symbol(svg: &mut Svg, sym: LegendSymbol, x: f64, y: f64) {
    match sym {
        LegendSymbol::Goal(s) => {
            let st = Stroke {
                colour: GOAL_COLOURS[s],
                width: 2.5,
                dash: None,
            };
            svg.line((x, y), (x + 30.0, y), st);
            svg.marker(GOAL_MARKERS[s], (x + 15.0, y), 5.0, GOAL_COLOURS[s]);
        }
        LegendSymbol::Mean => {
            let st = Stroke {
                colour: "#555555",
                width: 2.2,
                dash: None,
            };
            svg.line((x, y), (x + 30.0, y), st);
        }
        LegendSymbol::Band => {
            svg.rect(x, y - 7.0, 30.0, 14.0, "#7F7F7F", r#" fill-opacity="0.25""#);
        }
        LegendSymbol::Dashed => {
            let st = Stroke {
                colour: "#555555",
                width: 2.0,
                dash: Some("6 4"),
            };
            svg.line((x, y), (x + 30.0, y), st);
        }
    }
}

// Fig. 3

/// Plot area of a panel.
const PW: f64 = 400.0;
const PH: f64 = 250.0;
/// Margins of a panel: y ticks and title, right, panel title, x ticks and title.
const ML: f64 = 78.0;
const MR: f64 = 26.0;
const MT: f64 = 34.0;
const MB: f64 = 56.0;
/// A panel's cell: its plot area and margins.
const CELL_W: f64 = ML + PW + MR;
const CELL_H: f64 = MT + PH + MB;
/// The title and caption above the legend.
const HEADER: f64 = 62.0;

/// Fig. 3: one panel per group of runs (system and settings), each goal's
/// performance over trials: the mean over the group's seeds as a line with
/// the goal's marker, the min..max over them shaded, and the mean eval
/// curve dashed where the panel has eval curves. One legend above the
/// panels names the goals and the band ("min..max over N seeds").
pub fn learning_curves_svg(panels: &[Panel], opts: &PlotOptions) -> crate::Result<String> {
    let cols = if panels.len() > 1 { 2 } else { 1 };
    let rows = panels.len().div_ceil(cols).max(1);
    let width = cols as f64 * CELL_W + 20.0;
    let seeds = SeedsOf::panels(panels);
    let legend = legend(panels, &seeds);
    let (first_t, max_t) = trial_range(panels);
    let title = figure_title(panels, &seeds, max_t, width);

    let legend_h = legend.height(width - 40.0);
    let top0 = HEADER + legend_h + 6.0;
    let height = top0 + rows as f64 * CELL_H + 6.0;
    let mut svg = Svg::new(width, height);
    svg.title(
        width / 2.0,
        26.0,
        fit(18.0, &title, width - 20.0),
        "middle",
        &title,
    );
    svg.text(width / 2.0, 48.0, 13.0, "middle", &performance_caption());
    legend.draw(&mut svg, 20.0, HEADER, width - 40.0);
    if panels.is_empty() {
        svg.text(width / 2.0, top0 + 40.0, 14.0, "middle", "no runs to draw");
    }
    for (k, panel) in panels.iter().enumerate() {
        let cx = 10.0 + (k % cols) as f64 * CELL_W;
        let cy = top0 + (k / cols) as f64 * CELL_H;
        let x = trial_axis(first_t, max_t, opts.log_trials, cx + ML, cx + ML + PW);
        draw_panel(&mut svg, panel, (cx, cy), &x, seeds.same_seeds);
    }
    Ok(svg.finish())
}

/// The panels' seeds: one phrase for the whole figure when every panel has the same.
struct SeedsOf {
    /// Runs per panel.
    counts: Vec<usize>,
    /// Every panel has as many runs.
    same_count: bool,
    /// Every panel has the same seeds (`sets`, each sorted).
    same_seeds: bool,
    sets: Vec<Vec<u64>>,
}

impl SeedsOf {
    fn panels(panels: &[Panel]) -> SeedsOf {
        let counts: Vec<usize> = panels.iter().map(|p| p.curves.len()).collect();
        let same_count = counts.windows(2).all(|w| w[0] == w[1]);
        let sets: Vec<Vec<u64>> = panels
            .iter()
            .map(|p| {
                let mut s = p.seeds.clone();
                s.sort_unstable();
                s
            })
            .collect();
        let same_seeds = sets.windows(2).all(|w| w[0] == w[1]) && !sets.is_empty();
        SeedsOf {
            counts,
            same_count,
            same_seeds,
            sets,
        }
    }
}

/// The legend above the panels: the goals, then the mean line and the
/// band when a panel has several runs, and the eval line when one has evals.
fn legend(panels: &[Panel], seeds: &SeedsOf) -> LegendRow {
    let mut legend = LegendRow {
        entries: Vec::new(),
    };
    for (s, name) in GOAL_NAMES.iter().enumerate() {
        legend
            .entries
            .push((LegendSymbol::Goal(s), name.to_string()));
    }
    let n_seeds = seeds.counts.first().copied().unwrap_or(0);
    let max_count = seeds.counts.iter().copied().max().unwrap_or(0);
    if max_count > 1 {
        let (mean, band) = if seeds.same_count {
            (
                format!("line: mean over {n_seeds} seeds"),
                format!("band: min..max over {n_seeds} seeds"),
            )
        } else {
            (
                "line: mean over the panel's seeds".to_string(),
                "band: min..max over the panel's seeds (N in its title)".to_string(),
            )
        };
        legend.entries.push((LegendSymbol::Mean, mean));
        legend.entries.push((LegendSymbol::Band, band));
    }
    if panels.iter().any(|p| !p.evals.is_empty()) {
        legend.entries.push((
            LegendSymbol::Dashed,
            "dashed: eval, all 512 contexts (mean over seeds)".to_string(),
        ));
    }
    legend
}

/// The first trial after 0 and the last trial of any curve (1 when none).
fn trial_range(panels: &[Panel]) -> (u64, u64) {
    let max_t = panels
        .iter()
        .flat_map(|p| p.curves.iter().chain(&p.evals))
        .filter_map(|c| c.last())
        .map(|p| p.trials)
        .max()
        .unwrap_or(1)
        .max(1);
    let first_t = panels
        .iter()
        .flat_map(|p| p.curves.iter().chain(&p.evals))
        .filter_map(|c| c.iter().map(|p| p.trials).find(|&t| t > 0))
        .min()
        .unwrap_or(1);
    (first_t, max_t)
}

/// "Performance per goal", the panels' labels when they fit, the seeds
/// when every panel has the same, and the trials.
fn figure_title(panels: &[Panel], seeds: &SeedsOf, max_t: u64, width: f64) -> String {
    let mut title = String::from("Performance per goal");
    let labels: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let joined = labels.join(", ");
    if !joined.is_empty() && text_width(&joined, 18.0) < width * 0.55 {
        title.push_str(&format!(": {joined}"));
    }
    if seeds.same_seeds
        && let Some(s) = seeds.sets.first()
    {
        title.push_str(&format!(" · {}", seeds_phrase(s)));
    }
    title.push_str(&format!(" · {} trials", thousands(max_t)));
    title
}

/// One panel in the cell at `(cx, cy)`: its title, axes, then bands first
/// (so that no band hides a line), the mean and eval lines, the markers.
fn draw_panel(svg: &mut Svg, panel: &Panel, (cx, cy): (f64, f64), x: &Axis, same_seeds: bool) {
    let (left, top) = (cx + ML, cy + MT);
    let y = unit_axis(top + PH, top);
    let seeds = panel.curves.len();
    let mut ptitle = match seeds {
        1 => format!("{} (1 seed)", panel.label),
        n => format!("{} ({n} seeds)", panel.label),
    };
    if !same_seeds && !panel.seeds.is_empty() {
        ptitle.push_str(&format!(" · {}", seeds_phrase(&panel.seeds)));
    }
    let size = fit(15.0, &ptitle, PW + 40.0);
    svg.title(left + PW / 2.0, cy + 22.0, size, "middle", &ptitle);
    let y_ticks = linear_ticks(0.0, 1.0, 5, false);
    draw_axes(svg, x, &y, &y_ticks, Some(trial_title(x)), "performance");
    svg.clip_begin(left, top, PW, PH);
    let bands: Vec<Vec<(u64, f64, f64, f64)>> =
        (0..SPHERES).map(|s| spread(&panel.curves, s)).collect();
    if seeds > 1 {
        draw_bands(svg, &bands, x, &y);
    }
    draw_lines(svg, panel, &bands, x, &y);
    for (s, band) in bands.iter().enumerate() {
        for p in markers_along(&means(band, x, &y), 12.0 + 16.0 * s as f64, 48.0) {
            svg.marker(GOAL_MARKERS[s], p, 4.5, GOAL_COLOURS[s]);
        }
    }
    svg.group_end();
}

/// A spread's means as points.
fn means(band: &[(u64, f64, f64, f64)], x: &Axis, y: &Axis) -> Vec<(f64, f64)> {
    band.iter()
        .map(|&(t, m, _, _)| (x.px(t as f64), y.px(m)))
        .collect()
}

/// Each goal's min..max band, shaded.
fn draw_bands(svg: &mut Svg, bands: &[Vec<(u64, f64, f64, f64)>], x: &Axis, y: &Axis) {
    for (s, band) in bands.iter().enumerate() {
        if band.is_empty() {
            continue;
        }
        let mut poly: Vec<(f64, f64)> = band
            .iter()
            .map(|&(t, _, _, hi)| (x.px(t as f64), y.px(hi)))
            .collect();
        poly.extend(
            band.iter()
                .rev()
                .map(|&(t, _, lo, _)| (x.px(t as f64), y.px(lo))),
        );
        svg.polygon(&poly, GOAL_COLOURS[s], 0.16);
    }
}

/// Each goal's mean line, and its mean eval line dashed when the panel has evals.
fn draw_lines(
    svg: &mut Svg,
    panel: &Panel,
    bands: &[Vec<(u64, f64, f64, f64)>],
    x: &Axis,
    y: &Axis,
) {
    for (s, band) in bands.iter().enumerate() {
        svg.polyline(
            &means(band, x, y),
            Stroke {
                colour: GOAL_COLOURS[s],
                width: 2.2,
                dash: None,
            },
        );
        if !panel.evals.is_empty() {
            svg.polyline(
                &means(&spread(&panel.evals, s), x, y),
                Stroke {
                    colour: GOAL_COLOURS[s],
                    width: 1.8,
                    dash: Some("6 4"),
                },
            );
        }
    }
}
