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
//!   `f_d(k) = exp(-(c_d - c_{dk})^2 / (2 sigma_d^2)) = 2^(-4 (u_d - k)^2)`,
//!   `u_d = (c_d - lo_d) / h_d`. The five factors of a joint come from two
//!   `libm::exp2` calls ([`Rbf::factors`]); `y = (f_0 f_1) (f_2 f_3)` with
//!   unit index `i = ((k_0 5 + k_1) 5 + k_2) 5 + k_3`. Mathematically equal
//!   to Eq. 11; the operations and their order are fixed and part of the
//!   results.
//! - **Learning (Doya 2000-style TD(0) actor-critic).** With `V` the critic,
//!   `delta = r + gamma V(s') - V(s)` (`V(s') = 0` at a terminal step), the
//!   critic moves `w += lr_c delta y(s)`, `b_V += lr_c delta`, and each actor
//!   output `j` moves toward the executed (noisy) command:
//!   `u_j += lr_a delta (o^n_j - o_j) o_j (1 - o_j) y(s)`, `b_j` likewise.
//!   The action at `s'` is computed with the updated weights. Each step
//!   makes one pass over the weights (see [`crate::agent::Agent::learn`]):
//!   it adds the previous step's update and reads the five rows at `s'`;
//!   the rows after this step's update follow from `w . y' + g (y . y')`,
//!   with `y . y'` from the factors ([`overlap`]).
//! - **Noise.** Per joint `n_t = n_{t-1} + 0.08 (N(0, sd_e) - n_{t-1})`,
//!   `n_0 = 0` at the start of each trial, four draws per step from the
//!   `Noise` stream in joint order; `sd_e = 2.0 (1 - d_e)` with `d_e` an EMA
//!   (0.0005) of the expert's success (Eq. 14).
//! - **Reductions.** Every dot product over the 625 units (critic, each
//!   actor output) has one order: eight lane sums `s_l` over units
//!   `i = l mod 8` in index order (unit 624 last in `s_0`), folded as
//!   `t_l = s_l + s_{l+4}` and then `((t0 + t1) + (t2 + t3))`. Every
//!   step of a sum, and every weight update `w + g y`, is one fused
//!   multiply-add (`f64::mul_add`: IEEE 754 fusedMultiplyAdd, rounded once,
//!   so its result is the same on every CPU, in hardware or not). The
//!   [`kernel`] runs it as plain loops or, when the CPU has them, with AVX2
//!   and FMA; lanes are independent, so the bits do not depend on the
//!   compiler or the CPU (tested).
//! - **Storage.** The critic weights are one flat `Vec<f64>` of 625; the
//!   actor weights one flat `Vec<f64>` of `4 x 625`, output-major
//!   (`actor[j * 625 + i]`), so each of the five rows is contiguous.
//!
//! The sizes ([`CENTRES`], [`JOINTS`], [`UNITS`]) lie in `expert/sizes.rs`,
//! below both this file and its [`kernel`], which uses them.

use serde::{Deserialize, Serialize};

pub use sizes::{CENTRES, JOINTS, UNITS};

/// Per-joint activations of one state: `factors[d][k]` is unit `k` of
/// joint `d` (Eq. 11 is their product).
pub type Factors = [[f64; CENTRES]; JOINTS];

/// `2^(-4 k^2)` for `k = 0..5`, exact.
const TAIL: [f64; CENTRES] = [
    1.0,
    0.0625,
    1.52587890625e-5,
    1.4551915228366852e-11,
    5.421010862427522e-20,
];

/// The Gaussian RBF encoder of one arm's joint space (Eq. 11).
#[derive(Debug, Clone, PartialEq)]
pub struct Rbf {
    centres: [[f64; CENTRES]; JOINTS],
    /// Centre spacing `h` per joint.
    spacing: [f64; JOINTS],
    /// `1 / (2 sigma_d^2)` per joint.
    inv_two_var: [f64; JOINTS],
}

