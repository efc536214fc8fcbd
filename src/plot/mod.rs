//! Figures as SVG: learning curves per system (the paper's Fig. 3), one
//! goal of one run in detail (Fig. 5/7/9) and the eval heatmap.
//!
//! Pure functions from curves, trial records and evaluations to SVG text;
//! callers write the file (`cgrail summarize --plot`, `--detail-plot`,
//! `cgrail eval --plot`). Convert to PNG with any SVG renderer, e.g.
//! `rsvg-convert -o fig.png fig.svg`.
//!
//! The figures are in `curves` (Fig. 3), `detail` (Fig. 5/7/9) and
//! `heatmap` (the eval heatmap); `axis` and `svg` are what they share.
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

use crate::metrics::{CurvePoint, SPHERES, WINDOW};

mod axis;
mod curves;
mod detail;
mod heatmap;
mod svg;
#[cfg(test)]
mod tests;

pub use curves::learning_curves_svg;
pub use detail::goal_detail_svg;
pub use heatmap::eval_heatmap_svg;
use svg::Marker;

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
