//! SVG primitives of the plots: a document written element by element,
//! markers, strokes, and the text helpers (escaping, thousands
//! separators, a font-size that fits).

use std::fmt::Write as _;

use super::palette::TEXT;

/// A number as SVG coordinates are written: one decimal.
pub(super) fn n(v: f64) -> String {
    let v = if v.abs() < 0.05 { 0.0 } else { v };
    format!("{v:.1}")
}

/// `s` escaped for SVG text and attributes.
pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An integer with thousands separators: 50,000.
pub(super) fn thousands(v: u64) -> String {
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
pub(super) fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.55
}

/// The font size, at most `size`, at which bold `s` fits in `width` px.
pub(super) fn fit(size: f64, s: &str, width: f64) -> f64 {
    let w = text_width(s, size) * 1.1;
    if w <= width {
        size
    } else {
        (size * width / w).floor().max(12.0)
    }
}

/// A point marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Marker {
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
pub(super) struct Stroke<'a> {
    pub(super) colour: &'a str,
    pub(super) width: f64,
    pub(super) dash: Option<&'a str>,
}

impl Stroke<'_> {
    pub(super) fn attrs(&self) -> String {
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
pub(super) struct Svg {
    pub(super) s: String,
    pub(super) clips: usize,
}

impl Svg {
    pub(super) fn new(w: f64, h: f64) -> Svg {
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

    pub(super) fn raw(&mut self, text: &str) {
        self.s.push_str(text);
        self.s.push('\n');
    }

    /// Text at (x, y) (the baseline), anchored `start`, `middle` or `end`.
    pub(super) fn text(&mut self, x: f64, y: f64, size: f64, anchor: &str, txt: &str) {
        let _ = writeln!(
            self.s,
            r#"<text x="{}" y="{}" font-size="{size}" text-anchor="{anchor}">{}</text>"#,
            n(x),
            n(y),
            esc(txt)
        );
    }

    /// Bold text, for titles.
    pub(super) fn title(&mut self, x: f64, y: f64, size: f64, anchor: &str, txt: &str) {
        let _ = writeln!(
            self.s,
            r#"<text x="{}" y="{}" font-size="{size}" font-weight="bold" text-anchor="{anchor}">{}</text>"#,
            n(x),
            n(y),
            esc(txt)
        );
    }

    /// Text turned 90 degrees anticlockwise, centred on (x, y).
    pub(super) fn vtext(&mut self, x: f64, y: f64, size: f64, txt: &str) {
        let _ = writeln!(
            self.s,
            r#"<text x="{x}" y="{y}" font-size="{size}" text-anchor="middle" transform="rotate(-90 {x} {y})">{}</text>"#,
            esc(txt),
            x = n(x),
            y = n(y)
        );
    }

    pub(super) fn line(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), st: Stroke) {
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

    pub(super) fn polyline(&mut self, pts: &[(f64, f64)], st: Stroke) {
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

    pub(super) fn polygon(&mut self, pts: &[(f64, f64)], fill: &str, opacity: f64) {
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

    pub(super) fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: &str, extra: &str) {
        let _ = writeln!(
            self.s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{fill}"{extra}/>"#,
            n(x),
            n(y),
            n(w),
            n(h)
        );
    }

    pub(super) fn marker(&mut self, m: Marker, (x, y): (f64, f64), r: f64, colour: &str) {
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
    pub(super) fn clip_begin(&mut self, x: f64, y: f64, w: f64, h: f64) {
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

    pub(super) fn group_end(&mut self) {
        self.raw("</g>");
    }

    pub(super) fn finish(mut self) -> String {
        self.s.push_str("</svg>\n");
        self.s
    }
}
