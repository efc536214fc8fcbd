//! The goal selector: a contextual softmax bandit over the known goals'
//! values `Q(g | phi^g)` (Section III-B4; Appendix "Goal Selection and Value
//! Assignment", Eq. 8-9; Algorithm 1 l. 20-21).
//!
//! Each known goal `g` is evaluated in its own goal-specific context
//! `phi^g`; the probability of `g` is the softmax (temperature
//! `agent.goal_tau`, 0.01) of those values (Eq. 8). After the trial the
//! value of the pursued `(g, phi^g)` moves toward the trial's Delta C by an
//! EMA with factor `agent.goal_value_ema` (0.3, Eq. 9). Values start at 0.
//!
//! # Design
//!
//! The softmax subtracts the largest value before exponentiating
//! (`exp((Q_g - Q_max) / tau)`), which is the same distribution as Eq. 8
//! but never overflows at tau = 0.01. Sums run in goal order.

/// Softmax probabilities of `values` at temperature `tau` (Eq. 8).
pub fn softmax(values: &[f64], tau: f64) -> Vec<f64> {
    let mut max = f64::NEG_INFINITY;
    for &v in values {
        if v > max {
            max = v;
        }
    }
    let mut p: Vec<f64> = values.iter().map(|&v| libm::exp((v - max) / tau)).collect();
    let mut total = 0.0;
    for &x in &p {
        total += x;
    }
    for x in &mut p {
        *x /= total;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softmax_probabilities_by_hand() {
        let p = softmax(&[0.0, 0.01], 0.01);
        let e = core::f64::consts::E;
        assert!((p[0] - 1.0 / (1.0 + e)).abs() < 1e-15);
        assert!((p[1] - e / (1.0 + e)).abs() < 1e-15);
        let q = softmax(&[0.2, 0.2, 0.2], 0.01);
        for x in q {
            assert!((x - 1.0 / 3.0).abs() < 1e-15);
        }
        // Large values at tiny temperature do not overflow.
        let r = softmax(&[5.0, 4.9], 0.01);
        assert!(r[0] > 0.9999 && r[0] <= 1.0 && r[1] > 0.0);
        assert_eq!(softmax(&[0.7], 0.01), vec![1.0]);
    }
}
