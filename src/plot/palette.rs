//! The colours of every figure: Okabe and Ito's palette, the goals'
//! colours, and the grid, frame and text greys (the leaf of `plot/`).

use crate::metrics::SPHERES;

/// Okabe and Ito's colour-blind-safe palette: orange, sky blue, bluish
/// green, yellow, blue, vermillion, reddish purple, black.
pub const OKABE_ITO: [&str; 8] = [
    "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
];
pub(super) const ORANGE: &str = OKABE_ITO[0];
pub(super) const SKY_BLUE: &str = OKABE_ITO[1];
pub(super) const GREEN: &str = OKABE_ITO[2];
pub(super) const YELLOW: &str = OKABE_ITO[3];
pub(super) const BLUE: &str = OKABE_ITO[4];
pub(super) const VERMILLION: &str = OKABE_ITO[5];
pub(super) const PURPLE: &str = OKABE_ITO[6];
pub(super) const BLACK: &str = OKABE_ITO[7];
pub(super) const GRID: &str = "#E3E3E3";
pub(super) const MINOR_GRID: &str = "#F1F1F1";
pub(super) const FRAME: &str = "#555555";
pub(super) const TEXT: &str = "#222222";

/// Colours of the three goals (left, centre, right sphere) in every figure.
pub const GOAL_COLOURS: [&str; SPHERES] = [BLUE, ORANGE, GREEN];
