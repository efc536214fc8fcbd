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
//!   `t_l = s_l + s_{l+4}` and then `((t0 + t1) + (t2 + t3))`. The
//!   Every step of a sum, and every weight update `w + g y`, is one fused
//!   multiply-add (`f64::mul_add`: IEEE 754 fusedMultiplyAdd, rounded once,
//!   so its result is the same on every CPU, in hardware or not). The
//!   [`kernel`] runs it as plain loops or, when the CPU has them, with AVX2
//!   + FMA; lanes are independent, so the bits do not depend on the
//!   compiler or the CPU (tested).
//! - **Storage.** The critic weights are one flat `Vec<f64>` of 625; the
//!   actor weights one flat `Vec<f64>` of `4 x 625`, output-major
//!   (`actor[j * 625 + i]`), so each of the five rows is contiguous.

use serde::{Deserialize, Serialize};

/// RBF centres per joint.
pub const CENTRES: usize = 5;
/// Actuated joints per arm (the percept's joint angles).
pub use crate::percept::JOINTS;
/// RBF units (5^4).
pub const UNITS: usize = 625;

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
        for j in 0..JOINTS {
            self.actor_bias[j] += ga[j];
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
        let mut d = [dot(row(&self.critic, 0), y); 1 + JOINTS];
        for j in 0..JOINTS {
            d[1 + j] = dot(row(&self.actor, j), y);
        }
        d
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

/// `w . y` in the fixed order of the module docs (four lanes `i mod 4`,
/// unit 624 in lane 0, `((s0 + s1) + (s2 + s3))`).
pub fn dot(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
    kernel::dot(w, y)
}

/// The hot loops. Every dot product over the 625 units has one order (see
/// the module docs): eight lane sums `s_l` over units `i = l mod 8` in index
/// order, unit 624 last in `s_0`, folded as `t_l = s_l + s_{l+4}` and then
/// `((t0 + t1) + (t2 + t3))`. It is written twice: plain loops (any CPU)
/// and AVX2 + FMA (two 4-lane registers per sum), the latter when the CPU
/// has it (see [`kernel::best`]). Every multiply-add is fused (one rounding,
/// as `f64::mul_add`); lanes are independent, so both give the same bits
/// (tested). (An AVX-512 version, one 8-lane register per sum, gave the same
/// bits but whole runs 5% slower on the 2-core Xeon of the README's figures,
/// so it was left out.)
pub mod kernel {
    use super::{JOINTS, UNITS};

    const LANES: usize = 8;
    const BLOCKS: usize = UNITS / LANES; // 78; unit 624 is the tail
    const ROWS: usize = 1 + JOINTS;

    /// The fold of the eight lane sums.
    #[inline(always)]
    fn fold(s: [f64; LANES]) -> f64 {
        let t = [s[0] + s[4], s[1] + s[5], s[2] + s[6], s[3] + s[7]];
        (t[0] + t[1]) + (t[2] + t[3])
    }

    /// The five rows (critic, then actor outputs 0..4) as arrays.
    #[inline(always)]
    fn rows<'a>(critic: &'a mut [f64], actor: &'a mut [f64]) -> [&'a mut [f64; UNITS]; ROWS] {
        let (a0, rest) = actor.split_at_mut(UNITS);
        let (a1, rest) = rest.split_at_mut(UNITS);
        let (a2, a3) = rest.split_at_mut(UNITS);
        let arr = |x: &'a mut [f64]| -> &'a mut [f64; UNITS] {
            x.try_into().expect("a weight row has 625 units")
        };
        [arr(critic), arr(a0), arr(a1), arr(a2), arr(a3)]
    }

    pub(super) fn dot_plain(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
        let mut s = [0.0f64; LANES];
        for b in 0..BLOCKS {
            for l in 0..LANES {
                let i = LANES * b + l;
                s[l] = w[i].mul_add(y[i], s[l]);
            }
        }
        s[0] = w[UNITS - 1].mul_add(y[UNITS - 1], s[0]);
        fold(s)
    }

    /// Row `r` `+= g_r y` for the five rows and, with `DOT`, the updated
    /// rows' dot products at `yn` into `dots`. The rows are interleaved so
    /// that their five sums run side by side.
    #[inline(always)]
    fn update_plain<const DOT: bool>(
        w: [&mut [f64; UNITS]; ROWS],
        g: [f64; ROWS],
        y: &[f64; UNITS],
        yn: &[f64; UNITS],
        dots: &mut [f64; ROWS],
    ) {
        let mut s = [[0.0f64; LANES]; ROWS];
        for b in 0..BLOCKS {
            for r in 0..ROWS {
                for l in 0..LANES {
                    let i = LANES * b + l;
                    w[r][i] = g[r].mul_add(y[i], w[r][i]);
                    if DOT {
                        s[r][l] = w[r][i].mul_add(yn[i], s[r][l]);
                    }
                }
            }
        }
        finish::<DOT>(w, g, y, yn, s, dots);
    }

    /// The tail unit 624 and the folds.
    #[inline(always)]
    fn finish<const DOT: bool>(
        w: [&mut [f64; UNITS]; ROWS],
        g: [f64; ROWS],
        y: &[f64; UNITS],
        yn: &[f64; UNITS],
        mut s: [[f64; LANES]; ROWS],
        dots: &mut [f64; ROWS],
    ) {
        let i = UNITS - 1;
        for r in 0..ROWS {
            w[r][i] = g[r].mul_add(y[i], w[r][i]);
            if DOT {
                s[r][0] = w[r][i].mul_add(yn[i], s[r][0]);
                dots[r] = fold(s[r]);
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    mod x86 {
        use super::{BLOCKS, LANES, ROWS, UNITS, finish, fold};
        use std::arch::x86_64::*;

        /// Four f64 from `x[i..i + 4]`.
        #[inline]
        #[target_feature(enable = "avx2,fma")]
        fn load4(x: &[f64; UNITS], i: usize) -> __m256d {
            let x = &x[i..i + 4];
            // SAFETY: `x` holds four f64 (the slice above is bounds-checked).
            unsafe { _mm256_loadu_pd(x.as_ptr()) }
        }

        #[inline]
        #[target_feature(enable = "avx2,fma")]
        fn store4(x: &mut [f64; UNITS], i: usize, v: __m256d) {
            let x = &mut x[i..i + 4];
            // SAFETY: `x` holds four f64 (the slice above is bounds-checked).
            unsafe { _mm256_storeu_pd(x.as_mut_ptr(), v) }
        }

        #[inline]
        #[target_feature(enable = "avx2,fma")]
        fn lanes4(lo: __m256d, hi: __m256d) -> [f64; LANES] {
            let mut s = [0.0f64; LANES];
            // SAFETY: `s` holds eight f64.
            unsafe {
                _mm256_storeu_pd(s.as_mut_ptr(), lo);
                _mm256_storeu_pd(s.as_mut_ptr().add(4), hi);
            }
            s
        }

        #[target_feature(enable = "avx2,fma")]
        pub fn dot_avx2(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
            let mut lo = _mm256_setzero_pd();
            let mut hi = _mm256_setzero_pd();
            for b in 0..BLOCKS {
                let i = LANES * b;
                lo = _mm256_fmadd_pd(load4(w, i), load4(y, i), lo);
                hi = _mm256_fmadd_pd(load4(w, i + 4), load4(y, i + 4), hi);
            }
            let mut s = lanes4(lo, hi);
            s[0] = w[UNITS - 1].mul_add(y[UNITS - 1], s[0]);
            fold(s)
        }

        #[target_feature(enable = "avx2,fma")]
        pub fn update_avx2<const DOT: bool>(
            w: [&mut [f64; UNITS]; ROWS],
            g: [f64; ROWS],
            y: &[f64; UNITS],
            yn: &[f64; UNITS],
            dots: &mut [f64; ROWS],
        ) {
            let gv = g.map(|x| _mm256_set1_pd(x));
            let mut lo = [_mm256_setzero_pd(); ROWS];
            let mut hi = [_mm256_setzero_pd(); ROWS];
            for b in 0..BLOCKS {
                let i = LANES * b;
                let (y0, y1) = (load4(y, i), load4(y, i + 4));
                let (n0, n1) = (load4(yn, i), load4(yn, i + 4));
                for r in 0..ROWS {
                    let w0 = _mm256_fmadd_pd(gv[r], y0, load4(w[r], i));
                    let w1 = _mm256_fmadd_pd(gv[r], y1, load4(w[r], i + 4));
                    store4(w[r], i, w0);
                    store4(w[r], i + 4, w1);
                    if DOT {
                        lo[r] = _mm256_fmadd_pd(w0, n0, lo[r]);
                        hi[r] = _mm256_fmadd_pd(w1, n1, hi[r]);
                    }
                }
            }
            let mut s = [[0.0f64; LANES]; ROWS];
            for r in 0..ROWS {
                s[r] = lanes4(lo[r], hi[r]);
            }
            finish::<DOT>(w, g, y, yn, s, dots);
        }
    }

    /// `y[25 p + q] = a[p] b[q]` (the last step of the RBF encoding).
    #[inline(always)]
    fn outer_plain(a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
        for (p, row) in y.chunks_exact_mut(25).enumerate() {
            for (q, yq) in row.iter_mut().enumerate() {
                *yq = a[p] * b[q];
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn outer_avx2(a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
        outer_plain(a, b, y)
    }

    /// `y[25 p + q] = a[p] b[q]` at `level` (one product per unit, so every
    /// level gives the same bits).
    pub fn outer_at(level: Level, a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
        match level {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `level` was detected on this CPU.
            Level::Avx2 => unsafe { outer_avx2(a, b, y) },
            _ => outer_plain(a, b, y),
        }
    }

    /// [`outer_at`] at [`best`].
    pub fn outer(a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
        outer_at(best(), a, b, y)
    }

    /// Which implementation this CPU runs.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Level {
        /// Plain loops.
        Plain,
        /// AVX2.
        Avx2,
    }

    /// Every level this CPU can run, widest last.
    pub fn levels() -> Vec<Level> {
        let mut v = vec![Level::Plain];
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                v.push(Level::Avx2);
            }
        }
        v
    }

    /// The level [`dot`], [`outer`] and the experts' updates use: AVX2 + FMA if
    /// the CPU has them, else plain loops; `CGRAIL_KERNEL=plain` forces the
    /// plain loops. Both give the same bits; the variable exists to show
    /// that end to end and to time them.
    #[inline]
    pub fn best() -> Level {
        static CHOSEN: std::sync::OnceLock<Level> = std::sync::OnceLock::new();
        *CHOSEN.get_or_init(|| {
            let available = levels();
            let has = |l| available.contains(&l);
            match std::env::var("CGRAIL_KERNEL").as_deref() {
                Ok("plain") => Level::Plain,
                _ if has(Level::Avx2) => Level::Avx2,
                _ => Level::Plain,
            }
        })
    }

    /// `w . y` at `level` (which must be one of [`levels`]).
    pub fn dot_at(level: Level, w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
        match level {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `level` was detected on this CPU.
            Level::Avx2 => unsafe { x86::dot_avx2(w, y) },
            _ => dot_plain(w, y),
        }
    }

    /// `w . y` at [`best`].
    pub fn dot(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
        dot_at(best(), w, y)
    }

    /// Critic `+= gc y`, actor output `j` `+= ga_j y`; with `yn`, the five
    /// updated dot products at `yn` go to `dots` (critic first), at `level`.
    #[allow(clippy::too_many_arguments)]
    pub fn update_at(
        level: Level,
        critic: &mut [f64],
        actor: &mut [f64],
        gc: f64,
        ga: [f64; JOINTS],
        y: &[f64; UNITS],
        yn: Option<&[f64; UNITS]>,
        dots: &mut [f64; ROWS],
    ) {
        let w = rows(critic, actor);
        let g = [gc, ga[0], ga[1], ga[2], ga[3]];
        match (level, yn) {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `level` was detected on this CPU.
            (Level::Avx2, Some(yn)) => unsafe { x86::update_avx2::<true>(w, g, y, yn, dots) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            (Level::Avx2, None) => unsafe { x86::update_avx2::<false>(w, g, y, y, dots) },
            (_, Some(yn)) => update_plain::<true>(w, g, y, yn, dots),
            (_, None) => update_plain::<false>(w, g, y, y, dots),
        }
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

    /// Reproducible pseudo-random values in [-1, 1) (a 64-bit LCG).
    fn values(seed: u64, n: usize) -> Vec<f64> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect()
    }

    fn units(v: &[f64]) -> [f64; UNITS] {
        v[..UNITS].try_into().unwrap()
    }

    /// The documented order, written out from its definition.
    fn dot_by_definition(w: &[f64], y: &[f64]) -> f64 {
        let lane = |l: usize| {
            (0..UNITS)
                .filter(|i| i % 8 == l)
                .fold(0.0, |s, i| w[i].mul_add(y[i], s))
        };
        let t: Vec<f64> = (0..4).map(|l| lane(l) + lane(l + 4)).collect();
        (t[0] + t[1]) + (t[2] + t[3])
    }

    #[test]
    fn mul_add_is_the_correctly_rounded_fma() {
        // `f64::mul_add` (hardware FMA here, or the platform's fma) against
        // libm's software fma: both round once, so the bits must agree.
        let a = values(7, 20_000);
        let b = values(8, 20_000);
        let c = values(9, 20_000);
        for i in 0..a.len() {
            let (x, y, z) = (a[i], b[i] * 1e-7, c[i] * libm::exp2((i % 60) as f64 - 30.0));
            assert_eq!(
                x.mul_add(y, z).to_bits(),
                libm::fma(x, y, z).to_bits(),
                "{x} {y} {z}"
            );
        }
    }

    #[test]
    fn every_kernel_level_gives_the_documented_bits() {
        let levels = kernel::levels();
        assert_eq!(levels[0], kernel::Level::Plain);
        for seed in 1..20u64 {
            let w = units(&values(seed, UNITS));
            // Activations span many magnitudes, as the RBF's do.
            let y = units(
                &values(seed + 100, UNITS)
                    .iter()
                    .map(|v| libm::exp(-20.0 * v.abs()))
                    .collect::<Vec<_>>(),
            );
            let want = dot_by_definition(&w, &y);
            for &level in &levels {
                assert_eq!(
                    kernel::dot_at(level, &w, &y).to_bits(),
                    want.to_bits(),
                    "{level:?}"
                );
            }
            let yn = units(&values(seed + 200, UNITS));
            let critic0 = values(seed + 300, UNITS);
            let actor0 = values(seed + 400, UNITS * JOINTS);
            let g = values(seed + 500, 5);
            let mut reference = None;
            for &level in &levels {
                for with_dot in [true, false] {
                    let (mut c, mut a) = (critic0.clone(), actor0.clone());
                    let mut dots = [0.0; 5];
                    let ga = [g[1], g[2], g[3], g[4]];
                    kernel::update_at(
                        level,
                        &mut c,
                        &mut a,
                        g[0],
                        ga,
                        &y,
                        with_dot.then_some(&yn),
                        &mut dots,
                    );
                    // The update is w + g y per unit, whatever the level.
                    for i in 0..UNITS {
                        assert_eq!(c[i].to_bits(), g[0].mul_add(y[i], critic0[i]).to_bits());
                        for j in 0..JOINTS {
                            let k = j * UNITS + i;
                            assert_eq!(a[k].to_bits(), g[1 + j].mul_add(y[i], actor0[k]).to_bits());
                        }
                    }
                    if with_dot {
                        assert_eq!(dots[0].to_bits(), dot_by_definition(&c, &yn).to_bits());
                        for j in 0..JOINTS {
                            let want = dot_by_definition(&a[j * UNITS..(j + 1) * UNITS], &yn);
                            assert_eq!(dots[1 + j].to_bits(), want.to_bits(), "{level:?} row {j}");
                        }
                        let bits = dots.map(f64::to_bits);
                        assert_eq!(*reference.get_or_insert(bits), bits, "{level:?}");
                    }
                }
            }
        }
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
        a.actor[2 * UNITS + 9] = -0.7;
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
