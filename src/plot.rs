//! Figures as SVG: learning curves per system (the paper's Fig. 3), one
//! goal of one run in detail (Fig. 5/7/9) and the eval heatmap.
//!
//! Pure functions from curves, trial records and evaluations to SVG text;
//! callers write the file (`cgrail summarize --plot`, `--detail-plot`,
//! `cgrail eval --plot`). Convert to PNG with any SVG renderer, e.g.
//! `rsvg-convert -o fig.png fig.svg`.
//!
//! # Design
//!
//! - **Hand-written SVG**, as the scene drawing in [`crate::sim::svg`]:
//!   every element is placed here, so legends sit outside the plot areas,
//!   the heatmap has a colour bar and tests can check the layout in the
//!   text. Text is SVG `<text>` in the viewer's sans-serif font, at 13 px or
//!   more so that a figure reads at its natural size.
//! - **Colour-blind-safe colours** (Okabe and Ito's palette, [`OKABE_ITO`]).
//!   A goal has the same colour *and marker* in every figure: left sphere
//!   blue circle, centre orange square, right bluish green triangle
//!   ([`GOAL_COLOURS`]), so curves stay apart in grey-scale too. The eight
//!   local contexts of Fig. 9 differ by colour and marker; the heatmap uses
//!   the viridis colour map (dark = fails, light = succeeds).
//! - **Axes at round numbers**: ticks at 1, 2 or 5 x 10^k. The trial axis
//!   ("trial") starts at 0, or, with [`PlotOptions::log_trials`], is
//!   logarithmic from the power of ten at or below the first drawn trial,
//!   with ticks at the powers of ten.
//! - **Deterministic bytes**: the same input gives the same SVG (numbers
//!   printed with fixed decimals, logarithms through `libm`, no clock, no
//!   map iteration).

use std::fmt::Write as _;

use crate::experiment::TrialRecord;
use crate::metrics::{CurvePoint, Performance, SPHERES, WINDOW};

/// Okabe and Ito's colour-blind-safe palette: orange, sky blue, bluish
/// green, yellow, blue, vermillion, reddish purple, black.
pub const OKABE_ITO: [&str; 8] = [
    "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
];
const ORANGE: &str = OKABE_ITO[0];
const SKY_BLUE: &str = OKABE_ITO[1];
const GREEN: &str = OKABE_ITO[2];
const YELLOW: &str = OKABE_ITO[3];
const BLUE: &str = OKABE_ITO[4];
const VERMILLION: &str = OKABE_ITO[5];
const PURPLE: &str = OKABE_ITO[6];
const BLACK: &str = OKABE_ITO[7];
const GRID: &str = "#E3E3E3";
const MINOR_GRID: &str = "#F1F1F1";
const FRAME: &str = "#555555";
const TEXT: &str = "#222222";

/// Colours of the three goals (left, centre, right sphere) in every figure.
pub const GOAL_COLOURS: [&str; SPHERES] = [BLUE, ORANGE, GREEN];
/// Markers of the three goals (left, centre, right sphere) in every figure.
const GOAL_MARKERS: [Marker; SPHERES] = [Marker::Circle, Marker::Square, Marker::Triangle];

/// Names of the three goals by target sphere.
pub const GOAL_NAMES: [&str; SPHERES] = [
    "goal 1 (left sphere)",
    "goal 2 (centre sphere)",
    "goal 3 (right sphere)",
];

/// What the performance axis means (Section IV-B; [`crate::metrics`]).
fn performance_caption() -> String {
    format!(
        "performance: success over the last {WINDOW} attempts per context, mean over contexts \
         (a context: one of the 8 settings of the goal's own three obstacles)"
    )
}

/// Options shared by the learning-curve figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PlotOptions {
    /// Draw the trial axis on a log scale (ticks at powers of ten), which
    /// spreads out the early trials where the curves rise (default: `false`).
    pub log_trials: bool,
}

/// One panel of [`learning_curves_svg`]: a group of runs with the same
/// system and settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// What the group is (its system and the settings that differ).
    pub label: String,
    /// The seeds of its runs, in the order of `curves`.
    pub seeds: Vec<u64>,
    /// The learning curve of each run.
    pub curves: Vec<Vec<CurvePoint>>,
    /// The eval curve of each run (`cgrail summarize --eval`), or empty.
    pub evals: Vec<Vec<CurvePoint>>,
}

