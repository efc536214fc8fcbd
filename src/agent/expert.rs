//! Experts: continuous actor-critic on Gaussian RBF units (Section III-B6,
//! Appendix "Experts", Eq. 11-15).
//!
//! An expert owns one policy pi^g_{phi^g} for one arm. Its input is the four
//! actuated joint angles of that arm, encoded by 625 Gaussian radial basis
//! units (5 centres per joint, Eq. 11). The critic is linear in the units
//! (Eq. 12), the actor has four logistic outputs (Eq. 13); exploration noise
//! is Gaussian, smoothed by an EMA and scaled by the expert's noise-decrease
//! level (Eq. 14), added to the actor outputs (Eq. 15), clamped to `[0, 1]`
//! and remapped to per-joint deltas.
//!
//! # Design
//!
//! - **RBF grid.** The centres of joint `d` are `lo + k (hi - lo) / 4`,
//!   `k = 0..5`, spanning the joint's limits. With spacing `h` the width is
//!   `sigma^2 = h^2 / (8 ln 2)`, so a point midway between two neighbouring
//!   centres activates both at exactly 0.5 along that dimension (the
//!   appendix's rule). Eq. 11 is separable: `y_i = prod_d f_d(k_d)` with
//!   `f_d(k) = exp(-(c_d - c_{dk})^2 / (2 sigma_d^2))`. We compute the
//!   twenty factors with `libm::exp` and form `y = (f_0 f_1) (f_2 f_3)` with
//!   unit index `i = ((k_0 5 + k_1) 5 + k_2) 5 + k_3`. Mathematically equal
//!   to Eq. 11; the multiplication order is fixed and part of the results.
//! - **Learning (Doya 2000-style TD(0) actor-critic).** With `V` the critic,
//!   `delta = r + gamma V(s') - V(s)` (`V(s') = 0` at a terminal step), the
//!   critic moves `w += lr_c delta y(s)`, `b_V += lr_c delta`, and each actor
//!   output `j` moves toward the executed (noisy) command:
//!   `u_j += lr_a delta (o^n_j - o_j) o_j (1 - o_j) y(s)`, `b_j` likewise.
//!   The action at `s'` is computed with the updated weights. To make that a
//!   single pass over memory, the update of step `t` and the forward pass of
//!   step `t + 1` are fused in one loop ([`Expert::learn_and_forward`]).
//! - **Noise.** Per joint `n_t = n_{t-1} + 0.08 (N(0, sd_e) - n_{t-1})`,
//!   `n_0 = 0` at the start of each trial, four draws per step from the
//!   `Noise` stream in joint order; `sd_e = 2.0 (1 - d_e)` with `d_e` an EMA
//!   (0.0005) of the expert's success (Eq. 14).
//! - **Reductions.** In a forward pass each of the five dot products is one
//!   running sum over the 625 units in index order (the five run side by
//!   side in one loop); [`Expert::value`] alone (the critic at the next
//!   state, needed before the update) keeps four partial sums over units
//!   `4m + l` (the last unit, 624, joins `s0`) and adds them as
//!   `((s0 + s1) + (s2 + s3))`, then the bias. Fixed orders, so the bits do not depend on the
//!   compiler or the CPU.
//! - **Storage.** The critic weights are one flat `Vec<f64>` of 625; the
//!   actor weights one flat `Vec<f64>` of `4 x 625`, unit-major
//!   (`u[4 i + j]`), so the fused loop touches memory sequentially.

use serde::{Deserialize, Serialize};

/// RBF centres per joint.
pub const CENTRES: usize = 5;
/// Actuated joints per arm.
pub const JOINTS: usize = 4;
/// RBF units (5^4).
pub const UNITS: usize = 625;

/// The Gaussian RBF encoder of one arm's joint space (Eq. 11).
#[derive(Debug, Clone, PartialEq)]
pub struct Rbf {
    centres: [[f64; CENTRES]; JOINTS],
    /// `1 / (2 sigma_d^2)` per joint.
    inv_two_var: [f64; JOINTS],
}

impl Rbf {
    /// The grid for joints with `limits` (lo, hi) each, 5 centres spanning them.
    pub fn new(limits: [(f64, f64); JOINTS]) -> Self {
        let mut centres = [[0.0; CENTRES]; JOINTS];
        let mut inv_two_var = [0.0; JOINTS];
        for d in 0..JOINTS {
            let (lo, hi) = limits[d];
            let h = (hi - lo) / (CENTRES - 1) as f64;
            for (k, c) in centres[d].iter_mut().enumerate() {
                *c = lo + k as f64 * h;
            }
            // exp(-(h/2)^2 / (2 s^2)) = 1/2  <=>  2 s^2 = h^2 / (4 ln 2).
            let two_var = h * h / (4.0 * core::f64::consts::LN_2);
            inv_two_var[d] = 1.0 / two_var;
        }
        Rbf {
            centres,
            inv_two_var,
        }
    }

