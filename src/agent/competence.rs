//! The competence predictor `chi(g, phi^g)` and the competence-based
//! intrinsic motivation (CB-IM) Delta C (Section III-B9; Appendix
//! "Intrinsic Motivations", Eq. 10; Algorithm 1 lines 22 and 35-37).
//!
//! `chi` estimates the probability of achieving `g` in `phi^g`. Delta C is
//! the competence prediction improvement (CPI): by default Eq. 10, the
//! difference between the mean of the last `PT` competence predictions for
//! `(g, phi^g)` and the mean of the `PT` before them; before `2 PT`
//! predictions exist, the collection is split into two halves.
//!
//! # Design
//!
//! - **Predictor.** The paper leaves the predictor's form open. We use the
//!   standard one of competence-based IMs (Santucci et al. 2013 train a
//!   predictor of success toward the 0/1 outcome): an exponential moving
//!   average of the goal-matching outcome, `chi += rate (s - chi)`, one per
//!   goal-context, starting at 0 (nothing is known to be achievable), with
//!   `rate` = `agent.competence_rate` (default 0.1).
//! - **Competence predictions `CP_i`.** The prediction recorded for attempt
//!   `i` is the posterior `chi` after that attempt's update; the last `2 PT`
//!   are kept.
//! - **Fewer than `2 PT` predictions** (`n` of them): the older half is the
//!   first `floor(n / 2)`, the recent half the other `ceil(n / 2)`;
//!   with `n < 2` Delta C is 0.
//! - **`|CP_i|` in Eq. 10.** For predictions in `[0, 1]` the absolute value
//!   of each prediction changes nothing, so the bars can only mean that the
//!   signal is a magnitude: we read the CB-IM as the size of the competence
//!   *change*, `|Delta C|` (`agent.im_absolute = true`, the default). This
//!   also avoids a trap of the signed reading (`im_absolute = false`, Eq. 10
//!   and Algorithm 1 l. 37 taken literally): a goal-context whose competence
//!   once dropped gets a negative value, and at tau = 0.01 a value 0.05
//!   below the others makes a goal ~150 times less likely, so it is never
//!   practised again and its value never recovers (seen in cgrail runs: two
//!   of three goals abandoned after trial 1,000).
//! - **Per-trial reading.** `agent.im_signal = "posterior-minus-prior"` uses
//!   Algorithm 1 l. 37 literally: `Delta C = chi_after - chi_before`.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// Which reading of Delta C to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ImSignal {
    /// Eq. 10: mean of the last PT predictions minus mean of the PT before.
    #[default]
    Windowed,
    /// Algorithm 1 l. 37: posterior minus prior of this trial.
    PosteriorMinusPrior,
}

/// `x += rate (target - x)`: the EMA of Eq. 9 (and of every EMA in the agent).
pub fn ema(x: &mut f64, target: f64, rate: f64) {
    *x += rate * (target - *x);
}

/// The predictor and its recent predictions for one goal-context couple.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Competence {
    /// `chi(g, phi^g)`: the predicted probability of success.
    pub chi: f64,
    /// The last (at most `2 PT`) predictions, oldest first.
    pub history: VecDeque<f64>,
}

impl Competence {
    /// Update `chi` with the outcome of one attempt and record the new
    /// prediction, keeping the last `2 pt`.
    pub fn update(&mut self, success: bool, rate: f64, pt: usize) {
        ema(&mut self.chi, if success { 1.0 } else { 0.0 }, rate);
        self.history.push_back(self.chi);
        while self.history.len() > 2 * pt {
            self.history.pop_front();
        }
    }

    /// Eq. 10 over the recorded predictions (window `pt`).
    pub fn windowed_improvement(&self, pt: usize) -> f64 {
        let n = self.history.len();
        if n < 2 {
            return 0.0;
        }
        let (older, recent) = if n >= 2 * pt {
            (n - 2 * pt..n - pt, n - pt..n)
        } else {
            (0..n / 2, n / 2..n)
        };
        mean_abs(&self.history, recent) - mean_abs(&self.history, older)
    }
}

fn mean_abs(h: &VecDeque<f64>, r: std::ops::Range<usize>) -> f64 {
    let len = r.len() as f64;
    let mut s = 0.0;
    for i in r {
        s += h[i].abs();
    }
    s / len
}

/// The CB-IM Delta C of one trial.
pub fn delta_c(signal: ImSignal, absolute: bool, c: &Competence, prior: f64, pt: usize) -> f64 {
    let d = match signal {
        ImSignal::Windowed => c.windowed_improvement(pt),
        ImSignal::PosteriorMinusPrior => c.chi - prior,
    };
    if absolute { d.abs() } else { d }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ema_update() {
        let mut x = 0.0;
        ema(&mut x, 1.0, 0.3);
        assert_eq!(x, 0.3);
        ema(&mut x, 1.0, 0.3);
        assert!((x - 0.51).abs() < 1e-15);
        ema(&mut x, 0.0, 0.5);
        assert!((x - 0.255).abs() < 1e-15);
    }

    #[test]
    fn predictor_is_an_ema_of_success() {
        let mut c = Competence::default();
        c.update(true, 0.1, 20);
        assert_eq!(c.chi, 0.1);
        c.update(false, 0.1, 20);
        assert!((c.chi - 0.09).abs() < 1e-15);
        assert_eq!(c.history.len(), 2);
    }

    #[test]
    fn eq10_with_fewer_than_two_windows_splits_in_halves() {
        let mut c = Competence::default();
        assert_eq!(c.windowed_improvement(20), 0.0);
        c.history = VecDeque::from(vec![0.2]);
        assert_eq!(c.windowed_improvement(20), 0.0, "one sample: no change");
        c.history = VecDeque::from(vec![0.2, 0.6]);
        assert!((c.windowed_improvement(20) - 0.4).abs() < 1e-15);
        // Five samples: older = first two, recent = last three.
        c.history = VecDeque::from(vec![0.1, 0.3, 0.5, 0.6, 0.7]);
        let expect = (0.5 + 0.6 + 0.7) / 3.0 - (0.1 + 0.3) / 2.0;
        assert!((c.windowed_improvement(20) - expect).abs() < 1e-15);
    }

    #[test]
    fn eq10_with_full_windows_uses_the_last_two_pt() {
        let pt = 3;
        let mut c = Competence::default();
        for _ in 0..10 {
            c.update(true, 0.5, pt);
        }
        assert_eq!(c.history.len(), 2 * pt);
        let h: Vec<f64> = c.history.iter().copied().collect();
        let expect = (h[3] + h[4] + h[5]) / 3.0 - (h[0] + h[1] + h[2]) / 3.0;
        assert!((c.windowed_improvement(pt) - expect).abs() < 1e-15);
        assert!(expect > 0.0);
    }

    #[test]
    fn readings_of_delta_c() {
        let mut c = Competence::default();
        c.update(false, 0.1, 20);
        c.update(false, 0.1, 20);
        c.chi = 0.25;
        c.history = VecDeque::from(vec![0.5, 0.25]);
        assert_eq!(delta_c(ImSignal::Windowed, false, &c, 0.5, 20), -0.25);
        assert_eq!(delta_c(ImSignal::Windowed, true, &c, 0.5, 20), 0.25);
        assert_eq!(
            delta_c(ImSignal::PosteriorMinusPrior, false, &c, 0.5, 20),
            -0.25
        );
    }
}