/// Mean, min and max over seeds of one goal's curve, point by point, at
/// the trial counts every curve has (a cut or damaged run has fewer).
pub fn spread(seeds: &[Vec<CurvePoint>], sphere: usize) -> Vec<(u64, f64, f64, f64)> {
    let Some(first) = seeds.first() else {
        return vec![];
    };
    first
        .iter()
        .filter_map(|p| {
            let vals: Vec<f64> = seeds
                .iter()
                .map(|c| {
                    c.binary_search_by_key(&p.trials, |q| q.trials)
                        .ok()
                        .map(|i| c[i].perf[sphere])
                })
                .collect::<Option<Vec<f64>>>()?;
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Some((p.trials, mean, lo, hi))
        })
        .collect()
}

// ---------------------------------------------------------------------------
// SVG primitives

/// A number as SVG coordinates are written: one decimal.
fn n(v: f64) -> String {
    let v = if v.abs() < 0.05 { 0.0 } else { v };
    format!("{v:.1}")
}

/// `s` escaped for SVG text and attributes.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An integer with thousands separators: 50,000.
fn thousands(v: u64) -> String {
    let digits = v.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Rough width of `s` in the viewer's sans-serif font at `size` px.
fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.55
}

/// The font size, at most `size`, at which bold `s` fits in `width` px.
fn fit(size: f64, s: &str, width: f64) -> f64 {
    let w = text_width(s, size) * 1.1;
    if w <= width {
        size
    } else {
        (size * width / w).floor().max(12.0)
    }
}

/// The title of trial axis `x`.
fn trial_title(x: &Axis) -> &'static str {
    if x.log { "trial (log scale)" } else { "trial" }
}

/// A point marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
    TriangleDown,
    HollowCircle,
    HollowSquare,
    HollowDiamond,
}

/// A line style: colour, width, dash pattern.
#[derive(Clone, Copy)]
struct Stroke<'a> {
    colour: &'a str,
    width: f64,
    dash: Option<&'a str>,
}

impl Stroke<'_> {
    fn attrs(&self) -> String {
        let mut a = format!(
            r#"fill="none" stroke="{}" stroke-width="{}" stroke-linejoin="round""#,
            self.colour, self.width
        );
        if let Some(d) = self.dash {
            let _ = write!(a, r#" stroke-dasharray="{d}""#);
        }
        a
    }
}

/// An SVG document being written.
struct Svg {
    s: String,
    clips: usize,
}

