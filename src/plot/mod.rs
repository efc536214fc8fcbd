//! Figures as SVG: learning curves per system (the paper's Fig. 3), one
//! goal of one run in detail (Fig. 5/7/9) and the eval heatmap.
//!
//! Pure functions from curves, trial records and evaluations to SVG text;
//! callers write the file (`cgrail summarize --plot`, `--detail-plot`,
//! `cgrail eval --plot`). Convert to PNG with any SVG renderer, e.g.
//! `rsvg-convert -o fig.png fig.svg`.
//!
//! The figures are in `curves` (Fig. 3), `detail` (Fig. 5/7/9) and
//! `heatmap` (the eval heatmap); `palette`, `svg`, `axis` and `figure`
//! are what they share. The files use each other one way, in that order
//! (`tests/modules.rs` checks it): `palette.rs` (the colours) at the
//! bottom, then `svg.rs` (SVG elements), `axis.rs`, `figure.rs` (the
//! goals' markers and names, [`PlotOptions`], [`Panel`], [`spread`]), the
//! three figures, and this file, which only declares and re-exports.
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

mod axis;
mod curves;
mod detail;
mod figure;
mod heatmap;
mod palette;
mod svg;
#[cfg(test)]
mod tests;

pub use curves::learning_curves_svg;
pub use detail::goal_detail_svg;
pub use figure::{GOAL_NAMES, Panel, PlotOptions, spread};
pub use heatmap::eval_heatmap_svg;
pub use palette::{GOAL_COLOURS, OKABE_ITO};
