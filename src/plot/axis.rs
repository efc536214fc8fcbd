//! Axes of the plots: linear axes with ticks at 1, 2 or 5 x 10^k, log10
//! trial axes with ticks at the powers of ten, the grid and frame of a plot
//! area, and the seed lists of titles.

use std::fmt::Write as _;

use super::palette::{FRAME, GRID, MINOR_GRID};
use super::svg::{Stroke, Svg, n, text_width, thousands};

/// One axis: data `lo..hi` onto pixels `p0..p1` (linear or log10).
#[derive(Clone, Copy, Debug)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
    pub(super) p0: f64,
    pub(super) p1: f64,
}

impl Axis {
    pub(super) fn px(&self, v: f64) -> f64 {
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
    pub(super) fn ticks(&self, max: usize, integer: bool) -> (Vec<(f64, String)>, Vec<f64>) {
        if self.log {
            log_ticks(self.lo, self.hi)
        } else {
            (linear_ticks(self.lo, self.hi, max, integer), Vec::new())
        }
    }
}

/// Ticks at 1, 2 or 5 x 10^k inside `lo..=hi`, at most `max` steps apart.
pub(super) fn linear_ticks(lo: f64, hi: f64, max: usize, integer: bool) -> Vec<(f64, String)> {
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
pub(super) fn tick_label(v: f64, step: f64) -> String {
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
pub(super) fn log_ticks(lo: f64, hi: f64) -> (Vec<(f64, String)>, Vec<f64>) {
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
pub(super) fn trial_axis(first: u64, last: u64, log: bool, p0: f64, p1: f64) -> Axis {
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
pub(super) fn unit_axis(bottom: f64, top: f64) -> Axis {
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
pub(super) fn draw_axes(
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
pub(super) fn markers_along(pts: &[(f64, f64)], start: f64, dx: f64) -> Vec<(f64, f64)> {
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
pub(super) fn seed_list(seeds: &[u64]) -> String {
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

pub(super) fn seeds_phrase(seeds: &[u64]) -> String {
    match seeds.len() {
        1 => format!("seed {}", seeds[0]),
        _ => format!("seeds {}", seed_list(seeds)),
    }
}

/// A horizontal legend that wraps at `width`: one entry is a symbol drawn
/// by `draw` in a 30 px box, then its text.
/// The title of trial axis `x`.
pub(super) fn trial_title(x: &Axis) -> &'static str {
    if x.log { "trial (log scale)" } else { "trial" }
}