impl Svg {
    fn new(w: f64, h: f64) -> Svg {
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif" fill="{TEXT}">"#,
            w = n(w),
            h = n(h)
        );
        let _ = writeln!(
            s,
            r##"<rect x="0" y="0" width="{}" height="{}" fill="#FFFFFF"/>"##,
            n(w),
            n(h)
        );
        Svg { s, clips: 0 }
    }

    fn raw(&mut self, text: &str) {
        self.s.push_str(text);
        self.s.push('\n');
    }

    /// Text at (x, y) (the baseline), anchored `start`, `middle` or `end`.
    fn text(&mut self, x: f64, y: f64, size: f64, anchor: &str, txt: &str) {
        let _ = writeln!(
            self.s,
            r#"<text x="{}" y="{}" font-size="{size}" text-anchor="{anchor}">{}</text>"#,
            n(x),
            n(y),
            esc(txt)
        );
    }

    /// Bold text, for titles.
    fn title(&mut self, x: f64, y: f64, size: f64, anchor: &str, txt: &str) {
        let _ = writeln!(
            self.s,
            r#"<text x="{}" y="{}" font-size="{size}" font-weight="bold" text-anchor="{anchor}">{}</text>"#,
            n(x),
            n(y),
            esc(txt)
        );
    }

    /// Text turned 90 degrees anticlockwise, centred on (x, y).
    fn vtext(&mut self, x: f64, y: f64, size: f64, txt: &str) {
        let _ = writeln!(
            self.s,
            r#"<text x="{x}" y="{y}" font-size="{size}" text-anchor="middle" transform="rotate(-90 {x} {y})">{}</text>"#,
            esc(txt),
            x = n(x),
            y = n(y)
        );
    }

    fn line(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), st: Stroke) {
        let _ = writeln!(
            self.s,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {}/>"#,
            n(x1),
            n(y1),
            n(x2),
            n(y2),
            st.attrs()
        );
    }

    fn polyline(&mut self, pts: &[(f64, f64)], st: Stroke) {
        if pts.is_empty() {
            return;
        }
        let mut p = String::new();
        for (i, &(x, y)) in pts.iter().enumerate() {
            if i > 0 {
                p.push(' ');
            }
            let _ = write!(p, "{},{}", n(x), n(y));
        }
        let _ = writeln!(self.s, r#"<polyline points="{p}" {}/>"#, st.attrs());
    }

    fn polygon(&mut self, pts: &[(f64, f64)], fill: &str, opacity: f64) {
        let mut p = String::new();
        for (i, &(x, y)) in pts.iter().enumerate() {
            if i > 0 {
                p.push(' ');
            }
            let _ = write!(p, "{},{}", n(x), n(y));
        }
        let _ = writeln!(
            self.s,
            r#"<polygon points="{p}" fill="{fill}" fill-opacity="{opacity}" stroke="none"/>"#
        );
    }

    fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: &str, extra: &str) {
        let _ = writeln!(
            self.s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{fill}"{extra}/>"#,
            n(x),
            n(y),
            n(w),
            n(h)
        );
    }

    fn marker(&mut self, m: Marker, (x, y): (f64, f64), r: f64, colour: &str) {
        let (fill, sw) = match m {
            Marker::HollowCircle | Marker::HollowSquare | Marker::HollowDiamond => ("#FFFFFF", 1.6),
            _ => (colour, 1.0),
        };
        let style = format!(r#"fill="{fill}" stroke="{colour}" stroke-width="{sw}""#);
        let poly = |pts: &[(f64, f64)]| {
            let p: Vec<String> = pts
                .iter()
                .map(|&(dx, dy)| format!("{},{}", n(x + dx * r), n(y + dy * r)))
                .collect();
            format!(r#"<polygon points="{}" {style}/>"#, p.join(" "))
        };
        let el = match m {
            Marker::Circle | Marker::HollowCircle => format!(
                r#"<circle cx="{}" cy="{}" r="{}" {style}/>"#,
                n(x),
                n(y),
                n(r * 0.9)
            ),
            Marker::Square | Marker::HollowSquare => {
                poly(&[(-0.8, -0.8), (0.8, -0.8), (0.8, 0.8), (-0.8, 0.8)])
            }
            Marker::Triangle => poly(&[(0.0, -1.1), (1.0, 0.75), (-1.0, 0.75)]),
            Marker::TriangleDown => poly(&[(0.0, 1.1), (1.0, -0.75), (-1.0, -0.75)]),
            Marker::Diamond | Marker::HollowDiamond => {
                poly(&[(0.0, -1.15), (1.0, 0.0), (0.0, 1.15), (-1.0, 0.0)])
            }
        };
        self.raw(&el);
    }

    /// Open a group clipped to a rectangle (the plot area).
    fn clip_begin(&mut self, x: f64, y: f64, w: f64, h: f64) {
        self.clips += 1;
        let id = self.clips;
        let _ = writeln!(
            self.s,
            r#"<clipPath id="clip{id}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
            n(x),
            n(y),
            n(w),
            n(h)
        );
        let _ = writeln!(self.s, r#"<g clip-path="url(#clip{id})">"#);
    }

    fn group_end(&mut self) {
        self.raw("</g>");
    }

    fn finish(mut self) -> String {
        self.s.push_str("</svg>\n");
        self.s
    }
}

// ---------------------------------------------------------------------------
// Axes

/// One axis: data `lo..hi` onto pixels `p0..p1` (linear or log10).
#[derive(Clone, Copy, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    p0: f64,
    p1: f64,
}

impl Axis {
    fn px(&self, v: f64) -> f64 {
        let f = if self.log {
            let v = v.max(self.lo);
            (libm::log10(v) - libm::log10(self.lo)) / (libm::log10(self.hi) - libm::log10(self.lo))
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        self.p0 + f * (self.p1 - self.p0)
    }

    /// Labelled ticks at round numbers (at most about `max` of them) and,
    /// on a log axis, unlabelled minor ticks at 2..9 x 10^k.
    fn ticks(&self, max: usize, integer: bool) -> (Vec<(f64, String)>, Vec<f64>) {
        if self.log {
            log_ticks(self.lo, self.hi)
        } else {
            (linear_ticks(self.lo, self.hi, max, integer), Vec::new())
        }
    }
}

/// Ticks at 1, 2 or 5 x 10^k inside `lo..=hi`, at most `max` steps apart.
fn linear_ticks(lo: f64, hi: f64, max: usize, integer: bool) -> Vec<(f64, String)> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 {
        return vec![(lo, tick_label(lo, 1.0))];
    }
    let raw = span / max.max(1) as f64;
    let mag = libm::pow(10.0, libm::floor(libm::log10(raw)));
    let mut step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|k| k * mag)
        .find(|s| span / s <= max.max(1) as f64 + 1e-9)
        .unwrap_or(10.0 * mag);
    if integer {
        step = step.max(1.0);
    }
    let first = libm::ceil(lo / step - 1e-9);
    let mut out = Vec::new();
    let mut k = first;
    loop {
        let v = k * step;
        if v > hi + step * 1e-9 {
            break;
        }
        out.push((v, tick_label(v, step)));
        k += 1.0;
    }
    out
}