    /// The centres of joint `d`.
    pub fn centres(&self, d: usize) -> [f64; CENTRES] {
        self.centres[d]
    }

    /// The five activations of joint `d` at angle `c`.
    pub fn factors(&self, d: usize, c: f64) -> [f64; CENTRES] {
        let mut f = [0.0; CENTRES];
        for (k, fk) in f.iter_mut().enumerate() {
            let x = c - self.centres[d][k];
            *fk = libm::exp(-(x * x) * self.inv_two_var[d]);
        }
        f
    }

    /// Write the 625 activations at `joints` into `y`.
    pub fn encode(&self, joints: &[f64; JOINTS], y: &mut [f64; UNITS]) {
        let f0 = self.factors(0, joints[0]);
        let f1 = self.factors(1, joints[1]);
        let f2 = self.factors(2, joints[2]);
        let f3 = self.factors(3, joints[3]);
        let mut f01 = [0.0; CENTRES * CENTRES];
        let mut f23 = [0.0; CENTRES * CENTRES];
        for a in 0..CENTRES {
            for b in 0..CENTRES {
                f01[a * CENTRES + b] = f0[a] * f1[b];
                f23[a * CENTRES + b] = f2[a] * f3[b];
            }
        }
        for p in 0..CENTRES * CENTRES {
            let row = &mut y[p * CENTRES * CENTRES..(p + 1) * CENTRES * CENTRES];
            for (q, yq) in row.iter_mut().enumerate() {
                *yq = f01[p] * f23[q];
            }
        }
    }
}

/// The logistic function of Eq. 13, with `libm::exp`.
pub fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + libm::exp(-x))
}

/// The learnable parameters of one expert: critic (Eq. 12) and actor (Eq. 13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expert {
    /// Critic weights, one per unit.
    pub critic: Vec<f64>,
    /// Critic bias `b_V`.
    pub critic_bias: f64,
    /// Actor weights, unit-major: `actor[4 i + j]` links unit `i` to output `j`.
    pub actor: Vec<f64>,
    /// Actor biases `b_j`.
    pub actor_bias: [f64; JOINTS],
}

/// The outputs of one forward pass at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forward {
    /// Critic value `V(s)`.
    pub value: f64,
    /// Actor outputs `o_j` in `(0, 1)`.
    pub action: [f64; JOINTS],
}

impl Default for Expert {
    fn default() -> Self {
        Self::new()
    }
}

impl Expert {
    /// An untrained expert: all weights zero, so `V = 0` and `o_j = 0.5`
    /// (a zero joint delta).
    pub fn new() -> Self {
        Expert {
            critic: vec![0.0; UNITS],
            critic_bias: 0.0,
            actor: vec![0.0; UNITS * JOINTS],
            actor_bias: [0.0; JOINTS],
        }
    }

    /// Critic value at activations `y` (Eq. 12).
    pub fn value(&self, y: &[f64; UNITS]) -> f64 {
        let w = &self.critic[..UNITS];
        // Four partial sums over units i = 4m + l, added as ((s0 + s1) + (s2 + s3)).
        let mut s = [0.0f64; 4];
        let mut i = 0;
        while i + 4 <= UNITS {
            s[0] += w[i] * y[i];
            s[1] += w[i + 1] * y[i + 1];
            s[2] += w[i + 2] * y[i + 2];
            s[3] += w[i + 3] * y[i + 3];
            i += 4;
        }
        while i < UNITS {
            s[0] += w[i] * y[i];
            i += 1;
        }
        ((s[0] + s[1]) + (s[2] + s[3])) + self.critic_bias
    }

    /// Critic value and actor outputs at activations `y` (Eq. 12-13).
    pub fn forward(&self, y: &[f64; UNITS]) -> Forward {
        let w = &self.critic[..UNITS];
        let u = &self.actor[..UNITS * JOINTS];
        let mut acc = [0.0f64; 5];
        for i in 0..UNITS {
            let yi = y[i];
            acc[0] += w[i] * yi;
            acc[1] += u[4 * i] * yi;
            acc[2] += u[4 * i + 1] * yi;
            acc[3] += u[4 * i + 2] * yi;
            acc[4] += u[4 * i + 3] * yi;
        }
        let mut action = [0.0; JOINTS];
        for j in 0..JOINTS {
            action[j] = logistic(self.actor_bias[j] + acc[1 + j]);
        }
        Forward {
            value: acc[0] + self.critic_bias,
            action,
        }
    }