impl Rbf {
    /// The grid for joints with `limits` (lo, hi) each, 5 centres spanning them.
    pub fn new(limits: [(f64, f64); JOINTS]) -> Self {
        let mut centres = [[0.0; CENTRES]; JOINTS];
        let mut spacing = [0.0; JOINTS];
        let mut inv_two_var = [0.0; JOINTS];
        for d in 0..JOINTS {
            let (lo, hi) = limits[d];
            let h = (hi - lo) / (CENTRES - 1) as f64;
            for (k, c) in centres[d].iter_mut().enumerate() {
                *c = lo + k as f64 * h;
            }
            spacing[d] = h;
            // exp(-(h/2)^2 / (2 s^2)) = 1/2  <=>  2 s^2 = h^2 / (4 ln 2).
            let two_var = h * h / (4.0 * core::f64::consts::LN_2);
            inv_two_var[d] = 1.0 / two_var;
        }
        Rbf {
            centres,
            spacing,
            inv_two_var,
        }
    }

    /// The centres of joint `d`.
    pub fn centres(&self, d: usize) -> [f64; CENTRES] {
        self.centres[d]
    }

    /// The five activations of joint `d` at angle `c`:
    /// `f_k = 2^(-4 (u - k)^2)` with `u = (c - c_0) / h`, computed as
    /// `E R^k 2^(-4 k^2)` from `E = 2^(-4 u^2)` and `R = 2^(8 u)` (two
    /// `libm::exp2` calls; `R^k` by repeated multiplication, `2^(-4 k^2)`
    /// exact). Outside `u` in `[-1, 5]` (beyond the joint limits, where
    /// `R^k` could overflow) each factor is its own `libm::exp2`.
    pub fn factors(&self, d: usize, c: f64) -> [f64; CENTRES] {
        let u = (c - self.centres[d][0]) / self.spacing[d];
        let mut f = [0.0; CENTRES];
        if (-1.0..=5.0).contains(&u) {
            let e = libm::exp2(-4.0 * (u * u));
            let r = libm::exp2(8.0 * u);
            let mut p = e;
            for (k, fk) in f.iter_mut().enumerate() {
                if k > 0 {
                    p *= r;
                }
                *fk = p * TAIL[k];
            }
        } else {
            for (k, fk) in f.iter_mut().enumerate() {
                let x = u - k as f64;
                *fk = libm::exp2(-4.0 * (x * x));
            }
        }
        f
    }

    /// Write the 625 activations at `joints` into `y`; returns the
    /// per-joint factors they are made of.
    pub fn encode(&self, joints: &[f64; JOINTS], y: &mut [f64; UNITS]) -> Factors {
        let f = [
            self.factors(0, joints[0]),
            self.factors(1, joints[1]),
            self.factors(2, joints[2]),
            self.factors(3, joints[3]),
        ];
        let mut f01 = [0.0; CENTRES * CENTRES];
        let mut f23 = [0.0; CENTRES * CENTRES];
        for a in 0..CENTRES {
            for b in 0..CENTRES {
                f01[a * CENTRES + b] = f[0][a] * f[1][b];
                f23[a * CENTRES + b] = f[2][a] * f[3][b];
            }
        }
        kernel::outer(&f01, &f23, y);
        f
    }
}