/// A tick's label: integers with thousands separators, else as many
/// decimals as the step needs.
fn tick_label(v: f64, step: f64) -> String {
    if step >= 1.0 && v.fract() == 0.0 {
        let s = thousands(v.abs() as u64);
        if v < 0.0 { format!("−{s}") } else { s }
    } else {
        let decimals = (-libm::floor(libm::log10(step))).max(1.0) as usize;
        let s = format!("{:.*}", decimals, v.abs());
        let zero = s.bytes().all(|b| b == b'0' || b == b'.');
        if v < 0.0 && !zero {
            format!("−{s}")
        } else {
            s
        }
    }
}

/// Ticks of a log10 axis: labelled at the powers of ten inside `lo..=hi`
/// (and at 2 and 5 x 10^k when fewer than two powers fit), minor ticks at
/// the other multiples.
fn log_ticks(lo: f64, hi: f64) -> (Vec<(f64, String)>, Vec<f64>) {
    let mut major = Vec::new();
    let mut minor = Vec::new();
    let mut p = libm::floor(libm::log10(lo.max(1e-300)));
    while libm::pow(10.0, p) <= hi * (1.0 + 1e-9) {
        let base = libm::pow(10.0, p);
        for k in 1..10 {
            let v = base * k as f64;
            if v < lo * (1.0 - 1e-9) || v > hi * (1.0 + 1e-9) {
                continue;
            }
            if k == 1 {
                major.push((v, tick_label(v, base.min(1.0))));
            } else {
                minor.push(v);
            }
        }
        p += 1.0;
    }
    if major.len() < 2 {
        let extra: Vec<f64> = minor
            .iter()
            .copied()
            .filter(|v| {
                let k = v / libm::pow(10.0, libm::floor(libm::log10(*v)));
                (k - 2.0).abs() < 1e-6 || (k - 5.0).abs() < 1e-6
            })
            .collect();
        minor.retain(|v| !extra.contains(v));
        major.extend(extra.iter().map(|&v| (v, tick_label(v, v.min(1.0)))));
        major.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    (major, minor)
}

/// The trial axis of a figure whose data run from trial `first` (> 0) to
/// `last`.
fn trial_axis(first: u64, last: u64, log: bool, p0: f64, p1: f64) -> Axis {
    let last = last.max(1) as f64;
    if log {
        let lo = libm::pow(10.0, libm::floor(libm::log10(first.max(1) as f64)));
        let hi = if last > lo { last } else { lo * 10.0 };
        Axis {
            lo,
            hi,
            log: true,
            p0,
            p1,
        }
    } else {
        Axis {
            lo: 0.0,
            hi: last,
            log: false,
            p0,
            p1,
        }
    }
}

/// The performance axis, 0..1 with a little room at both ends.
fn unit_axis(bottom: f64, top: f64) -> Axis {
    Axis {
        lo: -0.02,
        hi: 1.03,
        log: false,
        p0: bottom,
        p1: top,
    }
}

/// Grid, frame, ticks and tick labels of a plot area; the axis titles if
/// given. `y_ticks` are the labelled ticks of the y axis.
fn draw_axes(
    svg: &mut Svg,
    x: &Axis,
    y: &Axis,
    y_ticks: &[(f64, String)],
    x_title: Option<&str>,
    y_title: &str,
) {
    let (left, right, bottom, top) = (x.p0, x.p1, y.p0, y.p1);
    let max_x_ticks = (((right - left) / 70.0) as usize).max(2);
    let (x_major, x_minor) = x.ticks(max_x_ticks, true);
    let grid = |c| Stroke {
        colour: c,
        width: 1.0,
        dash: None,
    };
    for &v in &x_minor {
        let px = x.px(v);
        svg.line((px, top), (px, bottom), grid(MINOR_GRID));
    }
    for (v, _) in &x_major {
        let px = x.px(*v);
        svg.line((px, top), (px, bottom), grid(GRID));
    }
    for (v, _) in y_ticks {
        let py = y.px(*v);
        svg.line((left, py), (right, py), grid(GRID));
    }
    let _ = writeln!(
        svg.s,
        r#"<rect class="plot-area" x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
        n(left),
        n(top),
        n(right - left),
        n(bottom - top)
    );
    let tick = Stroke {
        colour: FRAME,
        width: 1.0,
        dash: None,
    };
    for &v in &x_minor {
        let px = x.px(v);
        svg.line((px, bottom), (px, bottom + 3.0), tick);
    }
    for (v, label) in &x_major {
        let px = x.px(*v);
        svg.line((px, bottom), (px, bottom + 5.0), tick);
        svg.text(px, bottom + 19.0, 13.0, "middle", label);
    }
    for (v, label) in y_ticks {
        let py = y.px(*v);
        svg.line((left - 5.0, py), (left, py), tick);
        svg.text(left - 8.0, py + 4.5, 13.0, "end", label);
    }
    if let Some(t) = x_title {
        svg.text((left + right) / 2.0, bottom + 38.0, 14.0, "middle", t);
    }
    let widest = y_ticks
        .iter()
        .map(|(_, l)| text_width(l, 13.0))
        .fold(0.0, f64::max);
    svg.vtext(left - 16.0 - widest, (top + bottom) / 2.0, 14.0, y_title);
}

/// Markers along a drawn line, about every `dx` pixels, the first at
/// `start` pixels from the line's beginning (stagger series by `start`).
fn markers_along(pts: &[(f64, f64)], start: f64, dx: f64) -> Vec<(f64, f64)> {
    let Some(&(x0, _)) = pts.first() else {
        return vec![];
    };
    let mut next = x0 + start;
    let mut out = Vec::new();
    for &(x, y) in pts {
        if x >= next {
            out.push((x, y));
            next = x + dx;
        }
    }
    out
}

/// Seeds as a short list: "0–9", "0, 2, 5–7".
fn seed_list(seeds: &[u64]) -> String {
    let mut s: Vec<u64> = seeds.to_vec();
    s.sort_unstable();
    s.dedup();
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let mut j = i;
        while j + 1 < s.len() && s[j + 1] == s[j] + 1 {
            j += 1;
        }
        parts.push(match j - i {
            0 => s[i].to_string(),
            1 => format!("{}, {}", s[i], s[j]),
            _ => format!("{}–{}", s[i], s[j]),
        });
        i = j + 1;
    }
    parts.join(", ")
}