    /// Add `gc y` to the critic and `ga_j y` to actor output `j` (and the
    /// same to the biases), then return the forward pass at `y_next` with
    /// the updated weights. One pass over the weights.
    pub fn learn_and_forward(
        &mut self,
        y: &[f64; UNITS],
        gc: f64,
        ga: [f64; JOINTS],
        y_next: &[f64; UNITS],
    ) -> Forward {
        self.critic_bias += gc;
        for j in 0..JOINTS {
            self.actor_bias[j] += ga[j];
        }
        let w = &mut self.critic[..UNITS];
        let u = &mut self.actor[..UNITS * JOINTS];
        let mut acc = [0.0f64; 5];
        for i in 0..UNITS {
            let yi = y[i];
            let yn = y_next[i];
            w[i] += gc * yi;
            acc[0] += w[i] * yn;
            let ui = &mut u[4 * i..4 * i + 4];
            ui[0] += ga[0] * yi;
            acc[1] += ui[0] * yn;
            ui[1] += ga[1] * yi;
            acc[2] += ui[1] * yn;
            ui[2] += ga[2] * yi;
            acc[3] += ui[2] * yn;
            ui[3] += ga[3] * yi;
            acc[4] += ui[3] * yn;
        }
        let mut action = [0.0; JOINTS];
        for j in 0..JOINTS {
            action[j] = logistic(self.actor_bias[j] + acc[1 + j]);
        }
        Forward {
            value: acc[0] + self.critic_bias,
            action,
        }
    }

    /// Add `gc y` to the critic and `ga_j y` to the actor (a terminal update:
    /// no forward pass follows).
    pub fn learn(&mut self, y: &[f64; UNITS], gc: f64, ga: [f64; JOINTS]) {
        self.critic_bias += gc;
        for j in 0..JOINTS {
            self.actor_bias[j] += ga[j];
        }
        let w = &mut self.critic[..UNITS];
        let u = &mut self.actor[..UNITS * JOINTS];
        for i in 0..UNITS {
            let yi = y[i];
            w[i] += gc * yi;
            let ui = &mut u[4 * i..4 * i + 4];
            ui[0] += ga[0] * yi;
            ui[1] += ga[1] * yi;
            ui[2] += ga[2] * yi;
            ui[3] += ga[3] * yi;
        }
    }

    /// The actor gradient factors of the TD rule: `lr_a delta (o^n_j - o_j)
    /// o_j (1 - o_j)` per output.
    pub fn actor_steps(
        lr: f64,
        delta: f64,
        target: &[f64; JOINTS],
        out: &[f64; JOINTS],
    ) -> [f64; JOINTS] {
        let mut g = [0.0; JOINTS];
        for j in 0..JOINTS {
            g[j] = lr * delta * (target[j] - out[j]) * out[j] * (1.0 - out[j]);
        }
        g
    }

    /// Feed every parameter's bits, in a fixed order, to `h` (for the state digest).
    pub fn hash_into(&self, h: &mut blake3::Hasher) {
        let mut buf = Vec::with_capacity((UNITS * (JOINTS + 1) + JOINTS + 1) * 8);
        for w in &self.critic {
            buf.extend_from_slice(&w.to_bits().to_le_bytes());
        }
        buf.extend_from_slice(&self.critic_bias.to_bits().to_le_bytes());
        for w in &self.actor {
            buf.extend_from_slice(&w.to_bits().to_le_bytes());
        }
        for b in &self.actor_bias {
            buf.extend_from_slice(&b.to_bits().to_le_bytes());
        }
        h.update(&buf);
    }
}

/// Smoothed exploration noise of one trial (Eq. 14-15).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Noise {
    /// The current per-joint noise `n_t`.
    pub n: [f64; JOINTS],
}

impl Noise {
    /// `n_t = n_{t-1} + ema (sd z_j - n_{t-1})` for four standard normal `z`.
    pub fn advance(&mut self, sd: f64, ema: f64, z: [f64; JOINTS]) {
        for j in 0..JOINTS {
            self.n[j] += ema * (sd * z[j] - self.n[j]);
        }
    }

    /// Noisy commands `o^n = clamp(o + n, 0, 1)` (Eq. 15).
    pub fn apply(&self, o: &[f64; JOINTS]) -> [f64; JOINTS] {
        let mut c = [0.0; JOINTS];
        for j in 0..JOINTS {
            c[j] = (o[j] + self.n[j]).clamp(0.0, 1.0);
        }
        c
    }
}