/// `y_a . y_b` of two encoded states from their factors, by separability:
/// `prod_d sum_k a_dk b_dk`, each sum in `k` order, multiplied as
/// `(p0 p1) (p2 p3)` (20 products instead of 625).
pub fn overlap(a: &Factors, b: &Factors) -> f64 {
    let mut p = [0.0; JOINTS];
    for d in 0..JOINTS {
        p[d] = (0..CENTRES).fold(0.0, |s, k| s + a[d][k] * b[d][k]);
    }
    (p[0] * p[1]) * (p[2] * p[3])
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
    /// Actor weights, output-major: `actor[j * 625 + i]` links unit `i` to output `j`.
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
        dot(row(&self.critic, 0), y) + self.critic_bias
    }

    /// Critic value and actor outputs at activations `y` (Eq. 12-13).
    pub fn forward(&self, y: &[f64; UNITS]) -> Forward {
        self.forward_from(self.dots(y))
    }

    /// Add `gc` to the critic bias and `ga_j` to actor bias `j`.
    pub fn add_biases(&mut self, gc: f64, ga: [f64; JOINTS]) {
        self.critic_bias += gc;
        for (b, g) in self.actor_bias.iter_mut().zip(ga) {
            *b += g;
        }
    }

    /// Add `gc y` to the critic weights and `ga_j y` to actor output `j`'s
    /// (biases untouched).
    pub fn add_weights(&mut self, y: &[f64; UNITS], gc: f64, ga: [f64; JOINTS]) {
        let mut dots = [0.0; 1 + JOINTS];
        kernel::update_at(
            kernel::best(),
            &mut self.critic,
            &mut self.actor,
            gc,
            ga,
            y,
            None,
            &mut dots,
        );
    }

    /// [`Expert::add_weights`], then the five weight rows' dot products at
    /// `y_next` (critic first; biases not included). One pass over the weights.
    pub fn add_weights_and_dot(
        &mut self,
        y: &[f64; UNITS],
        gc: f64,
        ga: [f64; JOINTS],
        y_next: &[f64; UNITS],
    ) -> [f64; 1 + JOINTS] {
        let mut dots = [0.0; 1 + JOINTS];
        kernel::update_at(
            kernel::best(),
            &mut self.critic,
            &mut self.actor,
            gc,
            ga,
            y,
            Some(y_next),
            &mut dots,
        );
        dots
    }

    /// The five weight rows' dot products at `y` (critic first; no biases).
    pub fn dots(&self, y: &[f64; UNITS]) -> [f64; 1 + JOINTS] {
        kernel::dots(
            [
                row(&self.critic, 0),
                row(&self.actor, 0),
                row(&self.actor, 1),
                row(&self.actor, 2),
                row(&self.actor, 3),
            ],
            y,
        )
    }

    /// The forward pass from raw row dot products `d` (adds the biases).
    pub fn forward_from(&self, d: [f64; 1 + JOINTS]) -> Forward {
        let mut action = [0.0; JOINTS];
        for j in 0..JOINTS {
            action[j] = logistic(self.actor_bias[j] + d[1 + j]);
        }
        Forward {
            value: d[0] + self.critic_bias,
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
        self.add_biases(gc, ga);
        let d = self.add_weights_and_dot(y, gc, ga, y_next);
        self.forward_from(d)
    }

    /// Add `gc y` to the critic and `ga_j y` to the actor, weights and
    /// biases (a terminal update: no forward pass follows).
    pub fn learn(&mut self, y: &[f64; UNITS], gc: f64, ga: [f64; JOINTS]) {
        self.add_biases(gc, ga);
        self.add_weights(y, gc, ga);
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
        // The bytes of critic, critic bias, actor, actor biases, in that
        // order, fed through a stack buffer (no allocation per trial).
        let values = self
            .critic
            .iter()
            .chain(std::iter::once(&self.critic_bias))
            .chain(&self.actor)
            .chain(&self.actor_bias);
        let mut buf = [0u8; 16 * 1024];
        let mut n = 0;
        for v in values {
            buf[n..n + 8].copy_from_slice(&v.to_bits().to_le_bytes());
            n += 8;
            if n == buf.len() {
                h.update(&buf);
                n = 0;
            }
        }
        h.update(&buf[..n]);
    }
}

/// Row `r` of a row-major block of 625-unit rows.
fn row(rows: &[f64], r: usize) -> &[f64; UNITS] {
    rows[r * UNITS..(r + 1) * UNITS]
        .try_into()
        .expect("a weight row has 625 units")
}

/// `w . y` in the fixed order of the module docs (see [`kernel`]).
pub fn dot(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
    kernel::dot(w, y)
}

pub mod kernel;
mod sizes;

/// Smoothed exploration noise of one trial (Eq. 14-15).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Noise {
    /// The current per-joint noise `n_t`.
    pub n: [f64; JOINTS],
}

impl Noise {
    /// `n_t = n_{t-1} + ema (sd z_j - n_{t-1})` for four standard normal `z`.
    pub fn advance(&mut self, sd: f64, ema: f64, z: [f64; JOINTS]) {
        for (n, z) in self.n.iter_mut().zip(z) {
            *n += ema * (sd * z - *n);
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
mod tests;