fn seeds_phrase(seeds: &[u64]) -> String {
    match seeds.len() {
        1 => format!("seed {}", seeds[0]),
        _ => format!("seeds {}", seed_list(seeds)),
    }
}

/// A horizontal legend that wraps at `width`: one entry is a symbol drawn
/// by `draw` in a 30 px box, then its text.
struct LegendRow {
    entries: Vec<(LegendSymbol, String)>,
}

#[derive(Clone, Copy)]
enum LegendSymbol {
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

    fn entry_width(text: &str) -> f64 {
        36.0 + text_width(text, Self::SIZE) + 26.0
    }

    /// Rows the entries take in `width` pixels.
    fn rows(&self, width: f64) -> Vec<Vec<usize>> {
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

    fn height(&self, width: f64) -> f64 {
        self.rows(width).len() as f64 * Self::ROW + 8.0
    }

    /// Draw it centred in `x..x + width`, its top at `y`.
    fn draw(&self, svg: &mut Svg, x: f64, y: f64, width: f64) {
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

fn draw_symbol(svg: &mut Svg, sym: LegendSymbol, x: f64, y: f64) {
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

// ---------------------------------------------------------------------------
// Fig. 3

/// Fig. 3: one panel per group of runs (system and settings), each goal's
/// performance over trials: the mean over the group's seeds as a line with
/// the goal's marker, the min..max over them shaded, and the mean eval
/// curve dashed where the panel has eval curves. One legend above the
/// panels names the goals and the band ("min..max over N seeds").
pub fn learning_curves_svg(panels: &[Panel], opts: &PlotOptions) -> crate::Result<String> {
    const PW: f64 = 400.0; // plot area
    const PH: f64 = 250.0;
    const ML: f64 = 78.0; // y ticks and title
    const MR: f64 = 26.0;
    const MT: f64 = 34.0; // panel title
    const MB: f64 = 56.0; // x ticks and title
    let cols = if panels.len() > 1 { 2 } else { 1 };
    let rows = panels.len().div_ceil(cols).max(1);
    let cell_w = ML + PW + MR;
    let cell_h = MT + PH + MB;
    let width = cols as f64 * cell_w + 20.0;

    // Seeds: one phrase for the whole figure when every panel has the same.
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
    let n_seeds = counts.first().copied().unwrap_or(0);

    let mut legend = LegendRow {
        entries: Vec::new(),
    };
    for (s, name) in GOAL_NAMES.iter().enumerate() {
        legend
            .entries
            .push((LegendSymbol::Goal(s), name.to_string()));
    }
    let max_count = counts.iter().copied().max().unwrap_or(0);
    if max_count > 1 {
        let (mean, band) = if same_count {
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

    let mut title = String::from("Performance per goal");
    let labels: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let joined = labels.join(", ");
    if !joined.is_empty() && text_width(&joined, 18.0) < width * 0.55 {
        title.push_str(&format!(": {joined}"));
    }
    if same_seeds && let Some(s) = sets.first() {
        title.push_str(&format!(" · {}", seeds_phrase(s)));
    }
    title.push_str(&format!(" · {} trials", thousands(max_t)));

    let header = 62.0;
    let legend_h = legend.height(width - 40.0);
    let top0 = header + legend_h + 6.0;
    let height = top0 + rows as f64 * cell_h + 6.0;
    let mut svg = Svg::new(width, height);
    svg.title(
        width / 2.0,
        26.0,
        fit(18.0, &title, width - 20.0),
        "middle",
        &title,
    );
    svg.text(width / 2.0, 48.0, 13.0, "middle", &performance_caption());
    legend.draw(&mut svg, 20.0, header, width - 40.0);
    if panels.is_empty() {
        svg.text(width / 2.0, top0 + 40.0, 14.0, "middle", "no runs to draw");
    }

    for (k, panel) in panels.iter().enumerate() {
        let cx = 10.0 + (k % cols) as f64 * cell_w;
        let cy = top0 + (k / cols) as f64 * cell_h;
        let (left, top) = (cx + ML, cy + MT);
        let x = trial_axis(first_t, max_t, opts.log_trials, left, left + PW);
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
        draw_axes(
            &mut svg,
            &x,
            &y,
            &y_ticks,
            Some(trial_title(&x)),
            "performance",
        );
        svg.clip_begin(left, top, PW, PH);
        // Bands first, so that no band hides a line.
        let bands: Vec<Vec<(u64, f64, f64, f64)>> =
            (0..SPHERES).map(|s| spread(&panel.curves, s)).collect();
        if seeds > 1 {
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
        for (s, band) in bands.iter().enumerate() {
            let pts: Vec<(f64, f64)> = band
                .iter()
                .map(|&(t, m, _, _)| (x.px(t as f64), y.px(m)))
                .collect();
            svg.polyline(
                &pts,
                Stroke {
                    colour: GOAL_COLOURS[s],
                    width: 2.2,
                    dash: None,
                },
            );
            if !panel.evals.is_empty() {
                let ev: Vec<(f64, f64)> = spread(&panel.evals, s)
                    .iter()
                    .map(|&(t, m, _, _)| (x.px(t as f64), y.px(m)))
                    .collect();
                svg.polyline(
                    &ev,
                    Stroke {
                        colour: GOAL_COLOURS[s],
                        width: 1.8,
                        dash: Some("6 4"),
                    },
                );
            }
        }
        for (s, band) in bands.iter().enumerate() {
            let pts: Vec<(f64, f64)> = band
                .iter()
                .map(|&(t, m, _, _)| (x.px(t as f64), y.px(m)))
                .collect();
            for p in markers_along(&pts, 12.0 + 16.0 * s as f64, 48.0) {
                svg.marker(GOAL_MARKERS[s], p, 4.5, GOAL_COLOURS[s]);
            }
        }
        svg.group_end();
    }
    Ok(svg.finish())
}

// ---------------------------------------------------------------------------
// Fig. 5/7/9

/// Colours and markers of the 8 local contexts of Fig. 9, by context
/// (bit 0: the sphere's left obstacle, bit 1: middle, bit 2: right).
const CONTEXT_STYLES: [(&str, Marker); 8] = [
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

// ---------------------------------------------------------------------------
// The eval heatmap

/// The viridis colour map at `v` in 0..1 (11 stops, linear in between).
fn viridis(v: f64) -> String {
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
    const CW: f64 = 11.0;
    const CH: f64 = 17.0;
    const LEFT: f64 = 112.0;
    let grid_w = 64.0 * CW;
    let grid_h = 8.0 * CH;
    let panel_h = 40.0 + grid_h + 30.0;
    let header = 70.0;
    let mut goals: Vec<&crate::eval::GoalEval> = eval.goals.iter().collect();
    goals.sort_by_key(|g| (g.sphere.unwrap_or(u8::MAX), g.goal));
    let panels = goals.len().max(1);
    let bar_x = LEFT + grid_w + 40.0;
    let w = bar_x + 110.0;
    let h = header + panels as f64 * panel_h + 30.0;
    let mut svg = Svg::new(w, h);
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
    if goals.is_empty() {
        svg.text(
            w / 2.0,
            header + 40.0,
            14.0,
            "middle",
            "no goal discovered yet",
        );
    }
    for (k, g) in goals.iter().enumerate() {
        let top = header + k as f64 * panel_h + 34.0;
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
        for (x, &v) in g.by_context.iter().enumerate().take(512) {
            let x = x as u16;
            let own = crate::probe::local_setting(x, s) as f64;
            let rest = (x & 0x1ff) & !(0b111 << (3 * s));
            let other = ((rest & ((1 << (3 * s)) - 1)) | (rest >> (3 * s + 3) << (3 * s))) as f64;
            svg.rect(LEFT + other * CW, top + own * CH, CW, CH, &viridis(v), "");
        }
        svg.group_end();
        let _ = writeln!(
            svg.s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
            n(LEFT),
            n(top),
            n(grid_w),
            n(grid_h)
        );
        svg.text(LEFT - 10.0, top - 4.0, 12.0, "end", "L M R");
        for r in 0..8u32 {
            svg.text(
                LEFT - 10.0,
                top + (r as f64 + 0.5) * CH + 4.5,
                13.0,
                "end",
                &format!("{} {} {}", r & 1, (r >> 1) & 1, (r >> 2) & 1),
            );
        }
        svg.vtext(LEFT - 72.0, top + grid_h / 2.0, 13.0, "own obstacles");
        let tick = Stroke {
            colour: FRAME,
            width: 1.0,
            dash: None,
        };
        for c in (0..64u32).step_by(8).chain(std::iter::once(63)) {
            let px = LEFT + (c as f64 + 0.5) * CW;
            svg.line((px, top + grid_h), (px, top + grid_h + 4.0), tick);
            svg.text(px, top + grid_h + 17.0, 13.0, "middle", &c.to_string());
        }
        if k + 1 == goals.len() {
            svg.text(
                LEFT + grid_w / 2.0,
                top + grid_h + 36.0,
                14.0,
                "middle",
                "setting of the other six obstacles (their presence bits as a number)",
            );
        }
    }

    // The colour bar.
    let bar_top = header + 34.0;
    let bar_h = (panels as f64 * panel_h - 70.0).clamp(grid_h, 300.0);
    let steps = 50;
    let _ = writeln!(
        svg.s,
        r#"<g class="colour-bar" data-x="{}" data-y="{}" data-height="{}">"#,
        n(bar_x),
        n(bar_top),
        n(bar_h)
    );
    for i in 0..steps {
        let v0 = i as f64 / steps as f64;
        let y0 = bar_top + bar_h * (1.0 - (i + 1) as f64 / steps as f64);
        svg.rect(
            bar_x,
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
        n(bar_x),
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
        svg.line((bar_x + 18.0, py), (bar_x + 23.0, py), tick);
        svg.text(bar_x + 27.0, py + 4.5, 13.0, "start", &label);
    }
    svg.vtext(bar_x + 70.0, bar_top + bar_h / 2.0, 14.0, "success");
    svg.group_end();
    Ok(svg.finish())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Transfer;
    use crate::metrics::curve;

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
        assert!(
            svg.contains("goal 1 (left sphere): performance per local context · c-grail, seed 1")
        );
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
}