/// Map commands in `[0, 1]` to joint deltas: `(2 o - 1) max_delta`.
pub fn to_delta(cmd: &[f64; JOINTS], max_delta: &[f64; JOINTS]) -> [f64; JOINTS] {
    let mut d = [0.0; JOINTS];
    for j in 0..JOINTS {
        d[j] = (2.0 * cmd[j] - 1.0) * max_delta[j];
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Rbf {
        Rbf::new([(-1.0, 1.0), (0.0, 4.0), (-2.0, 6.0), (10.0, 20.0)])
    }

    #[test]
    fn activation_is_one_half_midway_between_centres() {
        let rbf = grid();
        for d in 0..JOINTS {
            let c = rbf.centres(d);
            for k in 0..CENTRES - 1 {
                let mid = 0.5 * (c[k] + c[k + 1]);
                let f = rbf.factors(d, mid);
                assert!((f[k] - 0.5).abs() < 1e-12, "joint {d} unit {k}: {}", f[k]);
                assert!((f[k + 1] - 0.5).abs() < 1e-12);
            }
            // At a centre the unit is fully active.
            assert_eq!(rbf.factors(d, c[2])[2], 1.0);
        }
    }

    #[test]
    fn encoding_matches_eq_11() {
        let rbf = grid();
        let x = [0.3, 1.1, 4.4, 12.0];
        let mut y = [0.0; UNITS];
        rbf.encode(&x, &mut y);
        // Unit (k0, k1, k2, k3) = (3, 1, 4, 0).
        let i = ((3 * 5 + 1) * 5 + 4) * 5;
        let mut s = 0.0;
        for (d, k) in [(0, 3), (1, 1), (2, 4), (3, 0)] {
            let c = rbf.centres(d)[k];
            let r = Rbf::new([(-1.0, 1.0), (0.0, 4.0), (-2.0, 6.0), (10.0, 20.0)]);
            s += (x[d] - c) * (x[d] - c) * r.inv_two_var[d];
        }
        let direct = libm::exp(-s);
        assert!(
            (y[i] - direct).abs() < 1e-14 * direct.max(1e-300),
            "{} vs {direct}",
            y[i]
        );
    }

    #[test]
    fn untrained_expert_outputs_zero_delta() {
        let e = Expert::new();
        let y = [0.1; UNITS];
        let f = e.forward(&y);
        assert_eq!(f.value, 0.0);
        assert_eq!(f.action, [0.5; 4]);
        assert_eq!(to_delta(&f.action, &[0.01; 4]), [0.0; 4]);
    }

    #[test]
    fn fused_update_equals_update_then_forward() {
        let rbf = grid();
        let mut y = [0.0; UNITS];
        let mut y2 = [0.0; UNITS];
        rbf.encode(&[0.1, 2.0, 1.0, 15.0], &mut y);
        rbf.encode(&[0.2, 2.1, 1.2, 15.5], &mut y2);
        let mut a = Expert::new();
        a.critic[7] = 0.3;
        a.actor[4 * 9 + 2] = -0.7;
        let mut b = a.clone();
        let ga = [0.01, -0.02, 0.03, 0.0];
        let fa = a.learn_and_forward(&y, 0.05, ga, &y2);
        b.learn(&y, 0.05, ga);
        let fb = b.forward(&y2);
        assert_eq!(a, b);
        assert_eq!(fa, fb);
        assert!((b.value(&y2) - fb.value).abs() < 1e-14);
    }

    #[test]
    fn td_update_moves_value_toward_target() {
        // One state, reward 1, terminal: V must approach 1 at rate lr_c |y|^2.
        let rbf = grid();
        let mut y = [0.0; UNITS];
        rbf.encode(&[0.0, 2.0, 2.0, 15.0], &mut y);
        let mut e = Expert::new();
        for _ in 0..200 {
            let v = e.value(&y);
            let delta = 1.0 - v;
            e.learn(&y, 0.02 * delta, [0.0; 4]);
        }
        let v = e.value(&y);
        assert!((v - 1.0).abs() < 0.05, "{v}");
    }

    #[test]
    fn actor_moves_toward_rewarded_command() {
        let out = [0.5; 4];
        let g = Expert::actor_steps(0.4, 1.0, &[1.0, 0.0, 0.5, 0.75], &out);
        assert_eq!(g, [0.05, -0.05, 0.0, 0.025]);
        // A negative TD error pushes away from the command.
        let g = Expert::actor_steps(0.4, -1.0, &[1.0, 0.0, 0.5, 0.75], &out);
        assert_eq!(g, [-0.05, 0.05, 0.0, -0.025]);
    }

    #[test]
    fn noise_ema_and_clamping() {
        let mut n = Noise::default();
        n.advance(2.0, 0.08, [1.0, -1.0, 0.0, 10.0]);
        assert_eq!(n.n, [0.16, -0.16, 0.0, 1.6]);
        n.advance(2.0, 0.08, [1.0, -1.0, 0.0, 10.0]);
        assert!((n.n[0] - (0.16 + 0.08 * (2.0 - 0.16))).abs() < 1e-15);
        let c = n.apply(&[0.5; 4]);
        assert_eq!(c[3], 1.0);
        assert_eq!(c[2], 0.5);
        assert_eq!(
            to_delta(&[1.0, 0.0, 0.5, 0.75], &[2.0; 4]),
            [2.0, -2.0, 0.0, 1.0]
        );
    }
}
